//! # Linear analysis: linearisation, modes with energy participation, frequency response
//!
//! Everything here works on a generic [`InputOutputSystem`](crate::system::InputOutputSystem)
//! `dx/dt = f(x, u)`, `y = g(x, u)` and knows nothing about actuators.
//!
//! ## Method
//!
//! **Linearisation** ([`linearise`]). About an operating point
//! `(x₀, u₀)` the model is `dx/dt = A δx + B δu`, `δy = C δx + D δu` with
//! `A = ∂f/∂x`, `B = ∂f/∂u`, `C = ∂g/∂x`, `D = ∂g/∂u`. A declared model
//! ([`crate::model::Model::linearise`]) has them exactly, by dual numbers; for any other
//! system each column is a central difference
//! `(f(v + h e_j) − f(v − h e_j)) / 2h` with error `O(h²)`. The step is
//! `h_j = max(ρ · max(|v_j|, s_j), h_abs)` with `ρ = ε^(1/3) ≈ 6e-6` (balancing truncation
//! `∝ h²` against rounding `∝ ε/h`) and `s_j` a per-variable scale (default 1 in SI units) so
//! that micrometre positions, amperes and 10⁴ N forces each get a step suited to their size —
//! see [`LinearisationOptions`].
//!
//! **Eigen-analysis** ([`modal_analysis`]). A is balanced (diagonal similarity by powers of
//! two) and decomposed with faer's real non-symmetric eigen-solver. Each complex-conjugate
//! pair `λ, λ̄` is one [`Mode`]: natural frequency `|λ|/2π`, damping ratio `ζ = −Re λ/|λ|`,
//! damped frequency `Im λ/2π`. Real eigenvalues are [`RealPole`]s with time constant `−1/λ`.
//! Each mode also says *where it lives*: for energy terms [`EnergyTerm`] (masses and
//! springs named by the caller) the energy of a term in the mode shape `v` is
//! `E = ½·c·|Σ_k w_k v_k|²` (proportional to its time-averaged energy), and the
//! participation of a part is its `E` divided by the total of its kind — kinetic shares sum
//! to 1 over the masses, strain shares sum to 1 over the springs.
//!
//! **Frequency response** ([`frequency_response`], [`bode`], [`bandwidth_hz`]).
//! `G(jω) = C (jωI − A)⁻¹ B + D`. A is balanced and reduced once to upper Hessenberg form
//! `H = Qᵀ A Q` (Householder), after which every frequency costs one O(n²) pivoted
//! elimination of `jωI − H` ([`TransferEvaluator`]). Phases are unwrapped continuously along
//! the grid. The bandwidth is the lowest frequency where `|G|` falls to `|G(0)|/√2`,
//! `G(0) = D − C A⁻¹ B` ([`static_gain`]).
//!
//! **Stability margins** ([`stability_margins`]) of a loop `L` closed with unity negative
//! feedback: at the gain crossover `|L| = 1`, phase margin `PM = 180° + ∠L`; at the phase
//! crossover `∠L = −180° (mod 360°)`, gain margin `GM = −20·log10|L|`. Crossings are
//! bracketed on a dense log grid and refined by bisection.
//!
//! ## Example: a mass on a spring, driven by a force
//!
//! ```
//! use ema_solver::linear::{
//!     EnergyTerm, LinearisationOptions, bode, linearise, log_space, modal_analysis,
//! };
//! use ema_solver::system::InputOutputSystem;
//!
//! /// m x'' + c x' + k x = F, output x.
//! struct Oscillator { m: f64, c: f64, k: f64 }
//! impl InputOutputSystem for Oscillator {
//!     fn state_count(&self) -> usize { 2 }
//!     fn input_count(&self) -> usize { 1 }
//!     fn output_count(&self) -> usize { 1 }
//!     fn state_labels(&self) -> Vec<String> { vec!["x".into(), "v".into()] }
//!     fn input_labels(&self) -> Vec<String> { vec!["force".into()] }
//!     fn output_labels(&self) -> Vec<String> { vec!["position".into()] }
//!     fn dynamics(&self, x: &[f64], u: &[f64], dx: &mut [f64]) {
//!         dx[0] = x[1];
//!         dx[1] = (u[0] - self.c * x[1] - self.k * x[0]) / self.m;
//!     }
//!     fn outputs(&self, x: &[f64], _u: &[f64], y: &mut [f64]) { y[0] = x[0]; }
//! }
//!
//! let plant = Oscillator { m: 2.0, c: 4.0, k: 2.0e4 };
//! let ss = linearise(&plant, &[0.0, 0.0], &[0.0], &LinearisationOptions::default())?;
//!
//! // One mode at √(k/m)/2π ≈ 15.9 Hz with ζ = c / (2√(km)) = 0.01.
//! let energy = [
//!     EnergyTerm::kinetic("mass", plant.m, 1),
//!     EnergyTerm::strain("spring", plant.k, vec![(0, 1.0)]),
//! ];
//! let modal = modal_analysis(&ss, &energy)?;
//! let mode = &modal.modes[0];
//! assert!((mode.freq_hz - 100.0 / (2.0 * std::f64::consts::PI)).abs() < 1e-6);
//! assert!((mode.damping_ratio - 0.01).abs() < 1e-8);
//! assert_eq!(mode.kinetic_share("mass"), Some(1.0));
//!
//! // Bode: static compliance 1/k below resonance, phase falling to −180° above it.
//! let input = ss.input_index("force")?;
//! let output = ss.output_index("position")?;
//! let points = bode(&ss, input, output, &log_space(0.1, 1000.0, 200)?)?;
//! assert!((points[0].magnitude * plant.k - 1.0).abs() < 1e-3);
//! assert!((points[199].phase_deg + 180.0).abs() < 1.0);
//! # Ok::<(), ema_solver::linear::LinearError>(())
//! ```

mod dense;
mod error;
mod frequency;
mod jacobian;
mod margins;
mod modes;
mod state_space;

pub use error::{LinearError, SignalKind, StateSpaceMatrix};
pub use frequency::{
    BodePoint, TransferEvaluator, bandwidth_hz, bode, dc_gain, frequency_response, log_space,
    static_gain,
};
pub use jacobian::{LinearisationOptions, linearise};
pub use margins::{LoopStability, StabilityMargins, closed_loop_stability, stability_margins};
pub use modes::{EnergyKind, EnergyTerm, ModalAnalysis, Mode, RealPole, modal_analysis};
pub use state_space::StateSpace;
