//! Errors of the forward simulation.

use roughtraj_actuator::ActuatorError;
use roughtraj_suspension::SettleError;

/// Why a forward simulation (or a control profile) was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ForwardError {
    /// The duration t_f is not a positive finite number.
    #[error("duration t_f = {duration} s is not a positive finite number of seconds")]
    InvalidDuration {
        /// The rejected duration, s.
        duration: f64,
    },
    /// A control parameter is NaN or infinite.
    #[error("control parameter `{name}` is not finite")]
    NonFiniteParameter {
        /// Name of the parameter.
        name: String,
    },
    /// The parameter vector has the wrong length.
    #[error("expected {expected} control parameters, got {got}")]
    ParameterCount {
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// A polynomial degree above the supported maximum.
    #[error("polynomial degree {degree} is above the supported maximum {max}")]
    DegreeTooHigh {
        /// Requested degree.
        degree: usize,
        /// Largest supported degree.
        max: usize,
    },
    /// A simulation setting is invalid.
    #[error("invalid simulation setting `{field}` = {value}: {reason}")]
    InvalidOption {
        /// The setting's name.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What a valid value is.
        reason: &'static str,
    },
    /// The start state has a non-finite component.
    #[error("the start state has a non-finite component (`{field}`)")]
    NonFiniteStart {
        /// The offending field.
        field: &'static str,
    },
    /// The step count would exceed the configured maximum (a huge duration or speed).
    #[error(
        "the simulation would need {steps} steps (max {max}); shorten the duration, or raise max_steps / the step sizes"
    )]
    TooManySteps {
        /// Steps required.
        steps: f64,
        /// Configured maximum.
        max: usize,
    },
    /// The vehicle left the terrain's domain.
    #[error("the vehicle left the terrain at step {step}, t = {t:.3} s, near ({x:.3}, {y:.3}) m")]
    LeftTerrain {
        /// Step index at which it happened.
        step: usize,
        /// Time, s.
        t: f64,
        /// Reference point x, m.
        x: f64,
        /// Reference point y, m.
        y: f64,
        /// The suspension's report.
        source: SettleError,
    },
    /// The suspension could not be settled.
    #[error("the suspension failed at step {step}, t = {t:.3} s, at ({x:.3}, {y:.3}) m")]
    Suspension {
        /// Step index at which it happened.
        step: usize,
        /// Time, s.
        t: f64,
        /// Reference point x, m.
        x: f64,
        /// Reference point y, m.
        y: f64,
        /// The suspension's error.
        source: SettleError,
    },
    /// The actuation model rejected a step.
    #[error("the actuation model failed at step {step}, t = {t:.3} s")]
    Actuation {
        /// Step index.
        step: usize,
        /// Time, s.
        t: f64,
        /// The actuator's error.
        source: ActuatorError,
    },
    /// The state became non-finite (e.g. pitch reached ±90°).
    #[error("the state became non-finite at step {step}, t = {t:.3} s (pitch reached ±90°?)")]
    NonFiniteState {
        /// Step index.
        step: usize,
        /// Time, s.
        t: f64,
    },
    /// A frozen-attitude replay was given no attitudes.
    #[error(
        "the frozen-attitude replay got no attitudes: pass the roll and pitch of every sample of a recorded simulation (at least one)"
    )]
    NoAttitudes,
    /// Exact derivatives were asked of a model that cannot give them.
    #[error(
        "exact derivatives are unavailable: {reason}; use the finite-difference or surrogate \
         Jacobian strategy"
    )]
    DerivativesUnavailable {
        /// Which part of the model lacks them.
        reason: &'static str,
    },
}

impl ForwardError {
    /// True when the failure is the vehicle leaving the terrain's domain.
    pub fn is_off_terrain(&self) -> bool {
        matches!(self, ForwardError::LeftTerrain { .. })
    }
}
