//! An active/active redundant pair: two identical drive chains (motor, controller, gear,
//! screw, nut, rod, each with its own anchorage and transmission spring) on the one reference
//! control surface (same inertia, arm and aerodynamic stiffness), crate defaults.
//!
//! Prints every structural and closed-loop mode (with where it lives), the 1 mm step and the
//! bandwidth; then, with a 10 µm bias on the right chain's position sensor, the steady force
//! fight between the chains (half the difference of their transmission forces) from the
//! linear model's static gain and from a nonlinear run. With `--fault SPEC` (repeatable, the
//! CLI's syntax with the chain in front: `right.jam@0.5`) or `--energy`, it runs the profile as
//! a mission instead and prints the mission's JSON (`faults`, `energy` with its balance).
//!
//! Run: `cargo run --release --example redundant_pair [-- --json] [--fault SPEC]… [--energy]`

use ema_actuator::solver::integrate::{DormandPrince, Integrator, Problem, Sampling};
use ema_actuator::solver::linear::dc_gain;
use ema_actuator::solver::model::{Quantity, Simplifications};
use ema_actuator::structure::{AerodynamicConnections, AerodynamicLoad, Mass};
use ema_actuator::system::chain::ChainConnections;
use ema_actuator::system::command::Command;
use ema_actuator::system::design::{BuildOptions, ChainKind, Design, ParameterSets};
use ema_actuator::system::evaluation::DrivenModel;
use ema_actuator::system::faults::FaultSchedule;
use ema_actuator::system::mission::{MissionOptions, MissionReport, run_design_mission};
use ema_actuator::system::stimulus::{InputBindings, ModelInputs};
use ema_actuator::system::variant::{VariantSummary, summarise};
use ema_actuator::system::{EmaParameters, Scenario, SimulationOptions};
use std::error::Error;

/// The position-sensor bias of the second study, m.
pub const SENSOR_OFFSET: f64 = 10e-6;

// --- model code (24 lines) ---------------------------------------------------------------
/// The pair on `parameters`: two chains (sets `left` and `right`) on one surface (the shared
/// set's surface and load).
pub fn design(parameters: &EmaParameters) -> Design {
    let p = *parameters;
    let sets = ParameterSets::shared(p)
        .with_set("left", p)
        .with_set("right", p);
    Design::new("redundant pair", sets, |m, cx| {
        let position_command = m.input("position_command");
        let command_rate = m.input("command_rate");
        let external_force = m.input("external_force");
        let s = cx.parameters("")?.structure;
        let surface_mass = Mass::new(s.surface_mass(), "structure.surface_inertia")?;
        let surface = m.add("surface", surface_mass, ())?;
        for side in ["left", "right"] {
            let connections = ChainConnections {
                position_command,
                command_rate,
                surface: Some(surface),
            };
            m.scoped(side, |m| {
                cx.drive_chain(m, side, ChainKind::Geared, connections)
            })?;
        }
        let external = cx.parameters("")?.load.external_force;
        let load = AerodynamicConnections {
            surface,
            external_force,
            constant_external_force: external,
        };
        m.add(
            "aero",
            AerodynamicLoad::of_parameter(s.aero_stiffness)?,
            load,
        )?;
        Ok(())
    })
}
// --- end of model code -------------------------------------------------------------------

/// The pair's figures.
#[derive(Debug, serde::Serialize)]
pub struct PairFigures {
    /// The standard figures of the nominal pair.
    #[serde(flatten)]
    pub summary: VariantSummary,
    /// Steady force fight with the sensor bias, N: from the linear static gain.
    pub force_fight_n: f64,
    /// The same, averaged over the last second of a 4 s nonlinear hold.
    pub force_fight_simulated_n: f64,
}

/// The right chain's sensor bias from the start.
fn biased() -> Result<FaultSchedule, Box<dyn Error>> {
    Ok(FaultSchedule::none()
        .with_options(&[format!("right.position_sensor.bias={SENSOR_OFFSET}@0")])?)
}

/// Every figure of the example.
pub fn figures(parameters: &EmaParameters) -> Result<PairFigures, Box<dyn Error>> {
    let pair = design(parameters);
    let summary = summarise(&pair, ("position_command", "surface_position"))?;
    let faulty = pair.build(&BuildOptions {
        faults: biased()?,
        ..BuildOptions::default()
    })?;
    let forces = ["left.transmission_force", "right.transmission_force"];
    let model = &faulty.model;
    let static_model = model
        .simplified(&Simplifications::ALL)
        .linearise(
            &vec![0.0; model.state_count()],
            &vec![0.0; model.input_count()],
            &forces,
        )?
        .model
        .remove_inert_states()?
        .0;
    let bias = static_model.input_index("right.position_sensor_offset")?;
    let gain = |output: usize| dc_gain(&static_model, bias, output);
    Ok(PairFigures {
        summary,
        force_fight_n: 0.5 * (gain(0)? - gain(1)?).abs() * SENSOR_OFFSET,
        force_fight_simulated_n: simulated_force_fight(&faulty, &forces)?,
    })
}

/// Half the difference of the transmission forces, averaged over the last second of a 4 s
/// hold at zero with the right sensor biased (the lightly damped surface mode averages out).
fn simulated_force_fight(
    declared: &ema_actuator::system::DeclaredModel,
    forces: &[&str; 2],
) -> Result<f64, Box<dyn Error>> {
    let model = &declared.model;
    let hold = Command::Step {
        time: 0.0,
        amplitude: 0.0,
    };
    let inputs = ModelInputs::new(declared, hold, &InputBindings::standard())?;
    let system = DrivenModel::for_declared(declared, inputs);
    let quantities = [model.quantity(forces[0])?, model.quantity(forces[1])?];
    let initial = vec![0.0; model.state_count()];
    let problem = Problem {
        start_time: 0.0,
        end_time: 4.0,
        initial_state: &initial,
        breakpoints: &[],
    };
    let (mut sum, mut count) = (0.0, 0usize);
    let mut derivative = vec![0.0; model.state_count()];
    let mut signals = vec![0.0; model.signal_count()];
    let mut observer = |t: f64, x: &[f64]| {
        if t >= 3.0 {
            system.evaluate(t, x, &mut derivative, &mut signals);
            let force = |q: Quantity| match q {
                Quantity::Signal(i) => signals[i],
                _ => f64::NAN,
            };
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

/// The profile of the pair as a mission with the faults `faults` (`--fault` specs).
pub fn mission(
    parameters: &EmaParameters,
    faults: &[String],
) -> Result<MissionReport, Box<dyn Error>> {
    Ok(run_design_mission(
        &design(parameters),
        Scenario::Profile,
        None,
        &FaultSchedule::none().with_options(faults)?,
        &SimulationOptions::default(),
        &MissionOptions::default(),
        &mut ema_actuator::system::NoTrace,
    )?)
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut faults = Vec::new();
    let mut words = args.iter();
    while let Some(word) = words.next() {
        match word.as_str() {
            "--fault" => faults.push(words.next().ok_or("--fault needs a SPEC")?.clone()),
            "--json" | "--energy" => {}
            other => return Err(format!("unknown argument `{other}`").into()),
        }
    }
    let parameters = EmaParameters::default();
    if !faults.is_empty() || args.iter().any(|a| a == "--energy") {
        let report = mission(&parameters, &faults)?;
        println!("{}", serde_json::to_string_pretty(&report.to_json())?);
        return Ok(());
    }
    let f = figures(&parameters)?;
    if args.iter().any(|a| a == "--json") {
        let s = &f.summary;
        let json = serde_json::json!({
            "first_structural_mode_hz": s.first_structural_mode.freq_hz,
            "first_structural_damping": s.first_structural_mode.damping_ratio,
            "first_closed_loop_mode_hz": s.first_closed_loop_mode.freq_hz,
            "step_overshoot_percent": s.step_overshoot_percent,
            "bandwidth_hz": s.bandwidth_hz,
            "force_fight_n": f.force_fight_n,
            "force_fight_simulated_n": f.force_fight_simulated_n,
            "structural_modes": s.structural_modes,
            "closed_loop_modes": s.closed_loop_modes,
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
            "step overshoot {:.2} %, bandwidth {:?} Hz; force fight at 10 µm bias: {:.1} N \
             (linear), {:.1} N (simulated)",
            s.step_overshoot_percent, s.bandwidth_hz, f.force_fight_n, f.force_fight_simulated_n
        );
    }
    Ok(())
}
