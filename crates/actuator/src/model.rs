//! The whole command → achieved-velocity model: layout, actuators and slip.

use crate::layout::InverseSolution;
use crate::slip::clip_slip;
use crate::{
    Actuator, ActuatorError, Attitude, BodyVelocity, Dynamics, Slip, SlipModel, WheelLayout,
};

/// The whole command → achieved-velocity model of a vehicle. Users may implement it.
///
/// A model is stateful and deterministic: [`ActuationModel::reset`] followed by the same steps
/// gives the same outputs bit for bit, and a clone continues exactly like the original (the
/// inverse solver clones a reset model and runs it many times).
pub trait ActuationModel: Clone + Send + Sync + std::fmt::Debug {
    /// Put every actuator in steady state at `initial` (the vehicle already moving at v0, ω0),
    /// clear delay buffers (filled with `initial`), so the next step starts from there.
    ///
    /// # Errors
    /// [`ActuatorError::NonFiniteCommand`] when `initial` is not finite.
    fn reset(&mut self, initial: BodyVelocity) -> Result<(), ActuatorError>;

    /// Advance the state by dt (s) with `command` held over the interval, at the given attitude
    /// (for slope-dependent slip); return the achieved body velocity at the end of the interval.
    /// Ideal actuators + no slip: returns `command` exactly.
    ///
    /// # Errors
    /// [`ActuatorError::InvalidTimeStep`], [`ActuatorError::NonFiniteCommand`],
    /// [`ActuatorError::NonFiniteAttitude`], or a model-specific error; after an error the
    /// state is unspecified until the next reset.
    fn step(
        &mut self,
        dt: f64,
        command: BodyVelocity,
        attitude: Attitude,
    ) -> Result<BodyVelocity, ActuatorError>;

    /// True when the model is the identity (ideal actuators, no slip): the simulator may then
    /// use the commands directly at intermediate times.
    fn is_identity(&self) -> bool;

    /// Number of wheels (for steering_angles).
    fn wheel_count(&self) -> usize;

    /// Current achieved steering angle per wheel, in layout order (0 for fixed wheels), into `out`
    /// (out.len() >= wheel_count()).
    fn steering_angles(&self, out: &mut [f64]);
}

/// One wheel's actuators and its last achieved motion.
#[derive(Debug, Clone)]
struct WheelState<A> {
    drive: A,
    steer: Option<A>,
    /// Last steering command (held while the wheel's demanded velocity is zero).
    steer_command_rad: f64,
    /// Achieved ground speed (m/s) and (cos, sin) of the achieved steering angle.
    speed_mps: f64,
    cos_steer: f64,
    sin_steer: f64,
}

/// Rate kinematics + per-wheel actuator dynamics + slip, for any wheel layout.
///
/// Each step: forward rate kinematics turns the command into a drive speed per wheel and a
/// steering angle per steered wheel; every actuator steps toward its demand (a steered wheel
/// whose demanded contact velocity is zero holds its previous steering command); the slip
/// fraction s at the current attitude scales the drive outputs to ground speeds (1 − s)·y; and
/// inverse rate kinematics returns the least-squares body velocity of those wheel motions.
///
/// `A` is the actuator model (the same type for drives and steering, e.g. [`Dynamics`], which
/// any pipeline of built-in stages is), `S` the slip model. Stepping never allocates.
#[derive(Debug, Clone)]
pub struct Actuation<A: Actuator = Dynamics, S: SlipModel = Slip> {
    layout: WheelLayout,
    wheels: Vec<WheelState<A>>,
    slip: S,
    identity: bool,
    last: InverseSolution,
}

impl Actuation {
    /// Ideal actuators and no slip on `layout`: the identity model.
    #[must_use]
    pub fn ideal(layout: WheelLayout) -> Self {
        Self::new(layout, Dynamics::ideal(), Dynamics::ideal(), Slip::None)
    }

    /// Rocky 7 layout with ideal actuators and no slip.
    #[must_use]
    pub fn rocky7_ideal() -> Self {
        Self::ideal(WheelLayout::rocky7())
    }
}

impl<A: Actuator, S: SlipModel> Actuation<A, S> {
    /// A model on `layout` with a copy of `drive` on every wheel, a copy of `steer` on every
    /// steered wheel, and `slip`; reset to rest (v = ω = 0).
    #[must_use]
    pub fn new(layout: WheelLayout, drive: A, steer: A, slip: S) -> Self {
        let identity = drive.is_identity()
            && (steer.is_identity() || layout.wheels().iter().all(|w| !w.steered))
            && slip.is_none();
        let wheels = layout
            .wheels()
            .iter()
            .map(|w| WheelState {
                drive: drive.clone(),
                steer: w.steered.then(|| steer.clone()),
                steer_command_rad: 0.0,
                speed_mps: 0.0,
                cos_steer: 1.0,
                sin_steer: 0.0,
            })
            .collect();
        let mut model = Self {
            layout,
            wheels,
            slip,
            identity,
            last: InverseSolution::default(),
        };
        model.reset_unchecked(BodyVelocity::default());
        model
    }

    /// The wheel layout.
    #[must_use]
    pub fn layout(&self) -> &WheelLayout {
        &self.layout
    }

    /// The slip model.
    #[must_use]
    pub fn slip_model(&self) -> &S {
        &self.slip
    }

    /// Drive actuator of wheel `index` (layout order), if the wheel exists.
    #[must_use]
    pub fn drive(&self, index: usize) -> Option<&A> {
        self.wheels.get(index).map(|w| &w.drive)
    }

    /// Steering actuator of wheel `index`, if the wheel exists and steers.
    #[must_use]
    pub fn steer(&self, index: usize) -> Option<&A> {
        self.wheels.get(index).and_then(|w| w.steer.as_ref())
    }

    /// The inverse-kinematics solution of the last step (velocity and rigid-body residual);
    /// the default (zeros) after a reset. For an identity model the velocity is the command
    /// and the residual is computed from the wheel motions as usual.
    #[must_use]
    pub fn last_solution(&self) -> InverseSolution {
        self.last
    }

    /// Each wheel's achieved ground speed (m/s, after slip) at the end of the last step, into
    /// `out` (layout order; `out.len() >= wheel_count()`, extra entries untouched).
    pub fn wheel_speeds(&self, out: &mut [f64]) {
        for (o, w) in out.iter_mut().zip(&self.wheels) {
            *o = w.speed_mps;
        }
    }

    fn reset_unchecked(&mut self, initial: BodyVelocity) {
        for (w, state) in self.layout.wheels().iter().zip(self.wheels.iter_mut()) {
            let demand = WheelLayout::demand(w, initial);
            state.drive.reset(demand.speed_mps);
            state.speed_mps = state.drive.output();
            state.steer_command_rad = demand.steer_rad;
            let angle = match &mut state.steer {
                Some(steer) => {
                    steer.reset(demand.steer_rad);
                    steer.output()
                }
                None => 0.0,
            };
            (state.sin_steer, state.cos_steer) = angle.sin_cos();
        }
        self.last = InverseSolution::default();
    }
}

impl<A: Actuator, S: SlipModel> ActuationModel for Actuation<A, S> {
    fn reset(&mut self, initial: BodyVelocity) -> Result<(), ActuatorError> {
        check_velocity(initial)?;
        self.reset_unchecked(initial);
        Ok(())
    }

    fn step(
        &mut self,
        dt: f64,
        command: BodyVelocity,
        attitude: Attitude,
    ) -> Result<BodyVelocity, ActuatorError> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(ActuatorError::InvalidTimeStep { dt_s: dt });
        }
        check_velocity(command)?;
        if !(attitude.roll.is_finite() && attitude.pitch.is_finite()) {
            return Err(ActuatorError::NonFiniteAttitude {
                roll_rad: attitude.roll,
                pitch_rad: attitude.pitch,
            });
        }
        let slip = self.slip.slip_fraction(attitude);
        if slip.is_nan() {
            return Err(ActuatorError::SlipNotANumber {
                roll_rad: attitude.roll,
                pitch_rad: attitude.pitch,
            });
        }
        let keep = 1.0 - clip_slip(slip);
        // dt and the command are validated above; wheel demands derived from them are finite
        // (an overflow to infinity surfaces as a non-finite inverse solution).
        for (w, state) in self.layout.wheels().iter().zip(self.wheels.iter_mut()) {
            let demand = WheelLayout::demand(w, command);
            state.speed_mps = keep * state.drive.step_unchecked(dt, demand.speed_mps)?;
            if let Some(steer) = &mut state.steer {
                if demand.velocity_x_mps != 0.0 || demand.velocity_y_mps != 0.0 {
                    state.steer_command_rad = demand.steer_rad;
                }
                let angle = steer.step_unchecked(dt, state.steer_command_rad)?;
                (state.sin_steer, state.cos_steer) = angle.sin_cos();
            }
        }
        let wheels = &self.wheels;
        let solution = self.layout.inverse_by(|i| {
            (
                wheels[i].speed_mps,
                wheels[i].cos_steer,
                wheels[i].sin_steer,
            )
        });
        if self.identity {
            // Exact by construction; the kinematic round trip would only add rounding.
            let residual_mps = solution.map_or(0.0, |s| s.residual_mps);
            self.last = InverseSolution {
                velocity: command,
                residual_mps,
            };
            return Ok(command);
        }
        self.last = solution?;
        Ok(self.last.velocity)
    }

    fn is_identity(&self) -> bool {
        self.identity
    }

    fn wheel_count(&self) -> usize {
        self.wheels.len()
    }

    fn steering_angles(&self, out: &mut [f64]) {
        for (o, w) in out.iter_mut().zip(&self.wheels) {
            *o = w.steer.as_ref().map_or(0.0, Actuator::output);
        }
    }
}

fn check_velocity(v: BodyVelocity) -> Result<(), ActuatorError> {
    if !v.v.is_finite() {
        return Err(ActuatorError::NonFiniteCommand {
            quantity: "v",
            value: v.v,
        });
    }
    if !v.omega.is_finite() {
        return Err(ActuatorError::NonFiniteCommand {
            quantity: "omega",
            value: v.omega,
        });
    }
    Ok(())
}
