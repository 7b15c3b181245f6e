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

/// The step weights of one (step length, previous step lengths, node count): what a step
/// needs, recomputed only when one of them changes (the forward model's steps repeat).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Weights {
    /// The key: step length and the previous two (bits), and the node count.
    dt_bits: u64,
    lengths_bits: [u64; HISTORY - 1],
    nodes: usize,
    /// Node times σ (1: this step's command, 0: the previous one, then −h₁/h, −(h₁ + h₂)/h).
    sigma: [f64; NODES],
    /// The weights cᵢ = Σₖ Lᵢₖ·wₖ (L: [`lagrange`] of `sigma`).
    c: [f64; NODES],
    /// e^(−x), the moments wₖ and their x-derivatives.
    decay: f64,
    w: [f64; NODES],
    w_dx: [f64; NODES],
}

impl Weights {
    const EMPTY: Self = Self {
        dt_bits: u64::MAX,
        lengths_bits: [0; HISTORY - 1],
        nodes: 0,
        sigma: [0.0; NODES],
        c: [0.0; NODES],
        decay: 1.0,
        w: [0.0; NODES],
        w_dx: [0.0; NODES],
    };

    fn new(tau_s: f64, dt_s: f64, lengths: &[f64; HISTORY - 1], nodes: usize) -> Self {
        let x = dt_s / tau_s;
        let all = moments(x);
        let mut w = [0.0; NODES];
        let mut w_dx = [0.0; NODES];
        for k in 0..NODES {
            w[k] = all[k];
            w_dx[k] = all[k] / x - all[k] + all[k + 1];
        }
        // The zero hold's only node is this step's command; the others add the previous
        // commands at their (normalised) times.
        let mut sigma = [1.0, 0.0, 0.0, 0.0];
        sigma[2] = -lengths[0] / dt_s;
        sigma[3] = sigma[2] - lengths[1] / dt_s;
        let lagrange = lagrange(&sigma, nodes);
        let mut c = [0.0; NODES];
        for (ci, li) in c.iter_mut().zip(&lagrange).take(nodes) {
            *ci = li.iter().zip(&w).map(|(l, w)| l * w).sum();
        }
        Self {
            dt_bits: dt_s.to_bits(),
            lengths_bits: lengths.map(f64::to_bits),
            nodes,
            sigma,
            c,
            decay: 1.0 - w[0],
            w,
            w_dx,
        }
    }

    #[inline]
    fn matches(&self, dt_s: f64, lengths: &[f64; HISTORY - 1], nodes: usize) -> bool {
        self.dt_bits == dt_s.to_bits()
            && self.nodes == nodes
            && (nodes <= 2 || self.lengths_bits[0] == lengths[0].to_bits())
            && (nodes <= 3 || self.lengths_bits[1] == lengths[1].to_bits())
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
/// quadratic). Every hold is stable for any dt and keeps a constant command's steady state
/// exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstOrderLag {
    tau_s: f64,
    hold: Hold,
    output: f64,
    /// The previous commands, newest first (`inputs[0]` is the current step's start), and the
    /// lengths of the steps between them (`lengths[0]` ended at `inputs[0]`).
    inputs: [f64; HISTORY],
    lengths: [f64; HISTORY - 1],
    /// How many of `inputs` are known since the reset (1..=HISTORY).
    known: usize,
    /// The last step's weights (steps usually repeat the same dt).
    weights: Weights,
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
            weights: Weights::EMPTY,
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

    /// Make `self.weights` this step's.
    #[inline]
    fn update_weights(&mut self, dt_s: f64) {
        let nodes = self.node_count();
        if !self.weights.matches(dt_s, &self.lengths, nodes) {
            self.update_weights_cold(dt_s, nodes);
        }
    }

    #[cold]
    #[inline(never)]
    fn update_weights_cold(&mut self, dt_s: f64, nodes: usize) {
        self.weights = Weights::new(self.tau_s, dt_s, &self.lengths, nodes);
    }

    /// The node values of a step with `command`: the command, then the previous ones.
    #[inline]
    fn nodes(&self, command: f64) -> [f64; NODES] {
        [command, self.inputs[0], self.inputs[1], self.inputs[2]]
    }

    /// Record `command` and the step's length as the newest history.
    #[inline]
    fn remember(&mut self, dt_s: f64, command: f64) {
        self.inputs = [command, self.inputs[0], self.inputs[1]];
        self.lengths = [dt_s, self.lengths[0]];
        self.known = (self.known + 1).min(HISTORY);
    }

    /// One exact step for validated inputs (cannot fail).
    #[inline]
    pub(super) fn advance(&mut self, dt_s: f64, command: f64) -> f64 {
        self.update_weights(dt_s);
        self.output = self.weights.apply(self.output, &self.nodes(command));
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
        // time moves (the older ones, at σ = −h₁/h, … when the step lengths change unevenly)
        // adds −p'(σᵢ)·σ̇ᵢ to its value (moving a node along a fixed polynomial), plus
        // ẋ·∂y/∂x = ẋ·(e^(−x)·(a₀ − y₀) + Σ_{k≥1} aₖ·w'ₖ).
        let y0 = self.output;
        let u = self.nodes(command);
        self.update_weights(dt_s);
        let weights = &self.weights;
        let n = weights.nodes;
        let mut a = [0.0; NODES];
        for (i, li) in lagrange(&weights.sigma, n).iter().enumerate().take(n) {
            for (ak, l) in a.iter_mut().zip(li) {
                *ak += l * u[i];
            }
        }
        let slope = |s: f64| a[1] + s * (2.0 * a[2] + s * 3.0 * a[3]);
        let (slope2, slope3) = (slope(weights.sigma[2]), slope(weights.sigma[3]));
        let dy_dx =
            weights.decay * (a[0] - y0) + (1..NODES).map(|k| a[k] * weights.w_dx[k]).sum::<f64>();
        let r1 = -weights.sigma[2];
        let r2 = weights.sigma[2] - weights.sigma[3];
        for (d, (o, s)) in out_dot
            .iter_mut()
            .zip(state.chunks_exact_mut(Self::TANGENT_LEN))
            .enumerate()
        {
            let (hd, cd) = (dt_dot[d], command_dot[d]);
            // ṙᵢ = (ḣᵢ − rᵢ·ḣ)/h; σ₂ = −r₁, σ₃ = −r₁ − r₂.
            let r1_dot = (s[4] - r1 * hd) / dt_s;
            let r2_dot = (s[5] - r2 * hd) / dt_s;
            let v = [
                cd,
                s[1],
                s[2] + slope2 * r1_dot,
                s[3] + slope3 * (r1_dot + r2_dot),
            ];
            let next = weights.apply(s[0], &v) + dy_dx * hd / self.tau_s;
            s[0] = next;
            s[3] = s[2];
            s[2] = s[1];
            s[1] = cd;
            s[5] = s[4];
            s[4] = hd;
            *o = next;
        }
        self.output = self.weights.apply(y0, &u);
        self.remember(dt_s, command);
        Ok(self.output)
    }
    fn reset(&mut self, value: f64) {
        self.output = value;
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
    fn time_constant_to_resolve(&self) -> Option<f64> {
        // Exact up to degree 3: the error then depends on the step and the command's smoothness,
        // not on τ (docs/models.md §4).
        match self.hold {
            Hold::Zero | Hold::Linear => Some(self.tau_s),
            Hold::Quadratic | Hold::Cubic => None,
        }
    }
}
