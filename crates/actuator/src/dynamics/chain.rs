//! Two actuators in series, as a generic type.

use super::{Actuator, lower_order, shorter};
use crate::ActuatorError;

/// Two actuators in series: `first`'s output is `second`'s command (e.g. delay then lag).
#[derive(Debug, Clone, PartialEq)]
pub struct Chain<A, B> {
    /// The stage the command enters.
    pub first: A,
    /// The stage whose output is the chain's output.
    pub second: B,
}

impl<A: Actuator, B: Actuator> Chain<A, B> {
    /// `first` then `second`.
    pub fn new(first: A, second: B) -> Self {
        Self { first, second }
    }
}

impl<A: Actuator, B: Actuator> Actuator for Chain<A, B> {
    fn reset(&mut self, value: f64) {
        self.first.reset(value);
        self.second.reset(self.first.output());
    }
    fn step(&mut self, dt_s: f64, command: f64) -> Result<f64, ActuatorError> {
        let mid = self.first.step(dt_s, command)?;
        self.second.step(dt_s, mid)
    }
    #[inline]
    fn step_unchecked(&mut self, dt_s: f64, command: f64) -> Result<f64, ActuatorError> {
        let mid = self.first.step_unchecked(dt_s, command)?;
        self.second.step_unchecked(dt_s, mid)
    }
    fn output(&self) -> f64 {
        self.second.output()
    }
    fn is_identity(&self) -> bool {
        self.first.is_identity() && self.second.is_identity()
    }
    fn time_constant(&self) -> Option<f64> {
        shorter(self.first.time_constant(), self.second.time_constant())
    }
    fn time_constant_to_resolve(&self) -> Option<f64> {
        let second = if self.first.preserves_smoothness() {
            self.second.time_constant_to_resolve()
        } else {
            self.second.time_constant()
        };
        shorter(self.first.time_constant_to_resolve(), second)
    }
    fn preserves_smoothness(&self) -> bool {
        self.first.preserves_smoothness() && self.second.preserves_smoothness()
    }
    fn is_memoryless(&self) -> bool {
        self.first.is_memoryless() && self.second.is_memoryless()
    }
    fn discretisation_order(&self) -> Option<u32> {
        lower_order(
            self.first.discretisation_order(),
            self.second.discretisation_order(),
        )
    }
}
