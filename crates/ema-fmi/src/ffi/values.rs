//! The get and set functions of every variable type: Float64, Boolean and String, which the
//! FMU has, and every other type, which it has none of.

use super::host::{get_arrays, host_str, null_argument, set_arrays, slice};
use super::registry::{Component, Instance3, OK, Status, ValueReference, c_string, with_component};
use crate::error::FmuError;
use std::ffi::c_char;

/// The get and set functions of a type whose values cross the C API as they are.
macro_rules! values_of_type {
    ($(
        $(#[$get_doc:meta])* $get:ident => $get_method:ident,
        $(#[$set_doc:meta])* $set:ident => $set_method:ident,
        $t:ty;
    )*) => {$(
        #[unsafe(no_mangle)]
        $(#[$get_doc])*
        pub extern "C" fn $get(
            instance: Instance3,
            value_references: *const ValueReference,
            n_value_references: usize,
            values: *mut $t,
            n_values: usize,
        ) -> Status {
            with_component(instance, stringify!($get), |c| {
                // SAFETY: the host passes arrays of the lengths it gives (FMI 3.0, 2.2.6.2),
                // the values writable.
                let (refs, out) = unsafe {
                    get_arrays(stringify!($get), value_references, n_value_references, values, n_values)
                }?;
                for (slot, &vr) in out.iter_mut().zip(refs) {
                    *slot = c.instance.$get_method(vr)?;
                }
                Ok(OK)
            })
        }

        #[unsafe(no_mangle)]
        $(#[$set_doc])*
        pub extern "C" fn $set(
            instance: Instance3,
            value_references: *const ValueReference,
            n_value_references: usize,
            values: *const $t,
            n_values: usize,
        ) -> Status {
            with_component(instance, stringify!($set), |c| {
                // SAFETY: the host passes arrays of the lengths it gives (FMI 3.0, 2.2.6.2).
                let (refs, given) = unsafe {
                    set_arrays(stringify!($set), value_references, n_value_references, values, n_values)
                }?;
                for (&vr, &value) in refs.iter().zip(given) {
                    c.instance.$set_method(vr, value)?;
                }
                Ok(OK)
            })
        }
    )*};
}

values_of_type! {
    /// `fmi3GetFloat64`.
    fmi3GetFloat64 => get_float64,
    /// `fmi3SetFloat64`: a non-finite value, or a parameter of the wrong mode, is refused.
    fmi3SetFloat64 => set_float64,
    f64;
    /// `fmi3GetBoolean`.
    fmi3GetBoolean => get_boolean,
    /// `fmi3SetBoolean`.
    fmi3SetBoolean => set_boolean,
    bool;
}

#[unsafe(no_mangle)]
/// `fmi3GetString`: the strings stay valid until the next `fmi3GetString` on the instance.
pub extern "C" fn fmi3GetString(
    instance: Instance3,
    value_references: *const ValueReference,
    n_value_references: usize,
    values: *mut *const c_char,
    n_values: usize,
) -> Status {
    with_component(instance, "fmi3GetString", |c| {
        // SAFETY: the host passes arrays of the lengths it gives, the values writable.
        let (refs, out) = unsafe {
            get_arrays(
                "fmi3GetString",
                value_references,
                n_value_references,
                values,
                n_values,
            )
        }?;
        read_strings(c, refs, out)
    })
}

/// The strings of `refs` into the host's `out`, kept alive in the component until its next
/// string read (FMI 3.0 and 2.0 alike).
pub(super) fn read_strings(
    c: &mut Component,
    refs: &[ValueReference],
    out: &mut [*const c_char],
) -> Result<Status, FmuError> {
    let mut strings = Vec::with_capacity(refs.len());
    for &vr in refs {
        strings.push(c_string(&c.instance.get_string(vr)?));
    }
    for (slot, string) in out.iter_mut().zip(&strings) {
        *slot = string.as_ptr();
    }
    c.strings = strings;
    Ok(OK)
}

#[unsafe(no_mangle)]
/// `fmi3SetString`.
pub extern "C" fn fmi3SetString(
    instance: Instance3,
    value_references: *const ValueReference,
    n_value_references: usize,
    values: *const *const c_char,
    n_values: usize,
) -> Status {
    with_component(instance, "fmi3SetString", |c| {
        // SAFETY: the host passes arrays of the lengths it gives.
        let (refs, given) = unsafe {
            set_arrays(
                "fmi3SetString",
                value_references,
                n_value_references,
                values,
                n_values,
            )
        }?;
        // SAFETY: each entry is a NUL-terminated string of the host, or null.
        unsafe { write_strings(c, "fmi3SetString", refs, given) }
    })
}

/// Sets the variables of `refs` to the host's strings `given` (FMI 3.0 and 2.0 alike); a
/// null or non-UTF-8 entry is refused, naming `function`.
///
/// # Safety
/// Each non-null entry of `given` must be a NUL-terminated string valid for the call.
pub(super) unsafe fn write_strings(
    c: &mut Component,
    function: &'static str,
    refs: &[ValueReference],
    given: &[*const c_char],
) -> Result<Status, FmuError> {
    for (&vr, &pointer) in refs.iter().zip(given) {
        // SAFETY: the caller passes NUL-terminated strings, or null.
        let text = unsafe { host_str(pointer) }
            .ok_or_else(|| null_argument(function, "values (a UTF-8 string)"))?;
        c.instance.set_string(vr, text)?;
    }
    Ok(OK)
}

/// Get and set functions of variables the FMU has none of: an empty call succeeds, any
/// reference is unknown. Each takes the instance and the value references, then the
/// arguments listed.
macro_rules! no_variables_of_type {
    ($($name:ident($($arg:ident: $t:ty),*);)*) => {$(
        #[unsafe(no_mangle)]
        /// No variable of this type: any reference is refused.
        pub extern "C" fn $name(
            instance: Instance3,
            value_references: *const ValueReference,
            n_value_references: usize,
            $($arg: $t),*
        ) -> Status {
            with_component(instance, stringify!($name), |_| {
                // SAFETY: the host passes an array of `n_value_references` references.
                unsafe { first_unknown(value_references, n_value_references) }
            })
        }
    )*};
}

/// `Ok` for no references, else the first as unknown.
///
/// # Safety
/// A non-null `value_references` must point to `n_value_references` references.
pub(super) unsafe fn first_unknown(
    value_references: *const ValueReference,
    n_value_references: usize,
) -> Result<Status, FmuError> {
    if n_value_references == 0 {
        return Ok(OK);
    }
    // SAFETY: the host passes an array of `n_value_references` references.
    let refs = unsafe { slice(value_references, n_value_references) };
    Err(FmuError::UnknownReference {
        value_reference: refs.and_then(|r| r.first().copied()).unwrap_or(0),
    })
}

no_variables_of_type! {
    fmi3GetFloat32(_values: *mut f32, _n_values: usize);
    fmi3SetFloat32(_values: *const f32, _n_values: usize);
    fmi3GetInt8(_values: *mut i8, _n_values: usize);
    fmi3SetInt8(_values: *const i8, _n_values: usize);
    fmi3GetUInt8(_values: *mut u8, _n_values: usize);
    fmi3SetUInt8(_values: *const u8, _n_values: usize);
    fmi3GetInt16(_values: *mut i16, _n_values: usize);
    fmi3SetInt16(_values: *const i16, _n_values: usize);
    fmi3GetUInt16(_values: *mut u16, _n_values: usize);
    fmi3SetUInt16(_values: *const u16, _n_values: usize);
    fmi3GetInt32(_values: *mut i32, _n_values: usize);
    fmi3SetInt32(_values: *const i32, _n_values: usize);
    fmi3GetUInt32(_values: *mut u32, _n_values: usize);
    fmi3SetUInt32(_values: *const u32, _n_values: usize);
    fmi3GetInt64(_values: *mut i64, _n_values: usize);
    fmi3SetInt64(_values: *const i64, _n_values: usize);
    fmi3GetUInt64(_values: *mut u64, _n_values: usize);
    fmi3SetUInt64(_values: *const u64, _n_values: usize);
    fmi3GetBinary(_value_sizes: *mut usize, _values: *mut *const u8, _n_values: usize);
    fmi3SetBinary(_value_sizes: *const usize, _values: *const *const u8, _n_values: usize);
    fmi3GetClock(_values: *mut bool);
    fmi3SetClock(_values: *const bool);
}
