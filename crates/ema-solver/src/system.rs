//! Systems of ordinary differential equations `dx/dt = f(t, x)` over a flat state vector with
//! named states, and the extension that exposes inputs and outputs for linear analysis.

/// An ODE system `dx/dt = f(t, x)` over a flat state vector whose entries have names.
pub trait OdeSystem {
    /// Number of states.
    fn dimension(&self) -> usize;

    /// Names of the states in state-vector order, for systems whose names are fixed at
    /// compile time (the default has none: such a system overrides [`OdeSystem::state_name`]).
    fn state_names(&self) -> &[&'static str] {
        &[]
    }

    /// Writes `f(t, x)` into `derivative` (both of length `dimension()`).
    fn rhs(&self, time: f64, state: &[f64], derivative: &mut [f64]);

    /// Name of state `index`, or `"?"` outside the range (for error messages). A declared
    /// model's names are owned (`left.motor_current`), so this is the method to call.
    fn state_name(&self, index: usize) -> &str {
        self.state_names().get(index).copied().unwrap_or("?")
    }

    /// Writes ∂fᵢ/∂xⱼ at `(time, state)` into `out[i·n + j]` (row-major, `n = dimension()`,
    /// `out.len() = n²`) and returns `true`; or returns `false`, leaving `out` unused, so that
    /// the caller uses finite differences (the default). Every implicit integrator calls this
    /// wherever it needs the Jacobian; a declared model supplies the exact one.
    fn jacobian(&self, time: f64, state: &[f64], out: &mut [f64]) -> bool {
        let _ = (time, state, out);
        false
    }

    /// Writes, as [`OdeSystem::jacobian`] does, the Jacobian at `(time, state)` of the
    /// system's stiffest regime, one it may enter later in the run (a contact open at rest
    /// that closes under load), and returns `true`; or returns `false` (the default) when it
    /// has none beyond the one at `state`. The automatic choice of method
    /// ([`crate::integrate::Automatic`]) judges stiffness on both.
    fn stiffest_jacobian(&self, time: f64, state: &[f64], out: &mut [f64]) -> bool {
        let _ = (time, state, out);
        false
    }

    /// Number of switching functions (see [`OdeSystem::switching`]); none by default.
    fn switching_count(&self) -> usize {
        0
    }

    /// Writes the `switching_count()` switching functions `g_k(t, x)` at `(time, state)` into
    /// `out`: functions whose change of sign marks where the right-hand side jumps or its
    /// Jacobian changes abruptly with the state (a contact that closes). The adaptive
    /// implicit methods end a step that the functions' tangents predict to straddle a change
    /// of sign just before it, cross it in a short step, and start afresh in the new regime: a
    /// new Jacobian, no memory of the old one in the step-size controller (Dormand–Prince,
    /// which has no Newton iteration to fail there, steps across). By default there are none.
    fn switching(&self, time: f64, state: &[f64], out: &mut [f64]) {
        let _ = (time, state, out);
    }

    /// Writes the gradient `∂g_k/∂x` of switching function `index` at `(time, state)` into
    /// `out` (`dimension()` long) and returns `true`; or returns `false` (the default) when
    /// the system does not give it. Where the right-hand side jumps as `g_k` changes sign,
    /// the forward sensitivities jump too (the crossing's time depends on the parameters),
    /// by `(f⁺ − f⁻)·(∂g_k/∂x·sⱼ)/(∂g_k/∂x·f⁻)`: a system that states switching functions
    /// and sensitivities gives these gradients, or its sensitivity run is refused.
    fn switching_gradient(&self, time: f64, state: &[f64], index: usize, out: &mut [f64]) -> bool {
        let _ = (time, state, index, out);
        false
    }

    /// Number of parameters whose forward sensitivities `sⱼ = ∂x/∂pⱼ` the system states (none
    /// by default). TR-BDF2 integrates them alongside the state, from zero at the start (an
    /// initial state that does not depend on the parameters), with
    /// [`OdeSystem::sensitivity_rhs`]; the other methods ignore them.
    fn sensitivity_count(&self) -> usize {
        0
    }

    /// Writes the right-hand sides of the parameters' sensitivity equations,
    /// `∂f/∂x(t, x)·sⱼ + ∂f/∂pⱼ(t, x)` for each parameter `j`, at `(time, state)`: `directions`
    /// holds the `sⱼ` and `out` receives the results, parameter by parameter (both
    /// `sensitivity_count()·dimension()` long), and returns `true`; or returns `false` (the
    /// default: no parameters). A declared model writes them exactly, by dual numbers.
    fn sensitivity_rhs(
        &self,
        time: f64,
        state: &[f64],
        directions: &[f64],
        out: &mut [f64],
    ) -> bool {
        let _ = (time, state, directions, out);
        false
    }
}

/// A system with explicit inputs `u` and outputs `y`:
/// `dx/dt = f(x, u)`, `y = g(x, u)` — the form that linearisation works on.
pub trait InputOutputSystem {
    /// Number of states.
    fn state_count(&self) -> usize;
    /// Number of inputs.
    fn input_count(&self) -> usize;
    /// Number of outputs.
    fn output_count(&self) -> usize;
    /// Names of the states.
    fn state_labels(&self) -> Vec<String>;
    /// Names of the inputs.
    fn input_labels(&self) -> Vec<String>;
    /// Names of the outputs.
    fn output_labels(&self) -> Vec<String>;
    /// Writes `f(x, u)` into `derivative`.
    fn dynamics(&self, state: &[f64], input: &[f64], derivative: &mut [f64]);
    /// Writes `g(x, u)` into `output`.
    fn outputs(&self, state: &[f64], input: &[f64], output: &mut [f64]);
}
