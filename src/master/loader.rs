//! Loading an FMI 3.0 Co-Simulation binary: dlopen through libc, all 75 functions resolved once into a
//! typed table, and a safe [`FmuInstance`] wrapper over the calls a master makes.
//!
//! Every function is looked up when the library is opened and stored with its C signature
//! (`fmi3FunctionTypes.h`) in one table; a call goes through a typed field, with no look-up
//! or cast per call. `fmi3Boolean` values coming from the unit (`fmi3GetBoolean`, the out-arguments of
//! `fmi3DoStep`) are read as bytes, non-zero meaning true: C code may store any non-zero value in a
//! `bool` through a cast or a memcpy, which as a Rust `bool` would be undefined behaviour.
//!
//! The unit's log messages are routed to the master's log (standard error, or a user sink) prefixed
//! with the instance name. The instance is freed and the library unloaded when dropped.
//!
//! [`FmuInstance`] is the import side's instance (a unit loaded from an archive); the export side's
//! `crate::fmi::Instance` is what our own units' binaries create inside themselves.
#![allow(unsafe_code)]

use super::archive::{self, ArchiveError, UnpackedFmu};
use super::description::{DescriptionError, ImportedDescription};
use std::ffi::{c_char, c_void, CStr, CString};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// `fmi3Status`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    /// fmi3OK
    Ok = 0,
    /// fmi3Warning
    Warning = 1,
    /// fmi3Discard
    Discard = 2,
    /// fmi3Error
    Error = 3,
    /// fmi3Fatal
    Fatal = 4,
}

impl Status {
    fn from_raw(v: i32) -> Status {
        match v {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            _ => Status::Fatal,
        }
    }
}

// C types of fmi3PlatformTypes.h as the table uses them. fmi3Boolean passed by value is C `bool`, which
// Rust's `bool` matches; behind a pointer it is `CBool` (a byte) so that what the unit writes is read as
// a byte.
type Inst = *mut c_void;
type Env = *mut c_void;
type State = *mut c_void;
type Vrs = *const u32;
type CStrP = *const c_char;
type CBool = u8;
type St = i32;
type Enum = i32;
type LogCb = unsafe extern "C" fn(Env, St, CStrP, CStrP);
type IntermediateCb = unsafe extern "C" fn(Env, f64, bool, bool, bool, bool, *mut CBool, *mut f64);
type ClockCb = unsafe extern "C" fn(Env);
type LockCb = unsafe extern "C" fn();

/// Declares `Fmi3Functions` (one typed field per function), [`FMI3_FUNCTIONS`] (the names in the
/// standard's order) and the resolver, from one list, so that a name and its signature never part.
macro_rules! fmi3_functions {
    ($n:literal; $( $field:ident = $sym:literal : fn($($arg:ty),* $(,)?) $(-> $ret:ty)? ;)*) => {
        /// Every function of FMI 3.0 with its signature from `fmi3FunctionTypes.h`, resolved once when
        /// the library is opened. The master calls the Co-Simulation subset; the others are resolved
        /// to check that the binary is complete, as the standard requires.
        #[allow(dead_code)]
        struct Fmi3Functions {
            $( $field: unsafe extern "C" fn($($arg),*) $(-> $ret)?, )*
        }

        /// The functions of FMI 3.0 (`fmi3Functions.h`), all of which a unit must export.
        pub const FMI3_FUNCTIONS: [&str; $n] = [$($sym),*];

        impl Fmi3Functions {
            /// Resolve every function in `handle`, in the standard's order: the first missing one is named.
            fn resolve(handle: *mut c_void, label: &str) -> Result<Self, LoadError> {
                Ok(Self { $( $field: {
                    let p = lookup(handle, $sym, label)?;
                    // SAFETY: p is the non-NULL address of the binary's `$sym`, which FMI 3.0 defines as
                    // a function of exactly this signature; on the POSIX platforms dlsym serves, a
                    // function pointer has the size and representation of a data pointer (transmute
                    // checks the size at compile time).
                    unsafe { std::mem::transmute::<*mut c_void, unsafe extern "C" fn($($arg),*) $(-> $ret)?>(p) }
                }, )* })
            }
        }
    };
}

fmi3_functions! { 75;
    get_version = "fmi3GetVersion": fn() -> CStrP;
    set_debug_logging = "fmi3SetDebugLogging": fn(Inst, bool, usize, *const CStrP) -> St;
    instantiate_model_exchange = "fmi3InstantiateModelExchange": fn(CStrP, CStrP, CStrP, bool, bool, Env, Option<LogCb>) -> Inst;
    instantiate_co_simulation = "fmi3InstantiateCoSimulation":
        fn(CStrP, CStrP, CStrP, bool, bool, bool, bool, Vrs, usize, Env, Option<LogCb>, Option<IntermediateCb>) -> Inst;
    instantiate_scheduled_execution = "fmi3InstantiateScheduledExecution":
        fn(CStrP, CStrP, CStrP, bool, bool, Env, Option<LogCb>, Option<ClockCb>, Option<LockCb>, Option<LockCb>) -> Inst;
    free_instance = "fmi3FreeInstance": fn(Inst);
    enter_initialization_mode = "fmi3EnterInitializationMode": fn(Inst, bool, f64, f64, bool, f64) -> St;
    exit_initialization_mode = "fmi3ExitInitializationMode": fn(Inst) -> St;
    enter_event_mode = "fmi3EnterEventMode": fn(Inst) -> St;
    terminate = "fmi3Terminate": fn(Inst) -> St;
    reset = "fmi3Reset": fn(Inst) -> St;
    get_float32 = "fmi3GetFloat32": fn(Inst, Vrs, usize, *mut f32, usize) -> St;
    get_float64 = "fmi3GetFloat64": fn(Inst, Vrs, usize, *mut f64, usize) -> St;
    get_int8 = "fmi3GetInt8": fn(Inst, Vrs, usize, *mut i8, usize) -> St;
    get_uint8 = "fmi3GetUInt8": fn(Inst, Vrs, usize, *mut u8, usize) -> St;
    get_int16 = "fmi3GetInt16": fn(Inst, Vrs, usize, *mut i16, usize) -> St;
    get_uint16 = "fmi3GetUInt16": fn(Inst, Vrs, usize, *mut u16, usize) -> St;
    get_int32 = "fmi3GetInt32": fn(Inst, Vrs, usize, *mut i32, usize) -> St;
    get_uint32 = "fmi3GetUInt32": fn(Inst, Vrs, usize, *mut u32, usize) -> St;
    get_int64 = "fmi3GetInt64": fn(Inst, Vrs, usize, *mut i64, usize) -> St;
    get_uint64 = "fmi3GetUInt64": fn(Inst, Vrs, usize, *mut u64, usize) -> St;
    get_boolean = "fmi3GetBoolean": fn(Inst, Vrs, usize, *mut CBool, usize) -> St;
    get_string = "fmi3GetString": fn(Inst, Vrs, usize, *mut CStrP, usize) -> St;
    get_binary = "fmi3GetBinary": fn(Inst, Vrs, usize, *mut usize, *mut *const u8, usize) -> St;
    get_clock = "fmi3GetClock": fn(Inst, Vrs, usize, *mut CBool) -> St;
    set_float32 = "fmi3SetFloat32": fn(Inst, Vrs, usize, *const f32, usize) -> St;
    set_float64 = "fmi3SetFloat64": fn(Inst, Vrs, usize, *const f64, usize) -> St;
    set_int8 = "fmi3SetInt8": fn(Inst, Vrs, usize, *const i8, usize) -> St;
    set_uint8 = "fmi3SetUInt8": fn(Inst, Vrs, usize, *const u8, usize) -> St;
    set_int16 = "fmi3SetInt16": fn(Inst, Vrs, usize, *const i16, usize) -> St;
    set_uint16 = "fmi3SetUInt16": fn(Inst, Vrs, usize, *const u16, usize) -> St;
    set_int32 = "fmi3SetInt32": fn(Inst, Vrs, usize, *const i32, usize) -> St;
    set_uint32 = "fmi3SetUInt32": fn(Inst, Vrs, usize, *const u32, usize) -> St;
    set_int64 = "fmi3SetInt64": fn(Inst, Vrs, usize, *const i64, usize) -> St;
    set_uint64 = "fmi3SetUInt64": fn(Inst, Vrs, usize, *const u64, usize) -> St;
    set_boolean = "fmi3SetBoolean": fn(Inst, Vrs, usize, *const CBool, usize) -> St;
    set_string = "fmi3SetString": fn(Inst, Vrs, usize, *const CStrP, usize) -> St;
    set_binary = "fmi3SetBinary": fn(Inst, Vrs, usize, *const usize, *const *const u8, usize) -> St;
    set_clock = "fmi3SetClock": fn(Inst, Vrs, usize, *const CBool) -> St;
    get_number_of_variable_dependencies = "fmi3GetNumberOfVariableDependencies": fn(Inst, u32, *mut usize) -> St;
    get_variable_dependencies = "fmi3GetVariableDependencies":
        fn(Inst, u32, *mut usize, *mut u32, *mut usize, *mut Enum, usize) -> St;
    get_fmu_state = "fmi3GetFMUState": fn(Inst, *mut State) -> St;
    set_fmu_state = "fmi3SetFMUState": fn(Inst, State) -> St;
    free_fmu_state = "fmi3FreeFMUState": fn(Inst, *mut State) -> St;
    serialized_fmu_state_size = "fmi3SerializedFMUStateSize": fn(Inst, State, *mut usize) -> St;
    serialize_fmu_state = "fmi3SerializeFMUState": fn(Inst, State, *mut u8, usize) -> St;
    deserialize_fmu_state = "fmi3DeserializeFMUState": fn(Inst, *const u8, usize, *mut State) -> St;
    get_directional_derivative = "fmi3GetDirectionalDerivative":
        fn(Inst, Vrs, usize, Vrs, usize, *const f64, usize, *mut f64, usize) -> St;
    get_adjoint_derivative = "fmi3GetAdjointDerivative":
        fn(Inst, Vrs, usize, Vrs, usize, *const f64, usize, *mut f64, usize) -> St;
    enter_configuration_mode = "fmi3EnterConfigurationMode": fn(Inst) -> St;
    exit_configuration_mode = "fmi3ExitConfigurationMode": fn(Inst) -> St;
    get_interval_decimal = "fmi3GetIntervalDecimal": fn(Inst, Vrs, usize, *mut f64, *mut Enum) -> St;
    get_interval_fraction = "fmi3GetIntervalFraction": fn(Inst, Vrs, usize, *mut u64, *mut u64, *mut Enum) -> St;
    get_shift_decimal = "fmi3GetShiftDecimal": fn(Inst, Vrs, usize, *mut f64) -> St;
    get_shift_fraction = "fmi3GetShiftFraction": fn(Inst, Vrs, usize, *mut u64, *mut u64) -> St;
    set_interval_decimal = "fmi3SetIntervalDecimal": fn(Inst, Vrs, usize, *const f64) -> St;
    set_interval_fraction = "fmi3SetIntervalFraction": fn(Inst, Vrs, usize, *const u64, *const u64) -> St;
    set_shift_decimal = "fmi3SetShiftDecimal": fn(Inst, Vrs, usize, *const f64) -> St;
    set_shift_fraction = "fmi3SetShiftFraction": fn(Inst, Vrs, usize, *const u64, *const u64) -> St;
    evaluate_discrete_states = "fmi3EvaluateDiscreteStates": fn(Inst) -> St;
    update_discrete_states = "fmi3UpdateDiscreteStates":
        fn(Inst, *mut CBool, *mut CBool, *mut CBool, *mut CBool, *mut CBool, *mut f64) -> St;
    enter_continuous_time_mode = "fmi3EnterContinuousTimeMode": fn(Inst) -> St;
    completed_integrator_step = "fmi3CompletedIntegratorStep": fn(Inst, bool, *mut CBool, *mut CBool) -> St;
    set_time = "fmi3SetTime": fn(Inst, f64) -> St;
    set_continuous_states = "fmi3SetContinuousStates": fn(Inst, *const f64, usize) -> St;
    get_continuous_state_derivatives = "fmi3GetContinuousStateDerivatives": fn(Inst, *mut f64, usize) -> St;
    get_event_indicators = "fmi3GetEventIndicators": fn(Inst, *mut f64, usize) -> St;
    get_continuous_states = "fmi3GetContinuousStates": fn(Inst, *mut f64, usize) -> St;
    get_nominals_of_continuous_states = "fmi3GetNominalsOfContinuousStates": fn(Inst, *mut f64, usize) -> St;
    get_number_of_event_indicators = "fmi3GetNumberOfEventIndicators": fn(Inst, *mut usize) -> St;
    get_number_of_continuous_states = "fmi3GetNumberOfContinuousStates": fn(Inst, *mut usize) -> St;
    enter_step_mode = "fmi3EnterStepMode": fn(Inst) -> St;
    get_output_derivatives = "fmi3GetOutputDerivatives": fn(Inst, Vrs, usize, *const i32, *mut f64, usize) -> St;
    do_step = "fmi3DoStep": fn(Inst, f64, f64, bool, *mut CBool, *mut CBool, *mut CBool, *mut f64) -> St;
    activate_model_partition = "fmi3ActivateModelPartition": fn(Inst, u32, f64) -> St;
}

/// The address of `name` in the library `handle`, or the error naming it.
fn lookup(handle: *mut c_void, name: &'static str, label: &str) -> Result<*mut c_void, LoadError> {
    let missing = || LoadError::MissingSymbol { path: label.into(), symbol: name };
    let cname = CString::new(name).map_err(|_| missing())?;
    // SAFETY: handle is a live dlopen handle (Library::open holds it) and cname a NUL-terminated string.
    let p = unsafe { libc::dlsym(handle, cname.as_ptr()) };
    if p.is_null() { Err(missing()) } else { Ok(p) }
}

/// Errors of loading and calling a unit.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// Unpacking failed.
    #[error(transparent)]
    Archive(#[from] ArchiveError),
    /// The model description is broken.
    #[error(transparent)]
    Description(#[from] DescriptionError),
    /// The binary for this platform is missing.
    #[error("{fmu}: expected the binary binaries/x86_64-linux/{id}.so but it is missing")]
    NoBinary {
        /// The FMU.
        fmu: String,
        /// The modelIdentifier.
        id: String,
    },
    /// dlopen failed.
    #[error("{path}: cannot load the shared library: {message}")]
    Dlopen {
        /// The binary.
        path: String,
        /// dlerror's text.
        message: String,
    },
    /// A function of the standard is not exported.
    #[error("{path}: expected the FMI 3.0 function {symbol} but the binary does not export it")]
    MissingSymbol {
        /// The binary.
        path: String,
        /// The missing name.
        symbol: &'static str,
    },
    /// fmi3InstantiateCoSimulation returned NULL.
    #[error("{instance}: fmi3InstantiateCoSimulation returned NULL (see the unit's log above)")]
    Instantiate {
        /// Instance name.
        instance: String,
    },
    /// A call returned fmi3Error or fmi3Fatal (or a Discard where the master cannot accept one).
    #[error("{instance}: {function} returned {status:?}{detail}")]
    Call {
        /// Instance name.
        instance: String,
        /// The FMI function.
        function: &'static str,
        /// Its status.
        status: Status,
        /// Extra context (variable names), may be empty.
        detail: String,
    },
    /// A variable name is unknown to the unit.
    #[error("{instance}: no variable named \"{name}\" in its model description")]
    UnknownVariable {
        /// Instance name.
        instance: String,
        /// The name asked for.
        name: String,
    },
}

/// Where unit log messages go: `(instance name, status, category, message)`.
pub type LogSink = Arc<dyn Fn(&str, Status, &str, &str) + Send + Sync>;

struct LogEnv {
    name: String,
    sink: LogSink,
    /// Messages at fmi3Error or above since the last take, to attach to errors.
    last_errors: Mutex<Vec<String>>,
}

/// The `fmi3LogMessageCallback` handed to every instance: forwards to the instance's [`LogSink`].
///
/// # Safety
/// `env` is NULL or the `LogEnv` of a live [`FmuInstance`]; `category` and `message` are NULL or
/// NUL-terminated strings valid for the call (as the standard requires of the unit).
unsafe extern "C" fn log_trampoline(env: *mut c_void, status: i32, category: *const c_char, message: *const c_char) {
    if env.is_null() {
        return;
    }
    // SAFETY: env is the LogEnv boxed by Fmu::instantiate and owned by the FmuInstance, alive until
    // after fmi3FreeInstance returns.
    let env = unsafe { &*(env as *const LogEnv) };
    let text = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: non-NULL: a NUL-terminated string valid for this call (see the function's contract).
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let (cat, msg) = (text(category), text(message));
    let st = Status::from_raw(status);
    if st >= Status::Error {
        if let Ok(mut v) = env.last_errors.lock() {
            v.push(msg.clone());
        }
    }
    // A panicking sink must not unwind into the unit's C frames.
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| (env.sink)(&env.name, st, &cat, &msg)));
}

/// A loaded library with every FMI 3.0 function resolved.
pub struct Library {
    handle: *mut c_void,
    path: PathBuf,
    api: Fmi3Functions,
}

// SAFETY: the handle and the function pointers are plain addresses, written once by `open` and only
// read until dlclose (in `drop`, when the last holder is gone); the functions themselves are called only
// through an FmuInstance, one thread at a time per instance.
unsafe impl Send for Library {}
// SAFETY: as above: shared references only read the handle and the function pointers.
unsafe impl Sync for Library {}

impl Library {
    /// dlopen `path` and resolve all 75 functions.
    pub fn open(path: &Path) -> Result<Self, LoadError> {
        let label = path.display().to_string();
        let c = CString::new(path.as_os_str().as_encoded_bytes()).map_err(|_| LoadError::Dlopen {
            path: label.clone(),
            message: "path contains a NUL byte".into(),
        })?;
        // SAFETY: c is a valid NUL-terminated path; RTLD_LOCAL keeps the unit's symbols out of the
        // global namespace, so two units exporting the same names do not clash.
        let handle = unsafe { libc::dlopen(c.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
        if handle.is_null() {
            // SAFETY: dlerror returns a thread-local message or NULL.
            let msg = unsafe { libc::dlerror() };
            let message = if msg.is_null() {
                "unknown error".into()
            } else {
                // SAFETY: a non-NULL dlerror result is a NUL-terminated string valid until the next dl* call.
                unsafe { CStr::from_ptr(msg) }.to_string_lossy().into_owned()
            };
            return Err(LoadError::Dlopen { path: label, message });
        }
        match Fmi3Functions::resolve(handle, &label) {
            Ok(api) => Ok(Library { handle, path: path.to_path_buf(), api }),
            Err(e) => {
                // SAFETY: handle came from dlopen above and nothing resolved from it is kept.
                unsafe { libc::dlclose(handle) };
                Err(e)
            }
        }
    }

    /// `fmi3GetVersion`.
    pub fn version(&self) -> String {
        // SAFETY: the function takes no argument and returns a static C string or NULL.
        let p = unsafe { (self.api.get_version)() };
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: non-NULL: a NUL-terminated string that lives as long as the library.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    }

    /// The binary's path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for Library {
    fn drop(&mut self) {
        // SAFETY: every instance made from this library holds an Arc to it and is freed first.
        unsafe { libc::dlclose(self.handle) };
    }
}

/// An FMU on disk, unpacked, described and loaded.
pub struct Fmu {
    /// The unit's description.
    pub description: ImportedDescription,
    library: Arc<Library>,
    unpacked: Arc<UnpackedFmu>,
    label: String,
}

impl Fmu {
    /// Unpack, parse and dlopen an `.fmu` file.
    pub fn load(path: &Path) -> Result<Self, LoadError> {
        let label = path.display().to_string();
        let unpacked = archive::unpack(path)?;
        let xml = unpacked.model_description()?;
        let description = ImportedDescription::parse(&xml, &format!("{label}!/modelDescription.xml"))?;
        let bin = unpacked.dir().join("binaries").join("x86_64-linux").join(format!("{}.so", description.model_identifier));
        if !bin.is_file() {
            return Err(LoadError::NoBinary { fmu: label, id: description.model_identifier.clone() });
        }
        let library = Arc::new(Library::open(&bin)?);
        Ok(Fmu { description, library, unpacked: Arc::new(unpacked), label })
    }

    /// The loaded library.
    pub fn library(&self) -> &Library {
        &self.library
    }

    /// The FMU file this came from.
    pub fn label(&self) -> &str {
        &self.label
    }

    /// The directory the FMU is unpacked in (removed when the last of this `Fmu` and its instances goes).
    pub fn unpacked_dir(&self) -> &Path {
        self.unpacked.dir()
    }

    /// Instantiate for Co-Simulation; log messages go to `sink` under `name`.
    pub fn instantiate(&self, name: &str, logging_on: bool, sink: LogSink) -> Result<FmuInstance, LoadError> {
        let env = Box::new(LogEnv { name: name.to_string(), sink, last_errors: Mutex::new(Vec::new()) });
        let mut res = self.unpacked.resources().display().to_string();
        res.push('/');
        let cname = CString::new(name).map_err(|_| LoadError::Instantiate { instance: name.into() })?;
        let ctoken = CString::new(self.description.instantiation_token.clone()).map_err(|_| LoadError::Instantiate { instance: name.into() })?;
        let cres = CString::new(res).map_err(|_| LoadError::Instantiate { instance: name.into() })?;
        let env_ptr = &*env as *const LogEnv as *mut c_void;
        let log: LogCb = log_trampoline;
        // SAFETY: every string is NUL-terminated and outlives the call; env_ptr stays valid as long as
        // the FmuInstance (it owns the Box); no intermediate variables are requested (NULL, 0).
        let inst = unsafe {
            (self.library.api.instantiate_co_simulation)(
                cname.as_ptr(), ctoken.as_ptr(), cres.as_ptr(), false, logging_on, false, false, std::ptr::null(), 0, env_ptr,
                Some(log), None,
            )
        };
        if inst.is_null() {
            return Err(LoadError::Instantiate { instance: name.into() });
        }
        Ok(FmuInstance { inst, env, library: self.library.clone(), _unpacked: self.unpacked.clone(), name: name.into() })
    }
}

/// An opaque saved state of an instance; freed with the instance or by [`FmuInstance::free_state`].
pub struct SavedState(*mut c_void);

// SAFETY: the state belongs to its instance and is only passed back to that instance's functions (by
// whichever thread holds the instance at the time, one at a time).
unsafe impl Send for SavedState {}

/// A Co-Simulation instance of an imported unit (the import side's counterpart of the unit's own
/// `crate::fmi::Instance`): every call checks the status and turns an error into a [`LoadError`]
/// naming the instance, the function and what the unit logged.
pub struct FmuInstance {
    inst: Inst,
    env: Box<LogEnv>,
    library: Arc<Library>,
    _unpacked: Arc<UnpackedFmu>,
    name: String,
}

// SAFETY: an instance is used from one thread at a time (&mut self on every call); FMI 3.0 allows an
// instance to move between threads as long as calls are not concurrent.
unsafe impl Send for FmuInstance {}

impl FmuInstance {
    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    fn api(&self) -> &Fmi3Functions {
        &self.library.api
    }

    fn check(&self, function: &'static str, raw: i32, detail: impl FnOnce() -> String) -> Result<Status, LoadError> {
        let status = Status::from_raw(raw);
        if status >= Status::Error {
            let logged = self.env.last_errors.lock().map(|mut v| std::mem::take(&mut *v)).unwrap_or_default();
            let mut d = detail();
            if !logged.is_empty() {
                d.push_str(": ");
                d.push_str(&logged.join("; "));
            }
            return Err(LoadError::Call { instance: self.name.clone(), function, status, detail: d });
        }
        Ok(status)
    }

    /// `fmi3EnterInitializationMode`.
    pub fn enter_initialization(&mut self, start: f64, stop: Option<f64>, tolerance: Option<f64>) -> Result<(), LoadError> {
        // SAFETY: inst is live; scalars only.
        let r = unsafe {
            (self.api().enter_initialization_mode)(self.inst, tolerance.is_some(), tolerance.unwrap_or(0.0), start, stop.is_some(), stop.unwrap_or(0.0))
        };
        self.check("fmi3EnterInitializationMode", r, String::new).map(|_| ())
    }

    /// `fmi3ExitInitializationMode`.
    pub fn exit_initialization(&mut self) -> Result<(), LoadError> {
        // SAFETY: inst is live; the function takes only the instance.
        let r = unsafe { (self.api().exit_initialization_mode)(self.inst) };
        self.check("fmi3ExitInitializationMode", r, String::new).map(|_| ())
    }

    /// `fmi3Terminate`.
    pub fn terminate(&mut self) -> Result<(), LoadError> {
        // SAFETY: inst is live; the function takes only the instance.
        let r = unsafe { (self.api().terminate)(self.inst) };
        self.check("fmi3Terminate", r, String::new).map(|_| ())
    }

    /// `fmi3Reset`.
    pub fn reset(&mut self) -> Result<(), LoadError> {
        // SAFETY: inst is live; the function takes only the instance.
        let r = unsafe { (self.api().reset)(self.inst) };
        self.check("fmi3Reset", r, String::new).map(|_| ())
    }

    /// `fmi3GetFloat64` for scalar variables.
    pub fn get_f64(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), LoadError> {
        assert_eq!(vrs.len(), out.len());
        // SAFETY: both arrays have vrs.len() elements (scalars: nValues = nValueReferences).
        let r = unsafe { (self.api().get_float64)(self.inst, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len()) };
        self.check("fmi3GetFloat64", r, || vr_list(vrs)).map(|_| ())
    }

    /// `fmi3GetDirectionalDerivative`: `out[i]` = Σ_j ∂unknowns[i]/∂knowns[j]·seed[j].
    pub fn directional_derivative(&mut self, unknowns: &[u32], knowns: &[u32], seed: &[f64], out: &mut [f64]) -> Result<(), LoadError> {
        assert_eq!(knowns.len(), seed.len());
        assert_eq!(unknowns.len(), out.len());
        // SAFETY: every array has the length passed with it.
        let r = unsafe {
            (self.api().get_directional_derivative)(self.inst, unknowns.as_ptr(), unknowns.len(), knowns.as_ptr(), knowns.len(), seed.as_ptr(), seed.len(), out.as_mut_ptr(), out.len())
        };
        self.check("fmi3GetDirectionalDerivative", r, || vr_list(knowns)).map(|_| ())
    }

    /// `fmi3SetFloat64` for scalar variables.
    pub fn set_f64(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), LoadError> {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: as get_f64.
        let r = unsafe { (self.api().set_float64)(self.inst, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len()) };
        self.check("fmi3SetFloat64", r, || vr_list(vrs)).map(|_| ())
    }

    /// `fmi3GetInt32` for scalar variables.
    pub fn get_i32(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), LoadError> {
        assert_eq!(vrs.len(), out.len());
        // SAFETY: as get_f64.
        let r = unsafe { (self.api().get_int32)(self.inst, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len()) };
        self.check("fmi3GetInt32", r, || format!(" for vrs {vrs:?}")).map(|_| ())
    }

    /// `fmi3SetInt32` for scalar variables.
    pub fn set_i32(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), LoadError> {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: as get_f64.
        let r = unsafe { (self.api().set_int32)(self.inst, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len()) };
        self.check("fmi3SetInt32", r, || format!(" for vrs {vrs:?}")).map(|_| ())
    }

    /// `fmi3GetInt64` for scalar variables.
    pub fn get_i64(&mut self, vrs: &[u32], out: &mut [i64]) -> Result<(), LoadError> {
        assert_eq!(vrs.len(), out.len());
        // SAFETY: as get_f64.
        let r = unsafe { (self.api().get_int64)(self.inst, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len()) };
        self.check("fmi3GetInt64", r, || format!(" for vrs {vrs:?}")).map(|_| ())
    }

    /// `fmi3SetInt64` for scalar variables.
    pub fn set_i64(&mut self, vrs: &[u32], values: &[i64]) -> Result<(), LoadError> {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: as get_f64.
        let r = unsafe { (self.api().set_int64)(self.inst, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len()) };
        self.check("fmi3SetInt64", r, || format!(" for vrs {vrs:?}")).map(|_| ())
    }

    /// `fmi3GetBoolean` for scalar variables: each byte the unit writes is true when non-zero.
    pub fn get_bool(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), LoadError> {
        assert_eq!(vrs.len(), out.len());
        let mut bytes = vec![0 as CBool; out.len()];
        // SAFETY: as get_f64; the unit writes one byte (C bool) per value into `bytes`.
        let r = unsafe { (self.api().get_boolean)(self.inst, vrs.as_ptr(), vrs.len(), bytes.as_mut_ptr(), bytes.len()) };
        self.check("fmi3GetBoolean", r, || format!(" for vrs {vrs:?}"))?;
        for (o, b) in out.iter_mut().zip(&bytes) {
            *o = *b != 0;
        }
        Ok(())
    }

    /// `fmi3SetBoolean` for scalar variables.
    pub fn set_bool(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), LoadError> {
        assert_eq!(vrs.len(), values.len());
        let bytes: Vec<CBool> = values.iter().map(|&b| CBool::from(b)).collect();
        // SAFETY: as get_f64; C bool is one byte holding 0 or 1.
        let r = unsafe { (self.api().set_boolean)(self.inst, vrs.as_ptr(), vrs.len(), bytes.as_ptr(), bytes.len()) };
        self.check("fmi3SetBoolean", r, || format!(" for vrs {vrs:?}")).map(|_| ())
    }

    /// `fmi3SetString` for one variable.
    pub fn set_string(&mut self, vr: u32, value: &str) -> Result<(), LoadError> {
        let c = CString::new(value).map_err(|_| LoadError::Call {
            instance: self.name.clone(),
            function: "fmi3SetString",
            status: Status::Error,
            detail: format!(" for vr {vr}: the value contains a NUL byte"),
        })?;
        let p = c.as_ptr();
        // SAFETY: one vr, one NUL-terminated string alive across the call.
        let r = unsafe { (self.api().set_string)(self.inst, &vr, 1, &p, 1) };
        self.check("fmi3SetString", r, || format!(" for vr {vr}")).map(|_| ())
    }

    /// `fmi3DoStep`. Returns the status (Ok, Warning or Discard) and whether the unit asked to terminate.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(Status, bool), LoadError> {
        let (mut ev, mut term, mut early, mut last): (CBool, CBool, CBool, f64) = (0, 0, 0, 0.0);
        // SAFETY: inst is live; the out-pointers point to locals of the C types.
        let r = unsafe { (self.api().do_step)(self.inst, t, h, false, &mut ev, &mut term, &mut early, &mut last) };
        let st = self.check("fmi3DoStep", r, || format!(" at t = {t} s, h = {h} s"))?;
        Ok((st, term != 0))
    }

    /// `fmi3GetFMUState`, into a new or a reused state.
    pub fn get_state(&mut self, reuse: Option<SavedState>) -> Result<SavedState, LoadError> {
        let mut p = reuse.map(|s| s.0).unwrap_or(std::ptr::null_mut());
        // SAFETY: p is NULL or a state of this instance, which the unit then overwrites in place.
        let r = unsafe { (self.api().get_fmu_state)(self.inst, &mut p) };
        self.check("fmi3GetFMUState", r, String::new)?;
        Ok(SavedState(p))
    }

    /// `fmi3SetFMUState`.
    pub fn set_state(&mut self, s: &SavedState) -> Result<(), LoadError> {
        // SAFETY: s.0 was returned by fmi3GetFMUState of this instance and not yet freed.
        let r = unsafe { (self.api().set_fmu_state)(self.inst, s.0) };
        self.check("fmi3SetFMUState", r, String::new).map(|_| ())
    }

    /// `fmi3FreeFMUState`.
    pub fn free_state(&mut self, s: SavedState) -> Result<(), LoadError> {
        let mut p = s.0;
        // SAFETY: p was returned by fmi3GetFMUState of this instance; it is consumed here.
        let r = unsafe { (self.api().free_fmu_state)(self.inst, &mut p) };
        self.check("fmi3FreeFMUState", r, String::new).map(|_| ())
    }
}

impl Drop for FmuInstance {
    fn drop(&mut self) {
        // SAFETY: inst is live and freed exactly once; env outlives this call (dropped after).
        unsafe { (self.api().free_instance)(self.inst) };
    }
}

/// A log sink that writes `[instance] STATUS category: message` to standard error.
pub fn stderr_sink() -> LogSink {
    Arc::new(|name, status, cat, msg| eprintln!("[{name}] {status:?} {cat}: {msg}"))
}

/// " for vr 3" or " for 128 value references (first 100)": short enough for an error message.
fn vr_list(vrs: &[u32]) -> String {
    match vrs {
        [one] => format!(" for vr {one}"),
        _ => format!(" for {} value references (first {})", vrs.len(), vrs.first().copied().unwrap_or(0)),
    }
}
