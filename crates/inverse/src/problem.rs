//! The trajectory-generation problem as a nonlinear system for roughtraj-newton:
//! residuals r(p) = terminal state(p) − goal over the constrained components, Jacobian by
//! finite differences of the forward model (paper eq. 4) with the step count held fixed, or by
//! Broyden's rank-one updates between them.

use roughtraj_actuator::ActuationModel;
use roughtraj_forward::{
    Controls, ForwardError, MAX_PARAMS, PolynomialControls, ReplayPoint, Simulator, StartState,
    TerminalJacobian, VehicleState,
};
use roughtraj_newton::{JacobianMut, Problem};

use crate::JacobianStrategy;
use roughtraj_suspension::Suspension;
use roughtraj_terrain::Terrain;

use crate::goal::{Component, Goal, TerminalError};

/// Largest number of constrained components.
pub(crate) const MAX_CONSTRAINTS: usize = 5;

/// A dense m×n Jacobian, column-major and packed (entry (i, j) at `j * m + i`).
pub(crate) type JacobianBuffer = [f64; MAX_CONSTRAINTS * MAX_PARAMS];

/// Broyden's updates are used only while they make progress: the largest scaled residual must
/// shrink at least by this factor per accepted step (an exact Jacobian costs n + 1 simulations, an approximate one 1, so slow progress is still cheaper), else the next Jacobian is exact.
const BROYDEN_CONTRACTION: f64 = 0.8;

/// The last Jacobian handed to the solver, where it was taken, and the residuals there.
#[derive(Debug, Clone, Copy)]
struct Approximation {
    jacobian: JacobianBuffer,
    p: [f64; MAX_PARAMS],
    r: [f64; MAX_CONSTRAINTS],
}

/// Where the problem's Jacobians come from ([`JacobianStrategy`]), with each source's state.
// One value per solve, updated in place: the variants' sizes do not matter (boxing them would
// allocate per Newton iteration instead).
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy)]
enum JacobianSource {
    /// Forward differences of the full model every time.
    FiniteDifference,
    /// Forward differences at the first call, then Broyden's rank-one updates from each
    /// accepted step; exact again when progress stalls or a step fails. The last Jacobian
    /// handed out, where, and the residuals there.
    Broyden { last: Option<Approximation> },
    /// Forward differences of the linearised-attitude model at p: the attitudes the full
    /// simulation at p recorded, replayed step by step (no settles) and corrected to first
    /// order for the displaced path (`ReplayPoint`). Exact when progress stalls, a step
    /// fails, or no recording at p is at hand (the 3D solve records every residual evaluation,
    /// so in practice only the first two apply). The residuals where it last handed one out.
    Surrogate {
        last_r: Option<[f64; MAX_CONSTRAINTS]>,
    },
    /// Exact derivatives of the full model by tangent propagation: every residual evaluation
    /// runs the tangent simulation, so the Jacobian at an accepted point costs nothing more.
    /// The exact Jacobian of the last residual evaluation, and where.
    Sensitivity {
        last: Option<([f64; MAX_PARAMS], TerminalJacobian)>,
    },
}

/// A residual evaluation whose result is already known (the drive of the flat solution).
#[derive(Debug, Clone)]
pub(crate) struct KnownEvaluation {
    pub p: [f64; MAX_PARAMS],
    pub steps: usize,
    pub state: VehicleState,
    /// The pose, attitude and attitude rates of every sample of that evaluation (for the
    /// linearised-attitude surrogate).
    pub attitudes: Vec<ReplayPoint>,
    /// Its exact Jacobian, if the evaluation computed one (the sensitivity strategy).
    pub jacobian: Option<TerminalJacobian>,
}

pub(crate) struct TrajectoryProblem<'a, S: Suspension, A: ActuationModel, T: Terrain + ?Sized> {
    pub sim: &'a mut Simulator<S, A>,
    pub terrain: &'a T,
    pub start: &'a StartState,
    pub goal: &'a Goal,
    pub components: [Component; MAX_CONSTRAINTS],
    pub n_components: usize,
    pub controls: PolynomialControls,
    pub fd_effect: f64,
    pub min_duration: f64,
    /// How Jacobians are obtained.
    source: JacobianSource,
    /// Tolerances of the components, for the progress test.
    tolerances: [f64; MAX_CONSTRAINTS],
    /// The result of the first residual evaluation, if known beforehand.
    known: Option<KnownEvaluation>,
    exact_next: bool,
    approximate_out: bool,
    steps: usize,
    last_p: [f64; MAX_PARAMS],
    last_r: [f64; MAX_CONSTRAINTS],
    last_state: Option<VehicleState>,
    /// Record the samples of every residual evaluation (not of finite-difference probes).
    record: bool,
    recorded: Vec<VehicleState>,
    recorded_p: Option<[f64; MAX_PARAMS]>,
    /// The attitudes of the last full-model residual evaluation, and where it was.
    attitudes: Vec<ReplayPoint>,
    attitudes_p: Option<[f64; MAX_PARAMS]>,
    /// Simulations run the linearised-attitude model (while the surrogate is differentiated).
    replaying: bool,
    /// Forward simulations run.
    pub evaluations: usize,
    /// Jacobians by finite differences of the full model.
    pub exact_jacobians: usize,
    /// Jacobians by a Broyden update or the surrogate strategy.
    pub approximate_jacobians: usize,
    /// Simulations of the surrogate model (linearised-attitude or flat-terrain).
    pub surrogate_evaluations: usize,
}

impl<'a, S: Suspension, A: ActuationModel, T: Terrain + ?Sized> TrajectoryProblem<'a, S, A, T> {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        sim: &'a mut Simulator<S, A>,
        terrain: &'a T,
        start: &'a StartState,
        goal: &'a Goal,
        components: &[Component],
        tolerances: &[f64],
        controls: PolynomialControls,
        fd_effect: f64,
        min_duration: f64,
    ) -> Self {
        let mut c = [Component::X; MAX_CONSTRAINTS];
        let n_components = components.len().min(MAX_CONSTRAINTS);
        c[..n_components].copy_from_slice(&components[..n_components]);
        let mut tol = [1.0; MAX_CONSTRAINTS];
        for (t, v) in tol.iter_mut().zip(tolerances) {
            *t = *v;
        }
        Self {
            sim,
            terrain,
            start,
            goal,
            components: c,
            n_components,
            controls,
            fd_effect,
            min_duration,
            source: JacobianSource::FiniteDifference,
            tolerances: tol,
            known: None,
            exact_next: false,
            approximate_out: false,
            steps: 0,
            last_p: [f64::NAN; MAX_PARAMS],
            last_r: [0.0; MAX_CONSTRAINTS],
            last_state: None,
            record: false,
            recorded: Vec::new(),
            recorded_p: None,
            attitudes: Vec::new(),
            attitudes_p: None,
            replaying: false,
            evaluations: 0,
            exact_jacobians: 0,
            approximate_jacobians: 0,
            surrogate_evaluations: 0,
        }
    }

    /// Obtain Jacobians by `strategy` (see [`JacobianSource`]).
    pub fn with_jacobian(mut self, strategy: JacobianStrategy) -> Self {
        self.source = match strategy {
            JacobianStrategy::FiniteDifference => JacobianSource::FiniteDifference,
            JacobianStrategy::Broyden => JacobianSource::Broyden { last: None },
            JacobianStrategy::Surrogate => JacobianSource::Surrogate { last_r: None },
            JacobianStrategy::Sensitivity => JacobianSource::Sensitivity { last: None },
        };
        self
    }

    /// The exact Jacobian the last residual evaluation computed (sensitivity source only).
    fn set_sensitivity(&mut self, value: Option<([f64; MAX_PARAMS], TerminalJacobian)>) {
        if let JacobianSource::Sensitivity { last } = &mut self.source {
            *last = value;
        }
    }

    /// The first residual evaluation at `known.p` takes `known.state` instead of simulating.
    pub fn with_known(mut self, known: Option<KnownEvaluation>) -> Self {
        self.known = known;
        self
    }

    /// Record the samples of every residual evaluation.
    pub fn recording(mut self) -> Self {
        self.record = true;
        self
    }

    /// The recorded samples if the last residual evaluation was at `p`.
    pub fn take_recorded(&mut self, p: &[f64]) -> Option<Vec<VehicleState>> {
        let at = self.recorded_p?;
        (at.get(..p.len()) == Some(p)).then(|| std::mem::take(&mut self.recorded))
    }

    /// The parameters of the last residual evaluation.
    pub fn last_params(&self) -> Option<&[f64]> {
        let n = self.controls.params().len();
        self.last_state.map(|_| &self.last_p[..n])
    }

    /// The terminal state of the last residual evaluation.
    pub fn last_state(&self) -> Option<&VehicleState> {
        self.last_state.as_ref()
    }

    fn evaluate(
        &mut self,
        p: &[f64],
        steps: Option<usize>,
        r: &mut [f64],
        record: bool,
    ) -> Result<(usize, VehicleState), ForwardError> {
        self.controls.set_params(p)?;
        let n = match steps {
            Some(n) => n,
            None => self.sim.step_count(self.terrain, &self.controls)?,
        };
        // Only a residual evaluation (steps: None) may take the known result.
        let known = match steps {
            None => self
                .known
                .take()
                .filter(|k| k.steps == n && k.p.get(..p.len()) == Some(p)),
            Some(_) => None,
        };
        let mut at = [f64::NAN; MAX_PARAMS];
        at[..p.len()].copy_from_slice(p);
        let state = match known {
            Some(k) => {
                self.set_sensitivity(k.jacobian.map(|j| (at, j)));
                self.attitudes = k.attitudes;
                self.attitudes_p = (!self.attitudes.is_empty()).then_some(at);
                k.state
            }
            None if self.replaying => {
                self.evaluations += 1;
                self.sim.simulate_terminal_replaying_linear(
                    self.start,
                    &self.controls,
                    Some(n),
                    &self.attitudes,
                )?
            }
            None => {
                self.evaluations += 1;
                // A residual evaluation with the sensitivity source simulates with tangents, so
                // the Jacobian at this point (if the solver accepts it) is already known.
                let tangents =
                    matches!(self.source, JacobianSource::Sensitivity { .. }) && steps.is_none();
                if tangents {
                    self.set_sensitivity(None);
                }
                if record {
                    self.recorded_p = None;
                    self.attitudes_p = None;
                    self.recorded.clear();
                    self.attitudes.clear();
                }
                let (buffer, attitudes) = (&mut self.recorded, &mut self.attitudes);
                let mut recording = |s: &VehicleState| {
                    buffer.push(*s);
                    attitudes.push(ReplayPoint::of(s));
                };
                let mut ignoring = |_: &VehicleState| {};
                let sink: &mut dyn FnMut(&VehicleState) = if record {
                    &mut recording
                } else {
                    &mut ignoring
                };
                let (state, jacobian) = if tangents {
                    let j = self.sim.simulate_with_jacobian(
                        self.terrain,
                        self.start,
                        &self.controls,
                        Some(n),
                        sink,
                    )?;
                    (j.state, Some(j))
                } else {
                    let state = self.sim.simulate_with(
                        self.terrain,
                        self.start,
                        &self.controls,
                        Some(n),
                        sink,
                    )?;
                    (state, None)
                };
                if let Some(j) = jacobian {
                    self.set_sensitivity(Some((at, j)));
                }
                if record {
                    self.recorded_p = Some(at);
                    self.attitudes_p = Some(at);
                }
                state
            }
        };
        let error = TerminalError::between(&state, self.start.pose, self.goal);
        for (ri, c) in r.iter_mut().zip(&self.components[..self.n_components]) {
            *ri = error.of(*c);
        }
        Ok((n, state))
    }

    fn fd_step(&self, p: &[f64], j: usize) -> f64 {
        let t = self.controls.duration().max(1e-3);
        let omega_degree = self.controls.omega_degree();
        let n = p.len();
        if j + 1 == n {
            let v = self.controls.command(t).v.abs().max(0.1);
            return self.fd_effect / v;
        }
        let power = if j < omega_degree {
            j + 1
        } else {
            j - omega_degree + 1
        } as i32;
        // ∫₀ᵀ h t^k dt = h T^{k+1}/(k+1)
        self.fd_effect * (power + 1) as f64 / t.powi(power + 1)
    }

    /// Forward differences at `p` (the last evaluated point, residuals in `last_r`) into the
    /// column-major m×n `out`; the step count is held at the last evaluation's.
    fn finite_difference(
        &mut self,
        p: &[f64],
        out: &mut [f64],
        m: usize,
    ) -> Result<(), ForwardError> {
        let base = self.last_r;
        let steps = self.steps;
        let mut probe = [0.0; MAX_PARAMS];
        let probe = &mut probe[..p.len()];
        let mut r = [0.0; MAX_CONSTRAINTS];
        for j in 0..p.len() {
            let h = self.fd_step(p, j);
            probe.copy_from_slice(p);
            probe[j] += h;
            // forward difference; if the probe leaves the map, try the other side
            let result = match self.evaluate(probe, Some(steps), &mut r[..m], false) {
                Ok(_) => Ok(h),
                Err(first) => {
                    probe[j] = p[j] - h;
                    match self.evaluate(probe, Some(steps), &mut r[..m], false) {
                        Ok(_) => Ok(-h),
                        Err(_) => Err(first),
                    }
                }
            };
            let h = result?;
            for i in 0..m {
                if let Some(x) = out.get_mut(j * m + i) {
                    *x = (r[i] - base[i]) / h;
                }
            }
        }
        // restore the controls to the evaluated point
        self.controls.set_params(p)?;
        Ok(())
    }

    fn scaled_size(&self, r: &[f64]) -> f64 {
        r.iter()
            .zip(&self.tolerances)
            .fold(0.0, |acc, (r, t)| acc.max(r.abs() / t))
    }

    /// Broyden's update (see [`secant_update`]) of `b`, taken at `from`, to the point `p` with
    /// the change `y` of the function it estimates the Jacobian of; the parameters are scaled by
    /// their inverse finite-difference steps (equal terminal effect), so the update is not
    /// dominated by the high-order coefficients' units.
    fn secant_update(
        &self,
        b: &JacobianBuffer,
        from: &[f64; MAX_PARAMS],
        p: &[f64],
        y: &[f64],
        m: usize,
    ) -> Option<JacobianBuffer> {
        let n = p.len();
        let mut s = [0.0; MAX_PARAMS];
        let mut scale = [0.0; MAX_PARAMS];
        for j in 0..n {
            s[j] = p[j] - from[j];
            scale[j] = 1.0 / self.fd_step(p, j);
        }
        secant_update(b, &s[..n], y, &scale[..n], m)
    }

    /// Whether the last accepted step shrank the scaled residual enough to keep trusting an
    /// approximate Jacobian (true when there is no previous point).
    fn progressing(&self, previous_r: Option<&[f64; MAX_CONSTRAINTS]>) -> bool {
        let m = self.n_components;
        previous_r.is_none_or(|prev| {
            self.scaled_size(&self.last_r[..m])
                <= BROYDEN_CONTRACTION * self.scaled_size(&prev[..m])
        })
    }

    /// The linearised-attitude surrogate's forward-difference Jacobian at `p` (the last evaluated
    /// point), with the step count of the last evaluation; None when the attitudes recorded
    /// there are not at hand.
    fn surrogate_at(
        &mut self,
        p: &[f64],
        m: usize,
    ) -> Result<Option<JacobianBuffer>, ForwardError> {
        if !self
            .attitudes_p
            .is_some_and(|a| a.get(..p.len()) == Some(p))
        {
            return Ok(None);
        }
        self.replaying = true;
        let saved = (self.last_r, self.evaluations);
        let result = (|| {
            // The replay's own residuals at p are the base of its differences (for Euler steps
            // they equal the full model's; for RK4 and midpoint nearly).
            let mut r_replay = [0.0; MAX_CONSTRAINTS];
            self.evaluate(p, Some(self.steps), &mut r_replay[..m], false)?;
            self.last_r = r_replay;
            let mut jacobian = [0.0; MAX_CONSTRAINTS * MAX_PARAMS];
            self.finite_difference(p, &mut jacobian[..m * p.len()], m)?;
            Ok(Some(jacobian))
        })();
        // Surrogate simulations are counted apart from the full model's.
        self.surrogate_evaluations += self.evaluations - saved.1;
        (self.last_r, self.evaluations) = saved;
        self.replaying = false;
        self.controls.set_params(p)?;
        result
    }

    /// The exact Jacobian at `p` (the last evaluated point) from the tangent simulation of
    /// that evaluation, or from a new one (with its step count) when it is not at hand (the
    /// first point's result may have been known beforehand).
    fn sensitivity_jacobian(
        &mut self,
        p: &[f64],
        m: usize,
    ) -> Result<JacobianBuffer, ForwardError> {
        self.exact_jacobians += 1;
        let cached = match self.source {
            JacobianSource::Sensitivity { last } => last
                .filter(|(at, _)| at.get(..p.len()) == Some(p))
                .map(|(_, j)| j),
            _ => None,
        };
        let jacobian = match cached {
            Some(j) => j,
            None => {
                self.controls.set_params(p)?;
                self.evaluations += 1;
                self.sim.simulate_terminal_jacobian(
                    self.terrain,
                    self.start,
                    &self.controls,
                    Some(self.steps),
                )?
            }
        };
        // The residuals in the start's frame: x_rel = c·Δx + s·Δy, y_rel = −s·Δx + c·Δy.
        let (s, c) = self.start.pose.yaw.sin_cos();
        let mut b = [0.0; MAX_CONSTRAINTS * MAX_PARAMS];
        for j in 0..p.len() {
            let (dx, dy) = (jacobian.x[j], jacobian.y[j]);
            for (i, component) in self.components[..m].iter().enumerate() {
                b[j * m + i] = match component {
                    Component::X => c * dx + s * dy,
                    Component::Y => -s * dx + c * dy,
                    Component::Yaw => jacobian.yaw[j],
                    Component::Omega => jacobian.omega[j],
                    Component::V => jacobian.v[j],
                };
            }
        }
        Ok(b)
    }

    fn exact(&mut self, p: &[f64], m: usize) -> Result<JacobianBuffer, ForwardError> {
        self.exact_jacobians += 1;
        let mut b = [0.0; MAX_CONSTRAINTS * MAX_PARAMS];
        self.finite_difference(p, &mut b[..m * p.len()], m)?;
        Ok(b)
    }

    /// The surrogate strategy's Jacobian at `p` (see [`JacobianSource::Surrogate`]) and whether it is
    /// approximate.
    fn surrogate_jacobian(
        &mut self,
        p: &[f64],
        m: usize,
        force_exact: bool,
    ) -> Result<(JacobianBuffer, bool), ForwardError> {
        let previous = match self.source {
            JacobianSource::Surrogate { last_r } => last_r,
            _ => None,
        };
        let trusted = !force_exact && self.progressing(previous.as_ref());
        let surrogate = if trusted {
            self.surrogate_at(p, m)?
        } else {
            None
        };
        if let JacobianSource::Surrogate { last_r } = &mut self.source {
            *last_r = Some(self.last_r);
        }
        match surrogate {
            Some(j) => Ok((j, true)),
            None => Ok((self.exact(p, m)?, false)),
        }
    }
}

/// Broyden's ("good") update of the m×n column-major matrix `b` for the step `s` (n) and the
/// change `y` (m) of the function whose Jacobian it estimates: B ← B + (y − B s)(D²s)ᵀ/(sᵀD²s)
/// with D = diag(`scale`). The result satisfies the secant condition B s = y and is the
/// smallest such change of B in the D⁻¹-scaled Frobenius norm (it leaves B v unchanged for
/// every v with vᵀD²s = 0). None when the scaled step is zero or the result is not finite.
pub(crate) fn secant_update(
    b: &JacobianBuffer,
    s: &[f64],
    y: &[f64],
    scale: &[f64],
    m: usize,
) -> Option<JacobianBuffer> {
    let n = s.len();
    let mut ds = [0.0; MAX_PARAMS];
    let mut denominator = 0.0;
    for ((d, s), k) in ds.iter_mut().zip(s).zip(scale) {
        *d = k * k * s;
        denominator += s * *d;
    }
    if !(denominator.is_finite() && denominator > 0.0) {
        return None;
    }
    let mut updated = *b;
    for (i, yi) in y.iter().enumerate().take(m) {
        let predicted: f64 = (0..n).map(|j| b[j * m + i] * s[j]).sum();
        let miss = yi - predicted;
        for j in 0..n {
            updated[j * m + i] += miss * ds[j] / denominator;
        }
    }
    updated[..m * n]
        .iter()
        .all(|x| x.is_finite())
        .then_some(updated)
}

impl<S: Suspension, A: ActuationModel, T: Terrain + ?Sized> Problem
    for TrajectoryProblem<'_, S, A, T>
{
    type Error = ForwardError;

    fn num_params(&self) -> usize {
        self.controls.params().len()
    }

    fn num_residuals(&self) -> usize {
        self.n_components
    }

    fn residuals(&mut self, p: &[f64], r: &mut [f64]) -> Result<(), ForwardError> {
        let (n, state) = self.evaluate(p, None, r, self.record)?;
        self.steps = n;
        self.last_p[..p.len()].copy_from_slice(p);
        self.last_r[..r.len()].copy_from_slice(r);
        self.last_state = Some(state);
        Ok(())
    }

    fn jacobian(&mut self, p: &[f64], mut jacobian: JacobianMut<'_>) -> Result<bool, ForwardError> {
        let m = self.n_components;
        let n = p.len();
        let force_exact = std::mem::take(&mut self.exact_next);
        let (buffer, approximate) = match self.source {
            JacobianSource::FiniteDifference => (self.exact(p, m)?, false),
            JacobianSource::Sensitivity { .. } => (self.sensitivity_jacobian(p, m)?, false),
            JacobianSource::Surrogate { .. } => self.surrogate_jacobian(p, m, force_exact)?,
            JacobianSource::Broyden { last: previous } => {
                let approximate = if force_exact {
                    None
                } else {
                    match &previous {
                        Some(prev) if self.progressing(Some(&prev.r)) => {
                            let mut y = [0.0; MAX_CONSTRAINTS];
                            for ((y, r), r0) in y.iter_mut().zip(&self.last_r).zip(&prev.r) {
                                *y = r - r0;
                            }
                            self.secant_update(&prev.jacobian, &prev.p, p, &y[..m], m)
                        }
                        _ => None,
                    }
                };
                let result = match approximate {
                    Some(b) => (b, true),
                    None => (self.exact(p, m)?, false),
                };
                let mut at = [0.0; MAX_PARAMS];
                at[..n].copy_from_slice(p);
                self.source = JacobianSource::Broyden {
                    last: Some(Approximation {
                        jacobian: result.0,
                        p: at,
                        r: self.last_r,
                    }),
                };
                result
            }
        };
        if approximate {
            self.approximate_jacobians += 1;
        }
        self.approximate_out = approximate;
        jacobian.as_mut_slice().copy_from_slice(&buffer[..m * n]);
        Ok(true)
    }

    fn refresh_jacobian(&mut self) -> bool {
        if self.approximate_out {
            self.approximate_out = false;
            self.exact_next = true;
            true
        } else {
            false
        }
    }

    fn project(&self, p: &mut [f64]) {
        if let Some(last) = p.last_mut()
            && (last.is_nan() || *last < self.min_duration)
        {
            *last = self.min_duration;
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
    use super::*;

    fn apply(b: &JacobianBuffer, v: &[f64], m: usize) -> Vec<f64> {
        (0..m)
            .map(|i| v.iter().enumerate().map(|(j, x)| b[j * m + i] * x).sum())
            .collect()
    }

    #[test]
    fn the_secant_update_meets_the_secant_condition_and_changes_nothing_else() {
        let (m, n) = (3, 4);
        let mut b = [0.0; MAX_CONSTRAINTS * MAX_PARAMS];
        for (k, x) in b[..m * n].iter_mut().enumerate() {
            *x = (k as f64 * 0.7).sin() + 0.1 * k as f64;
        }
        let s = [0.3, -0.2, 0.05, 1.5];
        let y = [1.0, -0.5, 0.25];
        let scale = [1.0, 10.0, 100.0, 0.5];
        let u = secant_update(&b, &s, &y, &scale, m).unwrap();
        for (got, want) in apply(&u, &s, m).iter().zip(y) {
            assert!((got - want).abs() < 1e-12, "B s = {got}, y = {want}");
        }
        // v with vᵀD²s = 0: B v unchanged.
        let v = [
            scale[1] * scale[1] * s[1],
            -scale[0] * scale[0] * s[0],
            0.0,
            0.0,
        ];
        for (a, c) in apply(&u, &v, m).iter().zip(apply(&b, &v, m)) {
            assert!((a - c).abs() < 1e-12);
        }
        // A zero step has no update.
        assert!(secant_update(&b, &[0.0; 4], &y, &scale, m).is_none());
    }

    #[test]
    fn the_update_is_exact_for_a_linear_function_along_the_step() {
        // J_true = B + rank-one error along D²s: one update recovers it exactly.
        let (m, n) = (2, 2);
        let mut b = [0.0; MAX_CONSTRAINTS * MAX_PARAMS];
        b[..4].copy_from_slice(&[1.0, 0.0, 0.0, 1.0]);
        let truth = [1.5, 0.2, 0.0, 1.0]; // column-major: error only in column 0
        let s = [0.01, 0.0];
        let y = [truth[0] * s[0], truth[1] * s[0]];
        let u = secant_update(&b, &s, &y, &[1.0, 1.0], m).unwrap();
        for (a, t) in u[..m * n].iter().zip(truth) {
            assert!((a - t).abs() < 1e-12, "{:?}", &u[..4]);
        }
    }
}
