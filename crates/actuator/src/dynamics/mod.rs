//! Actuator dynamics: how one actuator's output follows its command.
//!
//! Every model is a small state machine: [`Actuator::reset`] puts it in steady state at a value,
//! [`Actuator::step`] holds a command over `dt` seconds and returns the output at the end of the
//! interval. Stepping never allocates.

mod chain;
mod delay;
mod ideal;
mod lag;
mod pipeline;
mod rate_limit;
mod saturation;

pub use chain::Chain;
pub use delay::Delay;
pub use ideal::Ideal;
pub use lag::{FirstOrderLag, Hold};
pub use pipeline::{Dynamics, Stage};
pub use rate_limit::RateLimit;
pub use saturation::Saturation;

use crate::ActuatorError;

/// One actuator (a wheel's drive speed, or a steering angle): state plus a step rule.
///
/// Implementations must be deterministic: the same reset and the same sequence of steps give
/// the same outputs, bit for bit.
pub trait Actuator: Clone + Send + Sync + std::fmt::Debug {
    /// Put the actuator in steady state with output `value` (delay lines filled with `value`).
    fn reset(&mut self, value: f64);

    /// Hold `command` over `dt_s` seconds; return the output at the end of the interval.
    ///
    /// # Errors
    /// [`ActuatorError::InvalidTimeStep`] for `dt_s` ≤ 0 or not finite,
    /// [`ActuatorError::NonFiniteCommand`] for a NaN or infinite command, and model-specific
    /// errors (e.g. [`ActuatorError::DelayHistoryExhausted`]).
    fn step(&mut self, dt_s: f64, command: f64) -> Result<f64, ActuatorError>;

    /// [`Actuator::step`] for inputs the caller has already validated (`dt_s` finite and > 0,
    /// `command` finite): skips the checks. Composite models call it on their stages. The
    /// default forwards to [`Actuator::step`].
    ///
    /// # Errors
    /// Model-specific errors only (e.g. [`ActuatorError::DelayHistoryExhausted`]).
    #[inline]
    fn step_unchecked(&mut self, dt_s: f64, command: f64) -> Result<f64, ActuatorError> {
        self.step(dt_s, command)
    }

    /// The current output (the value returned by the last step, or the reset value).
    fn output(&self) -> f64;

    /// True when the output always equals the command (no dynamics at all).
    fn is_identity(&self) -> bool;

    /// The shortest time constant of the model's dynamics (s), if it has any: a lag's τ. The
    /// forward simulator keeps its steps a fraction of it, so the actuator's response is
    /// resolved. None by default.
    fn time_constant(&self) -> Option<f64> {
        None
    }

    /// The time constant (s) the forward simulator's steps must resolve, if any: that of a
    /// discretisation whose error grows with dt/τ for the forward model's smooth commands (a
    /// lag with zero or linear hold, or any lag behind a stage whose output kinks: a delay or
    /// a rate limit). A lag whose hold is exact for cubics needs none. By default,
    /// [`Actuator::time_constant`].
    fn time_constant_to_resolve(&self) -> Option<f64> {
        self.time_constant()
    }

    /// True when the output is a smooth function of a smooth command sequence, as far as a
    /// later lag's hold is concerned: false for stages whose output kinks (a delay, whose
    /// output starts moving at t = delay and is interpolated between samples; a rate limit).
    /// A saturation counts as smooth: it kinks only where it binds. True by default.
    fn preserves_smoothness(&self) -> bool {
        true
    }

    /// True when the output is a fixed function of the current command (no state that carries
    /// over a step: identity, saturation). The forward model's integrators keep their full order
    /// with memoryless actuators. By default, [`Actuator::is_identity`].
    fn is_memoryless(&self) -> bool {
        self.is_identity()
    }

    /// The order at which this stage's discretisation converges to its continuous-time model
    /// for the forward model's smooth commands, when it bounds the integrators' order (the
    /// integration-error estimate's Richardson order is the lower of the two): None for a
    /// memoryless stage; a lag's hold degree + 1; 2 for a delay (its samples are interpolated
    /// linearly) and a rate limit (its output kinks where a bound starts or stops binding). By
    /// default None when memoryless, else 2.
    fn discretisation_order(&self) -> Option<u32> {
        (!self.is_memoryless()).then_some(2)
    }

    /// Tangent (forward-mode derivative) support: the number of scalars of tangent state the
    /// actuator carries per direction (0 for a stateless one), or None when it cannot
    /// propagate derivatives. See [`Actuator::step_tangent`].
    fn tangent_len(&self) -> Option<usize> {
        None
    }

    /// [`Actuator::step_unchecked`] (the same output, bit for bit) that also propagates
    /// derivatives along `command_dot.len()` directions: `dt_dot[d]` and `command_dot[d]` are
    /// the derivatives of the step length and of the command along direction `d`, `state` the
    /// tangent state (`tangent_len() × directions`, direction-major; zero after a reset, which
    /// the caller does by filling it with 0), and the output's derivatives go to `out_dot`.
    /// Where the model is not differentiable (a saturation or rate limit exactly at its bound)
    /// the derivative is one-sided: that of the branch the step takes.
    ///
    /// # Errors
    /// As [`Actuator::step_unchecked`]; [`ActuatorError::TangentsUnsupported`] by default.
    fn step_tangent(
        &mut self,
        dt_s: f64,
        command: f64,
        dt_dot: &[f64],
        command_dot: &[f64],
        state: &mut [f64],
        out_dot: &mut [f64],
    ) -> Result<f64, ActuatorError> {
        let _ = (dt_s, command, dt_dot, command_dot, state, out_dot);
        Err(ActuatorError::TangentsUnsupported)
    }
}

/// Most derivative directions [`Actuator::step_tangent`] propagates at once (the forward
/// model's free parameters).
pub const MAX_DIRECTIONS: usize = 16;

/// The shorter of two optional time constants.
pub(crate) fn shorter(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, None) => a,
        (None, b) => b,
    }
}

/// The lower of two optional discretisation orders (None: no bound).
pub(crate) fn lower_order(a: Option<u32>, b: Option<u32>) -> Option<u32> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, None) => a,
        (None, b) => b,
    }
}

#[inline]
pub(crate) fn check_step(dt_s: f64, command: f64) -> Result<(), ActuatorError> {
    // `< ∞` is `is_finite()` for a positive number, in one comparison.
    if !(dt_s > 0.0 && dt_s < f64::INFINITY) {
        return Err(ActuatorError::InvalidTimeStep { dt_s });
    }
    if !command.is_finite() {
        return Err(ActuatorError::NonFiniteCommand {
            quantity: "actuator command",
            value: command,
        });
    }
    Ok(())
}
