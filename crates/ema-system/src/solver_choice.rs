//! The integrator as a front end asks for it: a method by the name `ema --method` and
//! Python's `method=` take, and the options it sets, turned here into checked
//! [`SimulationOptions`], so that every front end chooses, defaults and refuses the same way.
//!
//! Errors name the option as the front ends spell it ([`SolverRequest::OPTION_NAMES`]:
//! `rtol`, `max_step`, …; the command line writes them as flags, `--max-step`).

use crate::error::{EmaError, format_number};
use crate::scenario::{Method, SimulationOptions};

/// An integration method by name, without the step a fixed-step method also needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MethodChoice {
    /// [`Method::Auto`]: chosen per run.
    Auto,
    /// [`Method::Adaptive`]: Dormand–Prince 5(4).
    Adaptive,
    /// [`Method::TrBdf2`].
    TrBdf2,
    /// [`Method::Rosenbrock`]: ROS34PW2.
    Rosenbrock,
    /// [`Method::FixedStep`]: the classical RK4.
    Rk4,
    /// [`Method::LinearlyImplicit`]: the fixed-step ROS2.
    Ros2,
}

impl MethodChoice {
    /// Every method, in the order the allowed names are listed.
    pub const ALL: [Self; 6] = [
        Self::Auto,
        Self::Adaptive,
        Self::TrBdf2,
        Self::Rosenbrock,
        Self::Rk4,
        Self::Ros2,
    ];

    /// Its name ([`Method::name`]).
    pub fn name(self) -> &'static str {
        self.method(DEFAULT_FIXED_STEP).name()
    }

    /// The method's name.
    pub fn of(method: Method) -> Self {
        match method {
            Method::Auto => Self::Auto,
            Method::Adaptive => Self::Adaptive,
            Method::TrBdf2 => Self::TrBdf2,
            Method::Rosenbrock => Self::Rosenbrock,
            Method::FixedStep(_) => Self::Rk4,
            Method::LinearlyImplicit(_) => Self::Ros2,
        }
    }

    /// The method, with `fixed_step` (s) for the fixed-step ones.
    pub fn method(self, fixed_step: f64) -> Method {
        match self {
            Self::Auto => Method::Auto,
            Self::Adaptive => Method::Adaptive,
            Self::TrBdf2 => Method::TrBdf2,
            Self::Rosenbrock => Method::Rosenbrock,
            Self::Rk4 => Method::FixedStep(fixed_step),
            Self::Ros2 => Method::LinearlyImplicit(fixed_step),
        }
    }

    /// The options the method runs at unless told otherwise: those at which its metrics are
    /// converged where the library states them ([`SimulationOptions::dormand_prince`],
    /// [`SimulationOptions::rosenbrock`]), the default's otherwise.
    pub fn preset(self, fixed_step: f64) -> SimulationOptions {
        let preset = match self {
            Self::Adaptive => SimulationOptions::dormand_prince(),
            Self::Rosenbrock => SimulationOptions::rosenbrock(),
            Self::Auto | Self::TrBdf2 | Self::Rk4 | Self::Ros2 => SimulationOptions::default(),
        };
        SimulationOptions {
            method: self.method(fixed_step),
            ..preset
        }
    }

    /// The allowed names, as an error lists them: `auto | adaptive | …`.
    pub fn allowed() -> String {
        Self::ALL.map(Self::name).join(" | ")
    }
}

impl std::str::FromStr for MethodChoice {
    type Err = EmaError;

    fn from_str(name: &str) -> Result<Self, EmaError> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == name)
            .ok_or_else(|| EmaError::InvalidOption {
                name: "method".into(),
                value: name.into(),
                allowed: Self::allowed(),
            })
    }
}

impl std::fmt::Display for MethodChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The step of the fixed-step methods unless told otherwise, s: the step RK4 needs on the
/// reference (see [`Method::LinearlyImplicit`]).
pub const DEFAULT_FIXED_STEP: f64 = 1e-4;

/// A method and the options a front end sets over its preset ([`MethodChoice::preset`]);
/// `None` keeps the preset's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverRequest {
    /// The method.
    pub method: MethodChoice,
    /// Relative tolerance of the adaptive methods (`rtol`).
    pub relative_tolerance: Option<f64>,
    /// Absolute tolerance of the adaptive methods, SI units of the states (`atol`).
    pub absolute_tolerance: Option<f64>,
    /// Largest step of the adaptive methods, s (`max_step`; may be infinite).
    pub max_step: Option<f64>,
    /// Step of the fixed-step methods, s (`fixed_step`).
    pub fixed_step: f64,
    /// Step budget, accepted + rejected steps (`max_steps`).
    pub max_steps: Option<usize>,
    /// Wall-clock budget, s (`time_limit`; may be infinite).
    pub wall_clock_limit_s: Option<f64>,
}

impl Default for SolverRequest {
    /// The automatic method at its preset, [`DEFAULT_FIXED_STEP`] for the fixed-step ones.
    fn default() -> Self {
        Self {
            method: MethodChoice::Auto,
            relative_tolerance: None,
            absolute_tolerance: None,
            max_step: None,
            fixed_step: DEFAULT_FIXED_STEP,
            max_steps: None,
            wall_clock_limit_s: None,
        }
    }
}

impl SolverRequest {
    /// The names the options' errors give, as the front ends spell them.
    pub const OPTION_NAMES: [&'static str; 7] = [
        "method",
        "rtol",
        "atol",
        "max_step",
        "fixed_step",
        "max_steps",
        "time_limit",
    ];

    /// `method` at its preset.
    pub fn new(method: MethodChoice) -> Self {
        Self {
            method,
            ..Self::default()
        }
    }

    /// The simulation options asked for, each set option checked against its allowed range.
    pub fn options(&self) -> Result<SimulationOptions, EmaError> {
        let bad = |name: &str, value: f64, allowed: &str| EmaError::InvalidOption {
            name: name.to_owned(),
            value: format_number(value),
            allowed: allowed.to_owned(),
        };
        let positive_finite = |name: &str, value: Option<f64>, allowed: &str| match value {
            Some(v) if !(v > 0.0 && v.is_finite()) => Err(bad(name, v, allowed)),
            _ => Ok(()),
        };
        let positive = |name: &str, value: Option<f64>, allowed: &str| match value {
            Some(v) if v.is_nan() || v <= 0.0 => Err(bad(name, v, allowed)),
            _ => Ok(()),
        };
        positive_finite("rtol", self.relative_tolerance, "finite and > 0")?;
        positive_finite(
            "atol",
            self.absolute_tolerance,
            "finite and > 0 (SI units of the states)",
        )?;
        positive_finite("fixed_step", Some(self.fixed_step), "finite and > 0 s")?;
        positive("max_step", self.max_step, "> 0 s (may be inf)")?;
        if self.max_steps == Some(0) {
            return Err(EmaError::InvalidOption {
                name: "max_steps".into(),
                value: "0".into(),
                allowed: ">= 1".into(),
            });
        }
        positive(
            "time_limit",
            self.wall_clock_limit_s,
            "> 0 s (inf for no limit)",
        )?;
        let preset = self.method.preset(self.fixed_step);
        Ok(SimulationOptions {
            relative_tolerance: self.relative_tolerance.unwrap_or(preset.relative_tolerance),
            absolute_tolerance: self.absolute_tolerance.unwrap_or(preset.absolute_tolerance),
            max_step: self.max_step.unwrap_or(preset.max_step),
            max_steps: self.max_steps.unwrap_or(preset.max_steps),
            wall_clock_limit_s: self.wall_clock_limit_s.or(preset.wall_clock_limit_s),
            ..preset
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_method_is_read_back_from_its_name_and_its_method() {
        for choice in MethodChoice::ALL {
            assert_eq!(choice.name().parse::<MethodChoice>().unwrap(), choice);
            assert_eq!(MethodChoice::of(choice.method(1e-3)), choice);
        }
        let error = "euler".parse::<MethodChoice>().unwrap_err().to_string();
        assert!(
            error.contains("euler") && error.contains("auto | adaptive | trbdf2"),
            "{error}"
        );
    }

    #[test]
    fn the_presets_are_the_converged_options_and_an_option_set_wins() {
        let adaptive = SolverRequest::new(MethodChoice::Adaptive)
            .options()
            .unwrap();
        assert_eq!(adaptive, SimulationOptions::dormand_prince());
        let rosenbrock = SolverRequest::new(MethodChoice::Rosenbrock)
            .options()
            .unwrap();
        assert_eq!(rosenbrock, SimulationOptions::rosenbrock());
        assert_eq!(
            SolverRequest::default().options().unwrap(),
            SimulationOptions::default()
        );
        let rk4 = SolverRequest {
            method: MethodChoice::Rk4,
            fixed_step: 2e-4,
            relative_tolerance: Some(1e-5),
            ..SolverRequest::default()
        }
        .options()
        .unwrap();
        assert_eq!(rk4.method, Method::FixedStep(2e-4));
        assert_eq!(rk4.relative_tolerance, 1e-5);
        assert_eq!(
            rk4.absolute_tolerance,
            SimulationOptions::default().absolute_tolerance
        );
    }

    #[test]
    fn each_option_out_of_range_is_refused_under_its_name() {
        let cases: [(&str, SolverRequest); 6] = [
            (
                "rtol",
                SolverRequest {
                    relative_tolerance: Some(0.0),
                    ..SolverRequest::default()
                },
            ),
            (
                "atol",
                SolverRequest {
                    absolute_tolerance: Some(f64::INFINITY),
                    ..SolverRequest::default()
                },
            ),
            (
                "fixed_step",
                SolverRequest {
                    fixed_step: -1e-4,
                    ..SolverRequest::default()
                },
            ),
            (
                "max_step",
                SolverRequest {
                    max_step: Some(f64::NAN),
                    ..SolverRequest::default()
                },
            ),
            (
                "max_steps",
                SolverRequest {
                    max_steps: Some(0),
                    ..SolverRequest::default()
                },
            ),
            (
                "time_limit",
                SolverRequest {
                    wall_clock_limit_s: Some(0.0),
                    ..SolverRequest::default()
                },
            ),
        ];
        for (name, request) in cases {
            match request.options() {
                Err(EmaError::InvalidOption { name: refused, .. }) => assert_eq!(refused, name),
                other => panic!("{name}: {other:?}"),
            }
            assert!(SolverRequest::OPTION_NAMES.contains(&name));
        }
        // Infinite budgets are no budget, and allowed.
        let unbounded = SolverRequest {
            max_step: Some(f64::INFINITY),
            wall_clock_limit_s: Some(f64::INFINITY),
            ..SolverRequest::default()
        };
        assert!(unbounded.options().is_ok());
    }
}
