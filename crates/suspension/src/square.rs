//! The settle's own Newton iteration for its common case: every wheel on the ground and no
//! joint locked, as many wheels as unknowns (Rocky 7: six wheels; z, roll, pitch and three
//! coordinates).
//!
//! It is `roughtraj-newton`'s square path (same termination rules, trust limit, Armijo
//! backtracking with quadratic interpolation, best-iterate bookkeeping), written here for one
//! shape of problem so that it keeps what the general engine cannot: the Jacobian rows go
//! straight into the LU factors (no column-major copy, no per-entry range check, no weighting
//! pass), and the factors of the last step are kept, so that the contact reactions
//! (`Gᵀ λ = ∇z_load`) cost two triangular solves instead of a new Jacobian and a new
//! factorisation. The general engine still solves the reduced systems of active sets with a
//! lifted wheel or a locked joint.

use roughtraj_newton::Termination;

use crate::settle::MAX_UNKNOWNS;

/// LU factors with partial pivoting of a square matrix of runtime size `n ≤ MAX_UNKNOWNS`,
/// on the stack.
#[derive(Debug, Clone)]
pub(crate) struct SquareLu {
    /// Row-major; after [`factor`](Self::factor) the unit-lower L below the diagonal and U on
    /// and above it, of the row-permuted matrix.
    a: [[f64; MAX_UNKNOWNS]; MAX_UNKNOWNS],
    /// Row `k` of the factored matrix is row `perm[k]` of the original.
    perm: [usize; MAX_UNKNOWNS],
    n: usize,
    /// Whether `a` holds valid factors.
    factored: bool,
}

impl SquareLu {
    pub(crate) const fn new() -> Self {
        Self {
            a: [[0.0; MAX_UNKNOWNS]; MAX_UNKNOWNS],
            perm: [0; MAX_UNKNOWNS],
            n: 0,
            factored: false,
        }
    }

    /// Whether the factors are valid.
    pub(crate) fn is_factored(&self) -> bool {
        self.factored
    }

    /// Forgets the factors (another system was solved since).
    pub(crate) fn invalidate(&mut self) {
        self.factored = false;
    }

    /// Row `i` of the matrix to factor (call for every row `0..n`, then [`factor`](Self::factor)).
    pub(crate) fn set_row(&mut self, i: usize, row: &[f64; MAX_UNKNOWNS]) {
        if let Some(r) = self.a.get_mut(i) {
            *r = *row;
        }
        self.factored = false;
    }

    /// Factors the `n × n` matrix set by [`set_row`](Self::set_row); `false` if a pivot is at most
    /// `rank_tolerance` times the largest entry (numerically singular) or an entry is not
    /// finite.
    pub(crate) fn factor(&mut self, n: usize, rank_tolerance: f64) -> bool {
        self.n = n.min(MAX_UNKNOWNS);
        // One instance per size, so that every loop has a constant trip count (unrolled, no
        // bounds checks): a third of the instructions of the runtime-size loops.
        self.factored = match self.n {
            1 => self.factor_fixed::<1>(rank_tolerance),
            2 => self.factor_fixed::<2>(rank_tolerance),
            3 => self.factor_fixed::<3>(rank_tolerance),
            4 => self.factor_fixed::<4>(rank_tolerance),
            5 => self.factor_fixed::<5>(rank_tolerance),
            6 => self.factor_fixed::<6>(rank_tolerance),
            7 => self.factor_fixed::<7>(rank_tolerance),
            8 => self.factor_fixed::<8>(rank_tolerance),
            9 => self.factor_fixed::<9>(rank_tolerance),
            10 => self.factor_fixed::<10>(rank_tolerance),
            11 => self.factor_fixed::<11>(rank_tolerance),
            _ => false,
        };
        self.factored
    }

    #[allow(clippy::needless_range_loop)]
    fn factor_fixed<const N: usize>(&mut self, rank_tolerance: f64) -> bool {
        if N > MAX_UNKNOWNS {
            return false;
        }
        // On a local N × N copy (no aliasing with `perm`, every index below N): the loops
        // unroll and the bounds checks go.
        let mut a = [[0.0_f64; N]; N];
        let mut scale = 0.0_f64;
        let mut finite = true;
        for i in 0..N {
            a[i].copy_from_slice(&self.a[i][..N]);
            for v in a[i] {
                // |v| < ∞ is false for NaN too; a plain comparison, not `f64::max`'s NaN rule.
                let m = v.abs();
                finite &= m < f64::INFINITY;
                if m > scale {
                    scale = m;
                }
            }
        }
        if !finite || scale == 0.0 {
            return false;
        }
        let mut perm = [0_usize; N];
        for k in 0..N {
            perm[k] = k;
        }
        let threshold = rank_tolerance * scale;
        // L apart from U, so that every row update runs over whole rows (a constant trip
        // count: unrolled and vectorised). Left of the diagonal `a` then holds only rounding
        // residue of the eliminated entries (never read); U's entries see exactly the
        // operations of the textbook loop (`a[row][j] −= f·a[col][j]` for j > col).
        let mut l = [[0.0_f64; N]; N];
        for col in 0..N {
            let mut pivot = col;
            let mut best = a[col][col].abs();
            for row in col + 1..N {
                let v = a[row][col].abs();
                if v > best {
                    pivot = row;
                    best = v;
                }
            }
            if best <= threshold {
                return false;
            }
            if pivot != col {
                a.swap(col, pivot);
                l.swap(col, pivot);
                perm.swap(col, pivot);
            }
            let mut top = a[col];
            let inv = 1.0 / top[col];
            // Entries left of the pivot take no part (they are L's, kept in `l`).
            for t in top.iter_mut().take(col + 1) {
                *t = 0.0;
            }
            for row in col + 1..N {
                let f = a[row][col] * inv;
                l[row][col] = f;
                let r = &mut a[row];
                for j in 0..N {
                    r[j] -= f * top[j];
                }
            }
        }
        for i in 0..N {
            for j in 0..N {
                self.a[i][j] = if j < i { l[i][j] } else { a[i][j] };
            }
            self.perm[i] = perm[i];
        }
        true
    }

    /// Solves `A x = b` in place with the factors; `false` without valid factors.
    pub(crate) fn solve(&self, b: &mut [f64; MAX_UNKNOWNS]) -> bool {
        self.solve_many(std::slice::from_mut(b))
    }

    /// Solves `A x = b` in place for every right-hand side of `bs`; `false` without valid
    /// factors.
    pub(crate) fn solve_many(&self, bs: &mut [[f64; MAX_UNKNOWNS]]) -> bool {
        if !self.factored {
            return false;
        }
        // One instance per size, as for the factorisation.
        for b in bs {
            match self.n {
                1 => self.solve_fixed::<1>(b),
                2 => self.solve_fixed::<2>(b),
                3 => self.solve_fixed::<3>(b),
                4 => self.solve_fixed::<4>(b),
                5 => self.solve_fixed::<5>(b),
                6 => self.solve_fixed::<6>(b),
                7 => self.solve_fixed::<7>(b),
                8 => self.solve_fixed::<8>(b),
                9 => self.solve_fixed::<9>(b),
                10 => self.solve_fixed::<10>(b),
                11 => self.solve_fixed::<11>(b),
                _ => return false,
            }
        }
        true
    }

    #[allow(clippy::needless_range_loop)]
    fn solve_fixed<const N: usize>(&self, b: &mut [f64; MAX_UNKNOWNS]) {
        if N > MAX_UNKNOWNS {
            return;
        }
        // L y = P b (forward, unit diagonal).
        let mut y = [0.0; N];
        for i in 0..N {
            let mut v = b[self.perm[i]];
            for j in 0..i {
                v -= self.a[i][j] * y[j];
            }
            y[i] = v;
        }
        // U x = y (backward).
        for i in (0..N).rev() {
            let mut v = y[i];
            for j in i + 1..N {
                v -= self.a[i][j] * y[j];
            }
            y[i] = v / self.a[i][i];
        }
        b[..N].copy_from_slice(&y);
    }

    /// Solves `Aᵀ x = b` in place with the factors (`P A = L U`, so `Uᵀ Lᵀ P x = b`); `false`
    /// without valid factors. Entries of `b` beyond `n` must be zero (they stay so).
    pub(crate) fn solve_transposed(&self, b: &mut [f64; MAX_UNKNOWNS]) -> bool {
        if !self.factored {
            return false;
        }
        match self.n {
            1 => self.solve_transposed_fixed::<1>(b),
            2 => self.solve_transposed_fixed::<2>(b),
            3 => self.solve_transposed_fixed::<3>(b),
            4 => self.solve_transposed_fixed::<4>(b),
            5 => self.solve_transposed_fixed::<5>(b),
            6 => self.solve_transposed_fixed::<6>(b),
            7 => self.solve_transposed_fixed::<7>(b),
            8 => self.solve_transposed_fixed::<8>(b),
            9 => self.solve_transposed_fixed::<9>(b),
            10 => self.solve_transposed_fixed::<10>(b),
            11 => self.solve_transposed_fixed::<11>(b),
            _ => return false,
        }
        true
    }

    #[allow(clippy::needless_range_loop)]
    fn solve_transposed_fixed<const N: usize>(&self, b: &mut [f64; MAX_UNKNOWNS]) {
        if N > MAX_UNKNOWNS {
            return;
        }
        // Uᵀ w = b (forward).
        let mut w = [0.0; N];
        for i in 0..N {
            let mut v = b[i];
            for j in 0..i {
                v -= self.a[j][i] * w[j];
            }
            w[i] = v / self.a[i][i];
        }
        // Lᵀ z = w (backward, unit diagonal).
        for i in (0..N).rev() {
            let mut v = w[i];
            for j in i + 1..N {
                v -= self.a[j][i] * w[j];
            }
            w[i] = v;
        }
        // x = Pᵀ z.
        for i in 0..N {
            b[self.perm[i]] = w[i];
        }
    }
}

/// The problem [`solve`] iterates on: residuals and Jacobian rows at the last evaluated point.
pub(crate) trait SquareSystem {
    /// The evaluation's failure.
    type Error;
    /// Evaluates the residuals at `p` (the first `n` entries) into `r`.
    fn residuals(
        &mut self,
        p: &[f64; MAX_UNKNOWNS],
        r: &mut [f64; MAX_UNKNOWNS],
    ) -> Result<(), Self::Error>;
    /// Row `i` of the Jacobian at the point of the last successful [`residuals`](Self::residuals).
    fn jacobian_row(&self, i: usize) -> [f64; MAX_UNKNOWNS];
}

/// The iteration's settings (those of the general engine the settle used to configure).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Settings {
    pub n: usize,
    pub tolerance: f64,
    pub max_iterations: usize,
    pub max_backtracks: usize,
    /// Trust limit per unknown: a step is scaled down uniformly so that no |Δp_j| exceeds it.
    pub max_step: [f64; MAX_UNKNOWNS],
}

/// Line-search and termination constants, as `roughtraj_newton::SolverOptions`' defaults.
const SUFFICIENT_DECREASE: f64 = 1e-4;
const SHRINK: f64 = 0.5;
const STEP_TOLERANCE: f64 = 1e-14;
const DIVERGENCE_FACTOR: f64 = 1e8;
const RANK_TOLERANCE: f64 = 1e-12;

/// What [`solve`] did.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Outcome {
    pub termination: Termination,
    pub iterations: usize,
    pub evaluations: usize,
}

/// The initial evaluation failed or was not finite.
#[derive(Debug)]
pub(crate) enum Start<E> {
    Failed(E),
    NonFinite(f64),
}

fn merit(r: &[f64; MAX_UNKNOWNS], n: usize) -> f64 {
    0.5 * r.iter().take(n).map(|x| x * x).sum::<f64>()
}

fn finite(r: &[f64; MAX_UNKNOWNS], n: usize) -> bool {
    r.iter().take(n).all(|x| x.is_finite())
}

/// Newton's method on `system` from `p` (left at the best iterate; on convergence the last
/// evaluated point, whose evaluation the system still holds). `lu` keeps the factors of the
/// last step's Jacobian.
pub(crate) fn solve<S: SquareSystem>(
    system: &mut S,
    settings: &Settings,
    p: &mut [f64; MAX_UNKNOWNS],
    lu: &mut SquareLu,
) -> Result<Outcome, Start<S::Error>> {
    let n = settings.n.min(MAX_UNKNOWNS);
    let mut r = [0.0; MAX_UNKNOWNS];
    system.residuals(p, &mut r).map_err(Start::Failed)?;
    let mut evaluations = 1;
    if let Some(bad) = r.iter().take(n).find(|x| !x.is_finite()) {
        return Err(Start::NonFinite(*bad));
    }
    let mut phi = merit(&r, n);
    let phi0 = phi;
    let mut best = (*p, phi);
    let mut iteration = 0;
    let done = |termination, iteration, evaluations| Outcome {
        termination,
        iterations: iteration,
        evaluations,
    };
    loop {
        if r.iter().take(n).all(|x| x.abs() <= settings.tolerance) {
            return Ok(done(Termination::Converged, iteration, evaluations));
        }
        if phi < best.1 {
            best = (*p, phi);
        }
        // The exit paths below leave `p` at the best iterate.
        macro_rules! stop {
            ($termination:expr) => {{
                *p = best.0;
                return Ok(done($termination, iteration, evaluations));
            }};
        }
        if iteration >= settings.max_iterations {
            stop!(Termination::IterationLimit);
        }
        // Jacobian rows into the factors; the merit's gradient g = Jᵀ r on the way.
        let mut grad = [0.0; MAX_UNKNOWNS];
        for (i, ri) in r.iter().enumerate().take(n) {
            let row = system.jacobian_row(i);
            for (g, a) in grad.iter_mut().zip(&row).take(n) {
                *g += a * ri;
            }
            lu.set_row(i, &row);
        }
        if grad.iter().take(n).any(|g| !g.is_finite()) {
            stop!(Termination::NonFiniteJacobian);
        }
        if grad.iter().take(n).all(|g| *g == 0.0) {
            stop!(Termination::LocalMinimum);
        }
        if !lu.factor(n, RANK_TOLERANCE) {
            stop!(Termination::SingularJacobian);
        }
        let mut step = r;
        if !lu.solve(&mut step) || !finite(&step, n) {
            stop!(Termination::SingularJacobian);
        }
        let mut scale = 1.0_f64;
        for (x, limit) in step.iter().zip(&settings.max_step).take(n) {
            if x.abs() > *limit {
                scale = scale.min(limit / x.abs());
            }
        }
        for x in step.iter_mut().take(n) {
            *x *= -scale;
        }
        let slope: f64 = grad.iter().zip(&step).take(n).map(|(g, s)| g * s).sum();
        let mut alpha = 1.0;
        let mut attempts = 0;
        loop {
            let mut trial = *p;
            let mut negligible = true;
            for ((t, x), s) in trial.iter_mut().zip(p.iter()).zip(&step).take(n) {
                *t = x + alpha * s;
                negligible &= (*t - x).abs() <= STEP_TOLERANCE * (1.0 + x.abs());
            }
            if negligible {
                stop!(Termination::Stalled);
            }
            let mut r_trial = [0.0; MAX_UNKNOWNS];
            evaluations += 1;
            let mut trial_merit = f64::NAN;
            let accept = match system.residuals(&trial, &mut r_trial) {
                Ok(()) if finite(&r_trial, n) => {
                    trial_merit = merit(&r_trial, n);
                    if settings.max_backtracks == 0 {
                        true
                    } else {
                        // Armijo on the displacement taken.
                        let taken: f64 = grad
                            .iter()
                            .zip(trial.iter().zip(p.iter()))
                            .take(n)
                            .map(|(g, (t, x))| g * (t - x))
                            .sum();
                        trial_merit <= phi + SUFFICIENT_DECREASE * taken.min(0.0)
                    }
                }
                _ => false,
            };
            if accept {
                *p = trial;
                r = r_trial;
                phi = trial_merit;
                iteration += 1;
                break;
            }
            if settings.max_backtracks == 0 {
                stop!(if trial_merit.is_nan() {
                    Termination::NonFiniteResidual
                } else {
                    Termination::Stalled
                });
            }
            attempts += 1;
            if attempts > settings.max_backtracks {
                stop!(Termination::Stalled);
            }
            let mut next = SHRINK * alpha;
            if trial_merit.is_finite() && slope < 0.0 {
                // Minimiser of the quadratic through φ(0), φ'(0) and φ(α).
                let curvature = trial_merit - phi - slope * alpha;
                if curvature > 0.0 {
                    next = (-slope * alpha * alpha / (2.0 * curvature))
                        .clamp(0.1 * alpha, SHRINK * alpha);
                }
            }
            alpha = next;
        }
        if phi > DIVERGENCE_FACTOR * phi0 && phi0 > 0.0 {
            if phi < best.1 {
                best = (*p, phi);
            }
            stop!(Termination::Diverging);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn matrix(n: usize, seed: u64) -> [[f64; MAX_UNKNOWNS]; MAX_UNKNOWNS] {
        let mut a = [[0.0; MAX_UNKNOWNS]; MAX_UNKNOWNS];
        let mut s = seed;
        for row in a.iter_mut().take(n) {
            for v in row.iter_mut().take(n) {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                *v = ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0;
            }
        }
        a
    }

    /// The whole-row elimination yields, bit for bit, the factors of the textbook loop
    /// (partial pivoting, `a[row][j] −= f·a[col][j]` for j > col, L stored in place).
    #[test]
    #[allow(clippy::needless_range_loop)]
    fn whole_row_factors_equal_the_textbook_loops_bit_for_bit() {
        for n in 1..=MAX_UNKNOWNS {
            for seed in 0..20 {
                let a = matrix(n, seed * 17 + 3 * n as u64);
                let mut lu = SquareLu::new();
                for (i, row) in a.iter().enumerate().take(n) {
                    lu.set_row(i, row);
                }
                assert!(lu.factor(n, 1e-12));
                let (mut t, mut perm) = (a, [0_usize; MAX_UNKNOWNS]);
                for k in 0..n {
                    perm[k] = k;
                }
                for col in 0..n {
                    let mut pivot = col;
                    for row in col + 1..n {
                        if t[row][col].abs() > t[pivot][col].abs() {
                            pivot = row;
                        }
                    }
                    t.swap(col, pivot);
                    perm.swap(col, pivot);
                    let inv = 1.0 / t[col][col];
                    for row in col + 1..n {
                        let f = t[row][col] * inv;
                        t[row][col] = f;
                        for j in col + 1..n {
                            t[row][j] -= f * t[col][j];
                        }
                    }
                }
                for i in 0..n {
                    assert_eq!(lu.perm[i], perm[i], "n {n} seed {seed}");
                    for j in 0..n {
                        assert_eq!(
                            lu.a[i][j].to_bits(),
                            t[i][j].to_bits(),
                            "n {n} seed {seed} ({i}, {j})"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn lu_solves_and_solves_transposed_against_the_matrix_itself() {
        for n in 1..=MAX_UNKNOWNS {
            for seed in 0..20 {
                let a = matrix(n, seed * 31 + n as u64);
                let mut lu = SquareLu::new();
                for (i, row) in a.iter().enumerate().take(n) {
                    lu.set_row(i, row);
                }
                assert!(lu.factor(n, 1e-12), "n {n} seed {seed}");
                let mut b = [0.0; MAX_UNKNOWNS];
                for (i, v) in b.iter_mut().enumerate().take(n) {
                    *v = (i as f64 + 1.0).sin();
                }
                let (mut x, mut y) = (b, b);
                assert!(lu.solve(&mut x) && lu.solve_transposed(&mut y));
                for i in 0..n {
                    let ax: f64 = (0..n).map(|j| a[i][j] * x[j]).sum();
                    let aty: f64 = (0..n).map(|j| a[j][i] * y[j]).sum();
                    assert!(
                        (ax - b[i]).abs() < 1e-9,
                        "A x, n {n} row {i}: {ax} vs {}",
                        b[i]
                    );
                    assert!((aty - b[i]).abs() < 1e-9, "Aᵀ y, n {n} row {i}");
                }
            }
        }
    }

    #[test]
    fn lu_refuses_a_singular_matrix() {
        let mut lu = SquareLu::new();
        let mut row = [0.0; MAX_UNKNOWNS];
        row[0] = 1.0;
        row[1] = 2.0;
        lu.set_row(0, &row);
        row[0] = 2.0;
        row[1] = 4.0;
        lu.set_row(1, &row);
        assert!(!lu.factor(2, 1e-12));
        let mut b = [1.0; MAX_UNKNOWNS];
        assert!(!lu.solve(&mut b));
    }

    /// r_i(p) = p_i³ + p_i − c_i, coupled by a rotation: Newton converges quadratically.
    struct Cubic {
        c: [f64; MAX_UNKNOWNS],
        p: [f64; MAX_UNKNOWNS],
        n: usize,
    }

    impl SquareSystem for Cubic {
        type Error = ();
        fn residuals(
            &mut self,
            p: &[f64; MAX_UNKNOWNS],
            r: &mut [f64; MAX_UNKNOWNS],
        ) -> Result<(), ()> {
            self.p = *p;
            for i in 0..self.n {
                let q = p[i] + 0.1 * p[(i + 1) % self.n];
                r[i] = q * q * q + q - self.c[i];
            }
            Ok(())
        }
        fn jacobian_row(&self, i: usize) -> [f64; MAX_UNKNOWNS] {
            let mut row = [0.0; MAX_UNKNOWNS];
            let q = self.p[i] + 0.1 * self.p[(i + 1) % self.n];
            let d = 3.0 * q * q + 1.0;
            row[i] += d;
            row[(i + 1) % self.n] += 0.1 * d;
            row
        }
    }

    #[test]
    fn newton_finds_the_root_of_a_coupled_cubic() {
        let n = 6;
        let mut c = [0.0; MAX_UNKNOWNS];
        for (i, v) in c.iter_mut().enumerate().take(n) {
            *v = 3.0 * (i as f64 - 2.5);
        }
        let mut system = Cubic {
            c,
            p: [0.0; MAX_UNKNOWNS],
            n,
        };
        let settings = Settings {
            n,
            tolerance: 1e-12,
            max_iterations: 30,
            max_backtracks: 12,
            max_step: [0.5; MAX_UNKNOWNS],
        };
        let mut p = [0.0; MAX_UNKNOWNS];
        let mut lu = SquareLu::new();
        let out = solve(&mut system, &settings, &mut p, &mut lu).expect("starts");
        assert_eq!(out.termination, Termination::Converged);
        let mut r = [0.0; MAX_UNKNOWNS];
        system.residuals(&p, &mut r).expect("evaluates");
        assert!(r.iter().take(n).all(|x| x.abs() <= 1e-12));
        // Each q_i solves q³ + q = c_i on its own.
        for i in 0..n {
            let q = p[i] + 0.1 * p[(i + 1) % n];
            assert!((q * q * q + q - c[i]).abs() <= 1e-12);
        }
        // The trust limit of 0.5 per step bounds how fast it can get there.
        assert!(out.iterations >= 3 && out.iterations < 30, "{out:?}");
    }

    #[test]
    fn newton_stops_at_the_iteration_limit_on_the_best_iterate() {
        let n = 2;
        let mut c = [0.0; MAX_UNKNOWNS];
        c[0] = 1000.0;
        c[1] = -1000.0;
        let mut system = Cubic {
            c,
            p: [0.0; MAX_UNKNOWNS],
            n,
        };
        let settings = Settings {
            n,
            tolerance: 1e-12,
            max_iterations: 2,
            max_backtracks: 12,
            max_step: [0.5; MAX_UNKNOWNS],
        };
        let mut p = [0.0; MAX_UNKNOWNS];
        let mut lu = SquareLu::new();
        let out = solve(&mut system, &settings, &mut p, &mut lu).expect("starts");
        assert_eq!(out.termination, Termination::IterationLimit);
        assert_eq!(out.iterations, 2);
        // Two steps of at most 0.5 each.
        assert!(p.iter().take(n).all(|x| x.abs() <= 1.0 + 1e-12), "{p:?}");
        assert!(p[0] > 0.9 && p[1] < -0.9, "{p:?}");
    }
}
