//! The reduction gear between motor and screw, with an efficiency that depends on the direction
//! of power flow.
//!
//! # Equations
//!
//! Kinematics: `θsc = θm / N`, `ωsc = ωm / N`.
//!
//! Torque seen by the motor, for a screw torque demand `Tsc` (N·m) at motor speed `ωm`
//! (rad/s) — the spec's four-quadrant blend:
//!
//! ```text
//! s   = sign(Tsc) · tanh(ωm / ε)                 (sign(0) = 0)
//! Tin = (Tsc / N) · ( ½(1 + s) / η  +  ½(1 − s) · η )
//! ```
//!
//! When the motor drives the load (`Tsc·ωm > 0`, s → +1) the motor supplies `Tsc/(N η)`;
//! when the load back-drives the motor (`Tsc·ωm < 0`, s → −1) the motor sees only `Tsc·η/N`.
//! The tanh blends the two smoothly across zero speed.
//!
//! # Energy: the spec's blend is *not* passive in a tiny speed band (kept on purpose)
//!
//! The power drawn from the motor minus the power delivered to the screw is
//!
//! ```text
//! P_motor − P_screw = Tin·ωm − Tsc·ωm/N = (Tsc·ωm / N) · (factor − 1),
//! factor − 1 = (1 − η)/(2η) · [ (1 − η) + s·(1 + η) ].
//! ```
//!
//! Because `sign(s) = sign(Tsc·ωm)`, write `s = sign(Tsc·ωm)·t` with `t = tanh(|ωm|/ε)`:
//!
//! * driving (`Tsc·ωm > 0`): the bracket is `(1 − η) + t(1 + η) > 0`, so the gear loses power
//!   at every speed;
//! * back-driving (`Tsc·ωm < 0`): the loss is `(|Tsc·ωm|/N)·(1−η)/(2η)·[t(1+η) − (1−η)]`,
//!   which is **negative** — the gear *creates* energy — while `t < (1−η)/(1+η)`, i.e. inside
//!   the band
//!
//! ```text
//! |ωm| < ω_band = ε · atanh((1 − η)/(1 + η)).
//! ```
//!
//! The cause: at `s = 0` the blend gives `factor = (1/η + η)/2 > 1` for both directions, so
//! near zero speed a back-driving load is amplified instead of attenuated.
//!
//! Size of the defect. With `u = |ωm|/ε`, `a = 1 − η`, `b = 1 + η`, the created power is
//! `(|Tsc|/N)·(1−η)/(2η)·ε·u·(a − b·tanh u)`. Since tanh is concave on `[0, ∞)` it lies above
//! its chord on `[0, u₀]`, `u₀ = atanh(a/b)`, which bounds the maximum over the band:
//!
//! ```text
//! P_created ≤ (|Tsc|/N) · (1−η)/(2η) · ε · (1−η)·u₀/4        (upper bound)
//! P_created,max ≥ (|Tsc|/N) · (1−η)/(2η) · ε · (1−η)²/(4(1+η))  (value at u = a/(2b))
//! ```
//!
//! and the two agree to `atanh(q)/q − 1 ≈ q²/3` (q = a/b). For the defaults (η = 0.98,
//! ε = 0.01 rad/s, N = 3.33): `ω_band = 1.0101e-4 rad/s` of motor speed, the factor at rest is
//! 1.000204 (0.02 % torque amplification), and the created power is at most
//! **1.548e-9 W per N·m of screw torque** — about 6.3e-8 W at the ~41 N·m screw torque the
//! 70 A current limit can give. That is many orders of magnitude below every other power in
//! the model; the Coulomb and load-dependent screw friction, regularised with the same ε,
//! dissipate in the same band. We keep the spec's blend exactly (it is the contract) and
//! document the defect; [`Gear::non_passive_speed_band`] and [`Gear::max_created_power`] give
//! the numbers for any parameter set.

use crate::sign::{regularised_sign, strict_sign};
use ema_solver::ParameterError;
use ema_solver::number_parameter;
use ema_solver::params::{Field, Range, Section, check_positive};
use ema_solver::ports::{RotationalMotion, Torque};
use ema_solver::scalar::{Scalar, constant};
use serde::{Deserialize, Serialize};

/// Parameters of the reduction gear; TOML section `[gear]`, keys `gear.<field>`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GearParameters {
    /// Reduction ratio N: motor revolutions per screw revolution.
    pub ratio: f64,
    /// Efficiency η.
    pub efficiency: f64,
}

impl Default for GearParameters {
    fn default() -> Self {
        Self {
            ratio: 3.33,
            efficiency: 0.98,
        }
    }
}

impl Section for GearParameters {
    const NAME: &'static str = "gear";
    const FIELDS: &'static [Field<Self>] = &[
        number_parameter!(
            ratio,
            "",
            Range::POSITIVE,
            "reduction ratio N, motor turns per screw turn"
        ),
        number_parameter!(
            efficiency,
            "",
            Range::left_open(0.0, 1.0),
            "gear efficiency η, in the direction of power flow"
        ),
    ];
}

impl GearParameters {
    /// Checks `gear.ratio` > 0 and `gear.efficiency` in (0, 1] ([`Section::FIELDS`]); the
    /// error names the key.
    pub fn validate(&self) -> Result<(), ParameterError> {
        self.check_fields()
    }
}

/// The reduction gear: divides motor motion by N and maps the screw's torque demand to the
/// torque the motor sees, with the spec's direction-dependent efficiency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gear {
    ratio: f64,
    efficiency: f64,
    sign_regularization_speed: f64,
}

impl Gear {
    /// A gear from validated parameters; `sign_regularization_speed` is ε in rad/s of motor
    /// speed (the spec's `prsm.sign_regularization_speed`, checked under that key).
    pub fn new(
        parameters: &GearParameters,
        sign_regularization_speed: f64,
    ) -> Result<Self, ParameterError> {
        parameters.validate()?;
        check_positive(
            "prsm.sign_regularization_speed",
            sign_regularization_speed,
            "rad/s",
        )?;
        Ok(Self {
            ratio: parameters.ratio,
            efficiency: parameters.efficiency,
            sign_regularization_speed,
        })
    }

    /// The unit gear (N = 1, η = 1): what a direct drive holds in the gear's place, never
    /// evaluated.
    pub(crate) fn unit(sign_regularization_speed: f64) -> Self {
        Self {
            ratio: 1.0,
            efficiency: 1.0,
            sign_regularization_speed,
        }
    }

    /// Reduction ratio N.
    pub fn ratio(&self) -> f64 {
        self.ratio
    }

    /// Efficiency η.
    pub fn efficiency(&self) -> f64 {
        self.efficiency
    }

    /// Width ε of the regularised speed sign, rad/s.
    pub fn sign_regularization_speed(&self) -> f64 {
        self.sign_regularization_speed
    }

    /// The screw's motion: motor angle and speed divided by N.
    #[inline]
    pub fn screw_motion<S: Scalar>(&self, motor: RotationalMotion<S>) -> RotationalMotion<S> {
        RotationalMotion {
            angle: motor.angle / self.ratio,
            speed: motor.speed / self.ratio,
        }
    }

    /// The blend factor `½(1+s)/η + ½(1−s)·η` with `s = sign(Tsc)·tanh(ωm/ε)`: 1/η when the
    /// motor drives, η when the load back-drives.
    #[inline]
    pub fn efficiency_factor<S: Scalar>(&self, screw_torque: Torque<S>, motor_speed: S) -> S {
        self.efficiency_factor_with_speed_sign(
            screw_torque,
            regularised_sign(motor_speed, self.sign_regularization_speed),
        )
    }

    /// [`Gear::efficiency_factor`] with the regularised speed sign `tanh(ωm/ε)` already
    /// computed (the friction needs the same one).
    #[inline]
    pub fn efficiency_factor_with_speed_sign<S: Scalar>(
        &self,
        screw_torque: Torque<S>,
        speed_sign: S,
    ) -> S {
        let s = speed_sign * strict_sign(screw_torque.value());
        (s + 1.0) * 0.5 / self.efficiency + (constant::<S>(1.0) - s) * 0.5 * self.efficiency
    }

    /// [`Gear::motor_torque`] with the regularised speed sign `tanh(ωm/ε)` already computed.
    #[inline]
    pub fn motor_torque_with_speed_sign<S: Scalar>(
        &self,
        screw_torque: Torque<S>,
        speed_sign: S,
    ) -> Torque<S> {
        Torque(
            screw_torque.value() / self.ratio
                * self.efficiency_factor_with_speed_sign(screw_torque, speed_sign),
        )
    }

    /// The torque `Tin` the motor sees for the screw torque demand `Tsc` at motor speed `ωm`
    /// (rad/s): `Tin = (Tsc/N)·(½(1+s)/η + ½(1−s)·η)`, exactly the spec. See the module docs
    /// for the tiny band near zero speed where this blend is not passive.
    #[inline]
    pub fn motor_torque<S: Scalar>(&self, screw_torque: Torque<S>, motor_speed: S) -> Torque<S> {
        Torque(
            screw_torque.value() / self.ratio * self.efficiency_factor(screw_torque, motor_speed),
        )
    }

    /// The same gear with efficiency 1 (the ideal gear of the linear model).
    pub fn ideal(&self) -> Self {
        Self {
            efficiency: 1.0,
            ..*self
        }
    }

    /// `ω_band = ε·atanh((1−η)/(1+η))`, rad/s of motor speed: for back-driving at
    /// `|ωm| < ω_band` the spec's blend creates energy (0 for η = 1).
    pub fn non_passive_speed_band(&self) -> f64 {
        let eta = self.efficiency;
        self.sign_regularization_speed * ((1.0 - eta) / (1.0 + eta)).atanh()
    }

    /// Upper bound, in W, on the power the gear can create for a screw torque of magnitude
    /// `|Tsc|` (reached within `atanh(q)/q − 1 ≈ q²/3`, q = (1−η)/(1+η), inside the band):
    /// `(|Tsc|/N)·(1−η)/(2η)·ε·(1−η)·atanh((1−η)/(1+η))/4`.
    pub fn max_created_power(&self, screw_torque: Torque) -> f64 {
        let eta = self.efficiency;
        let u0 = ((1.0 - eta) / (1.0 + eta)).atanh();
        screw_torque.value().abs() / self.ratio * (1.0 - eta) / (2.0 * eta)
            * self.sign_regularization_speed
            * (1.0 - eta)
            * u0
            / 4.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_declared_range_is_enforced() {
        let failures = ema_solver::params::declaration::unenforced(GearParameters::validate);
        assert!(failures.is_empty(), "{failures:#?}");
    }
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    const EPS: f64 = 0.01;

    fn default_gear() -> Gear {
        Gear::new(&GearParameters::default(), EPS).unwrap()
    }

    /// Power drawn from the motor shaft minus the power delivered to the screw shaft.
    fn gear_loss(gear: &Gear, screw_torque: f64, motor_speed: f64) -> f64 {
        let motor_power =
            gear.motor_torque(Torque(screw_torque), motor_speed).value() * motor_speed;
        let screw_power = screw_torque
            * gear
                .screw_motion(RotationalMotion {
                    angle: 0.0,
                    speed: motor_speed,
                })
                .speed;
        motor_power - screw_power
    }

    #[test]
    fn defaults_and_validation_name_the_key() {
        let p = GearParameters::default();
        assert_eq!((p.ratio, p.efficiency), (3.33, 0.98));
        assert_eq!(p.validate(), Ok(()));
        for bad in [0.0, -3.33, f64::NAN, f64::INFINITY] {
            let err = GearParameters { ratio: bad, ..p }.validate().unwrap_err();
            assert_eq!(err.key, "gear.ratio");
        }
        for bad in [0.0, -0.5, 1.0001, f64::NAN] {
            let err = GearParameters {
                efficiency: bad,
                ..p
            }
            .validate()
            .unwrap_err();
            assert_eq!(err.key, "gear.efficiency");
        }
        assert!(
            GearParameters {
                efficiency: 1.0,
                ..p
            }
            .validate()
            .is_ok()
        );
        let err = Gear::new(&p, 0.0).unwrap_err();
        assert_eq!(err.key, "prsm.sign_regularization_speed");
        let err = Gear::new(&GearParameters { ratio: -1.0, ..p }, EPS).unwrap_err();
        assert_eq!(err.key, "gear.ratio");
    }

    #[test]
    fn toml_round_trip_and_unknown_key() {
        let p = GearParameters {
            ratio: 5.0,
            efficiency: 0.9,
        };
        let back: GearParameters = toml::from_str(&toml::to_string(&p).unwrap()).unwrap();
        assert_eq!(back, p);
        let partial: GearParameters = toml::from_str("ratio = 4.0").unwrap();
        assert_eq!(partial.efficiency, 0.98);
        assert!(toml::from_str::<GearParameters>("ratio = 4.0\nefficency = 0.9").is_err());
        let declared: Vec<&str> = GearParameters::declarations().map(|d| d.key).collect();
        assert_eq!(declared, ["ratio", "efficiency"]);
    }

    #[test]
    fn screw_motion_divides_by_the_ratio() {
        let gear = default_gear();
        let screw = gear.screw_motion(RotationalMotion {
            angle: 6.66,
            speed: -33.3,
        });
        assert_relative_eq!(screw.angle, 2.0, max_relative = 1e-15);
        assert_relative_eq!(screw.speed, -10.0, max_relative = 1e-15);
    }

    #[test]
    fn efficiency_limits_in_all_four_quadrants() {
        let gear = default_gear();
        let (n, eta) = (3.33, 0.98);
        let fast = 1.0; // 100 ε: tanh = 1 to machine precision
        for (tsc, w, expected) in [
            (2.0, fast, 2.0 / (n * eta)),    // driving, extending
            (-2.0, -fast, -2.0 / (n * eta)), // driving, retracting
            (2.0, -fast, 2.0 * eta / n),     // back-driven, retracting
            (-2.0, fast, -2.0 * eta / n),    // back-driven, extending
        ] {
            let tin = gear.motor_torque(Torque(tsc), w).value();
            assert_relative_eq!(tin, expected, max_relative = 1e-12);
        }
        // sign(0) = 0: no screw torque, no motor torque, at any speed.
        assert_eq!(gear.motor_torque(Torque(0.0), 5.0).value(), 0.0);
        // At rest s = 0: the blend gives (1/η + η)/2 for either sign of torque.
        assert_relative_eq!(
            gear.efficiency_factor(Torque(-1.0), 0.0),
            0.5 * (1.0 / eta + eta),
            max_relative = 1e-15
        );
    }

    #[test]
    fn lossless_gear_is_ideal() {
        let gear = Gear::new(
            &GearParameters {
                ratio: 4.0,
                efficiency: 1.0,
            },
            EPS,
        )
        .unwrap();
        for w in [-1.0, -1e-5, 0.0, 1e-5, 1.0] {
            assert_eq!(gear.motor_torque(Torque(-3.0), w).value(), -0.75);
        }
        assert_eq!(gear.non_passive_speed_band(), 0.0);
        assert_eq!(gear.max_created_power(Torque(10.0)), 0.0);
    }

    #[test]
    fn band_and_bound_for_the_defaults() {
        let gear = default_gear();
        assert_relative_eq!(
            gear.non_passive_speed_band(),
            1.0101354e-4,
            max_relative = 1e-6
        );
        assert_relative_eq!(
            gear.max_created_power(Torque(1.0)),
            1.5476732e-9,
            max_relative = 1e-6
        );
        // At the band edge the back-driving loss is zero (to rounding).
        let w = gear.non_passive_speed_band();
        let loss = gear_loss(&gear, -10.0, w);
        assert!(loss.abs() < 1e-12 * 10.0 * w, "{loss}");
    }

    /// The created power is really there (the defect exists) and the analytic maximum is tight:
    /// a fine scan of the band reaches it to 1e-4.
    #[test]
    fn energy_created_in_the_band_reaches_its_analytic_maximum() {
        let gear = default_gear();
        let band = gear.non_passive_speed_band();
        let tsc = 40.0;
        let bound = gear.max_created_power(Torque(tsc));
        let mut scanned_max: f64 = 0.0;
        for i in 1..20_000 {
            let w = band * f64::from(i) / 20_000.0;
            // Back-driving: positive screw torque while the motor turns backwards.
            let created = -gear_loss(&gear, tsc, -w);
            assert!(created > 0.0, "no energy created at {w} rad/s");
            assert!(created <= bound * (1.0 + 1e-9), "{created} > {bound}");
            scanned_max = scanned_max.max(created);
        }
        assert!(
            scanned_max >= bound * (1.0 - 1e-4),
            "{scanned_max} vs {bound}"
        );
        assert_relative_eq!(bound, 40.0 * 1.5476732e-9, max_relative = 1e-6);
    }

    fn any_gear() -> impl Strategy<Value = Gear> {
        (0.5f64..20.0, 0.5f64..=1.0, 1e-3f64..1.0).prop_map(|(ratio, efficiency, eps)| {
            Gear::new(&GearParameters { ratio, efficiency }, eps).unwrap()
        })
    }

    proptest! {
        /// Outside the band the gear never creates energy, in all four quadrants.
        #[test]
        fn gear_is_passive_outside_the_band(
            gear in any_gear(),
            screw_torque in -100.0f64..100.0,
            log_span in 0.0f64..1.0,
            negative in any::<bool>(),
        ) {
            let band = gear.non_passive_speed_band().max(1e-12);
            // Log-uniform from the band edge up to 1e4 rad/s, so the edge is well sampled.
            let magnitude = band * (1e4 / band).powf(log_span);
            let motor_speed = if negative { -magnitude } else { magnitude };
            let loss = gear_loss(&gear, screw_torque, motor_speed);
            let scale = (screw_torque * motor_speed / gear.ratio()).abs();
            prop_assert!(loss >= -1e-12 * scale, "loss {} at Tsc {} ωm {}", loss, screw_torque, motor_speed);
        }

        /// The loss is the closed form `(Tsc·ωm/N)·(factor − 1)`, non-negative whenever the
        /// motor drives, and inside the band the created power stays below the analytic bound.
        #[test]
        fn gear_loss_closed_form_and_band_bound(
            gear in any_gear(),
            screw_torque in -100.0f64..100.0,
            fraction in -1.0f64..1.0,
        ) {
            let motor_speed = fraction * gear.non_passive_speed_band();
            let loss = gear_loss(&gear, screw_torque, motor_speed);
            let factor = gear.efficiency_factor(Torque(screw_torque), motor_speed);
            let closed_form = screw_torque * motor_speed / gear.ratio() * (factor - 1.0);
            let scale = (screw_torque * motor_speed / gear.ratio()).abs();
            prop_assert!((loss - closed_form).abs() <= 1e-12 * scale);
            if screw_torque * motor_speed >= 0.0 {
                prop_assert!(loss >= -1e-12 * scale);
            }
            prop_assert!(-loss <= gear.max_created_power(Torque(screw_torque)) * (1.0 + 1e-9) + 1e-15 * scale);
        }
    }
}
