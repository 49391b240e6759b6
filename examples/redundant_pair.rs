//! An active/active redundant pair: two identical drive chains (motor, controller, gear,
//! screw, nut, rod, each with its own anchorage and transmission spring) on the one reference
//! control surface (same inertia, arm and aerodynamic stiffness), crate defaults.
//!
//! Prints the first structural and closed-loop modes (with where they live), the 1 mm step and
//! the bandwidth; then, with a 10 µm offset on the right chain's position sensor, the steady
//! force fight between the chains (half the difference of their transmission forces) from the
//! linear model's static gain and from a nonlinear run.
//!
//! Run: `cargo run --release --example redundant_pair [-- --json]`

use ema::solver::integrate::{DormandPrince, Integrator, Problem, Sampling};
use ema::solver::linear::dc_gain;
use ema::solver::model::{Driven, Model, ModelBuilder, ModelError, Quantity, Simplifications};
use ema::structure::{AerodynamicConnections, AerodynamicLoad, Mass};
use ema::system::chain::ChainConnections;
use ema::system::variant::{VariantSummary, summarise};
use ema::system::{DriveChain, EmaParameters, MetricNames, SimulationOptions};
use std::error::Error;

/// The position-sensor offset of the second study, m.
pub const SENSOR_OFFSET: f64 = 10e-6;

// --- model code (35 lines) ---------------------------------------------------------------
/// The pair on `parameters`. With `right_command` the right chain reads its own command input
/// `right.position_command` (a sensor offset b is a shifted command: `x_cmd − (xm + b)`).
pub fn declare(parameters: &EmaParameters, right_command: bool) -> Result<Model, ModelError> {
    let mut m = ModelBuilder::new();
    let position_command = m.input("position_command");
    let command_rate = m.input("command_rate");
    let external_force = m.input("external_force");
    let s = &parameters.structure;
    let surface = m.add(
        "surface",
        Mass::new(s.surface_mass(), "structure.surface_inertia")?,
        (),
    )?;
    for side in ["left", "right"] {
        m.scoped(side, |m| {
            let position_command = if right_command && side == "right" {
                m.input("position_command")
            } else {
                position_command
            };
            let connections = ChainConnections {
                position_command,
                command_rate,
                surface: Some(surface),
            };
            m.add("", DriveChain::new(parameters), connections)
        })?;
    }
    let aero = AerodynamicLoad::new(s.aero_stiffness)?;
    let load = AerodynamicConnections {
        surface,
        external_force,
        constant_external_force: parameters.load.external_force,
    };
    m.add("aero", aero, load)?;
    m.build()
}
// --- end of model code -------------------------------------------------------------------

/// The pair's figures.
#[derive(Debug, serde::Serialize)]
pub struct PairFigures {
    /// The standard figures of the nominal pair.
    #[serde(flatten)]
    pub summary: VariantSummary,
    /// Steady force fight with the sensor offset, N: from the linear static gain.
    pub force_fight_n: f64,
    /// The same, averaged over the last second of a 4 s nonlinear hold.
    pub force_fight_simulated_n: f64,
}

/// The metrics read the left chain's rod and motor, and the shared surface.
pub fn metric_names() -> MetricNames {
    MetricNames {
        rod_position: "left.rod_position".into(),
        current: "left.motor_current".into(),
        motor_speed: "left.motor_speed".into(),
        ..MetricNames::default()
    }
}

/// Every figure of the example.
pub fn figures(parameters: &EmaParameters) -> Result<PairFigures, Box<dyn Error>> {
    let pair = declare(parameters, false)?;
    let summary = summarise(
        &pair,
        &metric_names(),
        ("position_command", "surface_position"),
        |x, v, u| u.copy_from_slice(&[x, v, 0.0]),
    )?;
    let offset = declare(parameters, true)?;
    let forces = ["left.transmission_force", "right.transmission_force"];
    let static_model = offset
        .simplified(&Simplifications::ALL)
        .linearise(
            &vec![0.0; offset.state_count()],
            &vec![0.0; offset.input_count()],
            &forces,
        )?
        .model
        .remove_inert_states()?
        .0;
    let right = static_model.input_index("right.position_command")?;
    let gain = |output: usize| dc_gain(&static_model, right, output);
    Ok(PairFigures {
        summary,
        force_fight_n: 0.5 * (gain(0)? - gain(1)?).abs() * SENSOR_OFFSET,
        force_fight_simulated_n: simulated_force_fight(&offset, &forces)?,
    })
}

/// Half the difference of the transmission forces, averaged over the last second of a 4 s
/// hold at zero with the right sensor offset (the lightly damped surface mode averages out).
fn simulated_force_fight(model: &Model, forces: &[&str; 2]) -> Result<f64, Box<dyn Error>> {
    let Quantity::Input(right) = model.quantity("right.position_command")? else {
        return Err("right.position_command is not an input".into());
    };
    let system = Driven::new(model, move |_t: f64, u: &mut [f64]| {
        u.fill(0.0);
        u[right] = -SENSOR_OFFSET;
    });
    let quantities = [model.quantity(forces[0])?, model.quantity(forces[1])?];
    let initial = vec![0.0; model.state_count()];
    let problem = Problem {
        start_time: 0.0,
        end_time: 4.0,
        initial_state: &initial,
        breakpoints: &[],
    };
    let (mut sum, mut count) = (0.0, 0usize);
    let mut signals = vec![0.0; model.signal_count()];
    let mut inputs = vec![0.0; model.input_count()];
    let mut observer = |t: f64, x: &[f64]| {
        if t >= 3.0 {
            system.signals(t, x, &mut signals);
            system.inputs_at(t, &mut inputs);
            let force = |q: Quantity| Model::value(q, x, &inputs, &signals);
            sum += 0.5 * (force(quantities[0]) - force(quantities[1])).abs();
            count += 1;
        }
    };
    let solver = DormandPrince::new(SimulationOptions::default().adaptive_options())?;
    solver.solve(
        &system,
        &problem,
        &Sampling::Uniform { interval: 1e-3 },
        &mut observer,
    )?;
    Ok(sum / count.max(1) as f64)
}

fn main() -> Result<(), Box<dyn Error>> {
    let f = figures(&EmaParameters::default())?;
    if std::env::args().any(|a| a == "--json") {
        let s = &f.summary;
        let json = serde_json::json!({
            "first_structural_mode_hz": s.first_structural_mode.freq_hz,
            "first_structural_damping": s.first_structural_mode.damping_ratio,
            "first_closed_loop_mode_hz": s.first_closed_loop_mode.freq_hz,
            "step_overshoot_percent": s.step_overshoot_percent,
            "bandwidth_hz": s.bandwidth_hz,
            "force_fight_n": f.force_fight_n,
            "force_fight_simulated_n": f.force_fight_simulated_n,
            "summary": &f,
        });
        println!("{}", serde_json::to_string_pretty(&json)?);
    } else {
        let s = &f.summary;
        let (st, cl) = (&s.first_structural_mode, &s.first_closed_loop_mode);
        println!(
            "structural {:.3} Hz (ζ {:.4}, {:.0} % {}); closed loop {:.3} Hz (ζ {:.4}, {:.0} % {})",
            st.freq_hz,
            st.damping_ratio,
            100.0 * st.dominant_share,
            st.dominant_part,
            cl.freq_hz,
            cl.damping_ratio,
            100.0 * cl.dominant_share,
            cl.dominant_part
        );
        println!(
            "step overshoot {:.2} %, bandwidth {:?} Hz; force fight at 10 µm offset: {:.1} N \
             (linear), {:.1} N (simulated)",
            s.step_overshoot_percent, s.bandwidth_hz, f.force_fight_n, f.force_fight_simulated_n
        );
    }
    Ok(())
}
