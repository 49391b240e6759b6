//! `ema.modes`, `ema.bode`, `ema.margins`: the linear analyses, as the CLI's JSON gives them.

use crate::documents::document_dict;
use crate::error::{invalid, to_py};
use crate::model;
use ema_system::EmaError as RustError;
use ema_system::analysis::{
    KeptEffects, LinearOptions, LoopPoint, frequency_response, loop_margins,
};
use ema_system::documents::ModesSummary;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn linear_options(
    keep_clearance: bool,
    keep_gear_losses: bool,
    keep_friction: bool,
    keep_inert_states: bool,
) -> LinearOptions {
    LinearOptions::keeping(KeptEffects {
        clearance: keep_clearance,
        gear_losses: keep_gear_losses,
        friction: keep_friction,
        inert_states: keep_inert_states,
    })
}

/// The structural and closed-loop modes of a model (or of the reference on a parameter set),
/// every mode with the participation of every part, the real poles, whether each analysis is
/// stable and its growing eigenvalues, as `ema modes --json` gives them.
#[pyfunction]
#[pyo3(signature = (params, keep_clearance=false, keep_gear_losses=false, keep_friction=false, keep_inert_states=false))]
pub(crate) fn modes<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    keep_clearance: bool,
    keep_gear_losses: bool,
    keep_friction: bool,
    keep_inert_states: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let design = model::design_of(params)?;
    let options = linear_options(
        keep_clearance,
        keep_gear_losses,
        keep_friction,
        keep_inert_states,
    );
    let (report, series_formula_hz) = py
        .detach(move || {
            let declared = design.build(&Default::default())?;
            let report = ema_system::analysis::modes(&declared.model, &options)?;
            Ok::<_, RustError>((report, declared.series_formula_hz()))
        })
        .map_err(to_py)?;
    document_dict(py, &ModesSummary::new(&report, series_formula_hz))
}

/// The closed-loop frequency response from the input `input` to the quantity `output` (any of
/// the model's names) at `frequencies` (Hz), with the −3 dB bandwidth searched over
/// `bandwidth_range` (Hz; default: the frequencies' span).
#[pyfunction]
#[pyo3(signature = (params, input, output, frequencies, bandwidth_range=None, keep_clearance=false, keep_gear_losses=false, keep_friction=false, keep_inert_states=false))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn bode<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    input: String,
    output: String,
    frequencies: Vec<f64>,
    bandwidth_range: Option<(f64, f64)>,
    keep_clearance: bool,
    keep_gear_losses: bool,
    keep_friction: bool,
    keep_inert_states: bool,
) -> PyResult<Bound<'py, PyDict>> {
    if frequencies.is_empty() {
        return Err(invalid("frequencies", "empty".into(), "at least one, Hz"));
    }
    let range = bandwidth_range.unwrap_or_else(|| {
        let lowest = frequencies.iter().copied().fold(f64::INFINITY, f64::min);
        let highest = frequencies
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        (lowest, highest)
    });
    let design = model::design_of(params)?;
    let options = linear_options(
        keep_clearance,
        keep_gear_losses,
        keep_friction,
        keep_inert_states,
    );
    let report = py
        .detach(move || {
            let model = design.model()?;
            frequency_response(&model, &options, &input, &output, &frequencies, range)
        })
        .map_err(to_py)?;
    // The document with its points as numpy columns, one per field of a point.
    let dict = document_dict(py, &report)?;
    dict.del_item("points")?;
    let column = |f: fn(&ema_solver::linear::BodePoint) -> f64| -> Vec<f64> {
        report.points.iter().map(f).collect()
    };
    dict.set_item("freq_hz", column(|p| p.freq_hz).into_pyarray(py))?;
    dict.set_item("magnitude", column(|p| p.magnitude).into_pyarray(py))?;
    dict.set_item("magnitude_db", column(|p| p.magnitude_db).into_pyarray(py))?;
    dict.set_item("phase_deg", column(|p| p.phase_deg).into_pyarray(py))?;
    Ok(dict)
}

/// What `loop=` takes.
#[derive(FromPyObject)]
pub(crate) enum LoopChoice {
    /// A chain's name.
    Chain(String),
    /// `(error signal, feedback output)`.
    Signals(String, String),
}

/// The gain and phase margins of a loop (by default the only chain's position loop), as
/// `ema margins --json` gives them; an unstable closed loop is refused.
#[pyfunction]
#[pyo3(signature = (params, keep_clearance=false, keep_gear_losses=false, keep_friction=false, keep_inert_states=false, *, r#loop=None))]
pub(crate) fn margins<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyAny>,
    keep_clearance: bool,
    keep_gear_losses: bool,
    keep_friction: bool,
    keep_inert_states: bool,
    r#loop: Option<LoopChoice>,
) -> PyResult<Bound<'py, PyDict>> {
    let design = model::design_of(params)?;
    let options = linear_options(
        keep_clearance,
        keep_gear_losses,
        keep_friction,
        keep_inert_states,
    );
    let margins = py
        .detach(move || {
            let declared = design.build(&Default::default())?;
            let point = match r#loop {
                Some(LoopChoice::Signals(error, feedback)) => LoopPoint { error, feedback },
                Some(LoopChoice::Chain(chain)) => {
                    LoopPoint::of_chain(&declared, Some(&chain), "loop")?
                }
                None => LoopPoint::of_chain(&declared, None, "loop")?,
            };
            loop_margins(&declared.model, &options, &point)
        })
        .map_err(to_py)?;
    document_dict(py, &margins)
}
