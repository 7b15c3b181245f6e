//! The forward simulator: commands → actuation → kinetic model → suspension, step by step.

use roughtraj_actuator::{ActuationModel, Attitude, BodyVelocity};
use roughtraj_suspension::{
    Configuration, MAX_WHEELS, PlanarPose, SettleError, Settler, Suspension,
};
use roughtraj_terrain::{Plane, Terrain};

use crate::{Controls, ForwardError};

/// Numerical integrator for the kinetic model (x, y, yaw).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Forward Euler, the paper's (eq. 19–20): one suspension settle per step. First order: at
    /// the paper's 2.5 cm steps its terminal posture on the §6.1 crater is ~30 mm from the
    /// continuous-time model's (docs/models.md), far more than the 1 mm tolerance.
    Euler,
    /// Explicit midpoint (RK2): the suspension is also settled at the half-step pose, and the
    /// actuators stepped to the half step. Second order.
    Midpoint,
    /// Classical Runge–Kutta 4: the suspension is settled at the intermediate poses (the third
    /// stage's attitude predicted from the second's settle by default, see
    /// [`SimOptions::predict_third_stage`]) and the actuators are stepped to the half step and
    /// to the step's end, so every stage sees the achieved velocity at its time. Fourth order with memoryless actuation (ideal, slip);
    /// with actuator dynamics the order is that of their discretisation (second for lags with
    /// linear hold). The default.
    #[default]
    Rk4,
}

/// Whether the terrain's shape enters the simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TerrainMode {
    /// Settle the suspension on the terrain at every step (the 3D model).
    #[default]
    Full,
    /// Skip the suspension: attitude zero, z = 0 (the flat-terrain, 2D model). The terrain is not
    /// queried at all.
    Flat,
}

/// Settings of the forward simulation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimOptions {
    /// Integrator.
    pub integrator: Integrator,
    /// Longest time step, s.
    pub max_dt_s: f64,
    /// Longest distance step, m: no step covers more than this at the largest commanded speed,
    /// so terrain features are not skipped (keep it a fraction of the wheel radius / grid cell).
    pub max_ds_m: f64,
    /// Largest number of steps a simulation may take (guards against absurd durations).
    pub max_steps: usize,
    /// Whether the terrain is used.
    pub terrain_mode: TerrainMode,
    /// No step covers more than this fraction of the terrain's feature length
    /// ([`Terrain::feature_length`]: a grid's cell, a wave's 1/k, a bump's σ) at the largest
    /// commanded speed. The default ½ puts at least two steps in every grid cell, so each
    /// piece of the interpolated surface is sampled by whole steps rather than straddled by
    /// one; on analytic terrains it is a guard that binds only for short features.
    pub terrain_step_fraction: f64,
    /// No step lasts longer than this fraction of the shortest actuator time constant that
    /// needs resolving ([`ActuationModel::time_constant_to_resolve`]: a lag with zero or
    /// linear hold, or a lag behind a delay or rate limit). The default 0.4 keeps the
    /// linear-hold lag's second-order error below ¼ of the default 1 mm tolerance on the §6.1
    /// crater (docs/models.md, the integrator study; ½ leaves 0.29 mm). Lags with the default
    /// cubic hold are exact for cubic commands and need no such bound: their steps are the
    /// ideal actuators'.
    pub actuator_step_fraction: f64,
    /// RK4 only: the third stage takes its attitude from the second stage's settle, corrected
    /// to first order for the pose difference (`a₂ + (∂a/∂pose)₂·(p₃ − p₂)`, the rates the
    /// settle keeps, [`Configuration::attitude_rates`]) instead of settling again. The two
    /// stages are at the same time and their poses differ by `h/2·(k₂ − k₁)` = O(h²), so the
    /// prediction's error is O(h⁴) and the step's O(h⁵): the scheme stays fourth order, with a
    /// quarter fewer settles (docs/models.md measures both). A stage whose second-stage settle
    /// kept no rates (a lifted wheel, a locked joint) is settled. `false` settles every stage.
    pub predict_third_stage: bool,
}

/// The defaults (RK4, steps of at most 20 cm / 0.4 s, half a grid cell, 0.4 of the shortest
/// actuator time constant) were chosen by the integrator study in docs/models.md: their
/// integration error is below ¼ of the default tolerances on the §6.1 crater with every
/// actuator variant, on the examples and on every sampled §6.2 sweep trial.
impl Default for SimOptions {
    fn default() -> Self {
        Self {
            integrator: Integrator::Rk4,
            max_dt_s: 0.4,
            max_ds_m: 0.2,
            max_steps: 1_000_000,
            terrain_mode: TerrainMode::Full,
            terrain_step_fraction: 0.5,
            actuator_step_fraction: 0.4,
            predict_third_stage: true,
        }
    }
}

impl SimOptions {
    /// The paper's scheme: forward Euler with steps of at most 2.5 cm / 50 ms (eq. 19–20). Its
    /// integration error is ~30 mm on the §6.1 crater (docs/models.md): for reproducing the
    /// paper, not for plans that must be true to a millimetre.
    pub fn paper() -> Self {
        Self {
            integrator: Integrator::Euler,
            max_dt_s: 0.05,
            max_ds_m: 0.025,
            ..Self::default()
        }
    }

    /// Checks that the step sizes are positive and finite.
    pub fn validate(&self) -> Result<(), ForwardError> {
        if !(self.max_dt_s.is_finite() && self.max_dt_s > 0.0) {
            return Err(ForwardError::InvalidOption {
                field: "max_dt_s",
                value: self.max_dt_s,
                reason: "must be a positive number of seconds",
            });
        }
        if !(self.max_ds_m.is_finite() && self.max_ds_m > 0.0) {
            return Err(ForwardError::InvalidOption {
                field: "max_ds_m",
                value: self.max_ds_m,
                reason: "must be a positive number of metres",
            });
        }
        if !(self.terrain_step_fraction.is_finite() && self.terrain_step_fraction > 0.0) {
            return Err(ForwardError::InvalidOption {
                field: "terrain_step_fraction",
                value: self.terrain_step_fraction,
                reason: "must be a positive fraction of the terrain's feature length",
            });
        }
        if !(self.actuator_step_fraction.is_finite() && self.actuator_step_fraction > 0.0) {
            return Err(ForwardError::InvalidOption {
                field: "actuator_step_fraction",
                value: self.actuator_step_fraction,
                reason: "must be a positive fraction of the actuators' time constant",
            });
        }
        if self.max_steps == 0 {
            return Err(ForwardError::InvalidOption {
                field: "max_steps",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        Ok(())
    }
}

/// Where and how the vehicle starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartState {
    /// Planar pose (x, y m; yaw rad) of the reference point in the world.
    pub pose: PlanarPose,
    /// Achieved body velocity at t = 0; the actuators start in steady state at it.
    pub velocity: BodyVelocity,
    /// A configuration to seed the first settle (e.g. from a previous plan), or None.
    pub seed: Option<Configuration>,
}

impl StartState {
    /// A start at `pose` moving at `velocity`, with no seed.
    pub fn new(pose: PlanarPose, velocity: BodyVelocity) -> Self {
        Self {
            pose,
            velocity,
            seed: None,
        }
    }
}

/// The vehicle's state at one instant of a simulation (one trajectory sample).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleState {
    /// Time since the start, s.
    pub t: f64,
    /// Reference point x, m (world).
    pub x: f64,
    /// Reference point y, m (world).
    pub y: f64,
    /// Reference point altitude, m (0 in flat mode).
    pub z: f64,
    /// Roll, rad (+ left side up).
    pub roll: f64,
    /// Pitch, rad (+ nose down).
    pub pitch: f64,
    /// Yaw, rad, wrapped to (−π, π].
    pub yaw: f64,
    /// Yaw, rad, unwrapped (continuous along the trajectory).
    pub yaw_unwrapped: f64,
    /// Commanded forward speed, m/s.
    pub v_cmd: f64,
    /// Commanded yaw rate, rad/s.
    pub omega_cmd: f64,
    /// Achieved forward speed, m/s.
    pub v: f64,
    /// Achieved yaw rate, rad/s.
    pub omega: f64,
    /// Arc length ∫|v| dt travelled so far, m.
    pub arc_length: f64,
    /// Step index (0 at the start).
    pub step: usize,
    /// The settled suspension (joints, contacts), or None in flat mode.
    pub configuration: Option<Configuration>,
}

/// A full simulated trajectory: one sample per step, the start included.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Samples at t = 0, t₁, …, t_f.
    pub samples: Vec<VehicleState>,
    /// Names of the suspension joints (the order of [`Configuration::joints`]).
    pub joint_names: Vec<&'static str>,
    /// Names of the wheels (the order of [`Configuration::contacts`]).
    pub wheel_names: Vec<&'static str>,
}

impl Trajectory {
    /// The last sample (at t_f).
    pub fn terminal(&self) -> Option<&VehicleState> {
        self.samples.last()
    }

    /// Arc length ∫|v| dt of the whole trajectory, m.
    pub fn arc_length(&self) -> f64 {
        self.samples.last().map_or(0.0, |s| s.arc_length)
    }
}

/// Where a simulation's attitude (roll, pitch) comes from: the one switch between the 3D
/// model, the frozen- and linearised-attitude surrogates and the flat (2D) model.
#[derive(Debug, Clone, Copy)]
pub(crate) enum AttitudeSource<'a> {
    /// Settle the suspension on the terrain at every stage.
    Settle,
    /// Replay recorded attitudes (step k sees entry k; stages interpolate towards k + 1); the
    /// terrain is not queried.
    Replay(&'a [Attitude]),
    /// Replay recorded attitudes corrected to first order for the stage's pose:
    /// `a + (∂a/∂pose)·(pose − recorded pose)` (step k sees entry k; stages interpolate
    /// towards k + 1); the terrain is not queried.
    ReplayLinear(&'a [ReplayPoint]),
    /// Level: attitude zero, z = 0; the terrain is not queried.
    Level,
}

/// One recorded sample of a simulation for [`Simulator::simulate_terminal_replaying_linear`]:
/// its pose, its attitude, and how that attitude moves with the pose.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReplayPoint {
    /// World x, y (m) and yaw (rad) of the sample.
    pub pose: [f64; 3],
    /// Its roll and pitch.
    pub attitude: Attitude,
    /// `[[∂roll/∂x, ∂roll/∂y, ∂roll/∂yaw], [∂pitch/∂x, ∂pitch/∂y, ∂pitch/∂yaw]]` (zero: the
    /// attitude held, as [`Simulator::simulate_terminal_replaying`]).
    pub rates: [[f64; 3]; 2],
}

impl ReplayPoint {
    /// The replay point of a recorded sample: its pose and attitude, with the settle's
    /// attitude rates ([`Configuration::attitude_rates`]) when its configuration kept them.
    pub fn of(sample: &VehicleState) -> ReplayPoint {
        ReplayPoint {
            pose: [sample.x, sample.y, sample.yaw],
            attitude: Attitude::new(sample.roll, sample.pitch),
            rates: sample
                .configuration
                .as_ref()
                .and_then(Configuration::attitude_rates)
                .unwrap_or_default(),
        }
    }

    /// The attitude at fraction `w` from `self` towards `next` (interpolated linearly, the yaw
    /// difference wrapped), corrected to first order for the vehicle being at `pose`.
    fn at(&self, next: &ReplayPoint, w: f64, pose: Pose3) -> Attitude {
        let lerp = |a: f64, b: f64| a + (b - a) * w;
        let d_yaw_rec = wrap_angle(next.pose[2] - self.pose[2]);
        let rec = [
            lerp(self.pose[0], next.pose[0]),
            lerp(self.pose[1], next.pose[1]),
            self.pose[2] + d_yaw_rec * w,
        ];
        let d = [
            pose.x - rec[0],
            pose.y - rec[1],
            wrap_angle(pose.yaw - rec[2]),
        ];
        let correct = |base: f64, r0: &[f64; 3], r1: &[f64; 3]| {
            base + (0..3).map(|j| lerp(r0[j], r1[j]) * d[j]).sum::<f64>()
        };
        Attitude {
            roll: correct(
                lerp(self.attitude.roll, next.attitude.roll),
                &self.rates[0],
                &next.rates[0],
            ),
            pitch: correct(
                lerp(self.attitude.pitch, next.attitude.pitch),
                &self.rates[1],
                &next.rates[1],
            ),
        }
    }
}

impl<'a> AttitudeSource<'a> {
    /// The source a simulation with `options` uses: [`TerrainMode::Flat`] makes a settling
    /// simulation level.
    pub(crate) fn for_options(self, options: &SimOptions) -> AttitudeSource<'a> {
        match (self, options.terrain_mode) {
            (Self::Settle, TerrainMode::Flat) => Self::Level,
            (source, _) => source,
        }
    }
}

/// Wraps an angle to (−π, π] (angles already in range are returned unchanged): the one
/// definition, in roughtraj-fastmath.
pub use roughtraj_fastmath::wrap_angle;

#[derive(Debug, Clone, Copy)]
pub(crate) struct Pose3 {
    pub(crate) x: f64,
    pub(crate) y: f64,
    pub(crate) yaw: f64,
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct Rate {
    pub(crate) dx: f64,
    pub(crate) dy: f64,
    pub(crate) dyaw: f64,
}

/// The simply actuated, terrain-following kinetic model (paper eq. 13).
#[inline]
pub(crate) fn rate(pose: Pose3, attitude: Attitude, u: BodyVelocity) -> Rate {
    // Inline trigonometry (within 2.3e-16 of libm's): this runs once or four times per step,
    // and in flat mode it is most of a step's cost. Attitudes are mostly within ±π/4.
    let (sy, cy) = roughtraj_fastmath::sin_cos(pose.yaw);
    let (_, cp) = roughtraj_fastmath::sin_cos_quarter(attitude.pitch);
    let (_, cr) = roughtraj_fastmath::sin_cos_quarter(attitude.roll);
    Rate {
        dx: cy * cp * u.v,
        dy: sy * cp * u.v,
        dyaw: cr / cp * u.omega,
    }
}

#[inline]
pub(crate) fn advance(pose: Pose3, r: Rate, h: f64) -> Pose3 {
    Pose3 {
        x: pose.x + r.dx * h,
        y: pose.y + r.dy * h,
        yaw: pose.yaw + r.dyaw * h,
    }
}

/// Predicts the motion of a vehicle (suspension `S`, actuation `A`) under given controls.
///
/// Owns its scratch state (the settler, a working copy of the actuation model), so repeated
/// terminal-only simulations do not allocate.
#[derive(Debug, Clone)]
pub struct Simulator<S: Suspension, A: ActuationModel> {
    pub(crate) settler: Settler<S>,
    pub(crate) actuation: A,
    pub(crate) options: SimOptions,
    pub(crate) steering: [f64; MAX_WHEELS],
}

impl<S: Suspension, A: ActuationModel> Simulator<S, A> {
    /// A simulator for the vehicle made of `settler` and `actuation`.
    pub fn new(
        settler: Settler<S>,
        actuation: A,
        options: SimOptions,
    ) -> Result<Self, ForwardError> {
        options.validate()?;
        Ok(Self {
            settler,
            actuation,
            options,
            steering: [0.0; MAX_WHEELS],
        })
    }

    /// The settings.
    pub fn options(&self) -> &SimOptions {
        &self.options
    }

    /// Replaces the settings.
    pub fn set_options(&mut self, options: SimOptions) -> Result<(), ForwardError> {
        options.validate()?;
        self.options = options;
        Ok(())
    }

    /// The suspension solver.
    pub fn settler(&self) -> &Settler<S> {
        &self.settler
    }

    /// Mutable access to the suspension solver (e.g. to settle a single pose).
    pub fn settler_mut(&mut self) -> &mut Settler<S> {
        &mut self.settler
    }

    /// The actuation model (its state is reset at the start of every simulation).
    pub fn actuation(&self) -> &A {
        &self.actuation
    }

    /// Number of steps a simulation of `controls` on `terrain` takes with the current settings:
    /// max(⌈t_f / dt⌉, ⌈max|v_cmd|·t_f / ds⌉), with max|v_cmd| sampled at 33 points,
    /// dt = min(max_dt, actuator_step_fraction · the shortest actuator time constant to resolve) and
    /// ds = min(max_ds, terrain_step_fraction · the terrain's feature length) (the feature
    /// length is ignored in flat mode).
    pub fn step_count<T: Terrain + ?Sized, C: Controls>(
        &self,
        terrain: &T,
        controls: &C,
    ) -> Result<usize, ForwardError> {
        let t_f = controls.duration();
        if !(t_f.is_finite() && t_f > 0.0) {
            return Err(ForwardError::InvalidDuration { duration: t_f });
        }
        const SAMPLES: usize = 32;
        let mut v_max: f64 = 0.0;
        for i in 0..=SAMPLES {
            let v = controls.command(t_f * i as f64 / SAMPLES as f64).v;
            if !v.is_finite() {
                return Err(ForwardError::NonFiniteParameter {
                    name: "v(t)".to_string(),
                });
            }
            v_max = v_max.max(v.abs());
        }
        let mut max_ds = self.options.max_ds_m;
        if self.options.terrain_mode == TerrainMode::Full
            && let Some(length) = terrain.feature_length()
            && length.is_finite()
            && length > 0.0
        {
            max_ds = max_ds.min(self.options.terrain_step_fraction * length);
        }
        let mut max_dt = self.options.max_dt_s;
        if let Some(tau) = self.actuation.time_constant_to_resolve()
            && tau.is_finite()
            && tau > 0.0
        {
            max_dt = max_dt.min(self.options.actuator_step_fraction * tau);
        }
        let n_t = (t_f / max_dt).ceil();
        let n_s = (v_max * t_f / max_ds).ceil();
        let n = n_t.max(n_s).max(1.0);
        if n > self.options.max_steps as f64 {
            return Err(ForwardError::TooManySteps {
                steps: n,
                max: self.options.max_steps,
            });
        }
        Ok(n as usize)
    }

    /// Simulates and returns the terminal state only; allocation-free per step.
    ///
    /// `steps` fixes the number of (equal) steps; None uses [`Simulator::step_count`]. The
    /// inverse solver fixes it while it differentiates, so the step count does not jump between
    /// perturbed simulations.
    pub fn simulate_terminal<T: Terrain + ?Sized, C: Controls>(
        &mut self,
        terrain: &T,
        start: &StartState,
        controls: &C,
        steps: Option<usize>,
    ) -> Result<VehicleState, ForwardError> {
        self.run(
            terrain,
            start,
            controls,
            steps,
            AttitudeSource::Settle,
            &mut |_| {},
        )
    }

    /// Simulates the *frozen-attitude* model and returns the terminal state: the suspension is
    /// not settled; instead step k (from t_k to t_{k+1}) sees the attitude `attitudes[k]` (the
    /// last entry repeats if the slice is shorter; RK4 and midpoint stages interpolate between
    /// k and k + 1). With the attitudes a full simulation of the same step count recorded, an
    /// Euler replay of the same controls reproduces that simulation's motion exactly; for
    /// nearby controls it is the full model with the terrain's attitude held along time — the
    /// inverse solver differentiates it as a cheap surrogate. The terrain is not queried.
    ///
    /// # Errors
    /// As [`Simulator::simulate_terminal`]; [`ForwardError::NoAttitudes`] when `attitudes` is
    /// empty.
    pub fn simulate_terminal_replaying<C: Controls>(
        &mut self,
        start: &StartState,
        controls: &C,
        steps: Option<usize>,
        attitudes: &[Attitude],
    ) -> Result<VehicleState, ForwardError> {
        self.replay(
            start,
            controls,
            steps,
            AttitudeSource::Replay(attitudes),
            attitudes.is_empty(),
        )
    }

    /// Simulates the *linearised-attitude* model and returns the terminal state: as
    /// [`simulate_terminal_replaying`](Self::simulate_terminal_replaying), but each stage sees
    /// the recorded attitude corrected to first order for where the vehicle is,
    /// `a + (∂a/∂pose)·(pose − recorded pose)` ([`ReplayPoint`]). For nearby controls its
    /// differences approximate the full model's derivatives to first order in the attitude's
    /// response to the path's displacement, which the frozen replay leaves out. The terrain is
    /// not queried.
    ///
    /// # Errors
    /// As [`Simulator::simulate_terminal`]; [`ForwardError::NoAttitudes`] when `points` is
    /// empty.
    pub fn simulate_terminal_replaying_linear<C: Controls>(
        &mut self,
        start: &StartState,
        controls: &C,
        steps: Option<usize>,
        points: &[ReplayPoint],
    ) -> Result<VehicleState, ForwardError> {
        self.replay(
            start,
            controls,
            steps,
            AttitudeSource::ReplayLinear(points),
            points.is_empty(),
        )
    }

    /// A terminal-only simulation whose attitudes come from `source` (a replay: the terrain is
    /// not queried); `NoAttitudes` when the replay has none.
    fn replay<C: Controls>(
        &mut self,
        start: &StartState,
        controls: &C,
        steps: Option<usize>,
        source: AttitudeSource<'_>,
        empty: bool,
    ) -> Result<VehicleState, ForwardError> {
        if empty {
            return Err(ForwardError::NoAttitudes);
        }
        self.run(&Plane::FLAT, start, controls, steps, source, &mut |_| {})
    }

    /// Simulates and hands every sample (the start included) to `sink` as it is computed;
    /// returns the terminal state. Allocation-free per step: a caller that keeps its own buffer
    /// records trajectories without allocating.
    pub fn simulate_with<T: Terrain + ?Sized, C: Controls>(
        &mut self,
        terrain: &T,
        start: &StartState,
        controls: &C,
        steps: Option<usize>,
        sink: &mut dyn FnMut(&VehicleState),
    ) -> Result<VehicleState, ForwardError> {
        self.run(
            terrain,
            start,
            controls,
            steps,
            AttitudeSource::Settle,
            sink,
        )
    }

    /// Simulates and records every step.
    pub fn simulate_trajectory<T: Terrain + ?Sized, C: Controls>(
        &mut self,
        terrain: &T,
        start: &StartState,
        controls: &C,
        steps: Option<usize>,
    ) -> Result<Trajectory, ForwardError> {
        let n = match steps {
            Some(n) => n,
            None => self.step_count(terrain, controls)?,
        };
        // Reserve for a typical trajectory only; a huge step count grows the vector as it runs.
        let mut samples = Vec::with_capacity((n + 1).min(1 << 16));
        self.run(
            terrain,
            start,
            controls,
            Some(n),
            AttitudeSource::Settle,
            &mut |s| samples.push(*s),
        )?;
        let suspension = self.settler.suspension();
        Ok(Trajectory {
            samples,
            joint_names: suspension.joint_names().to_vec(),
            wheel_names: suspension.wheel_names().to_vec(),
        })
    }

    /// [`settle_into`](Self::settle_into), returning the configuration by value (the tangent
    /// simulation's stages).
    pub(crate) fn settle<T: Terrain + ?Sized>(
        &mut self,
        terrain: &T,
        source: AttitudeSource<'_>,
        pose: Pose3,
        seed: Option<&Configuration>,
        step: usize,
        t: f64,
    ) -> Result<Option<Configuration>, ForwardError> {
        let mut out = None;
        self.settle_into(terrain, source, pose, seed, step, t, &mut out)?;
        Ok(out)
    }

    /// Settles at `pose` into `out`, in place (`None` for a replayed or level attitude): the
    /// stages' configurations live in slots kept between steps, so a settle copies none.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn settle_into<T: Terrain + ?Sized>(
        &mut self,
        terrain: &T,
        source: AttitudeSource<'_>,
        pose: Pose3,
        seed: Option<&Configuration>,
        step: usize,
        t: f64,
        out: &mut Option<Configuration>,
    ) -> Result<(), ForwardError> {
        if !matches!(source, AttitudeSource::Settle) {
            *out = None;
            return Ok(());
        }
        let n_wheels = self.settler.suspension().wheel_count();
        let steering: &[f64] = if n_wheels == self.actuation.wheel_count() && n_wheels <= MAX_WHEELS
        {
            self.actuation
                .steering_angles(&mut self.steering[..n_wheels]);
            &self.steering[..n_wheels]
        } else {
            &[]
        };
        let planar = PlanarPose {
            x: pose.x,
            y: pose.y,
            yaw: pose.yaw,
        };
        let slot = out.get_or_insert_with(Configuration::default);
        self.settler
            .settle_into(terrain, planar, seed, steering, slot)
            .map_err(|source| map_settle_error(source, step, t, pose))
    }

    /// Checks a simulation's inputs (a finite start, a positive finite duration) and returns
    /// the duration and the step count: `steps` (at least 1), or
    /// [`step_count`](Self::step_count)'s.
    pub(crate) fn checked_steps<T: Terrain + ?Sized, C: Controls>(
        &self,
        terrain: &T,
        start: &StartState,
        controls: &C,
        steps: Option<usize>,
    ) -> Result<(f64, usize), ForwardError> {
        let p = start.pose;
        for (field, value) in [
            ("pose.x", p.x),
            ("pose.y", p.y),
            ("pose.yaw", p.yaw),
            ("velocity.v", start.velocity.v),
            ("velocity.omega", start.velocity.omega),
        ] {
            if !value.is_finite() {
                return Err(ForwardError::NonFiniteStart { field });
            }
        }
        let t_f = controls.duration();
        if !(t_f.is_finite() && t_f > 0.0) {
            return Err(ForwardError::InvalidDuration { duration: t_f });
        }
        let n = match steps {
            Some(n) => n.max(1),
            None => self.step_count(terrain, controls)?,
        };
        Ok((t_f, n))
    }

    fn run<T: Terrain + ?Sized, C: Controls>(
        &mut self,
        terrain: &T,
        start: &StartState,
        controls: &C,
        steps: Option<usize>,
        source: AttitudeSource<'_>,
        sink: &mut dyn FnMut(&VehicleState),
    ) -> Result<VehicleState, ForwardError> {
        let (t_f, n) = self.checked_steps(terrain, start, controls, steps)?;
        let dt = t_f / n as f64;
        self.actuation
            .reset(start.velocity)
            .map_err(|source| ForwardError::Actuation {
                step: 0,
                t: 0.0,
                source,
            })?;
        let integrator = self.options.integrator;
        let source = source.for_options(&self.options);
        // The attitude of step k at fraction w of it: the settled one, or the replayed one.
        let replayed = |k: usize, w: f64, pose: Pose3| -> Option<Attitude> {
            let a = match source {
                AttitudeSource::Replay(a) => a,
                AttitudeSource::ReplayLinear(points) => {
                    let at =
                        |i: usize| points.get(i).or(points.last()).copied().unwrap_or_default();
                    return Some(at(k).at(&at(k + 1), w, pose));
                }
                _ => return None,
            };
            let at = |i: usize| a.get(i).or(a.last()).copied().unwrap_or_default();
            let (a0, a1) = (at(k), at(k + 1));
            Some(if w == 0.0 {
                a0
            } else {
                Attitude {
                    roll: a0.roll + (a1.roll - a0.roll) * w,
                    pitch: a0.pitch + (a1.pitch - a0.pitch) * w,
                }
            })
        };
        self.run_steps(
            terrain, start, controls, n, dt, integrator, source, &replayed, sink,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn run_steps<T: Terrain + ?Sized, C: Controls>(
        &mut self,
        terrain: &T,
        start: &StartState,
        controls: &C,
        n: usize,
        dt: f64,
        integrator: Integrator,
        source: AttitudeSource<'_>,
        replayed: &dyn Fn(usize, f64, Pose3) -> Option<Attitude>,
        sink: &mut dyn FnMut(&VehicleState),
    ) -> Result<VehicleState, ForwardError> {
        let p = start.pose;
        let t_f = controls.duration();

        let mut pose = Pose3 {
            x: p.x,
            y: p.y,
            yaw: p.yaw,
        };
        // The settled configuration lives in `state` only (it seeds the next settle): no copies
        // of it beyond the one into each sample.
        let config = self.settle(terrain, source, pose, start.seed.as_ref(), 0, 0.0)?;
        // The actuators start in steady state at the start velocity; with slip the ground
        // velocity they achieve at t = 0⁺ is a fraction of it.
        let mut u = start.velocity;
        let attitude0 = replayed(0, 0.0, pose).unwrap_or_else(|| attitude_of(config.as_ref()));
        if let Some(achieved) = self
            .actuation
            .current_velocity(attitude0)
            .map_err(|source| ForwardError::Actuation {
                step: 0,
                t: 0.0,
                source,
            })?
        {
            u = achieved;
        }
        let cmd0 = controls.command(0.0);
        let mut state = make_state(0.0, pose, config, cmd0, u, 0.0, 0);
        sink(&state);

        // The stages' configurations, each settled in place in its slot (the step's end in
        // `state`'s): no kilobyte copies per settle.
        let (mut c2, mut c3, mut c4): (
            Option<Configuration>,
            Option<Configuration>,
            Option<Configuration>,
        ) = (None, None, None);
        let mut previous: Option<Configuration>;
        for k in 0..n {
            let t0 = k as f64 * dt;
            let t1 = if k + 1 == n { t_f } else { (k + 1) as f64 * dt };
            let h = t1 - t0;
            let attitude =
                replayed(k, 0.0, pose).unwrap_or_else(|| attitude_of(state.configuration.as_ref()));
            let cmd1 = controls.command(t1);
            let tm = t0 + 0.5 * h;
            let actuation_error =
                |step: usize, t: f64| move |source| ForwardError::Actuation { step, t, source };
            // Euler steps the actuators once per step (the paper's scheme). The midpoint rule and
            // RK4 step them twice, to the half step and to its end, so their stages see the
            // achieved velocity at the stage times rather than an interpolation: exact for
            // memoryless actuation (slip), and as accurate as the actuators' own
            // discretisation otherwise.
            // The step's end is settled from the stage settled nearest to it (RK4: the fourth
            // stage, millimetres away; midpoint: the half step), whose first-order prediction
            // (see `Settler::settle`) is then nearly exact.
            let (next, ds, u1, nearest) = match integrator {
                Integrator::Euler => {
                    let u1 = self
                        .actuation
                        .step(h, cmd1, attitude)
                        .map_err(actuation_error(k + 1, t1))?;
                    let r = rate(pose, attitude, u);
                    (advance(pose, r, h), u.v.abs() * h, u1, Nearest::Start)
                }
                Integrator::Midpoint => {
                    let um = self
                        .actuation
                        .step(0.5 * h, controls.command(tm), attitude)
                        .map_err(actuation_error(k + 1, tm))?;
                    let r1 = rate(pose, attitude, u);
                    let pm = advance(pose, r1, 0.5 * h);
                    let seed = state.configuration.as_ref();
                    self.settle_into(terrain, source, pm, seed, k + 1, tm, &mut c2)?;
                    let am = replayed(k, 0.5, pm).unwrap_or_else(|| attitude_of(c2.as_ref()));
                    let r2 = rate(pm, am, um);
                    let u1 = self
                        .actuation
                        .step(h - 0.5 * h, cmd1, am)
                        .map_err(actuation_error(k + 1, t1))?;
                    (advance(pose, r2, h), um.v.abs() * h, u1, Nearest::Second)
                }
                Integrator::Rk4 => {
                    let um = self
                        .actuation
                        .step(0.5 * h, controls.command(tm), attitude)
                        .map_err(actuation_error(k + 1, tm))?;
                    let k1 = rate(pose, attitude, u);
                    let p2 = advance(pose, k1, 0.5 * h);
                    let seed = state.configuration.as_ref();
                    self.settle_into(terrain, source, p2, seed, k + 1, tm, &mut c2)?;
                    let a2 = replayed(k, 0.5, p2).unwrap_or_else(|| attitude_of(c2.as_ref()));
                    let k2 = rate(p2, a2, um);
                    let p3 = advance(pose, k2, 0.5 * h);
                    let predicted = self.third_stage_prediction(source, c2.as_ref(), p3);
                    let a3 = match predicted {
                        Some((a3, _)) => a3,
                        None => {
                            self.settle_into(terrain, source, p3, c2.as_ref(), k + 1, tm, &mut c3)?;
                            replayed(k, 0.5, p3).unwrap_or_else(|| attitude_of(c3.as_ref()))
                        }
                    };
                    let k3 = rate(p3, a3, um);
                    let u1 = self
                        .actuation
                        .step(h - 0.5 * h, cmd1, a3)
                        .map_err(actuation_error(k + 1, t1))?;
                    let p4 = advance(pose, k3, h);
                    // A predicted third stage leaves its slot stale: seed from the second.
                    let seed = if predicted.is_some() {
                        c2.as_ref()
                    } else {
                        c3.as_ref()
                    };
                    self.settle_into(terrain, source, p4, seed, k + 1, t1, &mut c4)?;
                    let a4 = replayed(k, 1.0, p4).unwrap_or_else(|| attitude_of(c4.as_ref()));
                    let k4 = rate(p4, a4, u1);
                    let r = Rate {
                        dx: (k1.dx + 2.0 * k2.dx + 2.0 * k3.dx + k4.dx) / 6.0,
                        dy: (k1.dy + 2.0 * k2.dy + 2.0 * k3.dy + k4.dy) / 6.0,
                        dyaw: (k1.dyaw + 2.0 * k2.dyaw + 2.0 * k3.dyaw + k4.dyaw) / 6.0,
                    };
                    let ds = (u.v.abs() + 4.0 * um.v.abs() + u1.v.abs()) / 6.0 * h;
                    (advance(pose, r, h), ds, u1, Nearest::Fourth)
                }
            };
            if !(next.x.is_finite() && next.y.is_finite() && next.yaw.is_finite()) {
                return Err(ForwardError::NonFiniteState { step: k + 1, t: t1 });
            }
            pose = next;
            let seed = match nearest {
                Nearest::Second => c2.as_ref(),
                Nearest::Fourth => c4.as_ref(),
                Nearest::Start => {
                    // Euler: the step's start seeds its end, which is settled in its place.
                    previous = state.configuration;
                    previous.as_ref()
                }
            };
            self.settle_into(
                terrain,
                source,
                pose,
                seed,
                k + 1,
                t1,
                &mut state.configuration,
            )?;
            u = u1;
            let arc_length = state.arc_length + ds;
            refresh_state(&mut state, t1, pose, cmd1, u, arc_length, k + 1);
            sink(&state);
        }
        Ok(state)
    }
}

impl<S: Suspension, A: ActuationModel> Simulator<S, A> {
    /// RK4's third stage from its second (see [`SimOptions::predict_third_stage`]): the
    /// attitude at `p3` predicted from `c2`, settled at the second stage's pose, and the rates
    /// `∂(roll, pitch)/∂(x, y, yaw)` it used; `None` when the stage must be settled (prediction
    /// off, a replayed or level attitude, or a second stage that kept no rates).
    pub(crate) fn third_stage_prediction(
        &self,
        source: AttitudeSource<'_>,
        c2: Option<&Configuration>,
        p3: Pose3,
    ) -> Option<(Attitude, [[f64; 3]; 2])> {
        if !(self.options.predict_third_stage && matches!(source, AttitudeSource::Settle)) {
            return None;
        }
        let c2 = c2?;
        let rates = c2.attitude_rates()?;
        let from = c2.pose();
        let d = [p3.x - from.x, p3.y - from.y, wrap_angle(p3.yaw - from.yaw)];
        let dot = |r: &[f64; 3]| r[0] * d[0] + r[1] * d[1] + r[2] * d[2];
        Some((
            Attitude {
                roll: c2.roll + dot(&rates[0]),
                pitch: c2.pitch + dot(&rates[1]),
            },
            rates,
        ))
    }
}

/// Which configuration seeds a step's end settle.
#[derive(Debug, Clone, Copy)]
enum Nearest {
    /// The step's start (Euler).
    Start,
    /// The half step (midpoint).
    Second,
    /// The fourth stage (RK4).
    Fourth,
}

pub(crate) fn map_settle_error(
    source: SettleError,
    step: usize,
    t: f64,
    pose: Pose3,
) -> ForwardError {
    if matches!(source, SettleError::OffTerrain { .. }) {
        ForwardError::LeftTerrain {
            step,
            t,
            x: pose.x,
            y: pose.y,
            source,
        }
    } else {
        ForwardError::Suspension {
            step,
            t,
            x: pose.x,
            y: pose.y,
            source,
        }
    }
}

#[inline]
pub(crate) fn attitude_of(config: Option<&Configuration>) -> Attitude {
    config.map_or(Attitude::default(), |c| Attitude {
        roll: c.roll,
        pitch: c.pitch,
    })
}

/// `state` moved to the sample at `t` (its configuration already settled there, in place).
fn refresh_state(
    state: &mut VehicleState,
    t: f64,
    pose: Pose3,
    cmd: BodyVelocity,
    u: BodyVelocity,
    arc_length: f64,
    step: usize,
) {
    let config = state.configuration.as_ref();
    state.t = t;
    state.x = pose.x;
    state.y = pose.y;
    state.z = config.map_or(0.0, |c| c.z);
    state.roll = config.map_or(0.0, |c| c.roll);
    state.pitch = config.map_or(0.0, |c| c.pitch);
    state.yaw = wrap_angle(pose.yaw);
    state.yaw_unwrapped = pose.yaw;
    state.v_cmd = cmd.v;
    state.omega_cmd = cmd.omega;
    state.v = u.v;
    state.omega = u.omega;
    state.arc_length = arc_length;
    state.step = step;
}

pub(crate) fn make_state(
    t: f64,
    pose: Pose3,
    config: Option<Configuration>,
    cmd: BodyVelocity,
    u: BodyVelocity,
    arc_length: f64,
    step: usize,
) -> VehicleState {
    VehicleState {
        t,
        x: pose.x,
        y: pose.y,
        z: config.as_ref().map_or(0.0, |c| c.z),
        roll: config.as_ref().map_or(0.0, |c| c.roll),
        pitch: config.as_ref().map_or(0.0, |c| c.pitch),
        yaw: wrap_angle(pose.yaw),
        yaw_unwrapped: pose.yaw,
        v_cmd: cmd.v,
        omega_cmd: cmd.omega,
        v: u.v,
        omega: u.omega,
        arc_length,
        step,
        configuration: config,
    }
}

/// The identity actuation: achieved = commanded, no wheels, no state. The flat-terrain (2D)
/// model of the inverse solver uses it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IdentityActuation;

impl ActuationModel for IdentityActuation {
    fn reset(&mut self, _initial: BodyVelocity) -> Result<(), roughtraj_actuator::ActuatorError> {
        Ok(())
    }
    fn step(
        &mut self,
        _dt: f64,
        command: BodyVelocity,
        _attitude: Attitude,
    ) -> Result<BodyVelocity, roughtraj_actuator::ActuatorError> {
        Ok(command)
    }
    fn is_identity(&self) -> bool {
        true
    }
    fn wheel_count(&self) -> usize {
        0
    }
    fn steering_angles(&self, _out: &mut [f64]) {}
    fn supports_tangents(&self) -> bool {
        true
    }
    fn reset_tangent(
        &mut self,
        _initial: BodyVelocity,
        _directions: usize,
    ) -> Result<(), roughtraj_actuator::ActuatorError> {
        Ok(())
    }
    fn step_tangent(
        &mut self,
        _dt: f64,
        command: BodyVelocity,
        _attitude: Attitude,
        inputs: roughtraj_actuator::InputTangents<'_>,
        out_dot: &mut [BodyVelocity],
    ) -> Result<BodyVelocity, roughtraj_actuator::ActuatorError> {
        for (o, c) in out_dot.iter_mut().zip(inputs.command) {
            *o = *c;
        }
        Ok(command)
    }
    fn current_velocity_tangent(
        &mut self,
        _attitude: Attitude,
        _attitude_dot: &[Attitude],
        _out_dot: &mut [BodyVelocity],
    ) -> Result<Option<BodyVelocity>, roughtraj_actuator::ActuatorError> {
        Ok(None)
    }
}
