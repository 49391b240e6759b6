//! # ema-structure — masses, spring–dampers, aerodynamic load and series stiffness
//!
//! The structural chain of the actuator, from the airframe to the control surface:
//!
//! ```text
//! airframe ══ anchorage (Ka, Ca) ══ housing mh ── contact Fc ── nut mn
//!          ══ nut–rod (knr, cnr) ══ rod mr ══ transmission (Kts, Cts) ══ surface ms
//!          ── aerodynamic hinge load k_aero·xs + F_ext
//! ```
//!
//! * [`Mass`] — a translating mass; declared in a model it owns a node with states
//!   `{name}_position`, `{name}_velocity` (a body);
//! * [`SpringDamper`] — a spring with a parallel damper between two nodes (an element that
//!   writes `{name}_force`);
//! * [`AerodynamicLoad`] — the hinge load on the surface (an element);
//! * [`series_stiffness`], [`resonance_estimate_hz`] — the article's one-mass estimate of the
//!   first structural mode;
//! * [`StructureParameters`], [`LoadParameters`] — the `[structure]` and `[load]` sections.
//!
//! ## Sign conventions and units
//!
//! SI throughout (m, m/s, kg, N, N/m, N·s/m). Every position is measured along the actuator
//! axis, positive towards rod extension, from the position at rest. An effort is positive when
//! it pushes its flange towards extension. A spring–damper between an *upstream* flange (the
//! one nearer the airframe) and a *downstream* flange transmits `F = k·Δx + c·Δv` with
//! `Δ = upstream − downstream`: `+F` on the downstream flange, `−F` on the upstream one. The
//! surface's rotation is carried as travel at the arm, `xs = arm·angle`, so its inertia
//! becomes the mass `ms = J / arm²` (20 kg·m² at 0.1 m is the article's 2000 kg).
//!
//! ## Equations (the spec's structure)
//!
//! ```text
//! housing  mh·vh' = −Ka·xh − Ca·vh − Fc
//! nut      mn·vn' = Fc − Fnr,        Fnr = knr·(xn − xr) + cnr·(vn − vr)
//! rod      mr·vr' = Fnr − Ft,        Ft  = Kts·(xr − xs) + Cts·(vr − vs)
//! surface  ms·vs' = Ft − Faero,      Faero = k_aero·xs + F_ext
//! ```
//!
//! with `x' = v` for every mass; the contact force `Fc` comes from `ema-prsm` (the housing
//! carries the screw's thrust bearing, so it takes `−Fc`). Without input the chain is passive:
//! its energy `Σ ½m·v² + Σ ½k·Δx²` decays at the rate `−Σ c·Δv²` (tested in `tests/chain.rs`).
//!
//! ## The series estimate
//!
//! ```text
//! 1/Keq = 1/K_Z1 + 1/K_Z2 + 1/K_Z3,     f = √(Keq/m) / 2π
//! ```
//!
//! (K_Z1 anchorage, K_Z2 transmission, K_Z3 nut–rod, m the surface mass.) For
//! K_Z1 = K_Z2 = 1e7 N/m it gives 7.77 Hz. It over-estimates the chain's first mode slightly:
//! it ignores the contact stiffness (one more spring in series) and the housing, nut and rod
//! masses, both of which lower the frequency.
//!
//! ## Example: the rod's acceleration and the first-mode estimate
//!
//! ```
//! use ema_solver::ports::TranslationalMotion;
//! use ema_structure::{Mass, SpringDamper, StructureParameters, resonance_estimate_hz,
//!     series_stiffness};
//!
//! let p = StructureParameters::default();
//! let rod = Mass::new(p.rod_mass, "structure.rod_mass")?;
//! let nut_rod = SpringDamper::new(p.nut_rod_stiffness, p.nut_rod_damping,
//!     "structure.nut_rod")?;
//! let transmission = SpringDamper::new(p.transmission_stiffness, p.transmission_damping,
//!     "structure.transmission")?;
//!
//! // The nut is 1 µm ahead of the rod; the surface has not moved yet.
//! let nut = TranslationalMotion { position: 1e-6, velocity: 0.0 };
//! let surface = TranslationalMotion::GROUND;
//! let rod_motion = TranslationalMotion::GROUND;
//! let net = nut_rod.flange_forces(nut, rod_motion).downstream
//!     + transmission.flange_forces(rod_motion, surface).upstream;
//! assert!((rod.acceleration(net) - 100.0 / 5.0).abs() < 1e-9); // knr·1 µm = 100 N on 5 kg
//!
//! let keq = series_stiffness(&[1e7, 1e7, p.nut_rod_stiffness]).map_err(|e| e.to_string());
//! let f = resonance_estimate_hz(keq.unwrap_or(f64::NAN), p.surface_mass());
//! assert_eq!(format!("{f:.2}"), "7.77");
//! # Ok::<(), ema_solver::ParameterError>(())
//! ```
#![warn(missing_docs)]

pub mod aero;
pub mod mass;
pub mod params;
pub mod series;
pub mod spring;

pub use aero::{AerodynamicConnections, AerodynamicLoad, AerodynamicPart};
pub use mass::{Mass, MassPart};
pub use params::{LoadParameters, StructureParameters};
pub use series::{SeriesStiffnessError, resonance_estimate_hz, series_stiffness};
pub use spring::{FlangeForces, SpringDamper, SpringPart};
