//! `ema.modes`, `ema.bode`, `ema.margins`: the linear analyses, as the CLI's JSON gives them.

use crate::error::{invalid, to_py};
use crate::model;
use ema_solver::linear::{ModalAnalysis, Mode};
use ema_system::EmaError as RustError;
use ema_system::analysis::{
    KeptEffects, LinearOptions, LoopPoint, frequency_response, loop_margins,
};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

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

fn mode_dict<'py>(py: Python<'py>, mode: &Mode) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    dict.set_item("freq_hz", mode.freq_hz)?;
    dict.set_item("damping_ratio", mode.damping_ratio)?;
    dict.set_item("damped_freq_hz", mode.damped_freq_hz)?;
    let participation = PyDict::new(py);
    for (part, share) in &mode.participation {
        participation.set_item(part, share)?;
    }
    dict.set_item("participation", participation)?;
    Ok(dict)
}

fn analysis_dicts<'py>(
    py: Python<'py>,
    analysis: &ModalAnalysis,
) -> PyResult<(Bound<'py, PyList>, Bound<'py, PyList>)> {
    let modes = PyList::empty(py);
    for mode in &analysis.modes {
        modes.append(mode_dict(py, mode)?)?;
    }
    let poles = PyList::empty(py);
    for pole in &analysis.real_poles {
        let dict = PyDict::new(py);
        dict.set_item("eigenvalue", pole.eigenvalue)?;
        dict.set_item("time_constant_s", pole.time_constant_s)?;
        poles.append(dict)?;
    }
    Ok((modes, poles))
}

/// The structural and closed-loop modes of a model (or of the reference on a parameter set),
/// every mode with the participation of every part, as `ema modes --json` gives them.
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
    let (structural, structural_poles) = analysis_dicts(py, &report.structural)?;
    let (closed_loop, closed_poles) = analysis_dicts(py, &report.closed_loop)?;
    let dict = PyDict::new(py);
    dict.set_item("structural", structural)?;
    dict.set_item("closed_loop", closed_loop)?;
    let poles = PyDict::new(py);
    poles.set_item("structural", structural_poles)?;
    poles.set_item("closed_loop", closed_poles)?;
    dict.set_item("real_poles", poles)?;
    dict.set_item("series_formula_hz", series_formula_hz)?;
    dict.set_item("structural_stable", report.structural.is_stable())?;
    dict.set_item("closed_loop_stable", report.closed_loop.is_stable())?;
    Ok(dict)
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
    let column = |f: fn(&ema_solver::linear::BodePoint) -> f64| -> Vec<f64> {
        report.points.iter().map(f).collect()
    };
    let dict = PyDict::new(py);
    dict.set_item("input", &report.input)?;
    dict.set_item("output", &report.output)?;
    dict.set_item("freq_hz", column(|p| p.freq_hz).into_pyarray(py))?;
    dict.set_item("magnitude", column(|p| p.magnitude).into_pyarray(py))?;
    dict.set_item("magnitude_db", column(|p| p.magnitude_db).into_pyarray(py))?;
    dict.set_item("phase_deg", column(|p| p.phase_deg).into_pyarray(py))?;
    dict.set_item("bandwidth_hz", report.bandwidth_hz)?;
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
    let dict = PyDict::new(py);
    dict.set_item("gain_margin_db", margins.gain_margin_db)?;
    dict.set_item("phase_margin_deg", margins.phase_margin_deg)?;
    dict.set_item("crossover_hz", margins.crossover_hz)?;
    dict.set_item("phase_crossover_hz", margins.phase_crossover_hz)?;
    Ok(dict)
}
