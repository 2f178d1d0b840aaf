//! The C types of the FMI 3.0 ABI (`fmi3PlatformTypes.h`, `fmi3FunctionTypes.h`), written for Rust.
//!
//! Every alias has the size and signedness of its C counterpart on the platforms the standard
//! supports. `fmi3Boolean` is C `bool`, taken as a byte (`u8`): a C host may hand over any byte, and a
//! Rust `bool` holding one other than 0 or 1 is undefined behaviour; the exports map non-zero to true.
#![allow(non_camel_case_types)]

use std::ffi::{c_char, c_void};

/// Pointer to an FMU instance (`void*`).
pub type fmi3Instance = *mut c_void;
/// Pointer to the importer's environment, handed back in every callback (`void*`).
pub type fmi3InstanceEnvironment = *mut c_void;
/// Pointer to a saved FMU state (`void*`).
pub type fmi3FMUState = *mut c_void;
/// Handle of a variable (`uint32_t`).
pub type fmi3ValueReference = u32;
/// `float`.
pub type fmi3Float32 = f32;
/// `double`.
pub type fmi3Float64 = f64;
/// `int8_t`.
pub type fmi3Int8 = i8;
/// `uint8_t`.
pub type fmi3UInt8 = u8;
/// `int16_t`.
pub type fmi3Int16 = i16;
/// `uint16_t`.
pub type fmi3UInt16 = u16;
/// `int32_t`.
pub type fmi3Int32 = i32;
/// `uint32_t`.
pub type fmi3UInt32 = u32;
/// `int64_t`.
pub type fmi3Int64 = i64;
/// `uint64_t`.
pub type fmi3UInt64 = u64;
/// C `bool`, as a byte (0 = false, any other value = true).
pub type fmi3Boolean = u8;
/// `char`.
pub type fmi3Char = c_char;
/// NUL-terminated UTF-8 string (`const char*`).
pub type fmi3String = *const fmi3Char;
/// `uint8_t`.
pub type fmi3Byte = u8;
/// Binary data, length passed out of band (`const uint8_t*`).
pub type fmi3Binary = *const fmi3Byte;
/// C `bool` (active / inactive), as a byte like [`fmi3Boolean`].
pub type fmi3Clock = u8;

/// Status returned by every FMI function (`fmi3Status`, a C enum, so `int`-sized).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum fmi3Status {
    /// All well.
    fmi3OK = 0,
    /// Something may be wrong, the call succeeded.
    fmi3Warning = 1,
    /// The call was not carried out (never returned by this crate).
    fmi3Discard = 2,
    /// The call failed; the instance must be reset, restored or freed.
    fmi3Error = 3,
    /// The instance is unusable (returned after a panic in a model).
    fmi3Fatal = 4,
}

/// `fmi3DependencyKind`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum fmi3DependencyKind {
    /// Independent.
    fmi3Independent = 0,
    /// Constant factor.
    fmi3Constant = 1,
    /// Fixed factor.
    fmi3Fixed = 2,
    /// Tunable factor.
    fmi3Tunable = 3,
    /// Discrete factor.
    fmi3Discrete = 4,
    /// Any dependency.
    fmi3Dependent = 5,
}

/// `fmi3IntervalQualifier`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum fmi3IntervalQualifier {
    /// Not yet known.
    fmi3IntervalNotYetKnown = 0,
    /// Unchanged.
    fmi3IntervalUnchanged = 1,
    /// Changed.
    fmi3IntervalChanged = 2,
}

/// `fmi3LogMessageCallback`: `void (*)(fmi3InstanceEnvironment, fmi3Status, fmi3String category,
/// fmi3String message)`. `None` is the NULL pointer.
pub type fmi3LogMessageCallback =
    Option<unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String)>;

/// `fmi3ClockUpdateCallback`.
pub type fmi3ClockUpdateCallback = Option<unsafe extern "C" fn(fmi3InstanceEnvironment)>;

/// `fmi3IntermediateUpdateCallback`.
pub type fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(
        fmi3InstanceEnvironment,
        fmi3Float64,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        *mut fmi3Boolean,
        *mut fmi3Float64,
    ),
>;

/// `fmi3LockPreemptionCallback`.
pub type fmi3LockPreemptionCallback = Option<unsafe extern "C" fn()>;
/// `fmi3UnlockPreemptionCallback`.
pub type fmi3UnlockPreemptionCallback = Option<unsafe extern "C" fn()>;
