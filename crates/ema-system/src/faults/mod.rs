//! A run's faults: what fails, where, from when, as `[[fault]]` tables of the parameter file or
//! `--fault` options (`jam@0.5`, `right.jam@0.5`, `left.position_sensor.bias=1e-4@1`).
//!
//! A fault names the instance it acts on: a drive chain's scope (`right`), or nothing, which
//! means the model's only chain (a model of several chains refuses a fault without a target,
//! listing them). The model resolves each fault to the chain it targets when it is built, and
//! the chain declares the fault's parts and inputs there; a fault whose target the model does
//! not have is refused then, never silently inert.
//!
//! A fault does not make the model time-dependent: its activation (0 before its onset, 1 from
//! it on; for an offset, `bias + rate·(t − onset)`) is an input the driver sets from time, and
//! its onset is a breakpoint of the solver, so the first sample at or after the onset already
//! shows it. The parts of a fault are declared only when the run has that fault: a run without
//! faults is the spec's model, bit for bit.
//!
//! Two faults carry more than a number. A gust (`gust=FILE@ONSET`, or `kind = "gust"` with
//! `file = "…"` in a table) is a force profile ([`crate::gust`]) on the target's
//! external-force input (`external_force`, or `{target}.external_force`). A frozen force sensor
//! (`force_sensor.frozen@ONSET`) holds the reading the driver samples at the onset
//! ([`crate::mission`]): the rate of the transmission force involves the rod's and the
//! surface's accelerations, so unlike the position reading it cannot be tracked by a hold
//! state from inside the chain, and the run is split at the onset instead.
//!
//! One file per concept: `kind` (what fails, and its names), `fault` (one fault and its
//! `--fault` text), `schedule` (a run's faults and what they do at each time) and `tables`
//! (the parameter file's `[[fault]]` tables).

mod fault;
mod kind;
mod schedule;
mod tables;

pub use crate::parameter_layout::FAULT_TABLE;
pub use fault::Fault;
pub use kind::{FAULT_KINDS, FaultKind};
pub use schedule::FaultSchedule;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn command_line_forms_parse() {
        let f = Fault::parse("jam@0.5").unwrap();
        assert_eq!(f.onset, 0.5);
        assert_eq!(f.kind.name(), "jam");
        let f = Fault::parse("position_sensor.bias=1e-4@1").unwrap();
        assert_eq!(f.kind, FaultKind::PositionBias { bias: 1e-4 });
        for bad in [
            "jam",
            "jam@x",
            "position_sensor.bias@1",
            "gremlin@1",
            "jam@-1",
        ] {
            let err = Fault::parse(bad).unwrap_err().to_string();
            assert!(
                err.contains("--fault") || err.contains("onset"),
                "{bad}: {err}"
            );
        }
    }

    #[test]
    fn tables_parse_and_kinds_are_unique() {
        let text = "[motor]\nresistance = 1.0\n\n[[fault]]\nkind = \"jam\"\nonset = 0.5\n\
                    stiffness = 2e8\n\n[[fault]]\nkind = \"position_sensor.drift\"\n\
                    onset = 1\nvalue = 1e-3\n";
        let s = FaultSchedule::from_toml_str(text).unwrap();
        assert_eq!(s.faults().len(), 2);
        assert_eq!(
            s.faults()[0].kind,
            FaultKind::Jam {
                stiffness: Some(2e8),
                damping: None
            }
        );
        assert_eq!(s.onsets(), [0.5, 1.0]);
        assert!((s.position_offset(3.0) - 2e-3).abs() < 1e-15);
        assert_eq!(s.position_offset(0.99), 0.0);
        assert!(s.with(&[Fault::parse("jam@1").unwrap()]).is_err());
        let err = FaultSchedule::from_toml_str("[[fault]]\nkind = \"jam\"\nonset = 1\nk = 2\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("unknown key `k`"), "{err}");
    }

    #[test]
    fn gusts_come_from_files_in_options_and_tables() {
        let dir = std::env::temp_dir().join(format!("ema-gust-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let ramp = dir.join("ramp.csv");
        std::fs::write(&ramp, "time_s,force_n\n0,0\n0.1,1000\n0.2,0\n").unwrap();
        std::fs::write(dir.join("step.csv"), "time_s,force_n\n0,500\n1,500\n").unwrap();
        let option = format!("gust={}@0.5", ramp.display());
        let s = FaultSchedule::none()
            .with_options(&[option.as_str(), "jam@1"])
            .unwrap();
        assert_eq!(s.gust_force(0.49), 0.0);
        assert!((s.gust_force(0.55) - 500.0).abs() < 1e-9);
        assert_eq!(s.gust_force(3.0), 0.0);
        // The ramp starts at zero: no jump, so only the jam's onset is a breakpoint.
        assert_eq!(s.onsets(), [1.0]);
        assert_eq!(s.first_onset(), Some(0.5));
        assert!(
            s.with_options(&[option.as_str()]).is_err(),
            "one gust per run"
        );

        // In a table, the file is relative to the parameter file's directory.
        let config = dir.join("faults.toml");
        std::fs::write(
            &config,
            "[[fault]]\nkind = \"gust\"\nfile = \"step.csv\"\nonset = 0.3\n",
        )
        .unwrap();
        let s = FaultSchedule::from_config_file(&config).unwrap();
        assert_eq!(
            s.onsets(),
            [0.3],
            "a gust starting at 500 N jumps at its onset"
        );
        assert_eq!(s.gust_force(0.3), 500.0);
        assert_eq!(s.gust_force(0.3 - 1e-12), 0.0);

        let err = FaultSchedule::none()
            .with_options(&[format!("gust={}@1", dir.join("none.csv").display())])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("gust file") && err.contains("none.csv"),
            "{err}"
        );
        std::fs::write(&config, "[[fault]]\nkind = \"gust\"\nonset = 0.3\n").unwrap();
        let err = FaultSchedule::from_config_file(&config)
            .unwrap_err()
            .to_string();
        assert!(err.contains("file"), "{err}");
        for bad in ["gust@1", "gust=@1", "gust=a.csv"] {
            let err = FaultSchedule::none()
                .with_options(&[bad])
                .unwrap_err()
                .to_string();
            assert!(err.contains("gust=FILE@ONSET"), "{bad}: {err}");
        }
        assert!(Fault::parse("gust=a.csv@1").is_err());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn targets_are_read_off_the_front_of_the_kind() {
        let f = Fault::parse("right.jam@0.5").unwrap();
        assert_eq!((f.target.as_deref(), f.kind.name()), (Some("right"), "jam"));
        let f = Fault::parse("left.position_sensor.bias=1e-5@0.3").unwrap();
        assert_eq!(f.target.as_deref(), Some("left"));
        assert_eq!(f.kind, FaultKind::PositionBias { bias: 1e-5 });
        assert_eq!(f.label(), "left.position_sensor.bias");
        let f = Fault::parse("outer.inner.winding.phase_loss@1").unwrap();
        assert_eq!(f.target.as_deref(), Some("outer.inner"));
        assert_eq!(Fault::parse("jam@1").unwrap().target, None);
        for bad in ["right.gremlin@1", ".jam@1", "ri ght.jam@1", "right..jam@1"] {
            assert!(Fault::parse(bad).is_err(), "{bad}");
        }
        // One kind twice on one target is refused; on two targets it is two faults.
        let both = FaultSchedule::new(vec![
            Fault::parse("left.jam@1").unwrap(),
            Fault::parse("right.jam@2").unwrap(),
        ])
        .unwrap();
        assert_eq!(both.on_target(Some("right")).faults()[0].onset, 2.0);
        assert!(both.with(&[Fault::parse("right.jam@3").unwrap()]).is_err());
        let text = "[[fault]]\nkind = \"jam\"\ntarget = \"right\"\nonset = 0.5\n";
        let s = FaultSchedule::from_toml_str(text).unwrap();
        assert_eq!(s.faults()[0].target.as_deref(), Some("right"));
        // Untargeted faults go to the only chain; a gust stays on the top level.
        let moved = FaultSchedule::new(vec![Fault::parse("jam@1").unwrap()])
            .unwrap()
            .with_default_target("left");
        assert_eq!(moved.faults()[0].target.as_deref(), Some("left"));
    }

    #[test]
    fn activation_starts_at_the_onset_itself() {
        let s = FaultSchedule::new(vec![Fault::parse("jam@0.5").unwrap()]).unwrap();
        assert_eq!(s.activation("jam", 0.5), 1.0);
        assert_eq!(s.activation("jam", 0.5 - 1e-12), 0.0);
        assert_eq!(s.activation("winding.phase_loss", 9.0), 0.0);
    }
}
