//! The host's pointers: arrays, output arguments and strings, each checked for null and
//! length before it is read or written.

use super::registry::{OK, Status, ValueReference};
use crate::error::FmuError;
use std::ffi::{CStr, c_char};

/// A slice from a host pointer and length; `None` for a null pointer with a non-zero length.
///
/// # Safety
/// A non-null `pointer` must point to `length` initialised values that stay valid and
/// unaliased for `'a`.
pub(super) unsafe fn slice<'a, T>(pointer: *const T, length: usize) -> Option<&'a [T]> {
    if length == 0 {
        return Some(&[]);
    }
    if pointer.is_null() {
        return None;
    }
    // SAFETY: the caller guarantees `length` valid values behind a non-null pointer.
    Some(unsafe { std::slice::from_raw_parts(pointer, length) })
}

/// A mutable slice from a host pointer and length; `None` for a null pointer with a
/// non-zero length.
///
/// # Safety
/// A non-null `pointer` must point to `length` writable values, valid and unaliased for `'a`.
unsafe fn slice_mut<'a, T>(pointer: *mut T, length: usize) -> Option<&'a mut [T]> {
    if length == 0 {
        return Some(&mut []);
    }
    if pointer.is_null() {
        return None;
    }
    // SAFETY: the caller guarantees `length` writable values behind a non-null pointer.
    Some(unsafe { std::slice::from_raw_parts_mut(pointer, length) })
}

pub(super) fn null_argument(function: &'static str, what: &'static str) -> FmuError {
    FmuError::WrongLength {
        function,
        what,
        given: 0,
        expected: 1,
    }
}

/// Writes `value` through an optional host pointer.
///
/// # Safety
/// A non-null `pointer` must be valid for a write of `T`.
pub(super) unsafe fn write<T>(pointer: *mut T, value: T) {
    if !pointer.is_null() {
        // SAFETY: the caller guarantees a non-null pointer is valid for writes.
        unsafe { pointer.write(value) };
    }
}

/// A host string, or `None` for a null pointer.
///
/// # Safety
/// A non-null `pointer` must point to a NUL-terminated string valid for `'a`.
pub(super) unsafe fn host_str<'a>(pointer: *const c_char) -> Option<&'a str> {
    if pointer.is_null() {
        return None;
    }
    // SAFETY: the caller guarantees a NUL-terminated string.
    unsafe { CStr::from_ptr(pointer) }.to_str().ok()
}

/// The value references and values of a get or set call, checked for null and length.
///
/// # Safety
/// Non-null pointers must point to the given numbers of elements.
unsafe fn references<'a>(
    function: &'static str,
    value_references: *const ValueReference,
    n_value_references: usize,
    n_values: usize,
) -> Result<&'a [ValueReference], FmuError> {
    if n_values != n_value_references {
        return Err(FmuError::WrongLength {
            function,
            what: "values",
            given: n_values,
            expected: n_value_references,
        });
    }
    // SAFETY: the caller passes the host's array of `n_value_references` references.
    unsafe { slice(value_references, n_value_references) }
        .ok_or_else(|| null_argument(function, "valueReferences"))
}

/// The value references of a get call and the host's array their values go to, checked
/// for null and for equal lengths.
///
/// # Safety
/// Non-null pointers must point to the given numbers of elements, the values writable, all
/// valid and unaliased for `'a`.
pub(super) unsafe fn get_arrays<'a, T>(
    function: &'static str,
    value_references: *const ValueReference,
    n_value_references: usize,
    values: *mut T,
    n_values: usize,
) -> Result<(&'a [ValueReference], &'a mut [T]), FmuError> {
    // SAFETY: the caller passes the host's array of `n_value_references` references.
    let refs = unsafe { references(function, value_references, n_value_references, n_values) }?;
    // SAFETY: the caller passes the host's writable array of `n_values` values.
    let out =
        unsafe { slice_mut(values, n_values) }.ok_or_else(|| null_argument(function, "values"))?;
    Ok((refs, out))
}

/// The value references of a set call and the host's array of their values, checked for
/// null and for equal lengths.
///
/// # Safety
/// Non-null pointers must point to the given numbers of elements, valid for `'a`.
pub(super) unsafe fn set_arrays<'a, T>(
    function: &'static str,
    value_references: *const ValueReference,
    n_value_references: usize,
    values: *const T,
    n_values: usize,
) -> Result<(&'a [ValueReference], &'a [T]), FmuError> {
    // SAFETY: the caller passes the host's array of `n_value_references` references.
    let refs = unsafe { references(function, value_references, n_value_references, n_values) }?;
    // SAFETY: the caller passes the host's array of `n_values` values.
    let given =
        unsafe { slice(values, n_values) }.ok_or_else(|| null_argument(function, "values"))?;
    Ok((refs, given))
}

/// Copies `values` into the host's array of `n` entries, which must match.
///
/// # Safety
/// A non-null `out` must point to `n` writable values.
pub(super) unsafe fn copy_out(
    function: &'static str,
    what: &'static str,
    values: &[f64],
    out: *mut f64,
    n: usize,
) -> Result<Status, FmuError> {
    if n != values.len() {
        return Err(FmuError::WrongLength {
            function,
            what,
            given: n,
            expected: values.len(),
        });
    }
    // SAFETY: the host passes a writable array of `n` values.
    let out = unsafe { slice_mut(out, n) }.ok_or_else(|| null_argument(function, what))?;
    out.copy_from_slice(values);
    Ok(OK)
}
