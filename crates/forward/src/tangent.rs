//! Exact derivatives of the terminal state with respect to the controls' parameters, by
//! forward sensitivity (tangent) propagation through one simulation.
//!
//! For each free parameter p_j the simulation carries the derivative of its state alongside
//! the state itself, through every part of the model and the integrator's own arithmetic, so
//! the result is the derivative of the *discrete* model (the one the solver inverts), not of
//! an approximation of it:
//!
//! * **commands**: ∂u_cmd(t)/∂p_j from the profile ([`Controls::command_partials`]); the step
//!   count is held fixed, so the time grid t_k = k·t_f/n stretches with the duration and
//!   d t_k/d t_f = t_k/t_f adds u̇_cmd(t_k)·t_k/t_f, and every step length h moves by h/t_f;
//! * **actuators** (lags, delays, rate limits, saturation, rate kinematics, slip):
//!   [`ActuationModel::step_tangent`];
//! * **kinetics** (paper eq. 13): the derivative of ẋ = cos ψ cos θ v, ẏ = sin ψ cos θ v,
//!   ψ̇ = cos φ / cos θ · ω with respect to (ψ, θ, φ, v, ω);
//! * **suspension**: the attitude (φ, θ) depends on the pose and the steering angles through
//!   the settled contact; its derivative comes from the implicit function theorem on the
//!   converged contact system ([`Settler::sensitivity`](roughtraj_suspension::Settler::sensitivity)),
//!   applied to the pose's and the steering's derivatives;
//! * **integrator**: each Euler, midpoint or RK4 stage differentiated as written; RK4's
//!   predicted third stage ([`SimOptions::predict_third_stage`](crate::SimOptions)) through
//!   its prediction, whose rates' own derivative is taken from the settled third stage (exact
//!   to second order in the stages' offset; docs/models.md §5).
//!
//! At the non-differentiable points of the model (an actuator exactly at a saturation or
//! rate bound, a slip table's knot, a level attitude under slope-dependent slip, the settle's
//! contact switching rim points) the derivative is one-sided: that of the branch the
//! simulation takes.

// Derivatives are indexed by direction j across several parallel arrays; a range loop over j
// reads as the formulas do.
#![allow(clippy::needless_range_loop)]

use roughtraj_actuator::{ActuationModel, Attitude, BodyVelocity, InputTangents};
use roughtraj_suspension::{Configuration, MAX_WHEELS, Suspension};
use roughtraj_terrain::Terrain;

use crate::simulate::{
    AttitudeSource, Pose3, Rate, advance, attitude_of, make_state, map_settle_error, rate,
};
use crate::{
    Controls, ForwardError, Integrator, MAX_PARAMS, Simulator, StartState, TerrainMode,
    VehicleState,
};

/// The terminal state of a simulation and its derivatives with respect to each of the
/// controls' free parameters ([`Controls::params`] order).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TerminalJacobian {
    /// The terminal state (bit for bit that of [`Simulator::simulate_terminal`] with the same
    /// step count).
    pub state: VehicleState,
    /// Number of parameters (the length of the derivative rows).
    pub params: usize,
    /// ∂x/∂p_j, m per unit of p_j.
    pub x: [f64; MAX_PARAMS],
    /// ∂y/∂p_j.
    pub y: [f64; MAX_PARAMS],
    /// ∂yaw/∂p_j (of the unwrapped yaw), rad per unit of p_j.
    pub yaw: [f64; MAX_PARAMS],
    /// ∂v/∂p_j of the achieved terminal speed.
    pub v: [f64; MAX_PARAMS],
    /// ∂ω/∂p_j of the achieved terminal yaw rate.
    pub omega: [f64; MAX_PARAMS],
}

/// A pose's derivatives along every direction.
#[derive(Debug, Clone, Copy)]
struct PoseDot {
    x: [f64; MAX_PARAMS],
    y: [f64; MAX_PARAMS],
    yaw: [f64; MAX_PARAMS],
}

impl PoseDot {
    const ZERO: Self = Self {
        x: [0.0; MAX_PARAMS],
        y: [0.0; MAX_PARAMS],
        yaw: [0.0; MAX_PARAMS],
    };

    /// `self + r_dot·h + r·h_dot` (the derivative of `advance(pose, r, h)`).
    fn advance(
        &self,
        r_dot: &PoseDot,
        r: Rate,
        h: f64,
        h_dot: &[f64; MAX_PARAMS],
        n: usize,
    ) -> Self {
        let mut out = *self;
        for j in 0..n {
            out.x[j] += r_dot.x[j] * h + r.dx * h_dot[j];
            out.y[j] += r_dot.y[j] * h + r.dy * h_dot[j];
            out.yaw[j] += r_dot.yaw[j] * h + r.dyaw * h_dot[j];
        }
        out
    }
}

/// The derivative of the kinetic model's rate (paper eq. 13) along every direction.
fn rate_dot(
    pose: Pose3,
    attitude: Attitude,
    u: BodyVelocity,
    pose_dot: &PoseDot,
    attitude_dot: &[Attitude; MAX_PARAMS],
    u_dot: &[BodyVelocity; MAX_PARAMS],
    n: usize,
) -> PoseDot {
    let (sy, cy) = pose.yaw.sin_cos();
    let (sp, cp) = attitude.pitch.sin_cos();
    let (sr, cr) = attitude.roll.sin_cos();
    let mut out = PoseDot::ZERO;
    for j in 0..n {
        let (psi, theta, phi) = (pose_dot.yaw[j], attitude_dot[j].pitch, attitude_dot[j].roll);
        let (v, w) = (u_dot[j].v, u_dot[j].omega);
        out.x[j] = -sy * cp * u.v * psi - cy * sp * u.v * theta + cy * cp * v;
        out.y[j] = cy * cp * u.v * psi - sy * sp * u.v * theta + sy * cp * v;
        out.yaw[j] = (-sr / cp * phi + cr * sp / (cp * cp) * theta) * u.omega + cr / cp * w;
    }
    out
}

/// The RK4 combination (k1 + 2k2 + 2k3 + k4)/6 of four rate derivatives.
fn combine(k: [&PoseDot; 4], n: usize) -> PoseDot {
    let mut out = PoseDot::ZERO;
    for j in 0..n {
        out.x[j] = (k[0].x[j] + 2.0 * k[1].x[j] + 2.0 * k[2].x[j] + k[3].x[j]) / 6.0;
        out.y[j] = (k[0].y[j] + 2.0 * k[1].y[j] + 2.0 * k[2].y[j] + k[3].y[j]) / 6.0;
        out.yaw[j] = (k[0].yaw[j] + 2.0 * k[1].yaw[j] + 2.0 * k[2].yaw[j] + k[3].yaw[j]) / 6.0;
    }
    out
}

/// Where the parameters move the time grid: σ_j = (∂t_f/∂p_j)/t_f.
struct Grid {
    n: usize,
    sigma: [f64; MAX_PARAMS],
}

impl Grid {
    /// The derivatives of a time `t` on the grid (and of a step length `h`): t·σ_j.
    fn scaled(&self, t: f64) -> [f64; MAX_PARAMS] {
        let mut out = [0.0; MAX_PARAMS];
        for (o, s) in out.iter_mut().zip(&self.sigma[..self.n]) {
            *o = t * s;
        }
        out
    }

    /// The command at time `t` of the grid and its derivatives.
    fn command<C: Controls>(
        &self,
        controls: &C,
        t: f64,
        out: &mut [BodyVelocity; MAX_PARAMS],
    ) -> Result<BodyVelocity, ForwardError> {
        if !controls.command_partials(t, &mut out[..self.n]) {
            return Err(ForwardError::DerivativesUnavailable {
                reason: "the control profile gives no parameter derivatives",
            });
        }
        let rate = controls.command_rate(t);
        for (o, s) in out.iter_mut().zip(&self.sigma[..self.n]) {
            o.v += rate.v * t * s;
            o.omega += rate.omega * t * s;
        }
        Ok(controls.command(t))
    }
}

impl<S: Suspension, A: ActuationModel> Simulator<S, A> {
    /// Simulates like [`Simulator::simulate_terminal`] and also returns the exact derivatives
    /// of the terminal state (x, y, yaw, achieved v and ω) with respect to every free
    /// parameter of `controls`, by tangent propagation (see the module docs); `steps` fixes
    /// the step count as there (the derivative is that of the model with this step count).
    /// One simulation, plus one settle sensitivity per settle; allocation-free per step.
    ///
    /// # Errors
    /// As [`Simulator::simulate_terminal`]; [`ForwardError::DerivativesUnavailable`] when the
    /// controls or the actuation model cannot give derivatives (e.g. a custom model that does
    /// not implement the tangent methods); a settle sensitivity's failure (a singular contact
    /// Jacobian) as [`ForwardError::Suspension`].
    pub fn simulate_terminal_jacobian<T: Terrain + ?Sized, C: Controls>(
        &mut self,
        terrain: &T,
        start: &StartState,
        controls: &C,
        steps: Option<usize>,
    ) -> Result<TerminalJacobian, ForwardError> {
        self.simulate_with_jacobian(terrain, start, controls, steps, &mut |_| {})
    }

    /// [`Simulator::simulate_terminal_jacobian`] that also hands every sample (the start
    /// included) to `sink` as it is computed, as [`Simulator::simulate_with`] does (the same
    /// samples, bit for bit).
    ///
    /// # Errors
    /// As [`Simulator::simulate_terminal_jacobian`].
    pub fn simulate_with_jacobian<T: Terrain + ?Sized, C: Controls>(
        &mut self,
        terrain: &T,
        start: &StartState,
        controls: &C,
        steps: Option<usize>,
        sink: &mut dyn FnMut(&VehicleState),
    ) -> Result<TerminalJacobian, ForwardError> {
        let p = start.pose;
        let (t_f, n) = self.checked_steps(terrain, start, controls, steps)?;
        let np = controls.params().len();
        if np > MAX_PARAMS {
            return Err(ForwardError::DerivativesUnavailable {
                reason: "more free parameters than MAX_PARAMS",
            });
        }
        if !self.actuation.supports_tangents() {
            return Err(ForwardError::DerivativesUnavailable {
                reason: "the actuation model does not propagate derivatives",
            });
        }
        let mut grid = Grid {
            n: np,
            sigma: [0.0; MAX_PARAMS],
        };
        if let Some(i) = controls.duration_index()
            && let Some(s) = grid.sigma.get_mut(i)
        {
            *s = 1.0 / t_f;
        }
        self.actuation
            .reset_tangent(start.velocity, np)
            .map_err(|source| ForwardError::Actuation {
                step: 0,
                t: 0.0,
                source,
            })?;
        let source = AttitudeSource::Settle.for_options(&self.options);
        let dt = t_f / n as f64;
        let integrator = self.options.integrator;
        let actuation_error =
            |step: usize, t: f64| move |source| ForwardError::Actuation { step, t, source };

        let mut pose = Pose3 {
            x: p.x,
            y: p.y,
            yaw: p.yaw,
        };
        let mut pose_dot = PoseDot::ZERO;
        let config = self.settle(terrain, source, pose, start.seed.as_ref(), 0, 0.0)?;
        let attitude0 = attitude_of(config.as_ref());
        // The start pose and the reset actuators do not depend on the parameters.
        let zero_attitudes = [Attitude::default(); MAX_PARAMS];
        let mut u = start.velocity;
        let mut u_dot = [BodyVelocity::default(); MAX_PARAMS];
        if let Some(achieved) = self
            .actuation
            .current_velocity_tangent(attitude0, &zero_attitudes[..np], &mut u_dot[..np])
            .map_err(actuation_error(0, 0.0))?
        {
            u = achieved;
        }
        let cmd0 = controls.command(0.0);
        let mut state = make_state(0.0, pose, config, cmd0, u, 0.0, 0);
        sink(&state);
        let mut attitude_dot = [Attitude::default(); MAX_PARAMS];
        let mut cmd_dot = [BodyVelocity::default(); MAX_PARAMS];
        let mut cmd_m_dot = [BodyVelocity::default(); MAX_PARAMS];
        let mut um_dot = [BodyVelocity::default(); MAX_PARAMS];
        let mut u1_dot = [BodyVelocity::default(); MAX_PARAMS];

        for k in 0..n {
            let t0 = k as f64 * dt;
            let t1 = if k + 1 == n { t_f } else { (k + 1) as f64 * dt };
            let h = t1 - t0;
            let h_dot = grid.scaled(h);
            let half_dot = grid.scaled(0.5 * h);
            let rest_dot = grid.scaled(h - 0.5 * h);
            let tm = t0 + 0.5 * h;
            let config = state.configuration;
            let attitude = attitude_of(config.as_ref());
            let cmd1 = grid.command(controls, t1, &mut cmd_dot)?;
            // As in the plain simulation: the step's end is settled from the nearest stage.
            let (next, next_dot, ds, u1, nearest) = match integrator {
                Integrator::Euler => {
                    let u1 = self
                        .actuation
                        .step_tangent(
                            h,
                            cmd1,
                            attitude,
                            InputTangents {
                                dt: &h_dot[..np],
                                command: &cmd_dot[..np],
                                attitude: &attitude_dot[..np],
                            },
                            &mut u1_dot[..np],
                        )
                        .map_err(actuation_error(k + 1, t1))?;
                    let r = rate(pose, attitude, u);
                    let r_dot = rate_dot(pose, attitude, u, &pose_dot, &attitude_dot, &u_dot, np);
                    (
                        advance(pose, r, h),
                        pose_dot.advance(&r_dot, r, h, &h_dot, np),
                        u.v.abs() * h,
                        u1,
                        None,
                    )
                }
                Integrator::Midpoint => {
                    let cmd_m = grid.command(controls, tm, &mut cmd_m_dot)?;
                    let um = self
                        .actuation
                        .step_tangent(
                            0.5 * h,
                            cmd_m,
                            attitude,
                            InputTangents {
                                dt: &half_dot[..np],
                                command: &cmd_m_dot[..np],
                                attitude: &attitude_dot[..np],
                            },
                            &mut um_dot[..np],
                        )
                        .map_err(actuation_error(k + 1, tm))?;
                    let r1 = rate(pose, attitude, u);
                    let r1_dot = rate_dot(pose, attitude, u, &pose_dot, &attitude_dot, &u_dot, np);
                    let pm = advance(pose, r1, 0.5 * h);
                    let pm_dot = pose_dot.advance(&r1_dot, r1, 0.5 * h, &half_dot, np);
                    let cm = self.settle(terrain, source, pm, config.as_ref(), k + 1, tm)?;
                    let am = attitude_of(cm.as_ref());
                    let am_dot =
                        self.attitude_tangent(terrain, cm.as_ref(), pm, &pm_dot, np, k + 1, tm)?;
                    let r2 = rate(pm, am, um);
                    let r2_dot = rate_dot(pm, am, um, &pm_dot, &am_dot, &um_dot, np);
                    let u1 = self
                        .actuation
                        .step_tangent(
                            h - 0.5 * h,
                            cmd1,
                            am,
                            InputTangents {
                                dt: &rest_dot[..np],
                                command: &cmd_dot[..np],
                                attitude: &am_dot[..np],
                            },
                            &mut u1_dot[..np],
                        )
                        .map_err(actuation_error(k + 1, t1))?;
                    (
                        advance(pose, r2, h),
                        pose_dot.advance(&r2_dot, r2, h, &h_dot, np),
                        um.v.abs() * h,
                        u1,
                        cm,
                    )
                }
                Integrator::Rk4 => {
                    let cmd_m = grid.command(controls, tm, &mut cmd_m_dot)?;
                    let um = self
                        .actuation
                        .step_tangent(
                            0.5 * h,
                            cmd_m,
                            attitude,
                            InputTangents {
                                dt: &half_dot[..np],
                                command: &cmd_m_dot[..np],
                                attitude: &attitude_dot[..np],
                            },
                            &mut um_dot[..np],
                        )
                        .map_err(actuation_error(k + 1, tm))?;
                    let k1 = rate(pose, attitude, u);
                    let k1_dot = rate_dot(pose, attitude, u, &pose_dot, &attitude_dot, &u_dot, np);
                    let p2 = advance(pose, k1, 0.5 * h);
                    let p2_dot = pose_dot.advance(&k1_dot, k1, 0.5 * h, &half_dot, np);
                    let c2 = self.settle(terrain, source, p2, config.as_ref(), k + 1, tm)?;
                    let a2 = attitude_of(c2.as_ref());
                    let a2_dot =
                        self.attitude_tangent(terrain, c2.as_ref(), p2, &p2_dot, np, k + 1, tm)?;
                    let k2 = rate(p2, a2, um);
                    let k2_dot = rate_dot(p2, a2, um, &p2_dot, &a2_dot, &um_dot, np);
                    let p3 = advance(pose, k2, 0.5 * h);
                    let p3_dot = pose_dot.advance(&k2_dot, k2, 0.5 * h, &half_dot, np);
                    // As in the plain simulation, the third stage's attitude may be the second
                    // stage's first-order prediction a₃ = a₂ + A₂·(p₃ − p₂) (A₂ the rates its
                    // settle kept). Its derivative is a₂' + A₂·(p₃' − p₂') + (dA₂)·(p₃ − p₂); the
                    // last term is the attitude's second derivative along p₂' and p₃ − p₂,
                    // which by symmetry is the change of the attitude's derivative along p₂'
                    // between the two stages: (A₃ − A₂)·p₂' (+ the same for the steering), to
                    // second order in p₃ − p₂ = O(h²). So a₃' = t₃ + A₂·(p₃' − p₂') with t₃ the
                    // attitude derivative at p₃ (settled for it, not for the primal) along p₂'.
                    let predicted = self.third_stage_prediction(source, c2.as_ref(), p3);
                    let (a3, a3_dot, c3) = match predicted {
                        Some((a3, rates)) => {
                            let c3 = self.settle(terrain, source, p3, c2.as_ref(), k + 1, tm)?;
                            let mut a3_dot = self.attitude_tangent(
                                terrain,
                                c3.as_ref(),
                                p3,
                                &p2_dot,
                                np,
                                k + 1,
                                tm,
                            )?;
                            for j in 0..np {
                                let d = [
                                    p3_dot.x[j] - p2_dot.x[j],
                                    p3_dot.y[j] - p2_dot.y[j],
                                    p3_dot.yaw[j] - p2_dot.yaw[j],
                                ];
                                let dot = |r: &[f64; 3]| r[0] * d[0] + r[1] * d[1] + r[2] * d[2];
                                a3_dot[j].roll += dot(&rates[0]);
                                a3_dot[j].pitch += dot(&rates[1]);
                            }
                            (a3, a3_dot, None)
                        }
                        None => {
                            let c3 = self.settle(terrain, source, p3, c2.as_ref(), k + 1, tm)?;
                            let a3_dot = self.attitude_tangent(
                                terrain,
                                c3.as_ref(),
                                p3,
                                &p3_dot,
                                np,
                                k + 1,
                                tm,
                            )?;
                            (attitude_of(c3.as_ref()), a3_dot, c3)
                        }
                    };
                    let k3 = rate(p3, a3, um);
                    let k3_dot = rate_dot(p3, a3, um, &p3_dot, &a3_dot, &um_dot, np);
                    let u1 = self
                        .actuation
                        .step_tangent(
                            h - 0.5 * h,
                            cmd1,
                            a3,
                            InputTangents {
                                dt: &rest_dot[..np],
                                command: &cmd_dot[..np],
                                attitude: &a3_dot[..np],
                            },
                            &mut u1_dot[..np],
                        )
                        .map_err(actuation_error(k + 1, t1))?;
                    let p4 = advance(pose, k3, h);
                    let p4_dot = pose_dot.advance(&k3_dot, k3, h, &h_dot, np);
                    // Seeded as in the plain simulation (from the second stage when the third
                    // was predicted), so that the primal stays bit for bit the same.
                    let c4 =
                        self.settle(terrain, source, p4, c3.as_ref().or(c2.as_ref()), k + 1, t1)?;
                    let a4 = attitude_of(c4.as_ref());
                    let a4_dot =
                        self.attitude_tangent(terrain, c4.as_ref(), p4, &p4_dot, np, k + 1, t1)?;
                    let k4 = rate(p4, a4, u1);
                    let k4_dot = rate_dot(p4, a4, u1, &p4_dot, &a4_dot, &u1_dot, np);
                    let r = Rate {
                        dx: (k1.dx + 2.0 * k2.dx + 2.0 * k3.dx + k4.dx) / 6.0,
                        dy: (k1.dy + 2.0 * k2.dy + 2.0 * k3.dy + k4.dy) / 6.0,
                        dyaw: (k1.dyaw + 2.0 * k2.dyaw + 2.0 * k3.dyaw + k4.dyaw) / 6.0,
                    };
                    let r_dot = combine([&k1_dot, &k2_dot, &k3_dot, &k4_dot], np);
                    let ds = (u.v.abs() + 4.0 * um.v.abs() + u1.v.abs()) / 6.0 * h;
                    (
                        advance(pose, r, h),
                        pose_dot.advance(&r_dot, r, h, &h_dot, np),
                        ds,
                        u1,
                        c4,
                    )
                }
            };
            if !(next.x.is_finite() && next.y.is_finite() && next.yaw.is_finite()) {
                return Err(ForwardError::NonFiniteState { step: k + 1, t: t1 });
            }
            pose = next;
            pose_dot = next_dot;
            let config = self.settle(
                terrain,
                source,
                pose,
                nearest.as_ref().or(config.as_ref()),
                k + 1,
                t1,
            )?;
            attitude_dot =
                self.attitude_tangent(terrain, config.as_ref(), pose, &pose_dot, np, k + 1, t1)?;
            u = u1;
            u_dot = u1_dot;
            state = make_state(t1, pose, config, cmd1, u, state.arc_length + ds, k + 1);
            sink(&state);
        }
        let mut out = TerminalJacobian {
            state,
            params: np,
            x: [0.0; MAX_PARAMS],
            y: [0.0; MAX_PARAMS],
            yaw: [0.0; MAX_PARAMS],
            v: [0.0; MAX_PARAMS],
            omega: [0.0; MAX_PARAMS],
        };
        out.x[..np].copy_from_slice(&pose_dot.x[..np]);
        out.y[..np].copy_from_slice(&pose_dot.y[..np]);
        out.yaw[..np].copy_from_slice(&pose_dot.yaw[..np]);
        for j in 0..np {
            out.v[j] = u_dot[j].v;
            out.omega[j] = u_dot[j].omega;
        }
        Ok(out)
    }

    /// The derivatives of the attitude of `config` (settled at `pose`, with the actuation's
    /// current steering) along every direction, from the settle's sensitivity applied to the
    /// pose's and the steering angles' derivatives. Zero in flat mode.
    #[allow(clippy::too_many_arguments)]
    fn attitude_tangent<T: Terrain + ?Sized>(
        &mut self,
        terrain: &T,
        config: Option<&Configuration>,
        pose: Pose3,
        pose_dot: &PoseDot,
        np: usize,
        step: usize,
        t: f64,
    ) -> Result<[Attitude; MAX_PARAMS], ForwardError> {
        let mut out = [Attitude::default(); MAX_PARAMS];
        let Some(config) = config else {
            return Ok(out);
        };
        if self.options.terrain_mode == TerrainMode::Flat {
            return Ok(out);
        }
        let n_wheels = self.settler.suspension().wheel_count();
        let steered = n_wheels == self.actuation.wheel_count() && n_wheels <= MAX_WHEELS;
        let steering: &[f64] = if steered {
            self.actuation
                .steering_angles(&mut self.steering[..n_wheels]);
            &self.steering[..n_wheels]
        } else {
            &[]
        };
        let sensitivity = self
            .settler
            .sensitivity(terrain, config, steering)
            .map_err(|source| map_settle_error(source, step, t, pose))?;
        let mut steering_dot = [0.0; MAX_WHEELS];
        for (j, o) in out.iter_mut().enumerate().take(np) {
            let (dx, dy, dyaw) = (pose_dot.x[j], pose_dot.y[j], pose_dot.yaw[j]);
            let mut roll =
                sensitivity.x.roll * dx + sensitivity.y.roll * dy + sensitivity.yaw.roll * dyaw;
            let mut pitch =
                sensitivity.x.pitch * dx + sensitivity.y.pitch * dy + sensitivity.yaw.pitch * dyaw;
            if steered {
                self.actuation
                    .steering_tangents(j, &mut steering_dot[..n_wheels]);
                for (d, s) in sensitivity.steering().iter().zip(&steering_dot[..n_wheels]) {
                    roll += d.roll * s;
                    pitch += d.pitch * s;
                }
            }
            *o = Attitude { roll, pitch };
        }
        Ok(out)
    }
}
