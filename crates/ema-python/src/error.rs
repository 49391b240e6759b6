//! The Python exception every library error arrives as, with the library's message.

use ema_system::EmaError as RustError;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

pyo3::create_exception!(
    ema,
    EmaError,
    PyValueError,
    "An error of the ema library: a parameter out of range, an unknown key, a failed run. \
     The message is the library's, naming the key, its value and the allowed range."
);

/// `error` as the Python exception, with its message.
pub(crate) fn to_py(error: RustError) -> PyErr {
    EmaError::new_err(error.to_string())
}

/// An option `name` refused at `value`, naming what is `allowed`.
pub(crate) fn invalid(name: &str, value: String, allowed: &str) -> PyErr {
    to_py(RustError::InvalidOption {
        name: name.to_owned(),
        value,
        allowed: allowed.to_owned(),
    })
}
