//! Rate kinematics, actuator dynamics and wheel slip: what a wheeled vehicle *actually* does
//! when commanded a body speed v and yaw rate ω (Howard & Kelly, model 1).
//!
//! The trajectory generator inverts this model, so it is a clean, stateful, deterministic
//! state machine behind a trait ([`ActuationModel`]) that users can implement for their own
//! vehicles; [`Actuation`] is the built-in implementation for any wheel layout.
//!
//! # The model
//! Body frame: x forward, y left, z up; units SI. Each step of length dt, with the command
//! (v, ω) held over the step:
//!
//! 1. **Forward rate kinematics.** Wheel i, with contact point (xᵢ, yᵢ) in the body plane, must
//!    move at vᵢ = (v − ω·yᵢ, ω·xᵢ). A steered wheel is commanded the steering angle
//!    δᵢ = atan2(ω·xᵢ, v − ω·yᵢ), folded into (−π/2, π/2] with a signed drive speed ±‖vᵢ‖; a fixed
//!    wheel is commanded its rolling component v − ω·yᵢ and skids laterally at ω·xᵢ.
//! 2. **Actuator dynamics.** Each drive speed and steering angle follows its command through an
//!    [`Actuator`]: ideal, first-order lag y' = (u − y)/τ (stepped exactly for the input its
//!    [`Hold`] reconstructs between the commands: held, linear, or — the default — the cubic
//!    through the last four commands, fourth-order accurate for smooth commands at any dt/τ),
//!    transport delay y(t) = u(t − d), rate and acceleration limits, saturation (e.g. Rocky 7's
//!    ±60° steering), or a pipeline of these.
//! 3. **Slip.** A [`SlipModel`] gives the slip fraction s at the current attitude — none,
//!    constant, s(α) = k·10⁻³·|α_deg|ⁿ + c with α the slope angle from roll and pitch, or a
//!    table — clipped to [0, 1); each wheel's ground speed is sᵢ' = (1 − s)·yᵢ.
//! 4. **Inverse rate kinematics.** The achieved (v, ω) minimises the squared mismatch between
//!    the rigid-body velocities (v − ω·yᵢ, ω·xᵢ) and the wheel motions: both components
//!    sᵢ'(cos δᵢ, sin δᵢ) for a steered wheel, the rolling component sᵢ' for a fixed one. The
//!    2×2 normal matrix depends only on the layout and is inverted once; the residual says how
//!    far the wheels are from a rigid-body motion ([`InverseSolution::residual_mps`]).
//!
//! Ideal actuators and no slip give back the command exactly ([`ActuationModel::is_identity`]).
//! Stepping never allocates: delay lines are allocated when built. It is also cheap (it runs once
//! per simulation step): the steering angles' atan and sin/cos are evaluated inline (within about
//! one ulp of libm), a steering angle that did not change costs no trigonometry and one at its
//! demanded value takes (cos δ, sin δ) from the contact velocity, an identity model skips the
//! inverse solve, the slip fraction is reused while the attitude repeats, and a delay line whose
//! buffer is full of equal steps costs one write and one read per step. Angles within ±π/4 (the
//! usual steering angles and attitudes) take sin/cos without argument reduction, and atan(y/x)
//! is reduced with a single division.
//!
//! Settings files use the serde types [`Rocky7Actuation`], [`ActuationSpec`], [`DynamicsSpec`],
//! [`StageSpec`] and [`SlipSpec`] (all `deny_unknown_fields`), validated into models with typed
//! [`ActuatorError`]s.
//!
//! # Example
//! ```
//! use roughtraj_actuator::{Actuation, ActuationModel, Attitude, BodyVelocity, Rocky7Actuation};
//!
//! # fn main() -> Result<(), roughtraj_actuator::ActuatorError> {
//! // Rocky 7 with its default lags (drive 0.1 s, steering 0.2 s, ±60°), already moving at 0.5 m/s.
//! let mut rover = Actuation::rocky7(&Rocky7Actuation::default())?;
//! rover.reset(BodyVelocity::new(0.5, 0.0))?;
//! // Command a left turn of radius 1 m and watch the yaw rate build up.
//! let command = BodyVelocity::new(0.5, 0.5);
//! let mut achieved = BodyVelocity::default();
//! for _ in 0..300 {
//!     achieved = rover.step(0.01, command, Attitude::default())?;
//! }
//! assert!((achieved.omega - 0.5).abs() < 1e-4 && (achieved.v - 0.5).abs() < 1e-4);
//!
//! // The front wheels steer toward a turning centre on the line x = 0.
//! let mut steer = [0.0; 6];
//! rover.steering_angles(&mut steer);
//! assert!((steer[0] - (0.40875_f64 / (1.0 - 0.2)).atan()).abs() < 1e-4);
//! # Ok(())
//! # }
//! ```

mod dynamics;
mod error;
mod layout;
mod model;
mod slip;
mod spec;
mod velocity;

pub use dynamics::{
    Actuator, Chain, Delay, Dynamics, FirstOrderLag, Hold, Ideal, MAX_DIRECTIONS, RateLimit,
    Saturation, Stage,
};
pub use error::ActuatorError;
pub use layout::{InverseSolution, Wheel, WheelDemand, WheelLayout, WheelMotion};
pub use model::{Actuation, ActuationModel, InputTangents};
pub use slip::{MAX_SLIP_FRACTION, Slip, SlipModel, SlipTable, clip_slip};
pub use spec::{
    ActuationSpec, DEFAULT_MIN_DT_S, DynamicsSpec, Rocky7Actuation, SlipSpec, StageSpec,
};
pub use velocity::{Attitude, BodyVelocity};
