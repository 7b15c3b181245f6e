//! The built-in stages as one type, and a pipeline of them (the actuator configured from
//! files).

use super::{
    Actuator, Delay, FirstOrderLag, Ideal, MAX_DIRECTIONS, RateLimit, Saturation, check_step,
    lower_order, shorter,
};
use crate::ActuatorError;

/// One stage of a [`Dynamics`] pipeline: the built-in models as one type.
// An explicit tag byte: the default layout hides the tag in the delay buffer's capacity, and
// every step tests each stage's kind, which then costs a handful of instructions instead of one.
// The lag variant is the largest (~1.3 kB: its cache of step weights per node count). Stages
// live in a vector built once; boxing the lag would add a pointer chase to every step.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
#[repr(u8)]
pub enum Stage {
    /// See [`Ideal`].
    Ideal(Ideal),
    /// See [`FirstOrderLag`].
    Lag(FirstOrderLag),
    /// See [`Delay`].
    Delay(Delay),
    /// See [`RateLimit`].
    RateLimit(RateLimit),
    /// See [`Saturation`].
    Saturation(Saturation),
}

impl Actuator for Stage {
    fn tangent_len(&self) -> Option<usize> {
        match self {
            Self::Ideal(a) => a.tangent_len(),
            Self::Lag(a) => a.tangent_len(),
            Self::Delay(a) => a.tangent_len(),
            Self::RateLimit(a) => a.tangent_len(),
            Self::Saturation(a) => a.tangent_len(),
        }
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
        match self {
            Self::Ideal(a) => a.step_tangent(dt_s, command, dt_dot, command_dot, state, out_dot),
            Self::Lag(a) => a.step_tangent(dt_s, command, dt_dot, command_dot, state, out_dot),
            Self::Delay(a) => a.step_tangent(dt_s, command, dt_dot, command_dot, state, out_dot),
            Self::RateLimit(a) => {
                a.step_tangent(dt_s, command, dt_dot, command_dot, state, out_dot)
            }
            Self::Saturation(a) => {
                a.step_tangent(dt_s, command, dt_dot, command_dot, state, out_dot)
            }
        }
    }
    fn reset(&mut self, value: f64) {
        match self {
            Self::Ideal(a) => a.reset(value),
            Self::Lag(a) => a.reset(value),
            Self::Delay(a) => a.reset(value),
            Self::RateLimit(a) => a.reset(value),
            Self::Saturation(a) => a.reset(value),
        }
    }
    #[inline]
    fn step(&mut self, dt_s: f64, command: f64) -> Result<f64, ActuatorError> {
        match self {
            Self::Ideal(a) => a.step(dt_s, command),
            Self::Lag(a) => a.step(dt_s, command),
            Self::Delay(a) => a.step(dt_s, command),
            Self::RateLimit(a) => a.step(dt_s, command),
            Self::Saturation(a) => a.step(dt_s, command),
        }
    }
    #[inline]
    fn step_unchecked(&mut self, dt_s: f64, command: f64) -> Result<f64, ActuatorError> {
        match self {
            Self::Ideal(a) => a.step_unchecked(dt_s, command),
            Self::Lag(a) => a.step_unchecked(dt_s, command),
            Self::Delay(a) => a.step_unchecked(dt_s, command),
            Self::RateLimit(a) => a.step_unchecked(dt_s, command),
            Self::Saturation(a) => a.step_unchecked(dt_s, command),
        }
    }
    fn output(&self) -> f64 {
        match self {
            Self::Ideal(a) => a.output(),
            Self::Lag(a) => a.output(),
            Self::Delay(a) => a.output(),
            Self::RateLimit(a) => a.output(),
            Self::Saturation(a) => a.output(),
        }
    }
    fn is_identity(&self) -> bool {
        match self {
            Self::Ideal(a) => a.is_identity(),
            Self::Lag(a) => a.is_identity(),
            Self::Delay(a) => a.is_identity(),
            Self::RateLimit(a) => a.is_identity(),
            Self::Saturation(a) => a.is_identity(),
        }
    }
    fn time_constant_to_resolve(&self) -> Option<f64> {
        match self {
            Self::Lag(a) => a.time_constant_to_resolve(),
            _ => None,
        }
    }
    fn preserves_smoothness(&self) -> bool {
        match self {
            Self::Ideal(a) => a.preserves_smoothness(),
            Self::Lag(a) => a.preserves_smoothness(),
            Self::Delay(a) => a.preserves_smoothness(),
            Self::RateLimit(a) => a.preserves_smoothness(),
            Self::Saturation(a) => a.preserves_smoothness(),
        }
    }
    fn time_constant(&self) -> Option<f64> {
        match self {
            Self::Lag(a) => a.time_constant(),
            _ => None,
        }
    }
    fn discretisation_order(&self) -> Option<u32> {
        match self {
            Self::Ideal(a) => a.discretisation_order(),
            Self::Lag(a) => a.discretisation_order(),
            Self::Delay(a) => a.discretisation_order(),
            Self::RateLimit(a) => a.discretisation_order(),
            Self::Saturation(a) => a.discretisation_order(),
        }
    }
    fn is_memoryless(&self) -> bool {
        match self {
            Self::Ideal(a) => a.is_memoryless(),
            Self::Lag(a) => a.is_memoryless(),
            Self::Delay(a) => a.is_memoryless(),
            Self::RateLimit(a) => a.is_memoryless(),
            Self::Saturation(a) => a.is_memoryless(),
        }
    }
}

/// A pipeline of built-in stages applied in order (the command enters the first stage); an
/// empty pipeline is the ideal actuator. This is the actuator type configured from files
/// (see [`crate::DynamicsSpec`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Dynamics {
    stages: Vec<Stage>,
    /// Output of an empty pipeline.
    output: f64,
}

impl Dynamics {
    /// The ideal actuator (no stages).
    #[must_use]
    pub fn ideal() -> Self {
        Self::default()
    }

    /// A pipeline of `stages`, command entering the first, then reset to 0.
    #[must_use]
    pub fn new(stages: Vec<Stage>) -> Self {
        let mut d = Self {
            stages,
            output: 0.0,
        };
        d.reset(0.0);
        d
    }

    /// Append a stage at the output end (the pipeline is then reset to its current output).
    #[must_use]
    pub fn then(mut self, stage: Stage) -> Self {
        self.stages.push(stage);
        let out = self.output;
        self.reset(out);
        self
    }

    /// The stages, command end first.
    #[must_use]
    pub fn stages(&self) -> &[Stage] {
        &self.stages
    }
}

/// Step every stage in order (the general pipeline), out of line.
#[inline(never)]
fn step_stages(stages: &mut [Stage], dt_s: f64, command: f64) -> Result<f64, ActuatorError> {
    let mut v = command;
    for s in stages {
        v = s.step_unchecked(dt_s, v)?;
    }
    Ok(v)
}

impl Actuator for Dynamics {
    fn tangent_len(&self) -> Option<usize> {
        self.stages
            .iter()
            .try_fold(0, |acc, s| s.tangent_len().map(|l| acc + l))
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
        let directions = command_dot.len();
        let mut v = command;
        let mut buffer = [0.0; MAX_DIRECTIONS];
        let Some(through) = buffer.get_mut(..directions) else {
            return Err(ActuatorError::TangentsUnsupported);
        };
        through.copy_from_slice(command_dot);
        let mut rest = state;
        for stage in &mut self.stages {
            let len = stage
                .tangent_len()
                .ok_or(ActuatorError::TangentsUnsupported)?;
            let (mine, others) = rest.split_at_mut(len * directions);
            rest = others;
            v = stage.step_tangent(dt_s, v, dt_dot, through, mine, out_dot)?;
            through.copy_from_slice(out_dot);
        }
        out_dot.copy_from_slice(through);
        self.output = v;
        Ok(v)
    }
    fn reset(&mut self, value: f64) {
        let mut v = value;
        for s in &mut self.stages {
            s.reset(v);
            v = s.output();
        }
        self.output = v;
    }
    #[inline]
    fn step(&mut self, dt_s: f64, command: f64) -> Result<f64, ActuatorError> {
        check_step(dt_s, command)?;
        self.step_unchecked(dt_s, command)
    }
    #[inline(always)]
    fn step_unchecked(&mut self, dt_s: f64, command: f64) -> Result<f64, ActuatorError> {
        // The common short pipelines inline (no call, no Result through memory); anything
        // else walks the stages out of line. Each arm applies the same stage rules in order.
        let v = match self.stages.as_mut_slice() {
            [] => command,
            [Stage::Lag(lag)] => lag.advance(dt_s, command),
            [Stage::Saturation(limit), Stage::Lag(lag)] => {
                lag.advance(dt_s, limit.advance(command))
            }
            // Rocky 7 with a transport delay (see crate::Rocky7Actuation).
            [Stage::Delay(delay), Stage::Lag(lag)] => {
                lag.advance(dt_s, delay.advance(dt_s, command)?)
            }
            [
                Stage::Delay(delay),
                Stage::Saturation(limit),
                Stage::Lag(lag),
            ] => lag.advance(dt_s, limit.advance(delay.advance(dt_s, command)?)),
            stages => step_stages(stages, dt_s, command)?,
        };
        self.output = v;
        Ok(v)
    }
    fn output(&self) -> f64 {
        self.output
    }
    fn is_identity(&self) -> bool {
        self.stages.iter().all(Actuator::is_identity)
    }
    fn time_constant_to_resolve(&self) -> Option<f64> {
        // A lag behind a stage whose output kinks needs its τ resolved whatever its hold.
        let mut smooth = true;
        let mut tau = None;
        for s in &self.stages {
            let own = if smooth {
                s.time_constant_to_resolve()
            } else {
                s.time_constant()
            };
            tau = shorter(tau, own);
            smooth &= s.preserves_smoothness();
        }
        tau
    }
    fn preserves_smoothness(&self) -> bool {
        self.stages.iter().all(Actuator::preserves_smoothness)
    }
    fn time_constant(&self) -> Option<f64> {
        self.stages
            .iter()
            .fold(None, |acc, s| shorter(acc, s.time_constant()))
    }
    fn is_memoryless(&self) -> bool {
        self.stages.iter().all(Actuator::is_memoryless)
    }
    fn discretisation_order(&self) -> Option<u32> {
        self.stages
            .iter()
            .fold(None, |acc, s| lower_order(acc, s.discretisation_order()))
    }
}
