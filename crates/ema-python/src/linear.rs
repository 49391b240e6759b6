//! `ema.modes`, `ema.bode`, `ema.margins`: the linear analyses, as the CLI's JSON gives them.

use crate::error::{invalid, to_py};
use crate::parameters::Parameters;
use ema_solver::linear::{ModalAnalysis, Mode};
use ema_system::analysis::KeptEffects;
use ema_system::linear::{
    LinearOptions, frequency_response, modes as modal_report, position_loop_margins,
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

/// The structural and closed-loop modes, as `ema modes --json` gives them.
#[pyfunction]
#[pyo3(signature = (params, keep_clearance=false, keep_gear_losses=false, keep_friction=false, keep_inert_states=false))]
pub(crate) fn modes<'py>(
    py: Python<'py>,
    params: &Parameters,
    keep_clearance: bool,
    keep_gear_losses: bool,
    keep_friction: bool,
    keep_inert_states: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let parameters = params.inner;
    let options = linear_options(
        keep_clearance,
        keep_gear_losses,
        keep_friction,
        keep_inert_states,
    );
    let report = py
        .detach(move || modal_report(&parameters, &options))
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
    dict.set_item("series_formula_hz", report.series_formula_hz)?;
    dict.set_item("structural_stable", report.structural.is_stable())?;
    dict.set_item("closed_loop_stable", report.closed_loop.is_stable())?;
    Ok(dict)
}

/// The closed-loop frequency response from `input` to `output` at `frequencies` (Hz), with
/// the −3 dB bandwidth searched over `bandwidth_range` (Hz; default: the frequencies' span).
#[pyfunction]
#[pyo3(signature = (params, input, output, frequencies, bandwidth_range=None, keep_clearance=false, keep_gear_losses=false, keep_friction=false, keep_inert_states=false))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn bode<'py>(
    py: Python<'py>,
    params: &Parameters,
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
    let parameters = params.inner;
    let options = linear_options(
        keep_clearance,
        keep_gear_losses,
        keep_friction,
        keep_inert_states,
    );
    let report = py
        .detach(move || {
            frequency_response(&parameters, &options, &input, &output, &frequencies, range)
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

/// The gain and phase margins of the position loop, as `ema margins --json` gives them.
#[pyfunction]
#[pyo3(signature = (params, keep_clearance=false, keep_gear_losses=false, keep_friction=false, keep_inert_states=false))]
pub(crate) fn margins<'py>(
    py: Python<'py>,
    params: &Parameters,
    keep_clearance: bool,
    keep_gear_losses: bool,
    keep_friction: bool,
    keep_inert_states: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let parameters = params.inner;
    let options = linear_options(
        keep_clearance,
        keep_gear_losses,
        keep_friction,
        keep_inert_states,
    );
    // The library refuses an unstable closed loop, naming its growing poles.
    let margins = py
        .detach(move || position_loop_margins(&parameters, &options))
        .map_err(to_py)?;
    let dict = PyDict::new(py);
    dict.set_item("gain_margin_db", margins.gain_margin_db)?;
    dict.set_item("phase_margin_deg", margins.phase_margin_deg)?;
    dict.set_item("crossover_hz", margins.crossover_hz)?;
    dict.set_item("phase_crossover_hz", margins.phase_crossover_hz)?;
    Ok(dict)
}
