//! The ideal actuator: output = command.

use super::{Actuator, check_step};
use crate::ActuatorError;

/// The ideal actuator: output = command, instantly.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Ideal {
    output: f64,
}

impl Ideal {
    /// An ideal actuator at rest (output 0).
    #[must_use]
    pub const fn new() -> Self {
        Self { output: 0.0 }
    }
}

impl Actuator for Ideal {
    fn tangent_len(&self) -> Option<usize> {
        Some(0)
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
        let _ = (dt_dot, state);
        out_dot.copy_from_slice(command_dot);
        self.step_unchecked(dt_s, command)
    }
    fn reset(&mut self, value: f64) {
        self.output = value;
    }
    fn step(&mut self, dt_s: f64, command: f64) -> Result<f64, ActuatorError> {
        check_step(dt_s, command)?;
        self.step_unchecked(dt_s, command)
    }
    #[inline]
    fn step_unchecked(&mut self, _dt_s: f64, command: f64) -> Result<f64, ActuatorError> {
        self.output = command;
        Ok(command)
    }
    fn output(&self) -> f64 {
        self.output
    }
    fn is_identity(&self) -> bool {
        true
    }
}
