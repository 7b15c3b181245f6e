//! The closed-form flat model (flat ground, ideal actuators) and the flat (2D) solve on it.
//!
//! # The model
//! On flat ground with ideal actuators the achieved velocities are the commands,
//! ω(t) = ω0 + p₁ t + … + p_n tⁿ (the paper's cubic: a, b, c) and v(t) a polynomial (the
//! paper's ideal-actuator case: v(t) = v0 + d t with d = (v_f − v0)/t_f), and the kinematics
//! x' = v cos ψ, y' = v sin ψ, ψ' = ω integrate in the start frame to
//!
//! ```text
//! ψ(t) = ω0 t + Σ p_k t^(k+1)/(k+1)          (a polynomial: exact)
//! x(T) + i y(T) = ∫₀ᵀ v(t) e^{iψ(t)} dt       (composite Gauss–Legendre quadrature)
//! ```
//!
//! with ω(T) and v(T) in closed form. There is no time step: the answer is the continuous-time
//! model's, to the quadrature's error.
//!
//! # The quadrature and its error bound
//! [`Quadrature::Adaptive`] (the default, 1e-10 m) splits [0, T] into the fewest equal panels
//! of 16 Gauss–Legendre nodes whose *a-priori* error bound is within the tolerance. For a
//! function f analytic in the Bernstein ellipse E_ρ (foci ±1, semi-axes (ρ ± 1/ρ)/2) with
//! |f| ≤ M there, the n-node Gauss rule on [−1, 1] errs by at most 64 M ρ^(−2n) / (15 (ρ² − 1))
//! (Trefethen, *Approximation Theory and Approximation Practice*, Thm. 19.3). On a panel of
//! centre c and half-width h, f(z) = v(c + hz) e^{iψ(c + hz)} is entire; with the Taylor
//! coefficients of ψ and v at c, |e^{iψ}| = e^{−Im ψ} ≤ exp(|g₁| (ρ − 1/ρ)/2 + Σ_{k≥2} |g_k| a^k)
//! and |v| ≤ Σ |f_k| a^k (a = (ρ + 1/ρ)/2; g_k, f_k the coefficients of z^k). The bound is taken
//! at the best ρ of a small table, summed over the panels (as P × the largest) and compared
//! with the tolerance; it costs no trigonometry. It bounds the position error |Δ(x + iy)|
//! (hence each of |Δx|, |Δy|); the terminal ψ, ω and v are exact polynomials. The derivatives
//! use the same nodes (their integrands carry an extra factor t^k, so their relative error is
//! comparable); the tests check them against central differences.
//!
//! On the 150-goal planar grid the solver's iterates need 1–3 panels (16–48 nodes); a point
//! that would need more than [`PlanarModel::max_panels`] panels (a heading that turns through
//! thousands of radians: a wild line-search trial) is refused with
//! [`PlanarError::TooManyPanels`], which the Newton solver treats as "step too long".
//!
//! # Derivatives (analytic)
//! With the same nodes: ∂(x + iy)/∂p_k = i ∫ v e^{iψ} t^(k+1)/(k+1) dt for the ω coefficients,
//! ∂(x + iy)/∂d_k = ∫ t^k e^{iψ} dt for free speed coefficients, and for the duration by the
//! Leibniz rule, ∂(x + iy)/∂T = v(T) e^{iψ(T)} + ∫ ∂v/∂T e^{iψ} dt, where the integral is
//! −(d/T) ∫ t e^{iψ} dt when d = (v_f − v0)/T is tied to T, and 0 for a free speed polynomial.
//! ∂ψ(T)/∂p_k = T^(k+1)/(k+1), ∂ψ(T)/∂T = ω(T), ∂ω(T)/∂p_k = T^k, ∂ω(T)/∂T = ω'(T).
//!
//! # The flat solve
//! [`FlatModel::ClosedForm`] makes [`Generator::solve_flat`](crate::Generator::solve_flat) (and
//! so the flat stage of `generate`) run Newton on this model with its analytic Jacobian — the
//! same residuals (start frame, yaw wrapped), tolerances, trust limit and line search as the
//! simulated flat model — on roughtraj-newton's fixed-size solver for the paper's 4×4 system
//! and its dense solver otherwise. The returned [`StageSummary`] has the same fields:
//! `simulations` counts model evaluations, `exact_jacobians` the analytic Jacobians.

use std::sync::LazyLock;

use roughtraj_forward::{
    Controls, ForwardError, MAX_DEGREE, MAX_PARAMS, PolynomialControls, SpeedProfile, wrap_angle,
};
use roughtraj_newton::{
    FixedSolver, IterationRecord, JacobianMut, Problem, SolveError, Solver, SolverOptions,
};

use crate::goal::{Component, Goal, TerminalError, Tolerances};
use crate::problem::MAX_CONSTRAINTS;
use crate::{InverseError, IterationSummary, StageSummary};

/// The model the flat (2D) stage solves on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlatModel {
    /// The forward simulator in flat mode (terrain skipped, ideal actuation), with the
    /// integrator and steps of `flat_integrator` / `flat_max_step_m` (by default the 3D
    /// model's, so the 2D miss measures the terrain alone).
    #[default]
    Simulated,
    /// The closed-form model ([`PlanarModel`]): the continuous-time flat motion by Gauss–Legendre
    /// quadrature, exact to 1e-10 m, with an analytic Jacobian. Several times faster and free
    /// of integration error; the flat simulator then only records trajectories.
    ClosedForm,
}

/// How [`PlanarModel`] places its quadrature nodes.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quadrature {
    /// The fewest equal panels of 16 Gauss–Legendre nodes whose a-priori bound on the position
    /// error is at most `tolerance_m` (see the module docs).
    Adaptive {
        /// Bound on the terminal position error, m (> 0).
        tolerance_m: f64,
    },
    /// Exactly this many equal panels (≥ 1) of 16 nodes, whatever the error: a model that is
    /// smooth in the parameters at any step (for finite-difference checks).
    Panels(usize),
}

impl Default for Quadrature {
    fn default() -> Self {
        Self::Adaptive { tolerance_m: 1e-10 }
    }
}

/// Why the closed-form model could not evaluate.
#[derive(Debug, thiserror::Error)]
pub enum PlanarError {
    /// The controls rejected the parameters (non-finite, wrong count, duration not positive).
    #[error("the controls rejected the parameters")]
    Controls(#[from] ForwardError),
    /// The heading turns so fast that even the largest panel count leaves the error bound above
    /// the tolerance.
    #[error(
        "the heading polynomial turns too fast for the closed-form flat model: {panels} panels of 16 Gauss-Legendre nodes still leave an error bound of {bound_m:.1e} m (tolerance {tolerance_m:.1e} m); shorten the duration or the omega coefficients, raise max_panels, or use FlatModel::Simulated"
    )]
    TooManyPanels {
        /// Panels tried.
        panels: usize,
        /// The error bound with that many panels, m.
        bound_m: f64,
        /// The tolerance, m.
        tolerance_m: f64,
    },
    /// The quadrature settings are invalid.
    #[error("invalid closed-form quadrature: {reason}")]
    InvalidQuadrature {
        /// What a valid setting is.
        reason: &'static str,
    },
}

/// Terminal state of the closed-form flat model, in the start frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarEnd {
    /// x along the start heading, m.
    pub x_m: f64,
    /// y to the start's left, m.
    pub y_m: f64,
    /// Heading change ψ(T) − ψ(0), rad, unwrapped.
    pub yaw_rad: f64,
    /// Terminal yaw rate ω(T), rad/s.
    pub omega_rad_s: f64,
    /// Terminal speed v(T), m/s.
    pub v_m_s: f64,
    /// Quadrature panels used (16 nodes each).
    pub panels: usize,
    /// The a-priori bound on the position error |Δ(x + iy)|, m (infinite for
    /// [`Quadrature::Panels`], which does not compute it).
    pub error_bound_m: f64,
}

impl PlanarEnd {
    /// The terminal error against `goal` (achieved − goal; yaw wrapped).
    pub fn error(&self, goal: &Goal) -> TerminalError {
        TerminalError {
            x: self.x_m - goal.x,
            y: self.y_m - goal.y,
            yaw: wrap_angle(self.yaw_rad - goal.yaw),
            omega: self.omega_rad_s - goal.omega,
            v: self.v_m_s - goal.v,
        }
    }
}

/// ∂(x, y, ψ, ω, v)(T)/∂p of the closed-form model, p in the order of
/// [`Controls::params`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarJacobian {
    rows: [[f64; MAX_PARAMS]; 5],
    n: usize,
}

impl Default for PlanarJacobian {
    fn default() -> Self {
        Self {
            rows: [[0.0; MAX_PARAMS]; 5],
            n: 0,
        }
    }
}

impl PlanarJacobian {
    /// ∂(component)/∂p_j for every parameter j.
    pub fn row(&self, c: Component) -> &[f64] {
        &self.rows[component_index(c)][..self.n]
    }

    /// Number of parameters (columns).
    pub fn num_params(&self) -> usize {
        self.n
    }
}

fn component_index(c: Component) -> usize {
    match c {
        Component::X => 0,
        Component::Y => 1,
        Component::Yaw => 2,
        Component::Omega => 3,
        Component::V => 4,
    }
}

/// Positive nodes of the 16-point Gauss–Legendre rule on [−1, 1] (the others are their
/// negatives), and their weights (Abramowitz & Stegun, Table 25.4); the tests check that the
/// rule integrates every polynomial of degree ≤ 31 exactly.
const GL16_NODES: [f64; 8] = [
    0.095_012_509_837_637_44,
    0.281_603_550_779_258_9,
    0.458_016_777_657_227_37,
    0.617_876_244_402_643_8,
    0.755_404_408_355_003,
    0.865_631_202_387_831_8,
    0.944_575_023_073_232_6,
    0.989_400_934_991_649_9,
];
const GL16_WEIGHTS: [f64; 8] = [
    0.189_450_610_455_068_5,
    0.182_603_415_044_923_58,
    0.169_156_519_395_002_54,
    0.149_595_988_816_576_74,
    0.124_628_971_255_533_88,
    0.095_158_511_682_492_79,
    0.062_253_523_938_647_894,
    0.027_152_459_411_754_096,
];
/// Nodes per panel.
const NODES: usize = 16;

/// One entry of the ellipse table: ρ, the semi-axes a = (ρ + 1/ρ)/2 and b = (ρ − 1/ρ)/2, and
/// ln(64 / (15 (ρ² − 1)) · ρ^(−32)), the log of the 16-node bound without M.
#[derive(Debug, Clone, Copy)]
struct Ellipse {
    a: f64,
    b: f64,
    log_factor: f64,
}

static ELLIPSES: LazyLock<[Ellipse; 8]> = LazyLock::new(|| {
    [1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 16.0, 32.0].map(|rho: f64| Ellipse {
        a: 0.5 * (rho + 1.0 / rho),
        b: 0.5 * (rho - 1.0 / rho),
        log_factor: (64.0 / (15.0 * (rho * rho - 1.0))).ln() - 2.0 * NODES as f64 * rho.ln(),
    })
});

/// A polynomial c₀ + c₁ t + … in ascending coefficients (at most MAX_DEGREE + 2 of them).
#[derive(Debug, Clone, Copy)]
struct Poly {
    c: [f64; MAX_DEGREE + 2],
    len: usize,
}

impl Poly {
    #[inline]
    fn eval(&self, t: f64) -> f64 {
        let mut acc = 0.0;
        for &c in self.c[..self.len].iter().rev() {
            acc = acc * t + c;
        }
        acc
    }

    /// The derivative's value at t.
    fn derivative(&self, t: f64) -> f64 {
        let mut acc = 0.0;
        for k in (1..self.len).rev() {
            acc = acc * t + k as f64 * self.c[k];
        }
        acc
    }

    /// The coefficients of p(c + s) in s (a Taylor shift by repeated synthetic division).
    #[inline]
    fn shifted(&self, c: f64) -> Self {
        let mut out = *self;
        let n = self.len;
        for i in 0..n {
            for j in (i..n.saturating_sub(1)).rev() {
                out.c[j] += c * out.c[j + 1];
            }
        }
        out
    }
}

/// The command polynomials of one evaluation.
#[derive(Debug, Clone, Copy)]
struct Commands {
    /// ω(t) = w₀ + w₁ t + …
    omega: Poly,
    /// ψ(t) = ∫ω: coefficients w_k/(k+1) of t^(k+1).
    psi: Poly,
    /// v(t).
    v: Poly,
    /// The duration T, s.
    t_f: f64,
    /// Whether d = (v_f − v0)/T is tied to T (the speed slope is then not a parameter).
    tied: bool,
    /// Free speed coefficients (0 when tied).
    n_speed: usize,
    /// ω coefficients (without ω0).
    n_omega: usize,
}

impl Commands {
    fn of(controls: &PolynomialControls) -> Self {
        let t_f = controls.duration();
        let w = controls.omega_coefficients();
        let mut omega = Poly {
            c: [0.0; MAX_DEGREE + 2],
            len: w.len() + 1,
        };
        omega.c[0] = controls.omega0();
        omega.c[1..=w.len()].copy_from_slice(w);
        let mut psi = Poly {
            c: [0.0; MAX_DEGREE + 2],
            len: w.len() + 2,
        };
        for k in 0..omega.len {
            psi.c[k + 1] = omega.c[k] / (k + 1) as f64;
        }
        let mut v = Poly {
            c: [0.0; MAX_DEGREE + 2],
            len: 1,
        };
        v.c[0] = controls.v0();
        let (tied, n_speed) = match controls.speed_profile() {
            SpeedProfile::TerminalSpeed { v_f } => {
                v.c[1] = (v_f - controls.v0()) / t_f;
                v.len = 2;
                (true, 0)
            }
            SpeedProfile::Polynomial { .. } => {
                let d = controls.speed_coefficients();
                v.c[1..=d.len()].copy_from_slice(d);
                v.len = d.len() + 1;
                (false, d.len())
            }
        };
        Self {
            omega,
            psi,
            v,
            t_f,
            tied,
            n_speed,
            n_omega: w.len(),
        }
    }

    /// ln of the 16-node error bound on the panel of centre `c`, half-width `h`, without the
    /// ln(h·|v|) part: returns (the best over the ellipse table of ln factor + max|Im ψ| + the
    /// relative growth of |v|, |v(c)|).
    #[inline]
    fn panel_log_bound(&self, c: f64, h: f64) -> (f64, f64) {
        // ψ(c + hz) − ψ(c) = Σ g_k z^k with g_k = e_{k−1} hᵏ / k, e the shifted ω.
        let e = self.omega.shifted(c);
        let mut g = [0.0; MAX_DEGREE + 2];
        let mut hk = h;
        for (k, (gk, ek)) in g.iter_mut().zip(&e.c[..e.len]).enumerate() {
            *gk = (ek * hk / (k + 1) as f64).abs();
            hk *= h;
        }
        let f = self.v.shifted(c);
        let v0 = f.c[0].abs();
        let mut fv = [0.0; MAX_DEGREE + 2];
        let mut hk = h;
        for (fk, c) in fv.iter_mut().zip(&f.c[..f.len]).skip(1) {
            *fk = (c * hk).abs();
            hk *= h;
        }
        let mut best = f64::INFINITY;
        for el in ELLIPSES.iter() {
            // max |Im ψ| on E_ρ: |Im z| ≤ b, |Im z^k| ≤ |z|^k ≤ aᵏ
            let mut im = g[0] * el.b;
            let mut ak = el.a;
            for gk in &g[1..e.len] {
                ak *= el.a;
                im += gk * ak;
            }
            // ln |v| ≤ ln|v(c)| + Σ |f_k| hᵏ aᵏ / |v(c)|  (ln(1 + x) ≤ x); v(c) = 0: below.
            let mut grow = 0.0;
            let mut ak = 1.0;
            for fk in &fv[1..f.len] {
                ak *= el.a;
                grow += fk * ak;
            }
            // ln(|v(c)| + grow) − ln|v(c)| ≤ grow/|v(c)|; the exact log when that is large
            let growth = if v0 > 0.0 && grow <= v0 {
                grow / v0
            } else if v0 > 0.0 {
                (1.0 + grow / v0).ln()
            } else {
                // |v(c)| = 0: |v| ≤ grow, reported against a reference speed of 1
                grow.max(f64::MIN_POSITIVE).ln()
            };
            // the table is in increasing ρ and the log bound is convex in ρ (−32 ln ρ against
            // convex powers of a, b; only the rare log branches of `growth` are not): stop once
            // it rises — any ρ gives a valid bound, this only picks a good one
            let log_bound = el.log_factor + im + growth;
            if log_bound > best {
                break;
            }
            best = log_bound;
        }
        (best, if v0 > 0.0 { v0 } else { 1.0 })
    }

    /// The bound on the position error with `panels` equal panels, m: the sum of the panels'
    /// bounds h·|v(c)|·exp(L), bounded by P·h·max|v(c)|·exp(max L) (one exp, no logs).
    fn error_bound(&self, panels: usize) -> f64 {
        let h = 0.5 * self.t_f / panels as f64;
        let mut worst_log = f64::NEG_INFINITY;
        let mut v_max: f64 = 0.0;
        for j in 0..panels {
            let c = (2 * j + 1) as f64 * h;
            let (log_bound, v) = self.panel_log_bound(c, h);
            worst_log = worst_log.max(log_bound);
            v_max = v_max.max(v);
        }
        panels as f64 * h * v_max * worst_log.exp()
    }
}

/// The moments one pass over the nodes accumulates: Σ w v e^{iψ} t^k (k = 0 and the ω
/// coefficients' powers 2…n+1) and Σ w e^{iψ} t^k (k = 1…, for the speed coefficients and the
/// tied slope).
#[derive(Debug, Clone, Copy)]
struct Moments {
    /// Σ w v cos ψ t^k, Σ w v sin ψ t^k.
    vc: [f64; MAX_DEGREE + 3],
    vs: [f64; MAX_DEGREE + 3],
    /// Σ w cos ψ t^k, Σ w sin ψ t^k.
    c: [f64; MAX_DEGREE + 2],
    s: [f64; MAX_DEGREE + 2],
}

/// The closed-form flat model: flat ground, ideal actuators, continuous time. See the module
/// docs.
///
/// ```
/// use roughtraj_forward::PolynomialControls;
/// use roughtraj_inverse::planar::PlanarModel;
/// // A constant turn at 0.25 rad/s and 1 m/s for 2π s: a quarter of a circle of radius 4 m.
/// let turn = PolynomialControls::cubic_to_speed(1.0, 0.25, 1.0, [0.0; 3], 2.0 * std::f64::consts::PI)
///     .unwrap();
/// let end = PlanarModel::default().terminal(&turn).unwrap();
/// assert!((end.x_m - 4.0).abs() < 1e-12 && (end.y_m - 4.0).abs() < 1e-12);
/// assert!((end.yaw_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
/// assert!(end.error_bound_m <= 1e-10);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarModel {
    quadrature: Quadrature,
    max_panels: usize,
}

impl Default for PlanarModel {
    fn default() -> Self {
        Self {
            quadrature: Quadrature::default(),
            max_panels: 256,
        }
    }
}

impl PlanarModel {
    /// A model with the given quadrature and at most `max_panels` panels (≥ 1).
    ///
    /// # Errors
    /// [`PlanarError::InvalidQuadrature`] for a tolerance that is not positive or a panel count
    /// of 0.
    pub fn new(quadrature: Quadrature, max_panels: usize) -> Result<Self, PlanarError> {
        match quadrature {
            Quadrature::Adaptive { tolerance_m }
                if !(tolerance_m.is_finite() && tolerance_m > 0.0) =>
            {
                return Err(PlanarError::InvalidQuadrature {
                    reason: "the tolerance must be a positive number of metres",
                });
            }
            Quadrature::Panels(0) => {
                return Err(PlanarError::InvalidQuadrature {
                    reason: "at least one panel",
                });
            }
            _ => {}
        }
        if max_panels == 0 {
            return Err(PlanarError::InvalidQuadrature {
                reason: "max_panels must be at least 1",
            });
        }
        Ok(Self {
            quadrature,
            max_panels,
        })
    }

    /// The quadrature settings.
    pub fn quadrature(&self) -> Quadrature {
        self.quadrature
    }

    /// The largest number of panels an adaptive evaluation may use.
    pub fn max_panels(&self) -> usize {
        self.max_panels
    }

    /// The terminal state of `controls`.
    ///
    /// # Errors
    /// [`PlanarError::TooManyPanels`] when the adaptive quadrature cannot meet its tolerance.
    pub fn terminal(&self, controls: &PolynomialControls) -> Result<PlanarEnd, PlanarError> {
        let commands = Commands::of(controls);
        let panels = self.panels_for(&commands)?;
        Ok(self.integrate::<false>(&commands, panels.0, panels.1, None))
    }

    /// The terminal state of `controls` and its Jacobian with respect to the parameters.
    ///
    /// # Errors
    /// As [`PlanarModel::terminal`].
    pub fn terminal_with_jacobian(
        &self,
        controls: &PolynomialControls,
        jacobian: &mut PlanarJacobian,
    ) -> Result<PlanarEnd, PlanarError> {
        let commands = Commands::of(controls);
        let panels = self.panels_for(&commands)?;
        Ok(self.integrate::<true>(&commands, panels.0, panels.1, Some(jacobian)))
    }

    /// The panel count and its error bound.
    fn panels_for(&self, commands: &Commands) -> Result<(usize, f64), PlanarError> {
        let tolerance_m = match self.quadrature {
            Quadrature::Panels(p) => return Ok((p, f64::INFINITY)),
            Quadrature::Adaptive { tolerance_m } => tolerance_m,
        };
        let mut panels = 1;
        loop {
            let bound = commands.error_bound(panels);
            if bound <= tolerance_m {
                return Ok((panels, bound));
            }
            if panels >= self.max_panels {
                return Err(PlanarError::TooManyPanels {
                    panels,
                    bound_m: bound,
                    tolerance_m,
                });
            }
            // one at a time while few, then ~25% more each time
            panels = (if panels < 8 {
                panels + 1
            } else {
                panels + panels / 4
            })
            .min(self.max_panels);
        }
    }

    fn integrate<const JAC: bool>(
        &self,
        k: &Commands,
        panels: usize,
        error_bound_m: f64,
        jacobian: Option<&mut PlanarJacobian>,
    ) -> PlanarEnd {
        let t_f = k.t_f;
        let h = 0.5 * t_f / panels as f64;
        // highest powers needed: t^(n_omega+1) with v, t^max(n_speed, 1) without
        let n_vpow = k.n_omega + 2;
        let n_pow = k.n_speed.max(1) + 1;
        let mut m = Moments {
            vc: [0.0; MAX_DEGREE + 3],
            vs: [0.0; MAX_DEGREE + 3],
            c: [0.0; MAX_DEGREE + 2],
            s: [0.0; MAX_DEGREE + 2],
        };
        let (mut sum_c, mut sum_s) = (0.0, 0.0);
        for j in 0..panels {
            let centre = (2 * j + 1) as f64 * h;
            for (x, w) in GL16_NODES.iter().zip(GL16_WEIGHTS) {
                for t in [centre - h * x, centre + h * x] {
                    let (s, c) = roughtraj_fastmath::sin_cos(k.psi.eval(t));
                    let v = k.v.eval(t);
                    let (wc, ws) = (w * v * c, w * v * s);
                    sum_c += wc;
                    sum_s += ws;
                    if JAC {
                        // Σ w v e^{iψ} t^k for k ≥ 2, Σ w e^{iψ} t^k for k ≥ 1
                        let (mut pc, mut ps) = (w * c * t, w * s * t);
                        m.c[1] += pc;
                        m.s[1] += ps;
                        for kk in 2..n_pow {
                            pc *= t;
                            ps *= t;
                            m.c[kk] += pc;
                            m.s[kk] += ps;
                        }
                        let t2 = t * t;
                        let (mut qc, mut qs) = (wc * t2, ws * t2);
                        m.vc[2] += qc;
                        m.vs[2] += qs;
                        for kk in 3..n_vpow {
                            qc *= t;
                            qs *= t;
                            m.vc[kk] += qc;
                            m.vs[kk] += qs;
                        }
                    }
                }
            }
        }
        let x = h * sum_c;
        let y = h * sum_s;
        let yaw = k.psi.eval(t_f);
        let omega = k.omega.eval(t_f);
        let v_end = if k.tied {
            // v0 + (v_f − v0)/T · T
            k.v.c[0] + k.v.c[1] * t_f
        } else {
            k.v.eval(t_f)
        };
        if JAC && let Some(jac) = jacobian {
            let n = k.n_omega + k.n_speed + 1;
            jac.n = n;
            for row in jac.rows.iter_mut() {
                row[..n].fill(0.0);
            }
            // ω coefficients p_i (t^(i+1) in ω, t^(i+2)/(i+2) in ψ)
            let mut tp = t_f; // T^(i+1)
            for i in 0..k.n_omega {
                let kk = i + 2;
                let scale = h / kk as f64;
                jac.rows[0][i] = -scale * m.vs[kk];
                jac.rows[1][i] = scale * m.vc[kk];
                jac.rows[2][i] = tp * t_f / kk as f64;
                jac.rows[3][i] = tp;
                tp *= t_f;
            }
            // free speed coefficients d_i (t^(i+1) in v)
            let mut tp = t_f;
            for i in 0..k.n_speed {
                let col = k.n_omega + i;
                jac.rows[0][col] = h * m.c[i + 1];
                jac.rows[1][col] = h * m.s[i + 1];
                jac.rows[4][col] = tp;
                tp *= t_f;
            }
            // the duration (Leibniz)
            let col = n - 1;
            let (s_end, c_end) = roughtraj_fastmath::sin_cos(yaw);
            let (mut dx, mut dy) = (v_end * c_end, v_end * s_end);
            if k.tied {
                let slope = k.v.c[1] / t_f; // d/T
                dx -= slope * h * m.c[1];
                dy -= slope * h * m.s[1];
            } else {
                jac.rows[4][col] = k.v.derivative(t_f);
            }
            jac.rows[0][col] = dx;
            jac.rows[1][col] = dy;
            jac.rows[2][col] = omega;
            jac.rows[3][col] = k.omega.derivative(t_f);
        }
        PlanarEnd {
            x_m: x,
            y_m: y,
            yaw_rad: yaw,
            omega_rad_s: omega,
            v_m_s: v_end,
            panels,
            error_bound_m,
        }
    }
}

/// The flat solve on the closed-form model: residuals, analytic Jacobian, t_f kept positive.
struct ClosedFormProblem<'a> {
    model: PlanarModel,
    controls: PolynomialControls,
    goal: &'a Goal,
    components: [Component; MAX_CONSTRAINTS],
    m: usize,
    min_duration: f64,
    jacobian: PlanarJacobian,
    last_p: [f64; MAX_PARAMS],
    last: Option<PlanarEnd>,
    evaluations: usize,
    jacobians: usize,
}

impl ClosedFormProblem<'_> {
    fn evaluate(&mut self, p: &[f64]) -> Result<PlanarEnd, PlanarError> {
        self.last = None;
        self.controls.set_params(p)?;
        self.evaluations += 1;
        let end = self
            .model
            .terminal_with_jacobian(&self.controls, &mut self.jacobian)?;
        self.last_p[..p.len()].copy_from_slice(p);
        self.last = Some(end);
        Ok(end)
    }
}

impl Problem for ClosedFormProblem<'_> {
    type Error = PlanarError;

    fn num_params(&self) -> usize {
        self.controls.params().len()
    }

    fn num_residuals(&self) -> usize {
        self.m
    }

    fn residuals(&mut self, p: &[f64], r: &mut [f64]) -> Result<(), PlanarError> {
        let end = self.evaluate(p)?;
        let e = end.error(self.goal);
        for (ri, c) in r.iter_mut().zip(&self.components[..self.m]) {
            *ri = e.of(*c);
        }
        Ok(())
    }

    fn jacobian(&mut self, p: &[f64], mut jacobian: JacobianMut<'_>) -> Result<bool, PlanarError> {
        if self.last.is_none() || self.last_p[..p.len()] != *p {
            self.evaluate(p)?;
        }
        self.jacobians += 1;
        for (i, c) in self.components[..self.m].iter().enumerate() {
            for (j, d) in self.jacobian.row(*c).iter().enumerate() {
                jacobian.set(i, j, *d);
            }
        }
        Ok(true)
    }

    fn project(&self, p: &mut [f64]) {
        if let Some(last) = p.last_mut()
            && (last.is_nan() || *last < self.min_duration)
        {
            *last = self.min_duration;
        }
    }
}

/// The flat stage on the closed-form model: Newton from `controls` (the closed-form guess) to
/// the goal over `components` within `tolerances`, with the simulated flat stage's trust limit
/// (t_f changes by at most 50% per step), line search and duration floor.
pub(crate) fn solve_flat_stage(
    goal: &Goal,
    components: &[Component],
    tolerances: &Tolerances,
    controls: PolynomialControls,
    max_iterations: usize,
) -> Result<StageSummary, InverseError> {
    let n = controls.params().len();
    let m = components.len().min(MAX_CONSTRAINTS);
    let mut options = SolverOptions::new(components.iter().map(|c| tolerances.of(*c)).collect());
    options.max_iterations = max_iterations;
    options.record_history = false;
    let t0 = controls.duration();
    let mut max_step = vec![f64::INFINITY; n];
    max_step[n - 1] = 0.5 * t0.max(0.1);
    options.max_step = Some(max_step);
    let mut c = [Component::X; MAX_CONSTRAINTS];
    c[..m].copy_from_slice(&components[..m]);
    let mut problem = ClosedFormProblem {
        model: PlanarModel::default(),
        controls,
        goal,
        components: c,
        m,
        min_duration: 1e-3 * t0.max(1e-3),
        jacobian: PlanarJacobian::default(),
        last_p: [f64::NAN; MAX_PARAMS],
        last: None,
        evaluations: 0,
        jacobians: 0,
    };
    let xy = IterationSummary::position_indices(components);
    let mut history: Vec<IterationSummary> = Vec::with_capacity(8);
    let observer = |r: &IterationRecord<'_>| history.push(IterationSummary::of(r, xy));
    let solver_error = |e: roughtraj_newton::OptionsError| InverseError::FlatModelSolver {
        source: Box::new(e.into()),
    };
    let mut p = [0.0; MAX_PARAMS];
    p[..n].copy_from_slice(controls.params());
    let report = if (n, m) == (4, 4) {
        let mut solver = FixedSolver::<4, 4>::new(&options).map_err(solver_error)?;
        let mut p4 = [p[0], p[1], p[2], p[3]];
        let report = solver.solve_observed(&mut problem, &mut p4, observer);
        p[..4].copy_from_slice(&p4);
        report
    } else {
        let mut solver = Solver::new(n, m, options).map_err(solver_error)?;
        let mut observer = observer;
        solver.solve_observed(&mut problem, &mut p[..n], &mut observer)
    };
    let report = match report {
        Ok(r) => r,
        Err(SolveError::InitialEvaluation(source)) => {
            return Err(InverseError::FlatModel { source });
        }
        Err(e) => {
            return Err(InverseError::FlatModelSolver {
                source: Box::new(e),
            });
        }
    };
    // The terminal state at the returned point: the last evaluation's when it was there.
    let p = &p[..n];
    let end = match problem.last {
        Some(end) if problem.last_p[..n] == *p => end,
        _ => problem
            .evaluate(p)
            .map_err(|source| InverseError::FlatModel { source })?,
    };
    let mut controls = problem.controls;
    controls
        .set_params(p)
        .map_err(|source| InverseError::FlatModel {
            source: PlanarError::Controls(source),
        })?;
    Ok(StageSummary {
        termination: report.termination,
        iterations: report.iterations,
        simulations: problem.evaluations,
        exact_jacobians: problem.jacobians,
        approximate_jacobians: 0,
        surrogate_simulations: 0,
        error: end.error(goal),
        controls,
        history,
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
    use super::*;

    /// ∫_{−1}^{1} x^k dx by the 16-node rule.
    fn rule(k: i32) -> f64 {
        GL16_NODES
            .iter()
            .zip(GL16_WEIGHTS)
            .map(|(x, w)| w * (x.powi(k) + (-x).powi(k)))
            .sum()
    }

    #[test]
    fn the_16_node_rule_integrates_every_polynomial_of_degree_31_exactly() {
        for k in 0..=31 {
            let exact = if k % 2 == 0 {
                2.0 / (k + 1) as f64
            } else {
                0.0
            };
            assert!(
                (rule(k) - exact).abs() < 2e-16,
                "x^{k}: {} vs {exact}",
                rule(k)
            );
        }
        // and not degree 32 (so the table is the 16-node rule, not a longer one)
        assert!((rule(32) - 2.0 / 33.0).abs() > 1e-12);
    }

    #[test]
    fn a_taylor_shift_reproduces_the_polynomial() {
        let p = Poly {
            c: [0.3, -1.0, 0.25, 0.125, 0.0, 0.0, 0.0, 0.0, 0.0],
            len: 4,
        };
        let q = p.shifted(2.5);
        for s in [-1.0, 0.0, 0.7, 3.0] {
            assert!((q.eval(s) - p.eval(2.5 + s)).abs() < 1e-12);
        }
    }

    #[test]
    fn the_error_bound_holds_and_shrinks_with_more_panels() {
        let controls =
            PolynomialControls::cubic_to_speed(1.0, 0.1, 0.5, [0.05, -0.01, 0.0004], 20.0).unwrap();
        let k = Commands::of(&controls);
        let reference = PlanarModel::new(Quadrature::Panels(64), 64)
            .unwrap()
            .terminal(&controls)
            .unwrap();
        let mut previous = f64::INFINITY;
        for panels in 1..=6 {
            let bound = k.error_bound(panels);
            let end = PlanarModel::new(Quadrature::Panels(panels), 64)
                .unwrap()
                .terminal(&controls)
                .unwrap();
            let err = (end.x_m - reference.x_m).hypot(end.y_m - reference.y_m);
            assert!(
                err <= bound.max(1e-13),
                "{panels} panels: error {err:e} > bound {bound:e}"
            );
            assert!(bound < previous);
            previous = bound;
        }
    }
}
