#![allow(clippy::unwrap_used, clippy::panic)]
use ema_system::faults::{Fault, FaultSchedule};
use ema_system::mission::{MissionOptions, run_mission};
use ema_system::{EmaParameters, NoTrace, Scenario, SimulationOptions};

#[test]
#[ignore]
fn explore() {
    let p = EmaParameters::default();
    for (scenario, fault, rtol) in [
        (Scenario::Step, None, 1e-6),
        (Scenario::Step, Some("position_sensor.frozen@1.2"), 1e-6),
        (Scenario::Profile, None, 1e-3),
        (Scenario::Profile, Some("jam@0.5"), 1e-3),
    ] {
        let faults = match fault {
            Some(f) => FaultSchedule::new(vec![Fault::parse(f).unwrap()]).unwrap(),
            None => FaultSchedule::none(),
        };
        let options = SimulationOptions {
            relative_tolerance: rtol,
            absolute_tolerance: rtol * 1e-3,
            ..SimulationOptions::default()
        };
        let t = std::time::Instant::now();
        let r = run_mission(&p, scenario, None, &faults, &options, &MissionOptions::default(), &mut NoTrace).unwrap();
        println!("{scenario} {fault:?} {:.1}s {:#?}", t.elapsed().as_secs_f64(), r);
    }
}
