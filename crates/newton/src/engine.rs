//! The Newton iteration shared by the dense ([`Solver`](crate::Solver)) and fixed-size
//! ([`FixedSolver`](crate::FixedSolver)) paths: termination tests, finite differences, trust
//! limit, line search / damping, best-iterate tracking. The linear algebra of one step is a
//! [`Kernel`].

// Index loops mirror the matrix formulas (several arrays indexed together).
#![allow(clippy::needless_range_loop)]

use crate::error::SolveError;
use crate::options::{Damping, FdScheme, Scalars};
use crate::problem::{JacobianMut, Problem};
use crate::report::{IterationRecord, Report, Termination};

/// The weighted Jacobian is numerically rank deficient.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Singular;

/// Linear algebra of one step.
pub(crate) trait Kernel {
    /// Solve for x (n entries) given the column-major m×n matrix `a`:
    /// m = n, λ = 0: a x = b; m > n, λ = 0: min ‖a x − b‖; m < n, λ = 0: min ‖x‖ s.t. a x = b;
    /// λ > 0: min ‖a x − b‖² + λ ‖diag(d) x‖².
    fn solve(
        &mut self,
        a: &[f64],
        b: &[f64],
        lambda: f64,
        d: &[f64],
        rank_tolerance: f64,
        x: &mut [f64],
    ) -> Result<(), Singular>;
}

/// Per-index settings (validated).
pub(crate) struct Vectors<'a> {
    pub tolerances: &'a [f64],
    pub weights: &'a [f64],
    pub lower: &'a [f64],
    pub upper: &'a [f64],
    pub max_step: &'a [f64],
    /// Absolute FD steps; 0 → relative.
    pub fd_abs: &'a [f64],
}

/// Working storage (n = parameters, m = residuals).
pub(crate) struct Buffers<'a> {
    pub p_trial: &'a mut [f64],   // n
    pub best_p: &'a mut [f64],    // n
    pub r: &'a mut [f64],         // m
    pub r_trial: &'a mut [f64],   // m
    pub best_r: &'a mut [f64],    // m
    pub jac: &'a mut [f64],       // m·n
    pub jw: &'a mut [f64],        // m·n
    pub rw: &'a mut [f64],        // m
    pub step: &'a mut [f64],      // n
    pub grad: &'a mut [f64],      // n
    pub col_scale: &'a mut [f64], // n
    pub fd_a: &'a mut [f64],      // m
    pub fd_b: &'a mut [f64],      // m
}

#[derive(Debug, Default, Clone, Copy)]
struct Counts {
    residual: usize,
    failed: usize,
    jacobian: usize,
}

/// ½ Σ (w_i r_i)².
pub(crate) fn merit(r: &[f64], w: &[f64]) -> f64 {
    0.5 * r.iter().zip(w).map(|(r, w)| (r * w) * (r * w)).sum::<f64>()
}

/// max_i |r_i| / tol_i.
pub(crate) fn max_scaled(r: &[f64], tol: &[f64]) -> f64 {
    r.iter()
        .zip(tol)
        .map(|(r, t)| r.abs() / t)
        .fold(0.0, f64::max)
}

fn converged(r: &[f64], tol: &[f64]) -> bool {
    r.iter().zip(tol).all(|(r, t)| r.abs() <= *t)
}

fn all_finite(x: &[f64]) -> bool {
    x.iter().all(|x| x.is_finite())
}

fn clamp_into(x: &mut [f64], lower: &[f64], upper: &[f64]) {
    for ((x, lo), hi) in x.iter_mut().zip(lower).zip(upper) {
        *x = x.max(*lo).min(*hi);
    }
}

/// Result of one probe evaluation.
enum Probe<E> {
    Finite,
    NonFinite,
    Failed(E),
}

fn evaluate<P: Problem + ?Sized>(
    problem: &mut P,
    x: &[f64],
    out: &mut [f64],
    counts: &mut Counts,
) -> Probe<P::Error> {
    counts.residual += 1;
    match problem.residuals(x, out) {
        Ok(()) if all_finite(out) => Probe::Finite,
        Ok(()) => Probe::NonFinite,
        Err(e) => {
            counts.failed += 1;
            Probe::Failed(e)
        }
    }
}

/// Run a solve from `p` (overwritten with the best iterate). Validation of sizes and options is
/// the caller's job; here p.len() = n and every buffer has its documented size.
pub(crate) fn run<P, K, O>(
    problem: &mut P,
    s: &Scalars,
    v: &Vectors<'_>,
    b: &mut Buffers<'_>,
    kernel: &mut K,
    p: &mut [f64],
    observer: &mut O,
) -> Result<Report, SolveError<P::Error>>
where
    P: Problem + ?Sized,
    K: Kernel,
    O: FnMut(&IterationRecord<'_>),
{
    if let Some(index) = p.iter().position(|x| !x.is_finite()) {
        return Err(SolveError::NonFiniteInitialPoint {
            index,
            value: p[index],
        });
    }
    clamp_into(p, v.lower, v.upper);
    problem.project(p);
    let mut counts = Counts {
        residual: 1,
        ..Counts::default()
    };
    if let Err(e) = problem.residuals(p, b.r) {
        return Err(SolveError::InitialEvaluation(e));
    }
    b.best_p.copy_from_slice(p);
    b.best_r.copy_from_slice(b.r);
    let mut best_merit = merit(b.r, v.weights);
    let outcome = iterate(
        problem,
        s,
        v,
        b,
        kernel,
        p,
        observer,
        &mut counts,
        &mut best_merit,
    );
    // Hand back the best iterate whatever happened.
    p.copy_from_slice(b.best_p);
    b.r.copy_from_slice(b.best_r);
    let (termination, iterations) = outcome?;
    Ok(Report {
        termination,
        iterations,
        residual_evaluations: counts.residual,
        failed_evaluations: counts.failed,
        jacobian_evaluations: counts.jacobian,
        merit: best_merit,
        max_scaled_residual: max_scaled(b.r, v.tolerances),
    })
}

#[allow(clippy::too_many_arguments)]
fn iterate<P, K, O>(
    problem: &mut P,
    s: &Scalars,
    v: &Vectors<'_>,
    b: &mut Buffers<'_>,
    kernel: &mut K,
    p: &mut [f64],
    observer: &mut O,
    counts: &mut Counts,
    best_merit: &mut f64,
) -> Result<(Termination, usize), SolveError<P::Error>>
where
    P: Problem + ?Sized,
    K: Kernel,
    O: FnMut(&IterationRecord<'_>),
{
    let n = p.len();
    let m = b.r.len();
    if !all_finite(b.r) {
        *best_merit = f64::NAN;
        return Ok((Termination::NonFiniteResidual, 0));
    }
    let mut phi = *best_merit;
    let phi0 = phi;
    let (mut lambda, lm) = match s.damping {
        Damping::None => (0.0, None),
        Damping::LevenbergMarquardt {
            initial,
            increase,
            decrease,
        } => (initial, Some((increase, decrease))),
    };
    // Lean square path: a square undamped system with gradient_tolerance = 0 needs neither the
    // column norms nor the cosine test (LocalMinimum reduces to "gradient exactly zero"), and
    // the LU kernel ignores the column scaling.
    let lean = m == n && lm.is_none() && s.gradient_tolerance == 0.0;
    let mut iteration = 0;
    let mut step_fraction = 0.0;
    let mut used_lambda = 0.0;
    // Set when the problem replaced an approximate Jacobian after a failed step: the iteration
    // is retried at the same point, without reporting it again.
    let mut retry = false;
    // A failed step ends the solve with `$termination`, unless the problem can replace an
    // approximate Jacobian with an exact one: then r(p) is re-evaluated (the problem may cache
    // state from it for `jacobian`) and the iteration is retried.
    macro_rules! fail {
        ($outer:lifetime, $termination:expr) => {{
            if problem.refresh_jacobian() {
                match evaluate(problem, p, b.r, counts) {
                    Probe::Finite => {
                        // The same point; its merit again, in case r(p) is not bit-reproducible.
                        phi = merit(b.r, v.weights);
                        retry = true;
                        continue $outer;
                    }
                    _ => return Ok(($termination, iteration)),
                }
            }
            return Ok(($termination, iteration));
        }};
    }
    'outer: loop {
        if std::mem::take(&mut retry) {
            // Same point, same residuals: straight to the new Jacobian.
        } else {
            observer(&IterationRecord {
                iteration,
                params: p,
                residuals: b.r,
                merit: phi,
                max_scaled_residual: max_scaled(b.r, v.tolerances),
                step_fraction,
                damping: used_lambda,
                residual_evaluations: counts.residual,
            });
            let is_converged = converged(b.r, v.tolerances);
            if phi < *best_merit || is_converged {
                b.best_p.copy_from_slice(p);
                b.best_r.copy_from_slice(b.r);
                *best_merit = phi;
            }
            if is_converged {
                return Ok((Termination::Converged, iteration));
            }
            if iteration >= s.max_iterations {
                return Ok((Termination::IterationLimit, iteration));
            }
        }

        // Jacobian at p (r(p) is already in b.r).
        counts.jacobian += 1;
        let analytic = match JacobianMut::new(b.jac, m) {
            Some(j) => problem
                .jacobian(p, j)
                .map_err(|source| SolveError::Jacobian {
                    iteration,
                    param: None,
                    source,
                })?,
            None => false,
        };
        if !analytic {
            finite_difference(problem, s, v, b, p, counts, iteration)?;
        }
        // Weighted system (the Jacobian's finite check folded into the weighting pass).
        let mut jac_finite = true;
        for (i, (rw, (r, w))) in b.rw.iter_mut().zip(b.r.iter().zip(v.weights)).enumerate() {
            *rw = r * w;
            for j in 0..n {
                let x = b.jac[j * m + i];
                jac_finite &= x.is_finite();
                b.jw[j * m + i] = x * w;
            }
        }
        if !jac_finite {
            fail!('outer, Termination::NonFiniteJacobian);
        }
        if lean {
            // Gradient of the merit (the line search needs it); no column norms.
            let mut stationary = true;
            for j in 0..n {
                let col = &b.jw[j * m..(j + 1) * m];
                let g: f64 = col.iter().zip(b.rw.iter()).map(|(a, r)| a * r).sum();
                b.grad[j] = g;
                stationary &= g == 0.0;
            }
            if stationary {
                fail!('outer, Termination::LocalMinimum);
            }
        } else {
            // Gradient of the merit, column norms, cosine test, column scaling floor.
            let rnorm = b.rw.iter().map(|x| x * x).sum::<f64>().sqrt();
            let mut max_col = 0.0_f64;
            let mut cosine = 0.0_f64;
            for j in 0..n {
                let col = &b.jw[j * m..(j + 1) * m];
                let g: f64 = col.iter().zip(b.rw.iter()).map(|(a, r)| a * r).sum();
                let c = col.iter().map(|x| x * x).sum::<f64>().sqrt();
                b.grad[j] = g;
                b.col_scale[j] = c;
                max_col = max_col.max(c);
                if c > 0.0 && rnorm > 0.0 {
                    cosine = cosine.max(g.abs() / (c * rnorm));
                }
            }
            if cosine <= s.gradient_tolerance {
                fail!('outer, Termination::LocalMinimum);
            }
            let floor = if max_col > 0.0 { 1e-8 * max_col } else { 1.0 };
            for d in b.col_scale.iter_mut() {
                *d = d.max(floor);
            }
        }

        // Step and line search.
        if compute_step(kernel, s, v, b, lambda).is_err() {
            fail!('outer, Termination::SingularJacobian);
        }
        let mut slope = dot(b.grad, b.step);
        let mut alpha = 1.0;
        let mut attempts = 0;
        loop {
            for j in 0..n {
                b.p_trial[j] = p[j] + alpha * b.step[j];
            }
            clamp_into(b.p_trial, v.lower, v.upper);
            problem.project(b.p_trial);
            let negligible = b
                .p_trial
                .iter()
                .zip(p.iter())
                .all(|(t, x)| (t - x).abs() <= s.step_tolerance * (1.0 + x.abs()));
            if negligible {
                fail!('outer, Termination::Stalled);
            }
            let probe = evaluate(problem, b.p_trial, b.r_trial, counts);
            let mut trial_merit = f64::NAN;
            let accept = match probe {
                Probe::Finite => {
                    trial_merit = merit(b.r_trial, v.weights);
                    if s.line_search.max_backtracks == 0 {
                        true
                    } else {
                        // Armijo on the displacement actually taken (bounds/projection may
                        // have bent the step).
                        let mut taken = 0.0;
                        for j in 0..n {
                            taken += b.grad[j] * (b.p_trial[j] - p[j]);
                        }
                        trial_merit <= phi + s.line_search.sufficient_decrease * taken.min(0.0)
                    }
                }
                Probe::NonFinite | Probe::Failed(_) => false,
            };
            if accept {
                p.copy_from_slice(b.p_trial);
                b.r.copy_from_slice(b.r_trial);
                phi = trial_merit;
                iteration += 1;
                step_fraction = alpha;
                used_lambda = lambda;
                if let Some((_, decrease)) = lm {
                    lambda = (lambda * decrease).max(1e-15);
                }
                break;
            }
            if s.line_search.max_backtracks == 0 {
                fail!('outer, match probe {
                    Probe::NonFinite => Termination::NonFiniteResidual,
                    _ => Termination::Stalled,
                });
            }
            attempts += 1;
            if attempts > s.line_search.max_backtracks {
                fail!('outer, Termination::Stalled);
            }
            if let Some((increase, _)) = lm {
                lambda *= increase;
                if compute_step(kernel, s, v, b, lambda).is_err() {
                    fail!('outer, Termination::SingularJacobian);
                }
                slope = dot(b.grad, b.step);
            } else {
                let shrink = s.line_search.shrink;
                let mut next = shrink * alpha;
                if trial_merit.is_finite() && slope < 0.0 {
                    // Minimiser of the quadratic through φ(0), φ'(0) and φ(α).
                    let curvature = trial_merit - phi - slope * alpha;
                    if curvature > 0.0 {
                        next = (-slope * alpha * alpha / (2.0 * curvature))
                            .clamp(0.1 * alpha, shrink * alpha);
                    }
                }
                alpha = next;
            }
        }
        if phi > s.divergence_factor * phi0 && phi0 > 0.0 {
            return Ok((Termination::Diverging, iteration));
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}

/// Δp = −(solution of WJ Δ ≈ W r), then the trust limit.
fn compute_step<K: Kernel>(
    kernel: &mut K,
    s: &Scalars,
    v: &Vectors<'_>,
    b: &mut Buffers<'_>,
    lambda: f64,
) -> Result<(), Singular> {
    kernel.solve(b.jw, b.rw, lambda, b.col_scale, s.rank_tolerance, b.step)?;
    if !all_finite(b.step) {
        return Err(Singular);
    }
    let mut scale = 1.0_f64;
    for (x, limit) in b.step.iter().zip(v.max_step) {
        if x.abs() > *limit {
            scale = scale.min(limit / x.abs());
        }
    }
    for x in b.step.iter_mut() {
        *x *= -scale;
    }
    Ok(())
}

/// Fill b.jac by finite differences around p (r(p) in b.r).
fn finite_difference<P: Problem + ?Sized>(
    problem: &mut P,
    s: &Scalars,
    v: &Vectors<'_>,
    b: &mut Buffers<'_>,
    p: &[f64],
    counts: &mut Counts,
    iteration: usize,
) -> Result<(), SolveError<P::Error>> {
    let m = b.r.len();
    for j in 0..p.len() {
        let h = if v.fd_abs[j] > 0.0 {
            v.fd_abs[j]
        } else {
            s.fd_relative * p[j].abs().max(1.0)
        };
        b.p_trial.copy_from_slice(p);
        // Probe x_j + h into `out`; returns the exact step taken.
        let mut probe = |h: f64, out: &mut [f64], trial: &mut [f64], counts: &mut Counts| {
            trial[j] = p[j] + h;
            let taken = trial[j] - p[j];
            let res = evaluate(problem, trial, out, counts);
            trial[j] = p[j];
            (taken, res)
        };
        let col = &mut b.jac[j * m..(j + 1) * m];
        match s.fd_scheme {
            FdScheme::Forward => {
                let first = if p[j] + h <= v.upper[j] { h } else { -h };
                let (t1, res1) = probe(first, b.fd_a, b.p_trial, counts);
                let (taken, res) = match res1 {
                    Probe::Finite => (t1, res1),
                    _ => {
                        let (t2, res2) = probe(-first, b.fd_a, b.p_trial, counts);
                        match (res2, res1) {
                            (Probe::Finite, _) => (t2, Probe::Finite),
                            (Probe::Failed(e), _) | (_, Probe::Failed(e)) => {
                                return Err(SolveError::Jacobian {
                                    iteration,
                                    param: Some(j),
                                    source: e,
                                });
                            }
                            _ => (t2, Probe::NonFinite),
                        }
                    }
                };
                for i in 0..m {
                    col[i] = match res {
                        Probe::Finite => (b.fd_a[i] - b.r[i]) / taken,
                        _ => f64::NAN,
                    };
                }
            }
            FdScheme::Central => {
                let (tp, rp) = probe(h, b.fd_a, b.p_trial, counts);
                let (tm, rm) = probe(-h, b.fd_b, b.p_trial, counts);
                match (rp, rm) {
                    (Probe::Finite, Probe::Finite) => {
                        for i in 0..m {
                            col[i] = (b.fd_a[i] - b.fd_b[i]) / (tp - tm);
                        }
                    }
                    (Probe::Finite, _) => {
                        for i in 0..m {
                            col[i] = (b.fd_a[i] - b.r[i]) / tp;
                        }
                    }
                    (_, Probe::Finite) => {
                        for i in 0..m {
                            col[i] = (b.fd_b[i] - b.r[i]) / tm;
                        }
                    }
                    (Probe::Failed(e), _) | (_, Probe::Failed(e)) => {
                        return Err(SolveError::Jacobian {
                            iteration,
                            param: Some(j),
                            source: e,
                        });
                    }
                    _ => col.fill(f64::NAN),
                }
            }
        }
    }
    Ok(())
}
