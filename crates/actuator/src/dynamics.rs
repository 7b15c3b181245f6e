//! Actuator dynamics: how one actuator's output follows its command.
//!
//! Every model is a small state machine: [`Actuator::reset`] puts it in steady state at a value,
//! [`Actuator::step`] holds a command over `dt` seconds and returns the output at the end of the
//! interval. Stepping never allocates.

use crate::ActuatorError;

/// One actuator (a wheel's drive speed, or a steering angle): state plus a step rule.
///
/// Implementations must be deterministic: the same reset and the same sequence of steps give
/// the same outputs, bit for bit.
pub trait Actuator: Clone + Send + Sync + std::fmt::Debug {
    /// Put the actuator in steady state with output `value` (delay lines filled with `value`).
    fn reset(&mut self, value: f64);

    /// Hold `command` over `dt_s` seconds; return the output at the end of the interval.
    ///
    /// # Errors
    /// [`ActuatorError::InvalidTimeStep`] for `dt_s` ≤ 0 or not finite,
    /// [`ActuatorError::NonFiniteCommand`] for a NaN or infinite command, and model-specific
    /// errors (e.g. [`ActuatorError::DelayHistoryExhausted`]).
    fn step(&mut self, dt_s: f64, command: f64) -> Result<f64, ActuatorError>;

    /// [`Actuator::step`] for inputs the caller has already validated (`dt_s` finite and > 0,
    /// `command` finite): skips the checks. Composite models call it on their stages. The
    /// default forwards to [`Actuator::step`].
    ///
    /// # Errors
    /// Model-specific errors only (e.g. [`ActuatorError::DelayHistoryExhausted`]).
    #[inline]
    fn step_unchecked(&mut self, dt_s: f64, command: f64) -> Result<f64, ActuatorError> {
        self.step(dt_s, command)
    }

    /// The current output (the value returned by the last step, or the reset value).
    fn output(&self) -> f64;

    /// True when the output always equals the command (no dynamics at all).
    fn is_identity(&self) -> bool;

    /// The shortest time constant of the model's dynamics (s), if it has any: a lag's τ. The
    /// forward simulator keeps its steps a fraction of it, so the actuator's response is
    /// resolved. None by default.
    fn time_constant(&self) -> Option<f64> {
        None
    }

    /// True when the output is a fixed function of the current command (no state that carries
    /// over a step: identity, saturation). The forward model's integrators keep their full order
    /// with memoryless actuators. By default, [`Actuator::is_identity`].
    fn is_memoryless(&self) -> bool {
        self.is_identity()
    }

    /// Tangent (forward-mode derivative) support: the number of scalars of tangent state the
    /// actuator carries per direction (0 for a stateless one), or None when it cannot
    /// propagate derivatives. See [`Actuator::step_tangent`].
    fn tangent_len(&self) -> Option<usize> {
        None
    }

    /// [`Actuator::step_unchecked`] (the same output, bit for bit) that also propagates
    /// derivatives along `command_dot.len()` directions: `dt_dot[d]` and `command_dot[d]` are
    /// the derivatives of the step length and of the command along direction `d`, `state` the
    /// tangent state (`tangent_len() × directions`, direction-major; zero after a reset, which
    /// the caller does by filling it with 0), and the output's derivatives go to `out_dot`.
    /// Where the model is not differentiable (a saturation or rate limit exactly at its bound)
    /// the derivative is one-sided: that of the branch the step takes.
    ///
    /// # Errors
    /// As [`Actuator::step_unchecked`]; [`ActuatorError::TangentsUnsupported`] by default.
    fn step_tangent(
        &mut self,
        dt_s: f64,
        command: f64,
        dt_dot: &[f64],
        command_dot: &[f64],
        state: &mut [f64],
        out_dot: &mut [f64],
    ) -> Result<f64, ActuatorError> {
        let _ = (dt_s, command, dt_dot, command_dot, state, out_dot);
        Err(ActuatorError::TangentsUnsupported)
    }
}

/// Most derivative directions [`Actuator::step_tangent`] propagates at once (the forward
/// model's free parameters).
pub const MAX_DIRECTIONS: usize = 16;

/// The shorter of two optional time constants.
pub(crate) fn shorter(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, None) => a,
        (None, b) => b,
    }
}

#[inline]
fn check_step(dt_s: f64, command: f64) -> Result<(), ActuatorError> {
    // `< ∞` is `is_finite()` for a positive number, in one comparison.
    if !(dt_s > 0.0 && dt_s < f64::INFINITY) {
        return Err(ActuatorError::InvalidTimeStep { dt_s });
    }
    if !command.is_finite() {
        return Err(ActuatorError::NonFiniteCommand {
            quantity: "actuator command",
            value: command,
        });
    }
    Ok(())
}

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
    fn advance(&mut self, dt_s: f64, command: f64) -> f64 {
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
    fn advance(&mut self, dt_s: f64, command: f64) -> Result<f64, ActuatorError> {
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
}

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

    /// The derivatives of [`Actuator::step_unchecked`]'s output and rate from the state
    /// before the step, branch by branch (tangent state: output, rate).
    fn rate_limit_tangent(
        &self,
        dt_s: f64,
        command: f64,
        dt_dot: &[f64],
        command_dot: &[f64],
        state: &mut [f64],
        out_dot: &mut [f64],
    ) {
        let error = command - self.output;
        let raw = error / dt_s;
        let accel = self.max_accel.is_finite();
        // Which bound binds, decided exactly as the step decides it.
        let mut cap = self.max_rate;
        let mut braking = None;
        if accel {
            let a_dt = self.max_accel * dt_s;
            let q = error.abs() / (a_dt * dt_s);
            let p = (((1.0 + 8.0 * q).sqrt() - 1.0) / 2.0).ceil().max(1.0);
            let b = braking_rate(error.abs(), self.max_accel, dt_s);
            if b < cap {
                cap = b;
                braking = Some(p);
            }
        }
        let wanted = raw.clamp(-cap, cap);
        let (lo, hi) = if accel {
            let a_dt = self.max_accel * dt_s;
            (self.rate - a_dt, self.rate + a_dt)
        } else {
            (f64::NEG_INFINITY, f64::INFINITY)
        };
        let rate = wanted.clamp(lo, hi);
        let lands = rate == raw;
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
}

/// The largest rate r ≥ 0 (units/s) from which braking at `accel` in steps of `dt` covers
/// exactly `distance`: with p = ⌈(√(1 + 8·distance/(a·dt²)) − 1)/2⌉ ≥ 1 steps,
/// distance = dt·(p·r − a·dt·p(p − 1)/2).
fn braking_rate(distance: f64, accel: f64, dt: f64) -> f64 {
    let a_dt = accel * dt;
    let q = distance / (a_dt * dt);
    let p = (((1.0 + 8.0 * q).sqrt() - 1.0) / 2.0).ceil().max(1.0);
    distance / (dt * p) + a_dt * (p - 1.0) / 2.0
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
        self.rate_limit_tangent(dt_s, command, dt_dot, command_dot, state, out_dot);
        self.step_unchecked(dt_s, command)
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
        let error = command - self.output;
        let mut cap = self.max_rate;
        if self.max_accel.is_finite() {
            cap = cap.min(braking_rate(error.abs(), self.max_accel, dt_s));
        }
        let wanted = (error / dt_s).clamp(-cap, cap);
        let rate = if self.max_accel.is_finite() {
            let a_dt = self.max_accel * dt_s;
            wanted.clamp(self.rate - a_dt, self.rate + a_dt)
        } else {
            wanted
        };
        self.rate = rate;
        // Land exactly on the command when the step reaches it.
        self.output = if rate == error / dt_s {
            command
        } else {
            self.output + rate * dt_s
        };
        Ok(self.output)
    }
    fn output(&self) -> f64 {
        self.output
    }
    fn is_identity(&self) -> bool {
        self.max_rate == f64::INFINITY && self.max_accel == f64::INFINITY
    }
}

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
    fn advance(&mut self, command: f64) -> f64 {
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
    fn is_memoryless(&self) -> bool {
        self.first.is_memoryless() && self.second.is_memoryless()
    }
}

/// One stage of a [`Dynamics`] pipeline: the built-in models as one type.
// An explicit tag byte: the default layout hides the tag in the delay buffer's capacity, and
// every step tests each stage's kind, which then costs a handful of instructions instead of one.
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
    fn time_constant(&self) -> Option<f64> {
        match self {
            Self::Lag(a) => a.time_constant(),
            _ => None,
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
    fn time_constant(&self) -> Option<f64> {
        self.stages
            .iter()
            .fold(None, |acc, s| shorter(acc, s.time_constant()))
    }
    fn is_memoryless(&self) -> bool {
        self.stages.iter().all(Actuator::is_memoryless)
    }
}
