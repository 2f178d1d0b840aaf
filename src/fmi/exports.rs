//! The 75 functions of `fmi3Functions.h`, exported unprefixed from the cdylib.
//!
//! Every export is written through the one macro [`fmi_fn!`]: it null-checks the instance, traces
//! the call (log category `logCalls`), and runs the body under [`Instance::guarded`] (a panic becomes
//! fmi3Fatal with a log message, an error fmi3Error with a message). The bodies only turn C arguments
//! into Rust values (NULL pointers with a non-zero length are refused with a message) and call the
//! safe [`Instance`] API. The units are picked by instantiationToken among those the crate root
//! registers with [`register_units!`](crate::register_units) (this layer never names them).
#![allow(unsafe_code)]
#![allow(non_snake_case)]
#![allow(clippy::missing_safety_doc)]
// Every unsafe operation in an unsafe fn sits in its own `unsafe` block with a SAFETY line.
#![deny(unsafe_op_in_unsafe_fn)]

use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use super::abi::*;
use super::instance::{CallResult, InstantiateArgs, Instance, LogFn};
use super::model::{Unit, Value, VarType};
use super::state::Snapshot;

/// `fmi3Version` of `fmi3Functions.h`.
pub const FMI_VERSION: &CStr = c"3.0";

/// The units this library serves, as registered at the crate root.
fn units() -> &'static [Unit] {
    crate::registered_units()
}

/// Wraps an importer-owned pointer so that the logging closure can be `Send`.
struct Env(fmi3InstanceEnvironment);
// SAFETY: the environment pointer is only handed back to the importer's own callback; the standard
// makes the importer responsible for its thread safety.
unsafe impl Send for Env {}

/// A [`LogFn`] that calls the importer's `logMessage` callback (None if that is NULL).
fn c_logger(cb: fmi3LogMessageCallback, env: fmi3InstanceEnvironment) -> Option<LogFn> {
    let cb = cb?;
    let env = Env(env);
    Some(Box::new(move |status, category, message| {
        let category = CString::new(category.replace('\0', " ")).unwrap_or_default();
        let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
        let env = &env;
        // SAFETY: `cb` is the importer's callback with the signature of fmi3LogMessageCallback; both
        // strings are NUL-terminated and outlive the call.
        unsafe { cb(env.0, status, category.as_ptr(), message.as_ptr()) }
    }))
}

/// `ptr[..n]` as a slice; NULL is accepted only for `n == 0`.
///
/// # Safety
/// A non-NULL `ptr` must point to `n` readable values of `T` that live for `'a`.
unsafe fn slice<'a, T>(ptr: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(format!("expected a non-NULL array {what} of {n} elements but was NULL"));
    }
    // SAFETY: non-NULL, and the caller guarantees n readable elements.
    Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
}

/// `ptr[..n]` as a mutable slice; NULL is accepted only for `n == 0`.
///
/// # Safety
/// A non-NULL `ptr` must point to `n` writable values of `T`, not aliased, that live for `'a`.
unsafe fn slice_mut<'a, T>(ptr: *mut T, n: usize, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() {
        return Err(format!("expected a non-NULL array {what} of {n} elements but was NULL"));
    }
    // SAFETY: non-NULL, and the caller guarantees n writable, unaliased elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
}

/// A C string as `&str`; `None` for NULL, an error for invalid UTF-8.
///
/// # Safety
/// A non-NULL `p` must point to a NUL-terminated string.
unsafe fn opt_str<'a>(p: *const c_char, what: &str) -> Result<Option<&'a str>, String> {
    if p.is_null() {
        return Ok(None);
    }
    // SAFETY: non-NULL and NUL-terminated by the caller's contract.
    let s = unsafe { CStr::from_ptr(p) };
    s.to_str().map(Some).map_err(|e| format!("expected {what} in UTF-8 but it is not: {e}"))
}

/// A non-NULL out pointer as a reference; NULL is refused with a message.
///
/// # Safety
/// A non-NULL `p` must point to a writable, properly aligned `T`, not aliased for `'a` (the standard
/// requires this of every out pointer an importer passes).
unsafe fn out_ptr<'a, T>(p: *mut T, what: &str) -> Result<&'a mut T, String> {
    // SAFETY: non-NULL is checked by as_mut; writable, aligned and unaliased by the caller's contract.
    unsafe { p.as_mut() }.ok_or_else(|| format!("expected a non-NULL pointer {what} but was NULL"))
}

/// A C `bool` that came in by value or in an array, read as a byte: any non-zero byte is true (a
/// Rust `bool` holding a byte other than 0 or 1 would be undefined behaviour).
fn c_bool(b: fmi3Boolean) -> bool {
    b != 0
}

/// Tag that marks memory as a saved FMU state of this library.
const STATE_TAG: u64 = 0x5242_5354_4154_4531; // "RBSTATE1"

/// What an `fmi3FMUState` points to.
struct StateBox {
    tag: u64,
    snapshot: Snapshot,
}

/// The state a non-NULL `fmi3FMUState` points to; NULL and a foreign tag are refused.
///
/// # Safety
/// A non-NULL `p` must be a state this library returned from fmi3GetFMUState or
/// fmi3DeserializeFMUState and that was not freed (the standard's contract with the importer), not
/// used through another reference for `'a`. The tag check catches some misuse, not all.
unsafe fn state_ref<'a>(p: fmi3FMUState) -> Result<&'a mut StateBox, String> {
    // SAFETY: by the caller's contract a non-NULL p points to a live StateBox of this library.
    let b = unsafe { p.cast::<StateBox>().as_mut() }.ok_or_else(|| "expected a non-NULL FMUState but was NULL".to_string())?;
    if b.tag != STATE_TAG {
        return Err(format!("expected an FMUState of this library (tag {STATE_TAG:#x}) but found tag {:#x}", b.tag));
    }
    Ok(b)
}

/// Store `snapshot` in `*slot`, reusing the state already there (the standard allows passing a
/// previously returned state to be overwritten).
///
/// # Safety
/// `slot` must be NULL (refused) or point to a writable `fmi3FMUState` that is NULL or a live state of
/// this library (see [`state_ref`]).
unsafe fn store_state(slot: *mut fmi3FMUState, snapshot: Snapshot) -> CallResult {
    // SAFETY: slot is writable by the caller's contract; NULL is refused.
    let slot = unsafe { out_ptr(slot, "FMUState") }?;
    if slot.is_null() {
        *slot = Box::into_raw(Box::new(StateBox { tag: STATE_TAG, snapshot })).cast();
    } else {
        // SAFETY: a non-NULL *slot is a live state of this library by the caller's contract.
        unsafe { state_ref(*slot) }?.snapshot = snapshot;
    }
    Ok(fmi3Status::fmi3OK)
}

/// The one wrapper of every export. Arms:
/// - `fn name(instance, args..) |inst| body`: instance functions returning `fmi3Status`;
/// - `free fn name(instance)`: `fmi3FreeInstance`;
/// - `static fn name(args..) -> T, on_panic: value, body`: functions without an instance.
macro_rules! fmi_fn {
    ($(#[$m:meta])* fn $name:ident(instance $(, $arg:ident : $ty:ty)* $(,)?) |$inst:ident| $body:block) => {
        $(#[$m])*
        #[no_mangle]
        pub unsafe extern "C" fn $name(instance: fmi3Instance $(, $arg: $ty)*) -> fmi3Status {
            // SAFETY: a non-NULL instance is a pointer returned by fmi3InstantiateCoSimulation and not
            // yet freed (the standard's contract with the importer).
            let Some(this) = (unsafe { instance.cast::<Instance>().as_mut() }) else {
                return fmi3Status::fmi3Error;
            };
            this.log_call_with(|| {
                let args: Vec<String> = vec![$(format!("{}={:?}", stringify!($arg), $arg)),*];
                format!("{}({})", stringify!($name), args.join(", "))
            });
            this.guarded(stringify!($name), |$inst: &mut Instance| -> CallResult { $body })
        }
    };
    ($(#[$m:meta])* free fn $name:ident(instance)) => {
        $(#[$m])*
        #[no_mangle]
        pub unsafe extern "C" fn $name(instance: fmi3Instance) {
            if instance.is_null() {
                return;
            }
            // SAFETY: a non-NULL instance was created by Box::into_raw in fmi3InstantiateCoSimulation
            // and the importer frees it once.
            let boxed = unsafe { Box::from_raw(instance.cast::<Instance>()) };
            // A panic in a model's destructor must not unwind into the host.
            let _ = catch_unwind(AssertUnwindSafe(move || drop(boxed)));
        }
    };
    ($(#[$m:meta])* static fn $name:ident($($arg:ident : $ty:ty),* $(,)?) -> $ret:ty, on_panic: $panic:expr, $body:block) => {
        $(#[$m])*
        #[no_mangle]
        pub unsafe extern "C" fn $name($($arg: $ty),*) -> $ret {
            match catch_unwind(AssertUnwindSafe(|| -> $ret { $body })) {
                Ok(r) => r,
                Err(_) => $panic,
            }
        }
    };
}

// ---------------------------------------------------------------------------------------------------
// Inquire version numbers, set debug logging, create and destroy instances

fmi_fn!(
    /// `fmi3GetVersion`: "3.0".
    static fn fmi3GetVersion() -> *const c_char, on_panic: std::ptr::null(), { FMI_VERSION.as_ptr() }
);

fmi_fn!(
    /// `fmi3SetDebugLogging`.
    fn fmi3SetDebugLogging(instance, loggingOn: fmi3Boolean, nCategories: usize, categories: *const fmi3String) |inst| {
        // SAFETY: categories has nCategories entries by the standard's contract.
        let cats = unsafe { slice(categories, nCategories, "categories") }?;
        let mut names = Vec::with_capacity(cats.len());
        for (i, &c) in cats.iter().enumerate() {
            // SAFETY: each entry is a NUL-terminated string or NULL.
            match unsafe { opt_str(c, "a category name") }? {
                Some(s) => names.push(s),
                None => return Err(format!("expected a category name but categories[{i}] was NULL")),
            }
        }
        inst.set_debug_logging(c_bool(loggingOn), &names)
    }
);

fmi_fn!(
    /// `fmi3InstantiateModelExchange`: not supported, returns NULL with a log message.
    static fn fmi3InstantiateModelExchange(
        instanceName: fmi3String,
        instantiationToken: fmi3String,
        resourcePath: fmi3String,
        visible: fmi3Boolean,
        loggingOn: fmi3Boolean,
        instanceEnvironment: fmi3InstanceEnvironment,
        logMessage: fmi3LogMessageCallback,
    ) -> fmi3Instance, on_panic: std::ptr::null_mut(), {
        let _ = (instanceName, instantiationToken, resourcePath, visible, loggingOn);
        if let Some(mut log) = c_logger(logMessage, instanceEnvironment) {
            log(fmi3Status::fmi3Error, "logStatusError",
                "fmi3InstantiateModelExchange: not supported: these units are Co-Simulation only (use fmi3InstantiateCoSimulation)");
        }
        std::ptr::null_mut()
    }
);

fmi_fn!(
    /// `fmi3InstantiateCoSimulation`: picks the unit by instantiationToken; NULL on any error.
    static fn fmi3InstantiateCoSimulation(
        instanceName: fmi3String,
        instantiationToken: fmi3String,
        resourcePath: fmi3String,
        visible: fmi3Boolean,
        loggingOn: fmi3Boolean,
        eventModeUsed: fmi3Boolean,
        earlyReturnAllowed: fmi3Boolean,
        requiredIntermediateVariables: *const fmi3ValueReference,
        nRequiredIntermediateVariables: usize,
        instanceEnvironment: fmi3InstanceEnvironment,
        logMessage: fmi3LogMessageCallback,
        intermediateUpdate: fmi3IntermediateUpdateCallback,
    ) -> fmi3Instance, on_panic: std::ptr::null_mut(), {
        let _ = (visible, requiredIntermediateVariables, intermediateUpdate);
        let mut log = c_logger(logMessage, instanceEnvironment);
        let strings = || -> Result<[Option<&str>; 3], String> {
            // SAFETY: each is NULL or a NUL-terminated string (the standard's contract).
            unsafe {
                Ok([
                    opt_str(instanceName, "instanceName")?,
                    opt_str(instantiationToken, "instantiationToken")?,
                    opt_str(resourcePath, "resourcePath")?,
                ])
            }
        };
        let [name, token, resources] = match strings() {
            Ok(s) => s,
            Err(msg) => {
                if let Some(l) = log.as_mut() {
                    l(fmi3Status::fmi3Error, "logStatusError", &format!("fmi3InstantiateCoSimulation: {msg}"));
                }
                return std::ptr::null_mut();
            }
        };
        let args = InstantiateArgs {
            instance_name: name,
            token,
            resource_path: resources,
            logging_on: c_bool(loggingOn),
            event_mode_used: c_bool(eventModeUsed),
            early_return_allowed: c_bool(earlyReturnAllowed),
            n_required_intermediate: nRequiredIntermediateVariables,
        };
        match Instance::instantiate(units(), &args, log) {
            Some(b) => Box::into_raw(b).cast(),
            None => std::ptr::null_mut(),
        }
    }
);

fmi_fn!(
    /// `fmi3InstantiateScheduledExecution`: not supported, returns NULL with a log message.
    static fn fmi3InstantiateScheduledExecution(
        instanceName: fmi3String,
        instantiationToken: fmi3String,
        resourcePath: fmi3String,
        visible: fmi3Boolean,
        loggingOn: fmi3Boolean,
        instanceEnvironment: fmi3InstanceEnvironment,
        logMessage: fmi3LogMessageCallback,
        clockUpdate: fmi3ClockUpdateCallback,
        lockPreemption: fmi3LockPreemptionCallback,
        unlockPreemption: fmi3UnlockPreemptionCallback,
    ) -> fmi3Instance, on_panic: std::ptr::null_mut(), {
        let _ = (instanceName, instantiationToken, resourcePath, visible, loggingOn, clockUpdate, lockPreemption, unlockPreemption);
        if let Some(mut log) = c_logger(logMessage, instanceEnvironment) {
            log(fmi3Status::fmi3Error, "logStatusError",
                "fmi3InstantiateScheduledExecution: not supported: these units are Co-Simulation only (use fmi3InstantiateCoSimulation)");
        }
        std::ptr::null_mut()
    }
);

fmi_fn!(
    /// `fmi3FreeInstance`; NULL is ignored.
    free fn fmi3FreeInstance(instance)
);

// ---------------------------------------------------------------------------------------------------
// Initialization, termination, reset

fmi_fn!(
    /// `fmi3EnterInitializationMode`.
    fn fmi3EnterInitializationMode(instance, toleranceDefined: fmi3Boolean, tolerance: fmi3Float64,
        startTime: fmi3Float64, stopTimeDefined: fmi3Boolean, stopTime: fmi3Float64) |inst| {
        inst.enter_initialization_mode(c_bool(toleranceDefined).then_some(tolerance), startTime, c_bool(stopTimeDefined).then_some(stopTime))
    }
);

fmi_fn!(
    /// `fmi3ExitInitializationMode`.
    fn fmi3ExitInitializationMode(instance) |inst| { inst.exit_initialization_mode() }
);

fmi_fn!(
    /// `fmi3EnterEventMode`: not supported (hasEventMode="false").
    fn fmi3EnterEventMode(instance) |inst| { inst.unsupported("fmi3EnterEventMode (hasEventMode=\"false\")") }
);

fmi_fn!(
    /// `fmi3Terminate`.
    fn fmi3Terminate(instance) |inst| { inst.terminate() }
);

fmi_fn!(
    /// `fmi3Reset`.
    fn fmi3Reset(instance) |inst| { inst.reset() }
);

// ---------------------------------------------------------------------------------------------------
// Getting and setting variable values

macro_rules! get_set_supported {
    ($get:ident, $set:ident, $t:ty) => {
        fmi_fn!(
            #[doc = concat!("`", stringify!($get), "`.")]
            fn $get(instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize,
                values: *mut $t, nValues: usize) |inst| {
                // SAFETY: arrays of the given lengths (the standard's contract); NULL refused.
                let vrs = unsafe { slice(valueReferences, nValueReferences, "valueReferences") }?;
                let out = unsafe { slice_mut(values, nValues, "values") }?;
                inst.get_scalars::<$t>(vrs, out)
            }
        );
        fmi_fn!(
            #[doc = concat!("`", stringify!($set), "`.")]
            fn $set(instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize,
                values: *const $t, nValues: usize) |inst| {
                // SAFETY: arrays of the given lengths (the standard's contract); NULL refused.
                let vrs = unsafe { slice(valueReferences, nValueReferences, "valueReferences") }?;
                let vals = unsafe { slice(values, nValues, "values") }?;
                inst.set_scalars::<$t>(vrs, vals)
            }
        );
    };
}

get_set_supported!(fmi3GetFloat64, fmi3SetFloat64, fmi3Float64);
get_set_supported!(fmi3GetInt32, fmi3SetInt32, fmi3Int32);
get_set_supported!(fmi3GetUInt32, fmi3SetUInt32, fmi3UInt32);
get_set_supported!(fmi3GetInt64, fmi3SetInt64, fmi3Int64);

fmi_fn!(
    /// `fmi3GetBoolean`.
    fn fmi3GetBoolean(instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize,
        values: *mut fmi3Boolean, nValues: usize) |inst| {
        // SAFETY: arrays of the given lengths (the standard's contract); NULL refused.
        let vrs = unsafe { slice(valueReferences, nValueReferences, "valueReferences") }?;
        let out = unsafe { slice_mut(values, nValues, "values") }?;
        let mut vals = vec![false; out.len()];
        let status = inst.get_scalars::<bool>(vrs, &mut vals)?;
        for (o, v) in out.iter_mut().zip(vals) {
            *o = v as fmi3Boolean;
        }
        Ok(status)
    }
);

fmi_fn!(
    /// `fmi3SetBoolean`: any non-zero byte is true (C `bool` read as bytes, never as a Rust `bool`).
    fn fmi3SetBoolean(instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize,
        values: *const fmi3Boolean, nValues: usize) |inst| {
        // SAFETY: arrays of the given lengths (the standard's contract); NULL refused. Read as u8 so
        // that a byte other than 0/1 from C is not undefined behaviour.
        let vrs = unsafe { slice(valueReferences, nValueReferences, "valueReferences") }?;
        let bytes = unsafe { slice(values, nValues, "values") }?;
        let vals: Vec<bool> = bytes.iter().map(|&b| c_bool(b)).collect();
        inst.set_scalars::<bool>(vrs, &vals)
    }
);

fmi_fn!(
    /// `fmi3GetString`: the returned pointers stay valid until the next fmi3GetString on this instance.
    fn fmi3GetString(instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize,
        values: *mut fmi3String, nValues: usize) |inst| {
        // SAFETY: arrays of the given lengths (the standard's contract); NULL refused.
        let vrs = unsafe { slice(valueReferences, nValueReferences, "valueReferences") }?;
        let out = unsafe { slice_mut(values, nValues, "values") }?;
        let strings = inst.get_strings(vrs, out.len())?;
        for (o, s) in out.iter_mut().zip(strings) {
            *o = s.as_ptr();
        }
        Ok(fmi3Status::fmi3OK)
    }
);

fmi_fn!(
    /// `fmi3SetString`.
    fn fmi3SetString(instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize,
        values: *const fmi3String, nValues: usize) |inst| {
        // SAFETY: arrays of the given lengths (the standard's contract); NULL refused.
        let vrs = unsafe { slice(valueReferences, nValueReferences, "valueReferences") }?;
        let ptrs = unsafe { slice(values, nValues, "values") }?;
        let mut vals = Vec::with_capacity(ptrs.len());
        for (i, &p) in ptrs.iter().enumerate() {
            // SAFETY: each entry is NULL or a NUL-terminated string.
            match unsafe { opt_str(p, "a string value") }? {
                Some(s) => vals.push(Value::String(s.to_string())),
                None => {
                    let vr = vrs.get(i).copied().unwrap_or_default();
                    return Err(format!("expected a string but values[{i}] was NULL for vr {vr}"));
                }
            }
        }
        inst.set_values(vrs, vals, VarType::String)
    }
);

macro_rules! get_set_unsupported {
    ($get:ident, $set:ident, $t:ty, $vt:ident) => {
        fmi_fn!(
            #[doc = concat!("`", stringify!($get), "`: no variable has this type; fmi3Error for any value reference.")]
            fn $get(instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize,
                values: *mut $t, nValues: usize) |inst| {
                let _ = (values, nValues);
                // SAFETY: array of the given length; NULL refused.
                let vrs = unsafe { slice(valueReferences, nValueReferences, "valueReferences") }?;
                inst.unsupported_type(VarType::$vt, vrs)
            }
        );
        fmi_fn!(
            #[doc = concat!("`", stringify!($set), "`: no variable has this type; fmi3Error for any value reference.")]
            fn $set(instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize,
                values: *const $t, nValues: usize) |inst| {
                let _ = (values, nValues);
                // SAFETY: array of the given length; NULL refused.
                let vrs = unsafe { slice(valueReferences, nValueReferences, "valueReferences") }?;
                inst.unsupported_type(VarType::$vt, vrs)
            }
        );
    };
}

get_set_unsupported!(fmi3GetFloat32, fmi3SetFloat32, fmi3Float32, Float32);
get_set_unsupported!(fmi3GetInt8, fmi3SetInt8, fmi3Int8, Int8);
get_set_unsupported!(fmi3GetUInt8, fmi3SetUInt8, fmi3UInt8, UInt8);
get_set_unsupported!(fmi3GetInt16, fmi3SetInt16, fmi3Int16, Int16);
get_set_unsupported!(fmi3GetUInt16, fmi3SetUInt16, fmi3UInt16, UInt16);
get_set_unsupported!(fmi3GetUInt64, fmi3SetUInt64, fmi3UInt64, UInt64);

fmi_fn!(
    /// `fmi3GetBinary`: no variable has this type.
    fn fmi3GetBinary(instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize,
        valueSizes: *mut usize, values: *mut fmi3Binary, nValues: usize) |inst| {
        let _ = (valueSizes, values, nValues);
        // SAFETY: array of the given length; NULL refused.
        let vrs = unsafe { slice(valueReferences, nValueReferences, "valueReferences") }?;
        inst.unsupported_type(VarType::Binary, vrs)
    }
);

fmi_fn!(
    /// `fmi3SetBinary`: no variable has this type.
    fn fmi3SetBinary(instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize,
        valueSizes: *const usize, values: *const fmi3Binary, nValues: usize) |inst| {
        let _ = (valueSizes, values, nValues);
        // SAFETY: array of the given length; NULL refused.
        let vrs = unsafe { slice(valueReferences, nValueReferences, "valueReferences") }?;
        inst.unsupported_type(VarType::Binary, vrs)
    }
);

fmi_fn!(
    /// `fmi3GetClock`: no clocks.
    fn fmi3GetClock(instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize,
        values: *mut fmi3Clock) |inst| {
        let _ = (valueReferences, nValueReferences, values);
        inst.unsupported("fmi3GetClock (clocks)")
    }
);

fmi_fn!(
    /// `fmi3SetClock`: no clocks.
    fn fmi3SetClock(instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize,
        values: *const fmi3Clock) |inst| {
        let _ = (valueReferences, nValueReferences, values);
        inst.unsupported("fmi3SetClock (clocks)")
    }
);

// ---------------------------------------------------------------------------------------------------
// Variable dependencies

fmi_fn!(
    /// `fmi3GetNumberOfVariableDependencies`: dependencies are not declared.
    fn fmi3GetNumberOfVariableDependencies(instance, valueReference: fmi3ValueReference, nDependencies: *mut usize) |inst| {
        let _ = (valueReference, nDependencies);
        inst.unsupported("fmi3GetNumberOfVariableDependencies (the model description declares no dependencies)")
    }
);

fmi_fn!(
    /// `fmi3GetVariableDependencies`: dependencies are not declared.
    fn fmi3GetVariableDependencies(instance, dependent: fmi3ValueReference, elementIndicesOfDependent: *mut usize,
        independents: *mut fmi3ValueReference, elementIndicesOfIndependents: *mut usize,
        dependencyKinds: *mut fmi3DependencyKind, nDependencies: usize) |inst| {
        let _ = (dependent, elementIndicesOfDependent, independents, elementIndicesOfIndependents, dependencyKinds, nDependencies);
        inst.unsupported("fmi3GetVariableDependencies (the model description declares no dependencies)")
    }
);

// ---------------------------------------------------------------------------------------------------
// FMU state

fmi_fn!(
    /// `fmi3GetFMUState`.
    fn fmi3GetFMUState(instance, FMUState: *mut fmi3FMUState) |inst| {
        let snapshot = inst.get_fmu_state()?;
        // SAFETY: FMUState points to the importer's slot (NULL refused), holding NULL or a live state.
        unsafe { store_state(FMUState, snapshot) }
    }
);

fmi_fn!(
    /// `fmi3SetFMUState`.
    fn fmi3SetFMUState(instance, FMUState: fmi3FMUState) |inst| {
        // SAFETY: a non-NULL FMUState is a live state of this library (the standard's contract).
        let b = unsafe { state_ref(FMUState) }?;
        inst.set_fmu_state(&b.snapshot)
    }
);

fmi_fn!(
    /// `fmi3FreeFMUState`: frees `*FMUState` and sets it to NULL; NULL is ignored.
    fn fmi3FreeFMUState(instance, FMUState: *mut fmi3FMUState) |inst| {
        let _ = inst;
        // SAFETY: FMUState points to the importer's slot; NULL refused.
        let slot = unsafe { out_ptr(FMUState, "FMUState") }?;
        if slot.is_null() {
            return Ok(fmi3Status::fmi3OK);
        }
        // SAFETY: a non-NULL *slot is a live state of this library (the standard's contract).
        unsafe { state_ref(*slot) }?.tag = 0;
        // SAFETY: *slot was created by Box::into_raw in store_state and is freed once (set to NULL).
        drop(unsafe { Box::from_raw((*slot).cast::<StateBox>()) });
        *slot = std::ptr::null_mut();
        Ok(fmi3Status::fmi3OK)
    }
);

fmi_fn!(
    /// `fmi3SerializedFMUStateSize`.
    fn fmi3SerializedFMUStateSize(instance, FMUState: fmi3FMUState, size: *mut usize) |inst| {
        let _ = inst;
        // SAFETY: a non-NULL FMUState is a live state of this library; size is writable (NULL refused).
        let n = unsafe { state_ref(FMUState) }?.snapshot.serialized_len();
        *unsafe { out_ptr(size, "size") }? = n;
        Ok(fmi3Status::fmi3OK)
    }
);

fmi_fn!(
    /// `fmi3SerializeFMUState`.
    fn fmi3SerializeFMUState(instance, FMUState: fmi3FMUState, serializedState: *mut fmi3Byte, size: usize) |inst| {
        let _ = inst;
        // SAFETY: a non-NULL FMUState is a live state of this library (the standard's contract).
        let bytes = unsafe { state_ref(FMUState) }?.snapshot.serialize();
        if size < bytes.len() {
            return Err(format!("expected size >= {} (fmi3SerializedFMUStateSize) but was {size}", bytes.len()));
        }
        // SAFETY: serializedState has `size` writable bytes by the standard's contract; NULL refused.
        let out = unsafe { slice_mut(serializedState, size, "serializedState") }?;
        out[..bytes.len()].copy_from_slice(&bytes);
        Ok(fmi3Status::fmi3OK)
    }
);

fmi_fn!(
    /// `fmi3DeserializeFMUState`: checks magic, version, token, lengths and checksum.
    fn fmi3DeserializeFMUState(instance, serializedState: *const fmi3Byte, size: usize, FMUState: *mut fmi3FMUState) |inst| {
        // SAFETY: serializedState has `size` readable bytes by the standard's contract; NULL refused.
        let bytes = unsafe { slice(serializedState, size, "serializedState") }?;
        let snapshot = inst.deserialize_fmu_state(bytes)?;
        // SAFETY: FMUState points to the importer's slot (NULL refused), holding NULL or a live state.
        unsafe { store_state(FMUState, snapshot) }
    }
);

// ---------------------------------------------------------------------------------------------------
// Derivatives, configuration, clocks, discrete states: not provided

fmi_fn!(
    /// `fmi3GetDirectionalDerivative`: for units that declare output dependencies (the bridge), the
    /// derivative of outputs with respect to inputs ([`Instance::directional_derivative`]); refused by
    /// the others (providesDirectionalDerivatives="false").
    fn fmi3GetDirectionalDerivative(instance, unknowns: *const fmi3ValueReference, nUnknowns: usize,
        knowns: *const fmi3ValueReference, nKnowns: usize, seed: *const fmi3Float64, nSeed: usize,
        sensitivity: *mut fmi3Float64, nSensitivity: usize) |inst| {
        // SAFETY: the importer passes arrays of the given lengths (NULL refused for a non-zero one).
        let unknowns = unsafe { slice(unknowns, nUnknowns, "unknowns") }?;
        // SAFETY: as above.
        let knowns = unsafe { slice(knowns, nKnowns, "knowns") }?;
        // SAFETY: as above.
        let seed = unsafe { slice(seed, nSeed, "seed") }?;
        // SAFETY: as above; the sensitivity array is the importer's, writable and not aliased.
        let sensitivity = unsafe { slice_mut(sensitivity, nSensitivity, "sensitivity") }?;
        inst.directional_derivative(unknowns, knowns, seed, sensitivity)
    }
);

fmi_fn!(
    /// `fmi3GetAdjointDerivative`: not provided (providesAdjointDerivatives="false").
    fn fmi3GetAdjointDerivative(instance, unknowns: *const fmi3ValueReference, nUnknowns: usize,
        knowns: *const fmi3ValueReference, nKnowns: usize, seed: *const fmi3Float64, nSeed: usize,
        sensitivity: *mut fmi3Float64, nSensitivity: usize) |inst| {
        let _ = (unknowns, nUnknowns, knowns, nKnowns, seed, nSeed, sensitivity, nSensitivity);
        inst.unsupported("fmi3GetAdjointDerivative (providesAdjointDerivatives=\"false\")")
    }
);

fmi_fn!(
    /// `fmi3EnterConfigurationMode`: there are no structural parameters.
    fn fmi3EnterConfigurationMode(instance) |inst| { inst.unsupported("fmi3EnterConfigurationMode (no structural parameters)") }
);

fmi_fn!(
    /// `fmi3ExitConfigurationMode`: there are no structural parameters.
    fn fmi3ExitConfigurationMode(instance) |inst| { inst.unsupported("fmi3ExitConfigurationMode (no structural parameters)") }
);

fmi_fn!(
    /// `fmi3GetIntervalDecimal`: no clocks.
    fn fmi3GetIntervalDecimal(instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize,
        intervals: *mut fmi3Float64, qualifiers: *mut fmi3IntervalQualifier) |inst| {
        let _ = (valueReferences, nValueReferences, intervals, qualifiers);
        inst.unsupported("fmi3GetIntervalDecimal (clocks)")
    }
);

fmi_fn!(
    /// `fmi3GetIntervalFraction`: no clocks.
    fn fmi3GetIntervalFraction(instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize,
        counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64, qualifiers: *mut fmi3IntervalQualifier) |inst| {
        let _ = (valueReferences, nValueReferences, counters, resolutions, qualifiers);
        inst.unsupported("fmi3GetIntervalFraction (clocks)")
    }
);

fmi_fn!(
    /// `fmi3GetShiftDecimal`: no clocks.
    fn fmi3GetShiftDecimal(instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize,
        shifts: *mut fmi3Float64) |inst| {
        let _ = (valueReferences, nValueReferences, shifts);
        inst.unsupported("fmi3GetShiftDecimal (clocks)")
    }
);

fmi_fn!(
    /// `fmi3GetShiftFraction`: no clocks.
    fn fmi3GetShiftFraction(instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize,
        counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64) |inst| {
        let _ = (valueReferences, nValueReferences, counters, resolutions);
        inst.unsupported("fmi3GetShiftFraction (clocks)")
    }
);

fmi_fn!(
    /// `fmi3SetIntervalDecimal`: no clocks.
    fn fmi3SetIntervalDecimal(instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize,
        intervals: *const fmi3Float64) |inst| {
        let _ = (valueReferences, nValueReferences, intervals);
        inst.unsupported("fmi3SetIntervalDecimal (clocks)")
    }
);

fmi_fn!(
    /// `fmi3SetIntervalFraction`: no clocks.
    fn fmi3SetIntervalFraction(instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize,
        counters: *const fmi3UInt64, resolutions: *const fmi3UInt64) |inst| {
        let _ = (valueReferences, nValueReferences, counters, resolutions);
        inst.unsupported("fmi3SetIntervalFraction (clocks)")
    }
);

fmi_fn!(
    /// `fmi3SetShiftDecimal`: no clocks.
    fn fmi3SetShiftDecimal(instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize,
        shifts: *const fmi3Float64) |inst| {
        let _ = (valueReferences, nValueReferences, shifts);
        inst.unsupported("fmi3SetShiftDecimal (clocks)")
    }
);

fmi_fn!(
    /// `fmi3SetShiftFraction`: no clocks.
    fn fmi3SetShiftFraction(instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize,
        counters: *const fmi3UInt64, resolutions: *const fmi3UInt64) |inst| {
        let _ = (valueReferences, nValueReferences, counters, resolutions);
        inst.unsupported("fmi3SetShiftFraction (clocks)")
    }
);

fmi_fn!(
    /// `fmi3EvaluateDiscreteStates`: no event mode.
    fn fmi3EvaluateDiscreteStates(instance) |inst| { inst.unsupported("fmi3EvaluateDiscreteStates (hasEventMode=\"false\")") }
);

fmi_fn!(
    /// `fmi3UpdateDiscreteStates`: no event mode.
    fn fmi3UpdateDiscreteStates(instance, discreteStatesNeedUpdate: *mut fmi3Boolean, terminateSimulation: *mut fmi3Boolean,
        nominalsOfContinuousStatesChanged: *mut fmi3Boolean, valuesOfContinuousStatesChanged: *mut fmi3Boolean,
        nextEventTimeDefined: *mut fmi3Boolean, nextEventTime: *mut fmi3Float64) |inst| {
        let _ = (discreteStatesNeedUpdate, terminateSimulation, nominalsOfContinuousStatesChanged,
            valuesOfContinuousStatesChanged, nextEventTimeDefined, nextEventTime);
        inst.unsupported("fmi3UpdateDiscreteStates (hasEventMode=\"false\")")
    }
);

// ---------------------------------------------------------------------------------------------------
// Model Exchange: not supported

fmi_fn!(
    /// `fmi3EnterContinuousTimeMode`: Model Exchange only.
    fn fmi3EnterContinuousTimeMode(instance) |inst| { inst.unsupported("fmi3EnterContinuousTimeMode (Model Exchange)") }
);

fmi_fn!(
    /// `fmi3CompletedIntegratorStep`: Model Exchange only.
    fn fmi3CompletedIntegratorStep(instance, noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
        enterEventMode: *mut fmi3Boolean, terminateSimulation: *mut fmi3Boolean) |inst| {
        let _ = (noSetFMUStatePriorToCurrentPoint, enterEventMode, terminateSimulation);
        inst.unsupported("fmi3CompletedIntegratorStep (Model Exchange)")
    }
);

fmi_fn!(
    /// `fmi3SetTime`: Model Exchange only.
    fn fmi3SetTime(instance, time: fmi3Float64) |inst| {
        let _ = time;
        inst.unsupported("fmi3SetTime (Model Exchange)")
    }
);

fmi_fn!(
    /// `fmi3SetContinuousStates`: Model Exchange only.
    fn fmi3SetContinuousStates(instance, continuousStates: *const fmi3Float64, nContinuousStates: usize) |inst| {
        let _ = (continuousStates, nContinuousStates);
        inst.unsupported("fmi3SetContinuousStates (Model Exchange)")
    }
);

fmi_fn!(
    /// `fmi3GetContinuousStateDerivatives`: Model Exchange only.
    fn fmi3GetContinuousStateDerivatives(instance, derivatives: *mut fmi3Float64, nContinuousStates: usize) |inst| {
        let _ = (derivatives, nContinuousStates);
        inst.unsupported("fmi3GetContinuousStateDerivatives (Model Exchange)")
    }
);

fmi_fn!(
    /// `fmi3GetEventIndicators`: Model Exchange only.
    fn fmi3GetEventIndicators(instance, eventIndicators: *mut fmi3Float64, nEventIndicators: usize) |inst| {
        let _ = (eventIndicators, nEventIndicators);
        inst.unsupported("fmi3GetEventIndicators (Model Exchange)")
    }
);

fmi_fn!(
    /// `fmi3GetContinuousStates`: Model Exchange only.
    fn fmi3GetContinuousStates(instance, continuousStates: *mut fmi3Float64, nContinuousStates: usize) |inst| {
        let _ = (continuousStates, nContinuousStates);
        inst.unsupported("fmi3GetContinuousStates (Model Exchange)")
    }
);

fmi_fn!(
    /// `fmi3GetNominalsOfContinuousStates`: Model Exchange only.
    fn fmi3GetNominalsOfContinuousStates(instance, nominals: *mut fmi3Float64, nContinuousStates: usize) |inst| {
        let _ = (nominals, nContinuousStates);
        inst.unsupported("fmi3GetNominalsOfContinuousStates (Model Exchange)")
    }
);

fmi_fn!(
    /// `fmi3GetNumberOfEventIndicators`: Model Exchange only.
    fn fmi3GetNumberOfEventIndicators(instance, nEventIndicators: *mut usize) |inst| {
        let _ = nEventIndicators;
        inst.unsupported("fmi3GetNumberOfEventIndicators (Model Exchange)")
    }
);

fmi_fn!(
    /// `fmi3GetNumberOfContinuousStates`: Model Exchange only.
    fn fmi3GetNumberOfContinuousStates(instance, nContinuousStates: *mut usize) |inst| {
        let _ = nContinuousStates;
        inst.unsupported("fmi3GetNumberOfContinuousStates (Model Exchange)")
    }
);

// ---------------------------------------------------------------------------------------------------
// Co-Simulation

fmi_fn!(
    /// `fmi3EnterStepMode`: only after Event Mode, which these units do not have.
    fn fmi3EnterStepMode(instance) |inst| {
        inst.unsupported("fmi3EnterStepMode (hasEventMode=\"false\": fmi3ExitInitializationMode enters Step Mode directly)")
    }
);

fmi_fn!(
    /// `fmi3GetOutputDerivatives`: not provided (maxOutputDerivativeOrder = 0).
    fn fmi3GetOutputDerivatives(instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize,
        orders: *const fmi3Int32, values: *mut fmi3Float64, nValues: usize) |inst| {
        let _ = (valueReferences, nValueReferences, orders, values, nValues);
        inst.unsupported("fmi3GetOutputDerivatives (maxOutputDerivativeOrder=\"0\")")
    }
);

fmi_fn!(
    /// `fmi3DoStep`: checks the communication point, the step size and the stop time; never returns early.
    fn fmi3DoStep(instance, currentCommunicationPoint: fmi3Float64, communicationStepSize: fmi3Float64,
        noSetFMUStatePriorToCurrentPoint: fmi3Boolean, eventHandlingNeeded: *mut fmi3Boolean,
        terminateSimulation: *mut fmi3Boolean, earlyReturn: *mut fmi3Boolean, lastSuccessfulTime: *mut fmi3Float64) |inst| {
        let _ = noSetFMUStatePriorToCurrentPoint;
        // SAFETY: the four out pointers are writable by the standard's contract; NULL refused.
        let (event, terminate, early, last) = unsafe {
            (
                out_ptr(eventHandlingNeeded, "eventHandlingNeeded")?,
                out_ptr(terminateSimulation, "terminateSimulation")?,
                out_ptr(earlyReturn, "earlyReturn")?,
                out_ptr(lastSuccessfulTime, "lastSuccessfulTime")?,
            )
        };
        let t = inst.do_step(currentCommunicationPoint, communicationStepSize)?;
        *event = 0;
        *terminate = 0;
        *early = 0;
        *last = t;
        Ok(fmi3Status::fmi3OK)
    }
);

// ---------------------------------------------------------------------------------------------------
// Scheduled Execution: not supported

fmi_fn!(
    /// `fmi3ActivateModelPartition`: Scheduled Execution only.
    fn fmi3ActivateModelPartition(instance, clockReference: fmi3ValueReference, activationTime: fmi3Float64) |inst| {
        let _ = (clockReference, activationTime);
        inst.unsupported("fmi3ActivateModelPartition (Scheduled Execution)")
    }
);
