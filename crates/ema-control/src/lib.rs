//! # ema-control — the cascade position controller of an electro-mechanical actuator
//!
//! One block, [`CascadeController`], with three
//! loops nested from the outside in (model spec, section 3; the article's position, speed and
//! current loops with the ±250 V and ±70 A limits):
//!
//! ```text
//! position:  xm    = r·θm (resolver, default)  or  xr − xh (LVDT)
//!            ωd    = Kp·(x_cmd − xm)  [+ ẋ_cmd / r   with velocity feed-forward]
//! speed:     i_pre = Kv·(ωd − ωm) + zv  [+ zf·r/(η·Kt)   with force feedback]
//!            id    = clamp(i_pre, −Imax, +Imax)
//!            zv'   = Kvi·(ωd − ωm)          (0 while winding up, see below)
//! current:   v_pre = Kip·(id − i) + zi
//!            V     = clamp(v_pre, −Vmax, +Vmax)
//!            zi'   = Kii·(id − i)           (0 while winding up)
//! force:     zf'   = 2π·f_F·(Ft − zf)       (with force feedback; otherwise zf' = 0)
//! ```
//!
//! | symbol | meaning | unit | key / source |
//! |---|---|---|---|
//! | x_cmd, ẋ_cmd | position command and its slope | m, m/s | measurement |
//! | xm | measured position | m | per `controller.position_sensor` |
//! | ωm, i, Ft | motor speed, current, transmission force | rad/s, A, N | measurements |
//! | Kp | position gain | rad/(s·m) | `controller.position_gain` |
//! | Kv, Kvi | speed-loop gains | A·s/rad, A/rad | `controller.speed_kp`, `controller.speed_ki` |
//! | Kip, Kii | current-loop gains | V/A, V/(A·s) | `controller.current_kp`, `controller.current_ki` |
//! | Vmax, Imax | limits | V, A | `controller.voltage_limit`, `controller.current_limit` |
//! | f_F | force-filter cut-off | Hz | `controller.force_filter_hz` |
//! | r | nut travel per motor radian, lead/(2π·N) | m/rad | [`PlantScaling::travel_per_radian`] |
//! | r/(η·Kt) | current per newton of transmission force | A/N | [`PlantScaling::force_to_current`] |
//! | zv, zi, zf | states `speed_integrator`, `current_integrator`, `filtered_force` | A, V, N | |
//!
//! Sign conventions: positive position is rod extension, positive speed and current drive the
//! rod outward, and every error is *demand minus measurement*, so every gain is positive.
//!
//! **Anti-windup** (clamping): an integrator is frozen (rate 0) while its loop's pre-clamp output
//! is beyond the limit *and* its integrand pushes further out (`i_pre > Imax` with a positive
//! integrand, or `i_pre < −Imax` with a negative one; likewise `v_pre` against Vmax). When the
//! integrand reverses, the integrator runs again, so it unwinds at once instead of having to
//! discharge what it accumulated during saturation.
//!
//! **Force filter**: the article's transfer function `(b1·s + b0)/(a1·s + a0)` with `b0 = 1`,
//! `b1 = 0`, `a1 = 1/(2π·f_F)`, `a0 = 1` is `1/(1 + s/(2π·f_F))`, a first-order low-pass with
//! unit static gain and cut-off f_F; its step response is `1 − exp(−2π·f_F·t)`. With force
//! feedback off the state zf is still carried (its rate is zero and it does not enter the
//! command) so that the state layout is the same in every configuration.
//!
//! The controller does not depend on the motor, gear or screw crates: whoever wires the system
//! passes the two drivetrain numbers in a [`PlantScaling`].
//!
//! ## Example
//!
//! The loops' equations, as the model's loops part evaluates them (the model's sensing part
//! forms the position error from the selected sensor; see [`part`]):
//!
//! ```
//! use ema_control::{CascadeController, ControllerMeasurements, ControllerParameters, PlantScaling};
//!
//! let scaling = PlantScaling::from_drivetrain(0.002, 3.33, 0.98, 0.179)?;
//! let controller = CascadeController::new(ControllerParameters::default(), scaling)?;
//! assert_eq!(ema_control::cascade::STATE_NAMES, ["speed_integrator", "current_integrator", "filtered_force"]);
//!
//! // 10 µm of error at rest: ωd = 1.43e5 · 1e-5 = 1.43 rad/s, id = 0.5 · 1.43 = 0.715 A,
//! // V = 20 · 0.715 = 14.3 V.
//! let at_rest = ControllerMeasurements::default();
//! let state = [0.0; CascadeController::STATE_COUNT];
//! let mut derivative = [0.0; CascadeController::STATE_COUNT];
//! let speed_demand = controller.speed_demand(1e-5, 0.0);
//! let command =
//!     controller.inner_loops(&state, &at_rest, speed_demand, controller.limits(), &mut derivative);
//! assert!((command.speed_demand - 1.43).abs() < 1e-12);
//! assert!((command.current_demand.value() - 0.715).abs() < 1e-12);
//! assert!((command.voltage.value() - 14.3).abs() < 1e-12);
//! // The current integrator starts at Kii · (id − i) = 2000 · 0.715 V/s.
//! assert!((derivative[CascadeController::CURRENT_INTEGRATOR] - 1430.0).abs() < 1e-9);
//!
//! // A 1 mm error saturates the drive at +250 V.
//! let far = controller.speed_demand(1e-3, 0.0);
//! let command = controller.inner_loops(&state, &at_rest, far, controller.limits(), &mut derivative);
//! assert_eq!(command.voltage.value(), 250.0);
//! # Ok::<(), ema_solver::ParameterError>(())
//! ```
#![warn(missing_docs)]

pub mod cascade;
pub mod faults;
pub mod parameters;
pub mod part;
pub mod sensor;
pub mod signals;

pub use cascade::{CascadeController, Limits};
pub use faults::{Activation, ControllerFaults, FaultSet, LimitFactor, NoFaults};
pub use parameters::{ControllerParameters, PlantScaling};
pub use part::{
    CascadeLoops, ControllerConnections, ControllerSignals, PositionSensing, SATURATIONS_INACTIVE,
};
pub use sensor::PositionSensor;
pub use signals::{ControllerCommand, ControllerMeasurements};
