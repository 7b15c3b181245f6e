//! Saturation: the command clamped to a range.

use super::{Actuator, check_step};
use crate::ActuatorError;

/// Saturation: the output is the command clamped to [min, max] (e.g. a ±60° steering limit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Saturation {
    min: f64,
    max: f64,
    output: f64,
}

impl Saturation {
    /// Clamp to [`min`, `max`] (either may be infinite).
    ///
    /// # Errors
    /// [`ActuatorError::InvalidSaturation`] when a bound is NaN or min > max.
    pub fn new(min: f64, max: f64) -> Result<Self, ActuatorError> {
        if min.is_nan() || max.is_nan() || min > max {
            return Err(ActuatorError::InvalidSaturation { min, max });
        }
        Ok(Self {
            min,
            max,
            output: 0.0_f64.clamp(min, max),
        })
    }

    /// One step (cannot fail).
    #[inline]
    pub(super) fn advance(&mut self, command: f64) -> f64 {
        // f64::clamp's rule (NaN passes through) without its bounds assertion: min ≤ max is
        // checked at construction.
        let mut v = command;
        if v < self.min {
            v = self.min;
        }
        if v > self.max {
            v = self.max;
        }
        self.output = v;
        v
    }

    /// Symmetric limit ±`limit`.
    ///
    /// # Errors
    /// [`ActuatorError::InvalidSaturation`] when `limit` is negative or NaN.
    pub fn symmetric(limit: f64) -> Result<Self, ActuatorError> {
        Self::new(-limit, limit)
    }
}

impl Actuator for Saturation {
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
        // Strictly inside the bounds the output follows the command; at or beyond one it is
        // the bound (the one-sided derivative at the bound itself).
        let inside = command > self.min && command < self.max;
        for (o, c) in out_dot.iter_mut().zip(command_dot) {
            *o = if inside { *c } else { 0.0 };
        }
        self.step_unchecked(dt_s, command)
    }
    fn reset(&mut self, value: f64) {
        self.output = value.clamp(self.min, self.max);
    }
    fn step(&mut self, dt_s: f64, command: f64) -> Result<f64, ActuatorError> {
        check_step(dt_s, command)?;
        self.step_unchecked(dt_s, command)
    }
    #[inline]
    fn step_unchecked(&mut self, _dt_s: f64, command: f64) -> Result<f64, ActuatorError> {
        Ok(self.advance(command))
    }
    fn output(&self) -> f64 {
        self.output
    }
    fn is_identity(&self) -> bool {
        self.min == f64::NEG_INFINITY && self.max == f64::INFINITY
    }
    fn is_memoryless(&self) -> bool {
        true
    }
}
