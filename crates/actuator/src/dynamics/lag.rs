//! The first-order lag y' = (u − y)/τ and the input holds it is discretised for.

use super::{Actuator, check_step};
use crate::ActuatorError;

/// How a discretised stage reconstructs its input between two steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Hold {
    /// The step's command held over the whole step (zero-order hold): exact for piecewise
    /// constant commands, first-order accurate for continuous ones (the output leads by half a
    /// step).
    #[default]
    Zero,
    /// The command interpolated linearly from the previous step's to this step's (first-order
    /// hold): exact for piecewise-linear commands, second-order accurate for smooth ones. The
    /// forward model's commands are polynomials of time, so this is the discretisation that
    /// converges to the continuous-time lag at the integrator's rate.
    Linear,
}

/// First-order lag y' = (u − y)/τ, discretised exactly for the input its [`Hold`] assumes.
///
/// Zero-order hold (u held over the step): y ← y + g·(u − y), g = 1 − e^(−dt/τ).
/// First-order hold (u ramping from the previous command u₀ to u over the step):
/// y ← y + g·(u₀ − y) + (1 − g·τ/dt)·(u − u₀), the exact solution for that ramp. Both are
/// stable for any dt and equal when the command is constant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstOrderLag {
    tau_s: f64,
    hold: Hold,
    output: f64,
    /// The previous step's command (the ramp's start under first-order hold).
    input: f64,
    /// Last step size, its gain 1 − e^(−dt/τ) and ramp gain 1 − g·τ/dt (steps usually repeat
    /// the same dt).
    cached_dt_s: f64,
    cached_gain: f64,
    cached_ramp: f64,
}

impl FirstOrderLag {
    /// A lag with time constant `tau_s` (s), zero-order hold, at rest (output 0).
    ///
    /// # Errors
    /// [`ActuatorError::InvalidTimeConstant`] unless `tau_s` is finite and > 0.
    pub fn new(tau_s: f64) -> Result<Self, ActuatorError> {
        if !(tau_s > 0.0 && tau_s.is_finite()) {
            return Err(ActuatorError::InvalidTimeConstant { tau_s });
        }
        Ok(Self {
            tau_s,
            hold: Hold::Zero,
            output: 0.0,
            input: 0.0,
            cached_dt_s: f64::NAN,
            cached_gain: 0.0,
            cached_ramp: 0.0,
        })
    }

    /// The same lag with another input hold.
    #[must_use]
    pub fn with_hold(mut self, hold: Hold) -> Self {
        self.hold = hold;
        self
    }

    /// The time constant τ (s).
    #[must_use]
    pub fn tau_s(&self) -> f64 {
        self.tau_s
    }

    /// The input hold.
    #[must_use]
    pub fn hold(&self) -> Hold {
        self.hold
    }

    /// One exact step for validated inputs (cannot fail).
    #[inline]
    pub(super) fn advance(&mut self, dt_s: f64, command: f64) -> f64 {
        if dt_s.to_bits() != self.cached_dt_s.to_bits() {
            // 1 − e^(−x) = −expm1(−x), accurate for small x.
            self.cached_gain = -(-dt_s / self.tau_s).exp_m1();
            self.cached_ramp = 1.0 - self.cached_gain * (self.tau_s / dt_s);
            self.cached_dt_s = dt_s;
        }
        match self.hold {
            Hold::Zero => self.output += self.cached_gain * (command - self.output),
            Hold::Linear => {
                self.output += self.cached_gain * (self.input - self.output)
                    + self.cached_ramp * (command - self.input);
                self.input = command;
            }
        }
        self.output
    }
}

impl Actuator for FirstOrderLag {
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
        // Pre-step state: y, and the ramp's start u₀ under linear hold.
        let (y, u0) = (self.output, self.input);
        let out = self.advance(dt_s, command);
        let (g, ramp, tau) = (self.cached_gain, self.cached_ramp, self.tau_s);
        for (d, (o, s)) in out_dot
            .iter_mut()
            .zip(state.chunks_exact_mut(2))
            .enumerate()
        {
            let (hd, cd) = (dt_dot[d], command_dot[d]);
            // g = 1 − e^(−dt/τ): ġ = e^(−dt/τ)·ḋt/τ; ρ = 1 − g·τ/dt: ρ̇ = −τ·ġ/dt + g·τ·ḋt/dt².
            let g_dot = (1.0 - g) * hd / tau;
            let (y_dot, u0_dot) = (s[0], s[1]);
            let next = match self.hold {
                Hold::Zero => y_dot + g * (cd - y_dot) + g_dot * (command - y),
                Hold::Linear => {
                    let ramp_dot = -tau * g_dot / dt_s + g * tau * hd / (dt_s * dt_s);
                    y_dot
                        + g * (u0_dot - y_dot)
                        + ramp * (cd - u0_dot)
                        + g_dot * (u0 - y)
                        + ramp_dot * (command - u0)
                }
            };
            s[0] = next;
            s[1] = cd;
            *o = next;
        }
        Ok(out)
    }
    fn reset(&mut self, value: f64) {
        self.output = value;
        self.input = value;
    }
    fn step(&mut self, dt_s: f64, command: f64) -> Result<f64, ActuatorError> {
        check_step(dt_s, command)?;
        self.step_unchecked(dt_s, command)
    }
    #[inline]
    fn step_unchecked(&mut self, dt_s: f64, command: f64) -> Result<f64, ActuatorError> {
        Ok(self.advance(dt_s, command))
    }
    fn output(&self) -> f64 {
        self.output
    }
    fn is_identity(&self) -> bool {
        false
    }
    fn time_constant(&self) -> Option<f64> {
        Some(self.tau_s)
    }
}
