//! The problem interface: residuals r(p), an optional analytic Jacobian, and a projection hook.

/// A nonlinear system r(p) = 0 (or a least-squares problem min ‖W r(p)‖²) of a few to a few
/// dozen unknowns.
///
/// `p` has [`num_params`](Problem::num_params) entries and `r` has
/// [`num_residuals`](Problem::num_residuals) entries; their units are the problem's own (the
/// solver only sees them through the tolerances, weights and finite-difference steps in
/// [`SolverOptions`](crate::SolverOptions)).
///
/// Evaluations may fail (for a trajectory generator: the vehicle leaves the map). A failure at
/// the initial point is returned to the caller as
/// [`SolveError::InitialEvaluation`](crate::SolveError::InitialEvaluation); a failure at a
/// trial point of the line search is treated as "step too long" and the step is shortened.
pub trait Problem {
    /// The caller's own evaluation error.
    type Error: std::error::Error + 'static;

    /// Number of unknowns n.
    fn num_params(&self) -> usize;

    /// Number of residuals m (m = n: Newton; m < n: minimum-norm steps; m > n: Gauss–Newton).
    fn num_residuals(&self) -> usize;

    /// Evaluate r(p) into `r` (every entry must be written).
    ///
    /// # Errors
    /// The caller's error when `p` cannot be evaluated.
    fn residuals(&mut self, p: &[f64], r: &mut [f64]) -> Result<(), Self::Error>;

    /// Write the analytic Jacobian ∂r/∂p at `p` into `jacobian` and return `Ok(true)`, or
    /// return `Ok(false)` (the default) to let the solver use finite differences.
    ///
    /// The solver always calls this at a point where [`residuals`](Problem::residuals) has just
    /// been evaluated successfully, so an implementation may reuse state cached by that call.
    ///
    /// # Errors
    /// The caller's error when the Jacobian cannot be evaluated at `p`.
    fn jacobian(&mut self, p: &[f64], jacobian: JacobianMut<'_>) -> Result<bool, Self::Error> {
        let _ = (p, jacobian);
        Ok(false)
    }

    /// Called when a step computed from the Jacobian the problem supplied failed: the line
    /// search found no acceptable point, the step was negligible, or the Jacobian was singular,
    /// non-finite or stationary. A problem that supplied an *approximate* Jacobian (a
    /// quasi-Newton update, a surrogate model's) returns `true` and supplies an exact one at the
    /// next [`jacobian`](Problem::jacobian) call; the solver then re-evaluates the residuals at
    /// the current point and retries the iteration instead of stopping. Return `false` (the
    /// default) when the Jacobian was already exact: the failure then stands. A problem must
    /// not return `true` twice in a row without supplying an exact Jacobian in between.
    fn refresh_jacobian(&mut self) -> bool {
        false
    }

    /// Map a trial point back into the feasible set (e.g. keep a duration positive). Called on
    /// every trial point after the step and the bounds of
    /// [`SolverOptions`](crate::SolverOptions) are applied; not called on finite-difference
    /// probes. The default does nothing.
    fn project(&self, p: &mut [f64]) {
        let _ = p;
    }
}

/// Mutable view of an m×n Jacobian J with J[(i, j)] = ∂r_i/∂p_j, stored column-major
/// (entry (i, j) at index `j * m + i`).
#[derive(Debug)]
pub struct JacobianMut<'a> {
    data: &'a mut [f64],
    nrows: usize,
}

impl<'a> JacobianMut<'a> {
    /// Wrap a column-major slice of `nrows * ncols` entries.
    ///
    /// Returns `None` when `nrows` is zero or does not divide the slice length.
    pub fn new(data: &'a mut [f64], nrows: usize) -> Option<Self> {
        if nrows == 0 || !data.len().is_multiple_of(nrows) {
            return None;
        }
        Some(Self { data, nrows })
    }

    /// Number of residuals m (rows).
    pub fn nrows(&self) -> usize {
        self.nrows
    }

    /// Number of parameters n (columns).
    pub fn ncols(&self) -> usize {
        self.data.len() / self.nrows
    }

    /// Set ∂r_i/∂p_j.
    ///
    /// # Panics
    /// When i ≥ m or j ≥ n: a Jacobian written outside its shape is a bug in the problem, and
    /// ignoring the write would hide it (as slice indexing does, this panics).
    pub fn set(&mut self, i: usize, j: usize, value: f64) {
        let at = self.index(i, j);
        self.data[at] = value;
    }

    /// Read ∂r_i/∂p_j.
    ///
    /// # Panics
    /// When i ≥ m or j ≥ n, as [`set`](Self::set).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.data[self.index(i, j)]
    }

    /// Column j: ∂r/∂p_j, m entries.
    ///
    /// # Panics
    /// When j ≥ n, as [`set`](Self::set).
    pub fn column_mut(&mut self, j: usize) -> &mut [f64] {
        let (m, n) = (self.nrows, self.ncols());
        assert!(
            j < n,
            "Jacobian column {j} out of range: the Jacobian has {n} columns"
        );
        &mut self.data[j * m..(j + 1) * m]
    }

    /// The storage index of (i, j), asserting it is inside the m × n shape.
    fn index(&self, i: usize, j: usize) -> usize {
        let (m, n) = (self.nrows, self.ncols());
        assert!(
            i < m && j < n,
            "Jacobian entry ({i}, {j}) out of range: the Jacobian is {m} × {n}"
        );
        j * m + i
    }

    /// The whole column-major storage.
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        self.data
    }
}

/// A [`Problem`] built from a residual closure (finite-difference Jacobian, no projection).
///
/// ```
/// use roughtraj_newton::{FnProblem, Problem};
/// let mut p = FnProblem::new(1, 1, |x: &[f64], r: &mut [f64]| {
///     r[0] = x[0] * x[0] - 2.0;
///     Ok::<(), std::convert::Infallible>(())
/// });
/// let mut r = [0.0];
/// p.residuals(&[1.0], &mut r).unwrap();
/// assert_eq!(r[0], -1.0);
/// ```
#[derive(Debug, Clone)]
pub struct FnProblem<F> {
    num_params: usize,
    num_residuals: usize,
    f: F,
}

impl<F> FnProblem<F> {
    /// A problem with `num_params` unknowns and `num_residuals` residuals computed by `f(p, r)`.
    pub fn new(num_params: usize, num_residuals: usize, f: F) -> Self {
        Self {
            num_params,
            num_residuals,
            f,
        }
    }
}

impl<F, E> Problem for FnProblem<F>
where
    F: FnMut(&[f64], &mut [f64]) -> Result<(), E>,
    E: std::error::Error + 'static,
{
    type Error = E;

    fn num_params(&self) -> usize {
        self.num_params
    }

    fn num_residuals(&self) -> usize {
        self.num_residuals
    }

    fn residuals(&mut self, p: &[f64], r: &mut [f64]) -> Result<(), E> {
        (self.f)(p, r)
    }
}

#[cfg(test)]
mod jacobian_mut_tests {
    use super::JacobianMut;

    #[test]
    fn entries_are_column_major() {
        let mut data = [0.0; 6];
        let mut j = JacobianMut::new(&mut data, 2).unwrap();
        j.set(1, 2, 5.0);
        j.column_mut(0)[1] = 3.0;
        assert_eq!(j.get(1, 2), 5.0);
        assert_eq!(data, [0.0, 3.0, 0.0, 0.0, 0.0, 5.0]);
    }

    #[test]
    #[should_panic(expected = "Jacobian entry (2, 0) out of range: the Jacobian is 2 × 3")]
    fn a_write_outside_the_shape_is_a_bug_not_ignored() {
        let mut data = [0.0; 6];
        JacobianMut::new(&mut data, 2).unwrap().set(2, 0, 1.0);
    }

    #[test]
    #[should_panic(expected = "Jacobian column 3 out of range")]
    fn a_column_outside_the_shape_is_a_bug() {
        let mut data = [0.0; 6];
        let _ = JacobianMut::new(&mut data, 2).unwrap().column_mut(3);
    }
}
