//! The crate's error type.

/// Everything that can go wrong when building or stepping an actuation model.
///
/// Every message says what was wrong and how to fix it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ActuatorError {
    /// A steered wheel was marked as not driven.
    #[error(
        "wheel {index} steers but is not driven: a free steered wheel is not modelled (it would \
         constrain only its direction); mark it driven, or make it a fixed wheel"
    )]
    UndrivenSteeredWheel {
        /// The wheel's index in the layout.
        index: usize,
    },
    /// Derivatives were asked of a model that cannot propagate them.
    #[error(
        "this actuation model cannot propagate exact derivatives (tangents); use a \
         finite-difference or surrogate Jacobian strategy with it"
    )]
    TangentsUnsupported,
    /// A first-order lag was given a time constant that is not strictly positive and finite.
    #[error(
        "lag time constant tau = {tau_s} s is invalid: it must be finite and > 0 \
         (use an ideal actuator instead of a lag for an instantaneous response)"
    )]
    InvalidTimeConstant {
        /// The rejected time constant (s).
        tau_s: f64,
    },
    /// A transport delay was negative or not finite.
    #[error("delay = {delay_s} s is invalid: it must be finite and >= 0 (use 0 for no delay)")]
    InvalidDelay {
        /// The rejected delay (s).
        delay_s: f64,
    },
    /// The smallest step a delay line is sized for was not strictly positive and finite.
    #[error(
        "delay min_dt = {min_dt_s} s is invalid: it must be finite and > 0 \
         (set it to the smallest time step the simulation will take)"
    )]
    InvalidMinTimeStep {
        /// The rejected minimum step (s).
        min_dt_s: f64,
    },
    /// A time step was not strictly positive and finite.
    #[error("time step dt = {dt_s} s is invalid: it must be finite and > 0")]
    InvalidTimeStep {
        /// The rejected step (s).
        dt_s: f64,
    },
    /// A command (or initial value) was NaN or infinite.
    #[error("{quantity} = {value} is not finite: pass finite commands (check the control inputs)")]
    NonFiniteCommand {
        /// What the value was (e.g. "v", "omega", "actuator command").
        quantity: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// The attitude passed to a step was NaN or infinite.
    #[error(
        "attitude (roll {roll_rad} rad, pitch {pitch_rad} rad) is not finite: \
         pass the suspension's attitude, or Attitude::default() on flat ground"
    )]
    NonFiniteAttitude {
        /// Roll (rad).
        roll_rad: f64,
        /// Pitch (rad).
        pitch_rad: f64,
    },
    /// A rate or acceleration limit was not strictly positive (or NaN).
    #[error(
        "{which} limit = {value} is invalid: it must be > 0 (use f64::INFINITY, or omit it, \
         for no limit)"
    )]
    InvalidLimit {
        /// Which limit ("rate" or "acceleration").
        which: &'static str,
        /// The rejected value (units of the actuated quantity per s, or per s²).
        value: f64,
    },
    /// Saturation bounds were NaN or not ordered.
    #[error("saturation bounds [{min}, {max}] are invalid: they must not be NaN and min <= max")]
    InvalidSaturation {
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// A steering limit was not strictly positive (or NaN).
    #[error(
        "steering limit = {limit_rad} rad is invalid: it must be > 0 \
         (e.g. 60° = 1.0472 rad; use f64::INFINITY for no limit)"
    )]
    InvalidSteeringLimit {
        /// The rejected limit (rad).
        limit_rad: f64,
    },
    /// The delay line ran out of history: steps were shorter than it was sized for.
    #[error(
        "delay line of {delay_s} s sized for steps >= {min_dt_s} s ran out of history at a step of \
         {dt_s} s: build the delay with a smaller min_dt_s"
    )]
    DelayHistoryExhausted {
        /// The delay (s).
        delay_s: f64,
        /// The smallest step the line was sized for (s).
        min_dt_s: f64,
        /// The offending step (s).
        dt_s: f64,
    },
    /// A slip parameter was invalid.
    #[error("slip model is invalid: {reason}")]
    InvalidSlip {
        /// What is wrong and how to fix it.
        reason: String,
    },
    /// A slip model returned NaN.
    #[error(
        "the slip model returned NaN at roll {roll_rad} rad, pitch {pitch_rad} rad: \
         a slip model must return a number (it is clipped to [0, 1))"
    )]
    SlipNotANumber {
        /// Roll (rad).
        roll_rad: f64,
        /// Pitch (rad).
        pitch_rad: f64,
    },
    /// A wheel layout had no wheels.
    #[error(
        "wheel layout has no wheels: give at least two wheels (or one steered wheel off the origin)"
    )]
    EmptyLayout,
    /// A wheel position was NaN or infinite.
    #[error(
        "wheel {index} position ({x_m}, {y_m}) m is not finite: give finite body-plane positions"
    )]
    NonFiniteWheelPosition {
        /// Index of the wheel in layout order.
        index: usize,
        /// Body x (m).
        x_m: f64,
        /// Body y (m).
        y_m: f64,
    },
    /// The wheels do not determine (v, ω): the least-squares normal matrix is singular.
    #[error(
        "the wheels do not determine (v, omega) (normal-matrix determinant {determinant}): \
         add wheels at different lateral positions, or steered wheels off the body origin"
    )]
    Unobservable {
        /// Determinant of the 2×2 normal matrix (m²).
        determinant: f64,
    },
    /// A slice had the wrong number of entries for the layout.
    #[error("expected {expected} wheel entries (one per wheel in layout order), got {got}")]
    WheelCountMismatch {
        /// Number of wheels in the layout.
        expected: usize,
        /// Number of entries given.
        got: usize,
    },
}
