//! Pure transport delay.

use super::{Actuator, check_step};
use crate::ActuatorError;

/// Pure transport delay: output(t) = command(t − delay).
///
/// The command history is kept as samples at the end of each step (the command held over that
/// step), in a ring buffer allocated at construction, and read back linearly interpolated in
/// time. When the delay is a whole number of steps the output is exactly an earlier command;
/// otherwise it is interpolated between the two neighbouring samples. Before the first step the
/// history is the reset value. Steps may vary in length but must not be shorter than `min_dt_s`
/// for long, or the buffer runs out ([`ActuatorError::DelayHistoryExhausted`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Delay {
    delay_s: f64,
    min_dt_s: f64,
    /// Ring buffer of (step length (s), command held over it); `head` is the newest entry
    /// (the last slot while the buffer is empty, so the first push lands in slot 0).
    samples: Vec<(f64, f64)>,
    head: usize,
    len: usize,
    /// Value of the sample just older than the oldest retained one (the reset value, or the
    /// last evicted command) and whether anything has been evicted since reset.
    tail_value: f64,
    evicted: bool,
    /// Number of newest entries whose step length equals the newest one's (bitwise): within
    /// that run the delayed sample is found by index arithmetic instead of a walk.
    uniform_run: usize,
    /// Read plan for the last step length (bits; 0 = none, never a valid step): whether the
    /// delay is a whole number `plan_back` of such steps, else the fraction `plan_frac` between
    /// samples `plan_back` and `plan_back + 1` back (so steady steps divide and round once).
    plan_dt_bits: u64,
    plan_exact: bool,
    plan_back: usize,
    plan_frac: f64,
    /// Steady state: the buffer is full, every retained step has the planned length and the
    /// delayed sample lies within it. While the step length repeats, a step then only writes
    /// the newest slot and reads at `read`, which advances with `head`.
    steady: bool,
    /// Slot of the sample `plan_back` steps back from the newest (valid while `steady` and
    /// `plan_back < capacity`).
    read: usize,
    output: f64,
}

impl Delay {
    /// Relative tolerance (of the step) within which a sample's age counts as exactly the
    /// delay, so that delays that are whole multiples of dt return earlier commands bit for bit
    /// despite rounding in the accumulated ages.
    const SNAP: f64 = 1e-9;

    /// A delay of `delay_s` seconds (≥ 0) for steps of at least `min_dt_s` seconds, at rest.
    ///
    /// The buffer holds ⌈delay/min_dt⌉ + 2 samples.
    ///
    /// # Errors
    /// [`ActuatorError::InvalidDelay`], [`ActuatorError::InvalidMinTimeStep`].
    pub fn new(delay_s: f64, min_dt_s: f64) -> Result<Self, ActuatorError> {
        if !(delay_s >= 0.0 && delay_s.is_finite()) {
            return Err(ActuatorError::InvalidDelay { delay_s });
        }
        if !(min_dt_s > 0.0 && min_dt_s.is_finite()) {
            return Err(ActuatorError::InvalidMinTimeStep { min_dt_s });
        }
        let needed = (delay_s / min_dt_s).ceil();
        // Guard against absurd sizes (e.g. a 1e-12 s min step): cap at 2^24 samples.
        if needed > f64::from(1u32 << 24) {
            return Err(ActuatorError::InvalidMinTimeStep { min_dt_s });
        }
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let capacity = needed as usize + 2;
        Ok(Self {
            delay_s,
            min_dt_s,
            samples: vec![(0.0, 0.0); capacity],
            head: capacity - 1,
            len: 0,
            tail_value: 0.0,
            evicted: false,
            uniform_run: 0,
            plan_dt_bits: 0,
            plan_exact: false,
            plan_back: 0,
            plan_frac: 0.0,
            steady: false,
            read: 0,
            output: 0.0,
        })
    }

    /// The delay (s).
    #[must_use]
    pub fn delay_s(&self) -> f64 {
        self.delay_s
    }

    /// The shortest step the buffer is sized for (s).
    #[must_use]
    pub fn min_dt_s(&self) -> f64 {
        self.min_dt_s
    }

    #[inline(always)]
    fn push(&mut self, dt_s: f64, command: f64) {
        let cap = self.samples.len();
        let head = self.head;
        let next = if head + 1 >= cap { 0 } else { head + 1 };
        // Step lengths are finite and > 0, so bitwise equality is `==`.
        let same_dt = self.uniform_run > 0
            && self
                .samples
                .get(head)
                .is_some_and(|s| s.0.to_bits() == dt_s.to_bits());
        if let Some(slot) = self.samples.get_mut(next) {
            if self.len == cap {
                // `next` is the oldest entry: it becomes the tail.
                self.tail_value = slot.1;
                self.evicted = true;
            } else {
                self.len += 1;
            }
            *slot = (dt_s, command);
        }
        self.uniform_run = if same_dt {
            (self.uniform_run + 1).min(self.len)
        } else {
            1
        };
        self.head = next;
    }

    /// Sample `j` steps back from the newest (j == len: the tail value).
    #[inline(always)]
    fn back(&self, j: usize) -> f64 {
        if j >= self.len {
            return self.tail_value;
        }
        let cap = self.samples.len();
        self.samples[if j <= self.head {
            self.head - j
        } else {
            self.head + cap - j
        }]
        .1
    }

    /// Where the delayed sample lies for steps of `dt_s`, in units of steps back.
    #[cold]
    fn plan(&mut self, dt_s: f64) {
        let x = self.delay_s / dt_s;
        let n = x.round();
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        if (x - n).abs() <= Self::SNAP {
            self.plan_exact = true;
            self.plan_back = n as usize;
            self.plan_frac = 0.0;
        } else {
            let j_f = x.floor();
            self.plan_exact = false;
            self.plan_back = j_f as usize;
            self.plan_frac = x - j_f;
        }
        self.plan_dt_bits = dt_s.to_bits();
    }

    /// Fast read when the delay falls within the run of equal steps; None otherwise.
    #[inline(always)]
    fn read_uniform(&mut self, dt_s: f64) -> Option<f64> {
        if dt_s.to_bits() != self.plan_dt_bits {
            self.plan(dt_s);
        }
        let j = self.plan_back;
        if self.plan_exact {
            return if j <= self.uniform_run {
                Some(self.back(j))
            } else {
                None
            };
        }
        if j < self.uniform_run {
            let (newer, older) = (self.back(j), self.back(j + 1));
            return Some(newer + self.plan_frac * (older - newer));
        }
        None
    }

    /// One step for validated inputs: record the command, read the delayed value.
    #[inline(always)]
    pub(super) fn advance(&mut self, dt_s: f64, command: f64) -> Result<f64, ActuatorError> {
        if self.steady && dt_s.to_bits() == self.plan_dt_bits {
            self.output = self.advance_steady(command);
            return Ok(self.output);
        }
        self.steady = false;
        self.push(dt_s, command);
        self.output = match self.read_uniform(dt_s) {
            Some(value) => value,
            None => self.read(dt_s)?,
        };
        self.update_steady();
        Ok(self.output)
    }

    /// [`Delay::advance`] in steady state with the planned step length: exactly what `push`
    /// and `read_uniform` do there (the buffer stays full, the run of equal steps stays the
    /// whole buffer, the oldest entry becomes the tail), with the read slot moving along.
    /// Every index is below the capacity by construction (`head` and `read` wrap).
    #[inline(always)]
    fn advance_steady(&mut self, command: f64) -> f64 {
        let cap = self.samples.len();
        let next = if self.head + 1 >= cap {
            0
        } else {
            self.head + 1
        };
        let read = if self.read + 1 >= cap {
            0
        } else {
            self.read + 1
        };
        let j = self.plan_back;
        // The slot just older than the new `read` (used only when retained, j + 1 < cap).
        let older_slot = self.read;
        let entry = (f64::from_bits(self.plan_dt_bits), command);
        self.tail_value = std::mem::replace(&mut self.samples[next], entry).1;
        self.evicted = true;
        self.head = next;
        self.read = read;
        let newer = if j < cap {
            self.samples[read].1
        } else {
            self.tail_value
        };
        if self.plan_exact {
            return newer;
        }
        let older = if j + 1 < cap {
            self.samples[older_slot].1
        } else {
            self.tail_value
        };
        newer + self.plan_frac * (older - newer)
    }

    /// Whether the next step with the planned length can take [`Delay::advance_steady`].
    #[inline(always)]
    fn update_steady(&mut self) {
        let cap = self.samples.len();
        let j = self.plan_back;
        self.steady = self.len == cap
            && self.uniform_run == cap
            && if self.plan_exact { j <= cap } else { j < cap };
        if self.steady && j < cap {
            self.read = if j <= self.head {
                self.head - j
            } else {
                self.head + cap - j
            };
        }
    }

    /// The delayed value: walk back from the newest sample accumulating ages.
    /// The derivatives of the output of the step just taken (see [`Actuator::step_tangent`]):
    /// the delayed sample's derivative, interpolated as the value was. The ages of the
    /// retained samples are sums of step lengths; their derivatives are taken as the ages
    /// times `dt_dot / dt_s`, i.e. every retained step scales with this one (true of the
    /// forward model's equal steps, whose lengths all scale with the duration). An
    /// interpolation weight f = (delay − age)/duration then moves by ḟ = −(ḋt/dt)·delay/duration.
    fn delayed_tangent(&self, dt_s: f64, dt_dot: &[f64], state: &[f64], out_dot: &mut [f64]) {
        let cap = self.samples.len();
        let len = cap + 1;
        let snap = Self::SNAP * dt_s;
        let mut idx = self.head;
        let mut age = 0.0;
        // What the output is made of: slot a, or slot a + f·(slot b − slot a) (b = cap: the tail).
        let mut pick: (usize, usize, f64, f64) = (cap, cap, 0.0, 0.0);
        for k in 0..self.len {
            let (duration, value) = self.samples[idx];
            if (age - self.delay_s).abs() <= snap {
                pick = (idx, idx, 0.0, 0.0);
                break;
            }
            let older_age = age + duration;
            let older_idx = if idx == 0 { cap - 1 } else { idx - 1 };
            let (older_slot, older_value) = if k + 1 < self.len {
                (older_idx, self.samples[older_idx].1)
            } else {
                (cap, self.tail_value)
            };
            if (older_age - self.delay_s).abs() <= snap {
                pick = (older_slot, older_slot, 0.0, 0.0);
                break;
            }
            if self.delay_s < older_age {
                let f = (self.delay_s - age) / duration;
                // ∂out/∂f = older − newer; ḟ per unit of ḋt/dt.
                let f_rate = -(self.delay_s / duration) * (older_value - value);
                pick = (idx, older_slot, f, f_rate);
                break;
            }
            age = older_age;
            idx = older_idx;
        }
        let (a, b, f, f_rate) = pick;
        for (d, (o, s)) in out_dot.iter_mut().zip(state.chunks_exact(len)).enumerate() {
            let sigma = dt_dot.get(d).copied().unwrap_or(0.0) / dt_s;
            *o = s[a] + f * (s[b] - s[a]) + f_rate * sigma;
        }
    }

    #[cold]
    #[inline(never)]
    fn read(&self, dt_s: f64) -> Result<f64, ActuatorError> {
        let cap = self.samples.len();
        let snap = Self::SNAP * dt_s;
        let mut idx = self.head;
        // Sample `idx` has age `age` (s); the next older one is `age + duration(idx)` old.
        let mut age = 0.0;
        for k in 0..self.len {
            let (duration, value) = self.samples[idx];
            if (age - self.delay_s).abs() <= snap {
                return Ok(value);
            }
            let older_age = age + duration;
            let older_idx = if idx == 0 { cap - 1 } else { idx - 1 };
            let older_value = if k + 1 < self.len {
                self.samples[older_idx].1
            } else {
                self.tail_value
            };
            if (older_age - self.delay_s).abs() <= snap {
                return Ok(older_value);
            }
            if self.delay_s < older_age {
                let f = (self.delay_s - age) / duration;
                return Ok(value + f * (older_value - value));
            }
            age = older_age;
            idx = older_idx;
        }
        if self.evicted {
            Err(ActuatorError::DelayHistoryExhausted {
                delay_s: self.delay_s,
                min_dt_s: self.min_dt_s,
                dt_s,
            })
        } else {
            Ok(self.tail_value)
        }
    }
}

impl Actuator for Delay {
    fn tangent_len(&self) -> Option<usize> {
        // One derivative per ring slot, and the tail's.
        Some(self.samples.len() + 1)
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
        let cap = self.samples.len();
        let len = cap + 1;
        let next = if self.head + 1 >= cap {
            0
        } else {
            self.head + 1
        };
        let evicting = self.len == cap;
        for (d, s) in state.chunks_exact_mut(len).enumerate() {
            if evicting {
                s[cap] = s[next];
            }
            s[next] = command_dot[d];
        }
        let out = self.advance(dt_s, command)?;
        self.delayed_tangent(dt_s, dt_dot, state, out_dot);
        Ok(out)
    }
    fn reset(&mut self, value: f64) {
        self.head = self.samples.len() - 1;
        self.len = 0;
        self.tail_value = value;
        self.evicted = false;
        self.uniform_run = 0;
        self.steady = false;
        self.output = value;
    }
    fn step(&mut self, dt_s: f64, command: f64) -> Result<f64, ActuatorError> {
        check_step(dt_s, command)?;
        self.step_unchecked(dt_s, command)
    }
    #[inline]
    fn step_unchecked(&mut self, dt_s: f64, command: f64) -> Result<f64, ActuatorError> {
        self.advance(dt_s, command)
    }
    fn output(&self) -> f64 {
        self.output
    }
    fn is_identity(&self) -> bool {
        self.delay_s == 0.0
    }
    fn preserves_smoothness(&self) -> bool {
        // The output kinks where the delayed command starts (t = delay) and is interpolated
        // linearly between the samples.
        self.is_identity()
    }
}
