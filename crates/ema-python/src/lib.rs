//! # ema-python — the `ema` Python package's compiled core (`ema._ema`)
//!
//! Thin bindings of `ema-system`: models read from a model file or built part by part
//! (`model`, `builder`), parameters with dotted keys, the scenarios with their time
//! series as numpy arrays, the linear analyses, sweeps, the tolerance Monte Carlo and the
//! calibration to a measured trace, each on
//! a model (a parameter set stands for the reference on it, the same path). Every
//! computation runs with the interpreter released (`Python::detach`), so other Python threads
//! go on while the model is solved. Errors arrive as `ema.EmaError` (a `ValueError`) with the
//! Rust message. The pure-Python side (`python/ema/__init__.py`) adds the Dask path of the
//! Monte Carlo.
#![warn(missing_docs)]

mod builder;
mod documents;
mod error;
mod fit;
mod interrupt;
mod linear;
mod model;
mod monte_carlo;
mod parameters;
mod simulate;
mod sweep;
mod values;

use numpy::PyArray1;
use pyo3::prelude::*;

/// The compiled core of the `ema` package.
#[pymodule]
fn _ema(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // NumPy's C API is looked up once, here: looked up later, a pending KeyboardInterrupt
    // makes the import fail inside the numpy crate, which then panics.
    let _ = PyArray1::<f64>::zeros(m.py(), 0, false);
    m.add("EmaError", m.py().get_type::<error::EmaError>())?;
    m.add_class::<parameters::Parameters>()?;
    // The docstring is made from the declarations, so it is set here rather than written.
    m.getattr("Parameters")?
        .setattr("__doc__", parameters::docstring())?;
    m.add_function(wrap_pyfunction!(simulate::_simulate, m)?)?;
    m.add_function(wrap_pyfunction!(linear::modes, m)?)?;
    m.add_function(wrap_pyfunction!(linear::bode, m)?)?;
    m.add_function(wrap_pyfunction!(linear::margins, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(monte_carlo::read_tolerances, m)?)?;
    m.add_function(wrap_pyfunction!(monte_carlo::_monte_carlo_batch, m)?)?;
    m.add_function(wrap_pyfunction!(fit::_fit, m)?)?;
    builder::register(m)?;
    Ok(())
}
