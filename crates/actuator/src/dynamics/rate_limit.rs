//! Rate and acceleration limits.

use super::{Actuator, check_step};
use crate::ActuatorError;

/// Rate and acceleration limits: the output moves toward the command no faster than
/// `max_rate` (units/s) and changes its rate by no more than `max_accel` (units/s²) per second.
///
/// With an acceleration limit the output brakes in time to stop exactly at the command: its
/// rate is capped at the largest r whose discrete stopping distance (this step at r, then rates
/// r − a·dt, r − 2a·dt, … down to the last positive one, then 0) fits in the remaining error.
/// Either limit may be infinite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateLimit {
    max_rate: f64,
    max_accel: f64,
    output: f64,
    rate: f64,
}

impl RateLimit {
    /// A limiter with `max_rate` (units/s) and `max_accel` (units/s²), both > 0 (infinite allowed).
    ///
    /// # Errors
    /// [`ActuatorError::InvalidLimit`] for a limit ≤ 0 or NaN.
    pub fn new(max_rate: f64, max_accel: f64) -> Result<Self, ActuatorError> {
        if max_rate.is_nan() || max_rate <= 0.0 {
            return Err(ActuatorError::InvalidLimit {
                which: "rate",
                value: max_rate,
            });
        }
        if max_accel.is_nan() || max_accel <= 0.0 {
            return Err(ActuatorError::InvalidLimit {
                which: "acceleration",
                value: max_accel,
            });
        }
        Ok(Self {
            max_rate,
            max_accel,
            output: 0.0,
            rate: 0.0,
        })
    }

    /// The current rate of change of the output (units/s).
    #[must_use]
    pub fn rate(&self) -> f64 {
        self.rate
    }

    /// What a step of `dt_s` toward `command` does from the current state: which bound binds
    /// and the rate it takes. The step and its tangent both read it, so the tangent follows
    /// the branch the step takes.
    #[inline]
    fn plan(&self, dt_s: f64, command: f64) -> Plan {
        let error = command - self.output;
        let raw = error / dt_s;
        let mut cap = self.max_rate;
        let mut braking = None;
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        if self.max_accel.is_finite() {
            let a_dt = self.max_accel * dt_s;
            // The braking cap (see [`braking_steps`]) with its step count, when it binds.
            let p = braking_steps(error.abs(), a_dt, dt_s);
            let b = error.abs() / (dt_s * p) + a_dt * (p - 1.0) / 2.0;
            if b < cap {
                cap = b;
                braking = Some(p);
            }
            (lo, hi) = (self.rate - a_dt, self.rate + a_dt);
        }
        let wanted = raw.clamp(-cap, cap);
        let rate = wanted.clamp(lo, hi);
        Plan {
            error,
            raw,
            cap,
            braking,
            wanted,
            lo,
            hi,
            rate,
            // Land exactly on the command when the step reaches it.
            lands: rate == raw,
        }
    }

    /// The derivatives of a step's output and rate from the state before it, branch by
    /// branch (tangent state: output, rate).
    fn plan_tangent(
        &self,
        plan: &Plan,
        dt_s: f64,
        dt_dot: &[f64],
        command_dot: &[f64],
        state: &mut [f64],
        out_dot: &mut [f64],
    ) {
        let &Plan {
            error,
            raw,
            cap,
            braking,
            wanted,
            lo,
            hi,
            rate,
            lands,
        } = plan;
        for (d, (o, s)) in out_dot
            .iter_mut()
            .zip(state.chunks_exact_mut(2))
            .enumerate()
        {
            let (hd, cd) = (dt_dot[d], command_dot[d]);
            let (y_dot, r_dot) = (s[0], s[1]);
            let e_dot = cd - y_dot;
            let raw_dot = e_dot / dt_s - error * hd / (dt_s * dt_s);
            // cap = |e|/(dt·p) + a·dt·(p − 1)/2 with p piecewise constant.
            let cap_dot = braking.map_or(0.0, |p| {
                error.signum() * e_dot / (dt_s * p) - error.abs() * hd / (dt_s * dt_s * p)
                    + self.max_accel * hd * (p - 1.0) / 2.0
            });
            let wanted_dot = if raw > cap {
                cap_dot
            } else if raw < -cap {
                -cap_dot
            } else {
                raw_dot
            };
            let rate_dot = if wanted < lo {
                r_dot - self.max_accel * hd
            } else if wanted > hi {
                r_dot + self.max_accel * hd
            } else {
                wanted_dot
            };
            let next = if lands {
                cd
            } else {
                y_dot + rate_dot * dt_s + rate * hd
            };
            s[0] = next;
            s[1] = rate_dot;
            *o = next;
        }
    }

    /// Take the planned step.
    #[inline]
    fn apply(&mut self, plan: &Plan, command: f64, dt_s: f64) -> f64 {
        self.rate = plan.rate;
        self.output = if plan.lands {
            command
        } else {
            self.output + plan.rate * dt_s
        };
        self.output
    }
}

/// One step's decisions (see [`RateLimit::plan`]).
#[derive(Debug, Clone, Copy)]
struct Plan {
    /// Command − output, and the rate that would land on the command in one step.
    error: f64,
    raw: f64,
    /// The rate cap (the rate limit or the braking rate) and, when braking binds, its step
    /// count p.
    cap: f64,
    braking: Option<f64>,
    /// The capped rate, the acceleration window around the current rate, the rate taken.
    wanted: f64,
    lo: f64,
    hi: f64,
    rate: f64,
    /// Whether the step lands on the command.
    lands: bool,
}

/// The braking cap: the largest rate r ≥ 0 (units/s) from which braking at a = `a_dt`/dt in
/// steps of `dt` covers exactly `distance` is r = distance/(dt·p) + a·dt·(p − 1)/2, with
/// p = ⌈(√(1 + 8·distance/(a·dt²)) − 1)/2⌉ ≥ 1 steps (distance = dt·(p·r − a·dt·p(p − 1)/2)).
/// Returns p.
#[inline]
fn braking_steps(distance: f64, a_dt: f64, dt: f64) -> f64 {
    let q = distance / (a_dt * dt);
    (((1.0 + 8.0 * q).sqrt() - 1.0) / 2.0).ceil().max(1.0)
}

impl Actuator for RateLimit {
    fn tangent_len(&self) -> Option<usize> {
        Some(2)
    }
    fn step_tangent(
        &mut self,
        dt_s: f64,
        command: f64,
        dt_dot: &[f64],
        command_dot: &[f64],
        state: &mut [f64],
        out_dot: &mut [f64],
    ) -> Result<f64, ActuatorError> {
        let plan = self.plan(dt_s, command);
        self.plan_tangent(&plan, dt_s, dt_dot, command_dot, state, out_dot);
        Ok(self.apply(&plan, command, dt_s))
    }
    fn reset(&mut self, value: f64) {
        self.output = value;
        self.rate = 0.0;
    }
    fn step(&mut self, dt_s: f64, command: f64) -> Result<f64, ActuatorError> {
        check_step(dt_s, command)?;
        self.step_unchecked(dt_s, command)
    }
    #[inline]
    fn step_unchecked(&mut self, dt_s: f64, command: f64) -> Result<f64, ActuatorError> {
        let plan = self.plan(dt_s, command);
        Ok(self.apply(&plan, command, dt_s))
    }
    fn output(&self) -> f64 {
        self.output
    }
    fn is_identity(&self) -> bool {
        self.max_rate == f64::INFINITY && self.max_accel == f64::INFINITY
    }
    fn preserves_smoothness(&self) -> bool {
        self.is_identity()
    }
}
