//! The first-order lag y' = (u − y)/τ and the input holds it is discretised for.
//!
//! # The discretisation
//! Over a step of length h from y₀, with the input reconstructed as a polynomial of the step's
//! normalised time σ = s/h ∈ [0, 1], u(σ) = Σₖ aₖ σᵏ, the lag's exact response is
//!
//! y(h) = e^(−x)·y₀ + Σₖ aₖ·wₖ(x),   x = h/τ,   wₖ(x) = ∫₀¹ x·e^(−x(1−σ))·σᵏ dσ,
//!
//! with w₀ = 1 − e^(−x) and, by parts, wₖ = 1 − (k/x)·wₖ₋₁. That recurrence loses digits when
//! x < k (it divides by x), so below x = 1 the highest moment is summed as a series and the
//! recurrence run downward, wₖ₋₁ = x·(1 − wₖ)/k, which is then the stable direction. The hold
//! decides the polynomial: the commands of the last steps, interpolated at their times
//! (Lagrange), so the step's weights on those commands are cᵢ = Σₖ Lᵢₖ·wₖ with Lᵢₖ the σᵏ
//! coefficient of command i's Lagrange basis polynomial. The homogeneous part is exact, so
//! every hold is stable for any h/τ; and a hold of degree d is exact whenever the input is a
//! polynomial of degree ≤ d over the commands it interpolates.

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
    /// hold): exact for piecewise-linear commands, second-order accurate for smooth ones.
    Linear,
    /// The quadratic through this step's command and the two before it: exact for quadratic
    /// commands, third-order accurate for smooth ones.
    Quadratic,
    /// The cubic through this step's command and the three before it (at their times; steps
    /// may differ in length): exact for cubic commands, fourth-order accurate for smooth ones,
    /// so RK4 keeps its order with lags. The forward model's commands are smooth functions of
    /// time, and with this hold its steps need not resolve the lag's τ (docs/models.md §4).
    /// A command that jumps or kinks is interpolated across the jump, so the output may
    /// overshoot for a step or two: use `zero` for piecewise-constant commands.
    Cubic,
}

impl Hold {
    /// The degree of the interpolating polynomial.
    #[must_use]
    pub const fn degree(self) -> usize {
        match self {
            Self::Zero => 0,
            Self::Linear => 1,
            Self::Quadratic => 2,
            Self::Cubic => 3,
        }
    }
}

/// Most commands a hold interpolates (the cubic's four).
const NODES: usize = 4;
/// Previous commands a lag keeps (the cubic's three).
const HISTORY: usize = NODES - 1;
/// Below this x = h/τ the moments are summed as a series and recurred downward.
const SERIES_BELOW: f64 = 1.0;

/// The moments wₖ(x), k = 0..=NODES (one beyond the highest degree, for their derivatives
/// w'ₖ = wₖ/x − wₖ + wₖ₊₁).
fn moments(x: f64) -> [f64; NODES + 1] {
    let mut w = [0.0; NODES + 1];
    // 1 − e^(−x) = −expm1(−x), accurate for small x.
    w[0] = -(-x).exp_m1();
    if x < SERIES_BELOW {
        // w_N = x·N!·Σₘ (−x)ᵐ/(m + N + 1)!: terms fall by x/(m + N + 2), below 1/(m + 6).
        let mut term = 1.0 / (NODES as f64 + 1.0);
        let mut sum = term;
        let mut m = 0.0;
        while term.abs() > 1e-18 * sum.abs() {
            term *= -x / (m + NODES as f64 + 2.0);
            sum += term;
            m += 1.0;
        }
        w[NODES] = x * sum;
        for k in (2..=NODES).rev() {
            w[k - 1] = x * (1.0 - w[k]) / k as f64;
        }
    } else {
        for k in 1..=NODES {
            w[k] = 1.0 - (k as f64 / x) * w[k - 1];
        }
    }
    w
}

/// The σᵏ coefficients of the Lagrange basis polynomials of `nodes[..m]`: `l[i][k]`.
fn lagrange(nodes: &[f64; NODES], m: usize) -> [[f64; NODES]; NODES] {
    let mut l = [[0.0; NODES]; NODES];
    for (i, li) in l.iter_mut().enumerate().take(m) {
        let mut poly = [0.0; NODES];
        poly[0] = 1.0;
        let mut denominator = 1.0;
        let mut degree = 0;
        for (j, &sj) in nodes.iter().enumerate().take(m) {
            if j == i {
                continue;
            }
            // poly ← poly·(σ − σⱼ)
            for k in (0..=degree + 1).rev() {
                let shifted = if k > 0 { poly[k - 1] } else { 0.0 };
                poly[k] = shifted - sj * poly[k];
            }
            degree += 1;
            denominator *= nodes[i] - sj;
        }
        for (out, p) in li.iter_mut().zip(poly) {
            *out = p / denominator;
        }
    }
    l
}

/// Relative difference within which two step lengths count as the same for [`Weights`]: the
/// forward model's equal steps t_(k+1) − t_k differ from t_f/n by rounding (up to ~k ulps), and
/// weights for a step 1e-12 longer change the output by ~1e-12·dt·|u'|, far below anything
/// the model resolves.
const SAME_STEP: f64 = 1e-12;

#[inline]
fn same_step(a: f64, b: f64) -> bool {
    (a - b).abs() <= SAME_STEP * b
}

/// The step weights of one (step length, previous step lengths, node count): what a step
/// needs, recomputed only when one of them changes (the forward model's steps repeat).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Weights {
    /// The key: step length and the previous two, the node count, and whether the interval
    /// is the whole time since the reset (see [`FirstOrderLag`]'s start-up).
    dt_s: f64,
    lengths: [f64; HISTORY - 1],
    nodes: usize,
    restart: bool,
    /// The interval's length (s): the step's, or the time since the reset.
    length: f64,
    /// Node times σ (1: this step's command, 0: the previous one, then −h₁/h, −(h₁ + h₂)/h).
    sigma: [f64; NODES],
    /// The weights cᵢ = Σₖ Lᵢₖ·wₖ, L the [`lagrange`] coefficients of `sigma`.
    c: [f64; NODES],
    lagrange: [[f64; NODES]; NODES],
    /// e^(−x), the moments wₖ and their x-derivatives.
    decay: f64,
    w: [f64; NODES],
    w_dx: [f64; NODES],
}

impl Weights {
    const EMPTY: Self = Self {
        dt_s: f64::NAN,
        lengths: [f64::NAN; HISTORY - 1],
        nodes: 0,
        restart: false,
        length: f64::NAN,
        sigma: [0.0; NODES],
        c: [0.0; NODES],
        lagrange: [[0.0; NODES]; NODES],
        decay: 1.0,
        w: [0.0; NODES],
        w_dx: [0.0; NODES],
    };

    fn new(
        tau_s: f64,
        dt_s: f64,
        lengths: &[f64; HISTORY - 1],
        nodes: usize,
        restart: bool,
    ) -> Self {
        // The interval and its node times σ ∈ (time − start)/length: this step's command at
        // 1 and the previous at 0, then the older ones at −h₁/h, −(h₁ + h₂)/h; or, for the
        // restart, the reset value at 0 and the commands since at their times, oldest first.
        let mut sigma = [1.0, 0.0, 0.0, 0.0];
        let length = if restart {
            let mut t = 0.0;
            for j in 2..nodes {
                t += lengths[nodes - 1 - j];
                sigma[j] = t;
            }
            let length = t + dt_s;
            for s in &mut sigma[2..nodes] {
                *s /= length;
            }
            length
        } else {
            sigma[2] = -lengths[0] / dt_s;
            sigma[3] = sigma[2] - lengths[1] / dt_s;
            dt_s
        };
        let x = length / tau_s;
        let all = moments(x);
        let mut w = [0.0; NODES];
        let mut w_dx = [0.0; NODES];
        for k in 0..NODES {
            w[k] = all[k];
            w_dx[k] = all[k] / x - all[k] + all[k + 1];
        }
        let lagrange = lagrange(&sigma, nodes);
        let mut c = [0.0; NODES];
        for (ci, li) in c.iter_mut().zip(&lagrange).take(nodes) {
            *ci = li.iter().zip(&w).map(|(l, w)| l * w).sum();
        }
        Self {
            dt_s,
            lengths: *lengths,
            nodes,
            restart,
            length,
            sigma,
            c,
            lagrange,
            decay: 1.0 - w[0],
            w,
            w_dx,
        }
    }

    #[inline]
    fn matches(
        &self,
        dt_s: f64,
        lengths: &[f64; HISTORY - 1],
        nodes: usize,
        restart: bool,
    ) -> bool {
        self.nodes == nodes
            && self.restart == restart
            && same_step(dt_s, self.dt_s)
            && (nodes <= 2 || same_step(lengths[0], self.lengths[0]))
            && (nodes <= 3 || same_step(lengths[1], self.lengths[1]))
    }

    /// One step from `y` with node values `u` (this step's command first). The commands are
    /// taken relative to the step's start u₁ (so a constant command keeps the output exactly
    /// where it is): y + w₀·(u₁ − y) + Σ_{i≠1} cᵢ·(uᵢ − u₁), the zero hold's y + w₀·(u₀ − y).
    /// Weights beyond the node count are 0. The tangent applies it to derivatives.
    #[inline]
    fn apply(&self, y: f64, u: &[f64; NODES]) -> f64 {
        if self.nodes == 1 {
            return y + self.w[0] * (u[0] - y);
        }
        let (c, base) = (&self.c, u[1]);
        y + self.w[0] * (base - y)
            + c[0] * (u[0] - base)
            + c[2] * (u[2] - base)
            + c[3] * (u[3] - base)
    }
}

/// First-order lag y' = (u − y)/τ, discretised exactly for the input its [`Hold`] assumes.
///
/// Zero-order hold (u held over the step): y ← y + g·(u − y), g = 1 − e^(−dt/τ). Linear
/// hold (u ramping from the previous command u₀ to u): y ← y + g·(u₀ − y) + (1 − g·τ/dt)·(u − u₀).
/// Quadratic and cubic holds: the polynomial through the last three or four commands (see the
/// module's docs for the weights). After a reset only the reset value is known before the
/// first command, so the first steps use the lower degrees the history allows (linear, then
/// quadratic); the step that first has the hold's full history then *restarts* from the
/// reset: its output is the lag's exact response since the reset to the polynomial through
/// every command since (the reset value included), so the start-up's lower-degree steps leave
/// no error in the state (only in the two outputs they returned) and a smooth command is
/// followed at the hold's full order from the start. Every hold is stable for any dt and keeps
/// a constant command's steady state exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstOrderLag {
    tau_s: f64,
    hold: Hold,
    output: f64,
    /// The previous commands, newest first (`inputs[0]` is the current step's start), and the
    /// lengths of the steps between them (`lengths[0]` ended at `inputs[0]`).
    inputs: [f64; HISTORY],
    lengths: [f64; HISTORY - 1],
    /// How many commands are known since the reset, the reset value included (1..=NODES).
    known: usize,
    /// The reset value (the output and the command at the reset).
    start: f64,
    /// The last weights for each node count (`weights[nodes − 1]`): steps usually repeat the
    /// same dt, and every simulation starts with the same one, two and three commands known.
    /// And the restart's (see the type's docs).
    weights: [Weights; NODES],
    restart_weights: Weights,
}

impl FirstOrderLag {
    /// Tangent state per direction: the output's derivative, the previous commands' and the
    /// previous step lengths'.
    const TANGENT_LEN: usize = 1 + HISTORY + (HISTORY - 1);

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
            inputs: [0.0; HISTORY],
            lengths: [0.0; HISTORY - 1],
            known: 1,
            start: 0.0,
            weights: [Weights::EMPTY; NODES],
            restart_weights: Weights::EMPTY,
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

    /// The number of commands this step's polynomial goes through.
    #[inline]
    fn node_count(&self) -> usize {
        match self.hold {
            Hold::Zero => 1,
            hold => (hold.degree() + 1).min(self.known + 1),
        }
    }

    /// Whether this step restarts from the reset: the first with the hold's full history.
    #[inline]
    fn restarts(&self) -> bool {
        let degree = self.hold.degree();
        degree >= 2 && self.known == degree
    }

    /// This step's weights (from the cache when the step repeats), its initial value (the
    /// output, or the reset value for a restart) and its node values.
    #[inline]
    fn step_setup(&mut self, dt_s: f64, command: f64) -> (&Weights, f64, [f64; NODES]) {
        let nodes = self.node_count();
        if self.restarts() {
            if !self
                .restart_weights
                .matches(dt_s, &self.lengths, nodes, true)
            {
                self.update_weights_cold(dt_s, nodes, true);
            }
            // The command, the reset value, then the commands since, oldest first.
            let mut u = [command, 0.0, 0.0, 0.0];
            for (j, v) in u.iter_mut().enumerate().take(nodes).skip(1) {
                *v = self.inputs[nodes - 1 - j];
            }
            return (&self.restart_weights, self.start, u);
        }
        let slot = nodes - 1;
        if !self.weights[slot].matches(dt_s, &self.lengths, nodes, false) {
            self.update_weights_cold(dt_s, nodes, false);
        }
        let u = [command, self.inputs[0], self.inputs[1], self.inputs[2]];
        (&self.weights[slot], self.output, u)
    }

    #[cold]
    #[inline(never)]
    fn update_weights_cold(&mut self, dt_s: f64, nodes: usize, restart: bool) {
        let w = Weights::new(self.tau_s, dt_s, &self.lengths, nodes, restart);
        if restart {
            self.restart_weights = w;
        } else {
            self.weights[nodes - 1] = w;
        }
    }

    /// Record `command` and the step's length as the newest history.
    #[inline]
    fn remember(&mut self, dt_s: f64, command: f64) {
        self.inputs = [command, self.inputs[0], self.inputs[1]];
        self.lengths = [dt_s, self.lengths[0]];
        self.known = (self.known + 1).min(NODES);
    }

    /// One exact step for validated inputs (cannot fail).
    #[inline]
    pub(super) fn advance(&mut self, dt_s: f64, command: f64) -> f64 {
        let (weights, y, u) = self.step_setup(dt_s, command);
        self.output = weights.apply(y, &u);
        self.remember(dt_s, command);
        self.output
    }
}

impl Actuator for FirstOrderLag {
    fn tangent_len(&self) -> Option<usize> {
        Some(Self::TANGENT_LEN)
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
        // y = e^(−x)·y₀ + Σₖ aₖ·wₖ(x), a the interpolant's coefficients. Its derivative: the
        // same step applied to the derivatives of y₀ and of the node values, where a node whose
        // time σ moves (the older ones, at σ = −h₁/h, … when the step lengths change unevenly,
        // or the restart's, at their share of the time since the reset) adds −p'(σᵢ)·σ̇ᵢ to its
        // value (moving a node along a fixed polynomial), plus
        // ẋ·∂y/∂x = ẋ·(e^(−x)·(a₀ − y₀) + Σ_{k≥1} aₖ·w'ₖ).
        let tau_s = self.tau_s;
        let restart = self.restarts();
        let (weights, y0, u) = self.step_setup(dt_s, command);
        let n = weights.nodes;
        let mut a = [0.0; NODES];
        for (i, li) in weights.lagrange.iter().enumerate().take(n) {
            for (ak, l) in a.iter_mut().zip(li) {
                *ak += l * u[i];
            }
        }
        let slope = |s: f64| a[1] + s * (2.0 * a[2] + s * 3.0 * a[3]);
        let slopes = weights.sigma.map(slope);
        let dy_dx =
            weights.decay * (a[0] - y0) + (1..NODES).map(|k| a[k] * weights.w_dx[k]).sum::<f64>();
        let length = weights.length;
        for (d, (o, s)) in out_dot
            .iter_mut()
            .zip(state.chunks_exact_mut(Self::TANGENT_LEN))
            .enumerate()
        {
            let (hd, cd) = (dt_dot[d], command_dot[d]);
            // Node values' derivatives (before the motion term), node times' σ̇, the initial
            // value's derivative and the interval's length's.
            let (mut v, mut sigma_dot, y0_dot, length_dot) = if restart {
                // σⱼ = Tⱼ/L, Tⱼ the time from the reset to node j, L = T_last + h; the reset
                // value (node 1, and the initial value) does not move with the parameters.
                let mut v = [cd, 0.0, 0.0, 0.0];
                let mut sigma_dot = [0.0; NODES];
                let mut t_dot = 0.0;
                for j in 2..n {
                    v[j] = s[n - j];
                    t_dot += s[4 + n - 1 - j];
                    sigma_dot[j] = t_dot;
                }
                let length_dot = t_dot + hd;
                for (sd, sigma) in sigma_dot.iter_mut().zip(&weights.sigma).take(n).skip(2) {
                    *sd = (*sd - sigma * length_dot) / length;
                }
                (v, sigma_dot, 0.0, length_dot)
            } else {
                // ṙᵢ = (ḣᵢ − rᵢ·ḣ)/h; σ₂ = −r₁, σ₃ = −r₁ − r₂.
                let r1 = -weights.sigma[2];
                let r2 = weights.sigma[2] - weights.sigma[3];
                let r1_dot = (s[4] - r1 * hd) / dt_s;
                let r2_dot = (s[5] - r2 * hd) / dt_s;
                (
                    [cd, s[1], s[2], s[3]],
                    [0.0, 0.0, -r1_dot, -(r1_dot + r2_dot)],
                    s[0],
                    hd,
                )
            };
            for ((vj, sd), p) in v.iter_mut().zip(&mut sigma_dot).zip(&slopes) {
                *vj -= p * *sd;
            }
            let next = weights.apply(y0_dot, &v) + dy_dx * length_dot / tau_s;
            s[0] = next;
            s[3] = s[2];
            s[2] = s[1];
            s[1] = cd;
            s[5] = s[4];
            s[4] = hd;
            *o = next;
        }
        self.output = weights.apply(y0, &u);
        self.remember(dt_s, command);
        Ok(self.output)
    }
    fn reset(&mut self, value: f64) {
        self.output = value;
        self.start = value;
        self.inputs = [value; HISTORY];
        self.lengths = [0.0; HISTORY - 1];
        self.known = 1;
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
    fn discretisation_order(&self) -> Option<u32> {
        // Exact for polynomial commands up to the hold's degree: the error is that of the
        // command's next Taylor term over a step.
        Some(u32::try_from(self.hold.degree()).map_or(4, |d| d + 1))
    }
    fn time_constant_to_resolve(&self) -> Option<f64> {
        // Exact up to degree 3: the error then depends on the step and the command's smoothness,
        // not on τ (docs/models.md §4).
        match self.hold {
            Hold::Zero | Hold::Linear => Some(self.tau_s),
            Hold::Quadratic | Hold::Cubic => None,
        }
    }
}
