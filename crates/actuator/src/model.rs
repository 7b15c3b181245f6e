//! The whole command → achieved-velocity model: layout, actuators and slip.

use crate::layout::InverseSolution;
use crate::slip::clip_slip;
use crate::{
    Actuator, ActuatorError, Attitude, BodyVelocity, Dynamics, MAX_DIRECTIONS, Slip, SlipModel,
    WheelLayout,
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

    /// The shortest time constant of any actuator (s), if any has dynamics with one (a lag).
    /// None by default.
    fn time_constant(&self) -> Option<f64> {
        None
    }

    /// The time constant (s) the simulator's steps must resolve, if any
    /// ([`Actuator::time_constant_to_resolve`]: a lag whose hold is not exact for smooth
    /// commands, or a lag behind a delay or rate limit). By default,
    /// [`ActuationModel::time_constant`].
    fn time_constant_to_resolve(&self) -> Option<f64> {
        self.time_constant()
    }

    /// True when every actuator is memoryless (identity or saturation; slip is a function of
    /// the attitude): the achieved velocity is then a function of the current command and
    /// attitude, and the forward integrators keep their full order. By default,
    /// [`ActuationModel::is_identity`].
    fn is_memoryless(&self) -> bool {
        self.is_identity()
    }

    /// The lowest discretisation order of any actuator ([`Actuator::discretisation_order`]):
    /// the order the forward integrators reach with this model is the lower of theirs and this
    /// one (None: no bound). By default None when memoryless, else 2.
    fn discretisation_order(&self) -> Option<u32> {
        (!self.is_memoryless()).then_some(2)
    }

    /// The achieved body velocity the current actuator state produces at `attitude`, without
    /// advancing time — after a reset, the velocity at t = 0⁺ (with slip it differs from the
    /// reset velocity: the wheels turn at it, the ground moves by (1 − s) of it). None means
    /// "the reset velocity itself" (the identity, and the default).
    ///
    /// # Errors
    /// [`ActuatorError::NonFiniteAttitude`] or a slip model's error.
    fn current_velocity(
        &mut self,
        _attitude: Attitude,
    ) -> Result<Option<BodyVelocity>, ActuatorError> {
        Ok(None)
    }

    /// Current achieved steering angle per wheel, in layout order (0 for fixed wheels), into `out`
    /// (out.len() >= wheel_count()).
    fn steering_angles(&self, out: &mut [f64]);

    /// Whether the model propagates exact derivatives ([`ActuationModel::step_tangent`]).
    /// False by default.
    fn supports_tangents(&self) -> bool {
        false
    }

    /// [`ActuationModel::reset`], and zero derivatives along `directions` directions (the
    /// initial state does not depend on the parameters being differentiated).
    ///
    /// # Errors
    /// As [`ActuationModel::reset`]; [`ActuatorError::TangentsUnsupported`] by default or for
    /// more than [`crate::MAX_DIRECTIONS`] directions.
    fn reset_tangent(
        &mut self,
        initial: BodyVelocity,
        directions: usize,
    ) -> Result<(), ActuatorError> {
        let _ = (initial, directions);
        Err(ActuatorError::TangentsUnsupported)
    }

    /// [`ActuationModel::step`] (the same result, bit for bit) that also propagates the
    /// derivatives set up by [`ActuationModel::reset_tangent`]: `inputs` holds the derivatives
    /// of the step length, the command and the attitude along each direction; the achieved
    /// velocity's go to `out_dot[d]`.
    ///
    /// # Errors
    /// As [`ActuationModel::step`]; [`ActuatorError::TangentsUnsupported`] by default.
    fn step_tangent(
        &mut self,
        dt: f64,
        command: BodyVelocity,
        attitude: Attitude,
        inputs: InputTangents<'_>,
        out_dot: &mut [BodyVelocity],
    ) -> Result<BodyVelocity, ActuatorError> {
        let _ = (dt, command, attitude, inputs, out_dot);
        Err(ActuatorError::TangentsUnsupported)
    }

    /// [`ActuationModel::current_velocity`] with its derivatives along the directions of
    /// [`ActuationModel::reset_tangent`] (`attitude_dot[d]` the attitude's) into `out_dot`
    /// (untouched when the result is None: the reset velocity, whose derivatives are zero).
    ///
    /// # Errors
    /// As [`ActuationModel::current_velocity`]; [`ActuatorError::TangentsUnsupported`] by
    /// default.
    fn current_velocity_tangent(
        &mut self,
        attitude: Attitude,
        attitude_dot: &[Attitude],
        out_dot: &mut [BodyVelocity],
    ) -> Result<Option<BodyVelocity>, ActuatorError> {
        let _ = (attitude, attitude_dot, out_dot);
        Err(ActuatorError::TangentsUnsupported)
    }

    /// The derivatives of [`ActuationModel::steering_angles`] along direction `direction`
    /// into `out` (0 for fixed wheels; nothing by default).
    fn steering_tangents(&self, direction: usize, out: &mut [f64]) {
        let _ = (direction, out);
    }
}

/// The derivatives of one step's inputs along each direction (see
/// [`ActuationModel::step_tangent`]).
#[derive(Debug, Clone, Copy)]
pub struct InputTangents<'a> {
    /// d(step length), s per unit of each direction.
    pub dt: &'a [f64],
    /// d(command) per direction.
    pub command: &'a [BodyVelocity],
    /// d(attitude) per direction.
    pub attitude: &'a [Attitude],
}

/// One wheel's derivatives (along each direction) for [`Actuation`]'s tangent propagation.
#[derive(Debug, Clone, Copy)]
struct WheelTangent {
    speed: [f64; MAX_DIRECTIONS],
    steer: [f64; MAX_DIRECTIONS],
    steer_command: [f64; MAX_DIRECTIONS],
    /// Offsets of the drive's and the steering's tangent states in [`Tangents::state`].
    drive_at: usize,
    steer_at: usize,
}

/// The tangent state of an [`Actuation`] (allocated by `reset_tangent`, reused after).
#[derive(Debug, Clone, Default)]
struct Tangents {
    directions: usize,
    wheels: Vec<WheelTangent>,
    state: Vec<f64>,
}

/// One wheel's actuators and its last achieved motion.
#[derive(Debug, Clone)]
struct WheelState<A> {
    drive: A,
    steer: Option<A>,
    /// Last steering command (held while the wheel's demanded velocity is zero).
    steer_command_rad: f64,
    /// Achieved ground speed (m/s) and (cos, sin) of the achieved steering angle `steer_rad`
    /// (kept so that an unchanged angle costs no trigonometry).
    speed_mps: f64,
    steer_rad: f64,
    cos_steer: f64,
    sin_steer: f64,
}

impl<A> WheelState<A> {
    /// Record the achieved steering angle and its (sin, cos), computed only when it changed:
    /// when the wheel is `at_demand` (moving, at the demanded angle of the contact velocity
    /// (vx, vy) of signed magnitude `speed`) they are that velocity's direction, signed like
    /// the speed (no trigonometry). Shared by the step and its tangent.
    #[inline]
    fn set_steer_angle(&mut self, angle: f64, at_demand: bool, speed: f64, vx: f64, vy: f64) {
        if angle.to_bits() != self.steer_rad.to_bits() {
            self.steer_rad = angle;
            (self.sin_steer, self.cos_steer) = if at_demand && speed.is_normal() {
                (vy / speed, vx / speed)
            } else {
                roughtraj_fastmath::sin_cos_quarter(angle)
            };
        }
    }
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
    /// `slip.is_none()`: the kept fraction is 1 at every attitude.
    no_slip: bool,
    /// Achieved velocity of the last step (None after a reset); its residual is computed on
    /// demand from the wheel state, which the step leaves as it was solved from.
    last: Option<BodyVelocity>,
    /// Derivative propagation state (empty unless `reset_tangent` was called).
    tangents: Tangents,
    /// Last (roll bits, pitch bits) and the kept fraction 1 − clip(s) there: the slip model is
    /// a pure function of the attitude, which often repeats from step to step.
    slip_cache: Option<((u64, u64), f64)>,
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
        let no_slip = slip.is_none();
        let identity = drive.is_identity()
            && (steer.is_identity() || layout.wheels().iter().all(|w| !w.steered))
            && no_slip;
        let wheels = layout
            .wheels()
            .iter()
            .map(|w| WheelState {
                drive: drive.clone(),
                steer: w.steered.then(|| steer.clone()),
                steer_command_rad: 0.0,
                speed_mps: 0.0,
                steer_rad: 0.0,
                cos_steer: 1.0,
                sin_steer: 0.0,
            })
            .collect();
        let mut model = Self {
            layout,
            wheels,
            slip,
            identity,
            no_slip,
            last: None,
            tangents: Tangents::default(),
            slip_cache: None,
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
    /// (the wheel round trip is skipped) and the residual is that of the wheel motions against
    /// the command (zero up to rounding).
    #[must_use]
    pub fn last_solution(&self) -> InverseSolution {
        self.last.map_or_else(InverseSolution::default, |velocity| {
            let wheels = &self.wheels;
            InverseSolution {
                velocity,
                residual_mps: self.layout.residual_by(velocity, |i| {
                    (
                        wheels[i].speed_mps,
                        wheels[i].cos_steer,
                        wheels[i].sin_steer,
                    )
                }),
            }
        })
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
            state.steer_rad = angle;
            (state.sin_steer, state.cos_steer) = roughtraj_fastmath::sin_cos_quarter(angle);
        }
        self.last = None;
    }

    /// The kept fraction 1 − clip(s) at `attitude` and its derivatives along the directions
    /// whose attitude derivatives are `attitude_dot` (0 where the slip is clipped).
    fn keep_with_tangent(
        &mut self,
        attitude: Attitude,
        attitude_dot: &[Attitude],
    ) -> Result<(f64, [f64; MAX_DIRECTIONS]), ActuatorError> {
        let mut keep_dot = [0.0; MAX_DIRECTIONS];
        if self.no_slip {
            return Ok((1.0, keep_dot));
        }
        let keep = self.keep_fraction(attitude)?;
        let s = self.slip.slip_fraction(attitude);
        if s > 0.0 && s < crate::MAX_SLIP_FRACTION {
            let (d_roll, d_pitch) = self
                .slip
                .slip_gradient(attitude)
                .ok_or(ActuatorError::TangentsUnsupported)?;
            for (k, a) in keep_dot.iter_mut().zip(attitude_dot) {
                *k = -(d_roll * a.roll + d_pitch * a.pitch);
            }
        }
        Ok((keep, keep_dot))
    }

    /// The kept fraction 1 − clip(s) of the drive outputs at `attitude` (finite), cached on the
    /// attitude's bits.
    #[inline]
    fn keep_fraction(&mut self, attitude: Attitude) -> Result<f64, ActuatorError> {
        let key = (attitude.roll.to_bits(), attitude.pitch.to_bits());
        if let Some((cached, keep)) = self.slip_cache
            && cached == key
        {
            return Ok(keep);
        }
        let slip = self.slip.slip_fraction(attitude);
        if slip.is_nan() {
            return Err(ActuatorError::SlipNotANumber {
                roll_rad: attitude.roll,
                pitch_rad: attitude.pitch,
            });
        }
        let keep = 1.0 - clip_slip(slip);
        self.slip_cache = Some((key, keep));
        Ok(keep)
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
        // `dt < ∞` rather than `is_finite()`: the same test (NaN fails both comparisons) in two
        // instructions.
        if !(dt > 0.0 && dt < f64::INFINITY) {
            return Err(ActuatorError::InvalidTimeStep { dt_s: dt });
        }
        check_velocity(command)?;
        check_attitude(attitude)?;
        let keep = if self.no_slip {
            1.0
        } else {
            self.keep_fraction(attitude)?
        };
        let BodyVelocity { v, omega } = command;
        // dt and the command are validated above; wheel demands derived from them are finite
        // (an overflow to infinity surfaces as a non-finite inverse solution). The right-hand
        // side of the inverse kinematics is accumulated on the way (WheelLayout::inverse_by).
        let (mut r1, mut r2) = (0.0, 0.0);
        for (w, state) in self.layout.wheels().iter().zip(self.wheels.iter_mut()) {
            // Forward rate kinematics (as WheelLayout::demand).
            let vx = v - omega * w.y_m;
            let Some(steer) = &mut state.steer else {
                state.speed_mps = keep * state.drive.step_unchecked(dt, vx)?;
                // (The wheel has no steering actuator exactly when it is not steered.)
                WheelLayout::accumulate_fixed(w, state.speed_mps, &mut r1, &mut r2);
                continue;
            };
            let vy = omega * w.x_m;
            let (speed, steer_rad) = WheelLayout::steer_demand(vx, vy);
            state.speed_mps = keep * state.drive.step_unchecked(dt, speed)?;
            let moving = vx != 0.0 || vy != 0.0;
            if moving {
                state.steer_command_rad = steer_rad;
            }
            let angle = steer.step_unchecked(dt, state.steer_command_rad)?;
            state.set_steer_angle(
                angle,
                moving && angle.to_bits() == steer_rad.to_bits(),
                speed,
                vx,
                vy,
            );
            WheelLayout::accumulate_steered(
                w,
                state.speed_mps,
                state.cos_steer,
                state.sin_steer,
                &mut r1,
                &mut r2,
            );
        }
        if self.identity {
            // Exact by construction; the kinematic round trip would only add rounding.
            self.last = Some(command);
            return Ok(command);
        }
        let velocity = self.layout.solve(r1, r2)?;
        self.last = Some(velocity);
        Ok(velocity)
    }

    fn is_identity(&self) -> bool {
        self.identity
    }

    fn time_constant(&self) -> Option<f64> {
        self.wheels.iter().fold(None, |acc, w| {
            let t = crate::dynamics::shorter(
                w.drive.time_constant(),
                w.steer.as_ref().and_then(Actuator::time_constant),
            );
            crate::dynamics::shorter(acc, t)
        })
    }

    fn time_constant_to_resolve(&self) -> Option<f64> {
        self.wheels.iter().fold(None, |acc, w| {
            let t = crate::dynamics::shorter(
                w.drive.time_constant_to_resolve(),
                w.steer
                    .as_ref()
                    .and_then(Actuator::time_constant_to_resolve),
            );
            crate::dynamics::shorter(acc, t)
        })
    }

    fn discretisation_order(&self) -> Option<u32> {
        self.wheels.iter().fold(None, |acc, w| {
            let o = crate::dynamics::lower_order(
                w.drive.discretisation_order(),
                w.steer.as_ref().and_then(Actuator::discretisation_order),
            );
            crate::dynamics::lower_order(acc, o)
        })
    }

    fn is_memoryless(&self) -> bool {
        self.wheels.iter().all(|w| {
            w.drive.is_memoryless() && w.steer.as_ref().is_none_or(Actuator::is_memoryless)
        })
    }

    fn current_velocity(
        &mut self,
        attitude: Attitude,
    ) -> Result<Option<BodyVelocity>, ActuatorError> {
        if self.identity || self.no_slip {
            // Without slip the reset state reproduces the reset velocity (up to rounding).
            return Ok(None);
        }
        check_attitude(attitude)?;
        let keep = self.keep_fraction(attitude)?;
        let (mut r1, mut r2) = (0.0, 0.0);
        for (w, state) in self.layout.wheels().iter().zip(self.wheels.iter_mut()) {
            state.speed_mps = keep * state.drive.output();
            if state.steer.is_some() {
                WheelLayout::accumulate_steered(
                    w,
                    state.speed_mps,
                    state.cos_steer,
                    state.sin_steer,
                    &mut r1,
                    &mut r2,
                );
            } else {
                WheelLayout::accumulate_fixed(w, state.speed_mps, &mut r1, &mut r2);
            }
        }
        let velocity = self.layout.solve(r1, r2)?;
        self.last = Some(velocity);
        Ok(Some(velocity))
    }

    fn wheel_count(&self) -> usize {
        self.wheels.len()
    }

    fn steering_angles(&self, out: &mut [f64]) {
        for (o, w) in out.iter_mut().zip(&self.wheels) {
            *o = w.steer.as_ref().map_or(0.0, Actuator::output);
        }
    }

    fn supports_tangents(&self) -> bool {
        self.slip.slip_gradient(Attitude::default()).is_some()
            && self.wheels.iter().all(|w| {
                w.drive.tangent_len().is_some()
                    && w.steer.as_ref().is_none_or(|s| s.tangent_len().is_some())
            })
    }

    fn reset_tangent(
        &mut self,
        initial: BodyVelocity,
        directions: usize,
    ) -> Result<(), ActuatorError> {
        if directions > MAX_DIRECTIONS || !self.supports_tangents() {
            return Err(ActuatorError::TangentsUnsupported);
        }
        self.reset(initial)?;
        let t = &mut self.tangents;
        t.directions = directions;
        t.wheels.clear();
        let mut at = 0;
        for w in &self.wheels {
            let drive = w.drive.tangent_len().unwrap_or(0) * directions;
            let steer = w
                .steer
                .as_ref()
                .and_then(Actuator::tangent_len)
                .unwrap_or(0)
                * directions;
            t.wheels.push(WheelTangent {
                speed: [0.0; MAX_DIRECTIONS],
                steer: [0.0; MAX_DIRECTIONS],
                steer_command: [0.0; MAX_DIRECTIONS],
                drive_at: at,
                steer_at: at + drive,
            });
            at += drive + steer;
        }
        t.state.clear();
        t.state.resize(at, 0.0);
        Ok(())
    }

    fn step_tangent(
        &mut self,
        dt: f64,
        command: BodyVelocity,
        attitude: Attitude,
        inputs: InputTangents<'_>,
        out_dot: &mut [BodyVelocity],
    ) -> Result<BodyVelocity, ActuatorError> {
        let nd = self.tangents.directions;
        let InputTangents {
            dt: dt_dot,
            command: command_dot,
            attitude: attitude_dot,
        } = inputs;
        if dt_dot.len() < nd
            || command_dot.len() < nd
            || attitude_dot.len() < nd
            || out_dot.len() < nd
        {
            return Err(ActuatorError::TangentsUnsupported);
        }
        if !(dt > 0.0 && dt < f64::INFINITY) {
            return Err(ActuatorError::InvalidTimeStep { dt_s: dt });
        }
        check_velocity(command)?;
        check_attitude(attitude)?;
        let (keep, keep_dot) = self.keep_with_tangent(attitude, &attitude_dot[..nd])?;
        let BodyVelocity { v, omega } = command;
        let (mut r1, mut r2) = (0.0, 0.0);
        let mut r1_dot = [0.0; MAX_DIRECTIONS];
        let mut r2_dot = [0.0; MAX_DIRECTIONS];
        let mut demand_dot = [0.0; MAX_DIRECTIONS];
        let mut output_dot = [0.0; MAX_DIRECTIONS];
        let dt_dot = &dt_dot[..nd];
        let Tangents { wheels, state, .. } = &mut self.tangents;
        for ((w, ws), wt) in self
            .layout
            .wheels()
            .iter()
            .zip(self.wheels.iter_mut())
            .zip(wheels.iter_mut())
        {
            let vx = v - omega * w.y_m;
            let drive_len = ws.drive.tangent_len().unwrap_or(0) * nd;
            let drive_state = state
                .get_mut(wt.drive_at..wt.drive_at + drive_len)
                .ok_or(ActuatorError::TangentsUnsupported)?;
            let Some(steer) = &mut ws.steer else {
                for (d, c) in demand_dot[..nd].iter_mut().zip(command_dot) {
                    *d = c.v - c.omega * w.y_m;
                }
                let y = ws.drive.step_tangent(
                    dt,
                    vx,
                    dt_dot,
                    &demand_dot[..nd],
                    drive_state,
                    &mut output_dot[..nd],
                )?;
                ws.speed_mps = keep * y;
                for d in 0..nd {
                    let s_dot = keep_dot[d] * y + keep * output_dot[d];
                    wt.speed[d] = s_dot;
                    if w.driven {
                        r1_dot[d] += s_dot;
                        r2_dot[d] -= w.y_m * s_dot;
                    }
                }
                WheelLayout::accumulate_fixed(w, ws.speed_mps, &mut r1, &mut r2);
                continue;
            };
            let vy = omega * w.x_m;
            let (speed, steer_rad) = WheelLayout::steer_demand(vx, vy);
            let moving = vx != 0.0 || vy != 0.0;
            // d|v| and d(atan(vy/vx)) of the contact velocity (speed signed like the demand).
            let m2 = vx * vx + vy * vy;
            for (d, c) in command_dot[..nd].iter().enumerate() {
                let (vx_dot, vy_dot) = (c.v - c.omega * w.y_m, c.omega * w.x_m);
                demand_dot[d] = if speed != 0.0 {
                    (vx * vx_dot + vy * vy_dot) / speed
                } else {
                    0.0
                };
                if moving {
                    wt.steer_command[d] = (vx * vy_dot - vy * vx_dot) / m2;
                }
            }
            let y = ws.drive.step_tangent(
                dt,
                speed,
                dt_dot,
                &demand_dot[..nd],
                drive_state,
                &mut output_dot[..nd],
            )?;
            ws.speed_mps = keep * y;
            for d in 0..nd {
                wt.speed[d] = keep_dot[d] * y + keep * output_dot[d];
            }
            if moving {
                ws.steer_command_rad = steer_rad;
            }
            let steer_len = steer.tangent_len().unwrap_or(0) * nd;
            let steer_state = state
                .get_mut(wt.steer_at..wt.steer_at + steer_len)
                .ok_or(ActuatorError::TangentsUnsupported)?;
            let angle = steer.step_tangent(
                dt,
                ws.steer_command_rad,
                dt_dot,
                &wt.steer_command[..nd],
                steer_state,
                &mut wt.steer[..nd],
            )?;
            ws.set_steer_angle(
                angle,
                moving && angle.to_bits() == steer_rad.to_bits(),
                speed,
                vx,
                vy,
            );
            let (c, sn, sp) = (ws.cos_steer, ws.sin_steer, ws.speed_mps);
            for d in 0..nd {
                // b = s·(cos δ, sin δ): ḃ = ṡ·(cos, sin) + s·δ̇·(−sin, cos).
                let bx_dot = wt.speed[d] * c - sp * sn * wt.steer[d];
                let by_dot = wt.speed[d] * sn + sp * c * wt.steer[d];
                r1_dot[d] += bx_dot;
                r2_dot[d] += -w.y_m * bx_dot + w.x_m * by_dot;
            }
            WheelLayout::accumulate_steered(w, sp, c, sn, &mut r1, &mut r2);
        }
        if self.identity {
            out_dot[..nd].copy_from_slice(&command_dot[..nd]);
            self.last = Some(command);
            return Ok(command);
        }
        let velocity = self.layout.solve(r1, r2)?;
        for d in 0..nd {
            out_dot[d] = self.layout.solve_tangent(r1_dot[d], r2_dot[d]);
        }
        self.last = Some(velocity);
        Ok(velocity)
    }

    fn current_velocity_tangent(
        &mut self,
        attitude: Attitude,
        attitude_dot: &[Attitude],
        out_dot: &mut [BodyVelocity],
    ) -> Result<Option<BodyVelocity>, ActuatorError> {
        let nd = self.tangents.directions;
        if self.identity || self.no_slip {
            return Ok(None);
        }
        if attitude_dot.len() < nd || out_dot.len() < nd {
            return Err(ActuatorError::TangentsUnsupported);
        }
        // The primal is `current_velocity`'s (it validates the attitude and sets the speeds).
        let Some(velocity) = self.current_velocity(attitude)? else {
            return Ok(None);
        };
        let (_, keep_dot) = self.keep_with_tangent(attitude, &attitude_dot[..nd])?;
        let mut r1_dot = [0.0; MAX_DIRECTIONS];
        let mut r2_dot = [0.0; MAX_DIRECTIONS];
        // Right after a reset the drive outputs and steering angles do not depend on the
        // parameters; only the kept fraction does (through the attitude).
        for ((w, ws), wt) in self
            .layout
            .wheels()
            .iter()
            .zip(&self.wheels)
            .zip(self.tangents.wheels.iter_mut())
        {
            let y = ws.drive.output();
            for d in 0..nd {
                wt.speed[d] = keep_dot[d] * y;
                if ws.steer.is_some() {
                    let bx_dot = wt.speed[d] * ws.cos_steer;
                    let by_dot = wt.speed[d] * ws.sin_steer;
                    r1_dot[d] += bx_dot;
                    r2_dot[d] += -w.y_m * bx_dot + w.x_m * by_dot;
                } else if w.driven {
                    r1_dot[d] += wt.speed[d];
                    r2_dot[d] -= w.y_m * wt.speed[d];
                }
            }
        }
        for d in 0..nd {
            out_dot[d] = self.layout.solve_tangent(r1_dot[d], r2_dot[d]);
        }
        Ok(Some(velocity))
    }

    fn steering_tangents(&self, direction: usize, out: &mut [f64]) {
        for ((o, w), wt) in out.iter_mut().zip(&self.wheels).zip(&self.tangents.wheels) {
            *o = if w.steer.is_some() {
                wt.steer.get(direction).copied().unwrap_or(0.0)
            } else {
                0.0
            };
        }
    }
}

fn check_attitude(attitude: Attitude) -> Result<(), ActuatorError> {
    if !(attitude.roll.is_finite() && attitude.pitch.is_finite()) {
        return Err(ActuatorError::NonFiniteAttitude {
            roll_rad: attitude.roll,
            pitch_rad: attitude.pitch,
        });
    }
    Ok(())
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
