//! # ema-prsm — the planetary roller screw mechanism: gear, screw, friction, clearance contact
//!
//! The parts between the motor shaft and the nut, each without states (the motor rotor, the
//! housing and the nut that carry the states live elsewhere):
//!
//! * [`gear`] — reduction N with a direction-dependent efficiency η ([`Gear`]);
//! * [`screw`] — lead l: screw rotation → nut travel, axial force → screw torque
//!   ([`RollerScrew`], [`travel_per_motor_radian`]);
//! * [`friction`] — Coulomb, Stribeck and load-dependent screw friction ([`ScrewFriction`]);
//! * [`contact`] — the axial contact through the clearance ([`ClearanceContact`],
//!   [`dead_zone`]);
//! * [`drive`] — all of these as one part of a model between the rotor, the housing and the
//!   nut ([`ScrewDrive`], [`ScrewDrivePart`]);
//! * [`jam`] — the roller-screw jam of a fault run: a stiff stop that holds the nut from the
//!   fault's onset ([`JamStop`]);
//! * [`params`] and [`GearParameters`] — the `[prsm]` and `[gear]` parameter sections;
//! * [`sign`] — strict and regularised signs.
//!
//! ## Sign conventions and units
//!
//! SI throughout (m, rad, s, N, N·m). Positive translation is rod extension; positive motor
//! speed is the direction that extends the rod. The contact force `Fc` is positive when the
//! screw pushes the nut towards extension (it acts `+Fc` on the nut and `−Fc` on the housing),
//! and the load torque `TL` is positive when the screw pushes the nut towards extension.
//!
//! ## Equations (the spec's, exactly)
//!
//! ```text
//! gear kinematics   θsc = θm/N,  ωsc = ωm/N
//! nut travel        u = (l/2π)·θsc = r·θm,   r = l/(2π N)   [m/rad; 9.558e-5 for defaults]
//! deflection        δ = xh + r·θm − xn,   δ' = vh + r·ωm − vn,   α = b/2
//! contact           δ > α:  Fc = max(kc(δ − α) + cc·δ', 0)
//!                   δ < −α: Fc = min(kc(δ + α) + cc·δ', 0)
//!                   else:   Fc = 0
//! load torque       TL = (l/2π)·Fc
//! friction          Tf = [Tc + Ts·exp(−|ωm/ωs|) + |TL|·(c + d·sgnε(ωm·TL))]·sgnε(ωm)
//!                   sgnε(ωm) = tanh(ωm/ε),  sgnε(ωm·TL) = sign(TL)·tanh(ωm/ε),  c ≥ |d|
//! screw demand      Tsc = TL + Tf
//! gear torque       s = sign(Tsc)·tanh(ωm/ε)           (sign(0) = 0)
//!                   Tin = (Tsc/N)·(½(1+s)/η + ½(1−s)·η)  — the torque the motor sees
//! ```
//!
//! `Tf` is the torque the screw needs on top of `TL`, so it carries the sign of the motion and
//! `Tf·ωm ≥ 0`. The gear's blend is passive except in a band `|ωm| < ε·atanh((1−η)/(1+η))`
//! (1.01e-4 rad/s for the defaults) where, back-driven, it creates at most 1.55e-9 W per N·m of
//! screw torque; see [`gear`] for the derivation. We keep the spec's formula on purpose.
//!
//! ## Example: one evaluation from motor shaft to motor torque
//!
//! ```
//! use ema_prsm::{ClearanceContact, Gear, GearParameters, PrsmParameters, RollerScrew,
//!     ScrewFriction, travel_per_motor_radian};
//! use ema_solver::ports::{RotationalMotion, TranslationalMotion};
//!
//! let prsm = PrsmParameters::default();
//! let gear = Gear::new(&GearParameters::default(), prsm.sign_regularization_speed)?;
//! let screw = RollerScrew::new(prsm.lead)?;
//! let friction = ScrewFriction::new(&prsm)?;
//! let contact = ClearanceContact::new(&prsm)?;
//!
//! // The motor has turned 0.1 rad and runs at 50 rad/s; the housing is still and the nut
//! // lags 5 µm behind the kinematic travel.
//! let motor = RotationalMotion { angle: 0.1, speed: 50.0 };
//! let travel = screw.nut_travel(gear.screw_motion(motor));
//! let r = travel_per_motor_radian(prsm.lead, gear.ratio());
//! assert!((travel.position - r * 0.1).abs() < 1e-15);
//! let nut = TranslationalMotion { position: travel.position - 5e-6, velocity: travel.velocity };
//!
//! let deflection = ClearanceContact::deflection(TranslationalMotion::GROUND, travel, nut);
//! let contact_force = contact.effort(deflection);             // kc·(5 µm − 1 µm) = 400 N
//! assert!((contact_force.value() - 400.0).abs() < 1e-6);
//!
//! let load_torque = screw.torque_for_force(contact_force);    // (l/2π)·400 N ≈ 0.127 N·m
//! let friction_torque = friction.torque(motor.speed, load_torque);
//! assert!(friction_torque.value() > 0.0);                     // opposes the motion
//! let motor_load = gear.motor_torque(load_torque + friction_torque, motor.speed);
//! // Driving: the motor supplies the screw demand divided by N·η.
//! let expected = (load_torque + friction_torque).value() / (gear.ratio() * gear.efficiency());
//! assert!((motor_load.value() - expected).abs() < 1e-12);
//! # Ok::<(), ema_solver::ParameterError>(())
//! ```
#![warn(missing_docs)]

pub mod contact;
pub mod drive;
pub mod friction;
pub mod gear;
pub mod jam;
pub mod params;
pub mod screw;
pub mod sign;

pub use contact::{ClearanceContact, dead_zone};
pub use drive::{
    CLEARANCE_CLOSED, ContactModel, DriveConnections, DriveSignals, IDEAL_GEAR, REMOVE_FRICTION,
    ScrewDrive, ScrewDrivePart,
};
pub use friction::ScrewFriction;
pub use gear::{Gear, GearParameters};
pub use jam::{JamConnections, JamHandle, JamPart, JamStop};
pub use params::PrsmParameters;
pub use screw::{RollerScrew, travel_per_motor_radian};
pub use sign::{regularised_sign, strict_sign};

#[cfg(test)]
mod tests {
    use super::*;

    /// The two sections as they appear in the parameter file.
    #[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct File {
        gear: GearParameters,
        prsm: PrsmParameters,
    }

    #[test]
    fn parameter_file_sections_round_trip_and_reject_unknown_keys() {
        let file = File {
            gear: GearParameters {
                ratio: 4.0,
                efficiency: 0.95,
            },
            prsm: PrsmParameters {
                clearance: 1e-5,
                ..PrsmParameters::default()
            },
        };
        let text = toml::to_string(&file).unwrap();
        assert!(text.contains("[prsm]") && text.contains("[gear]"), "{text}");
        let back: File = toml::from_str(&text).unwrap();
        assert_eq!(back, file);
        let bad = "[gear]\nratio = 3.0\n[prsm]\nclearence = 1e-5\n";
        let err = toml::from_str::<File>(bad).unwrap_err();
        assert!(err.to_string().contains("clearence"), "{err}");
    }
}
