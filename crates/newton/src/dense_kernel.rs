//! Dense step kernel on faer's allocation-free `*_in_place` decompositions: LU with partial
//! pivoting (square), Householder QR of WJ (over-determined), QR of (WJ)ᵀ (under-determined,
//! minimum norm), QR of the augmented matrix [WJ; √λ D] (damped).

// Index loops mirror the matrix formulas (several arrays indexed together).
#![allow(clippy::needless_range_loop)]

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::householder;
use faer::linalg::lu::partial_pivoting::{factor as lu_factor, solve as lu_solve};
use faer::linalg::qr::no_pivoting::{factor as qr_factor, solve as qr_solve};
use faer::linalg::triangular_solve;
use faer::perm::PermRef;
use faer::prelude::{Reborrow, ReborrowMut};
use faer::{Conj, Mat, MatMut, MatRef, Par};

use crate::engine::{Kernel, Singular};

/// Working storage sized once for n parameters and m residuals.
pub(crate) struct DenseKernel {
    m: usize,
    n: usize,
    lu: Mat<f64>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    /// (m + n) × n: the augmented damped matrix; its top m rows hold WJ for plain least squares.
    qr: Mat<f64>,
    qr_coeff: Mat<f64>,
    /// n × m: (WJ)ᵀ for minimum-norm steps.
    qrt: Mat<f64>,
    qrt_coeff: Mat<f64>,
    rhs: Mat<f64>,
    buffer: MemBuffer,
}

impl std::fmt::Debug for DenseKernel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DenseKernel")
            .field("m", &self.m)
            .field("n", &self.n)
            .finish_non_exhaustive()
    }
}

fn block_size(rows: usize, cols: usize) -> usize {
    qr_factor::recommended_block_size::<f64>(rows, cols).max(1)
}

impl DenseKernel {
    pub(crate) fn new(n: usize, m: usize) -> Self {
        let par = Par::Seq;
        let bs_aug = block_size(m + n, n);
        let bs_over = block_size(m, n);
        let bs = bs_aug.min(bs_over).max(1);
        let bs_t = block_size(n, m);
        let req = StackReq::any_of(&[
            lu_factor::lu_in_place_scratch::<usize, f64>(n, n, par, Default::default()),
            lu_solve::solve_in_place_scratch::<usize, f64>(n, 1, par),
            qr_factor::qr_in_place_scratch::<f64>(m + n, n, bs, par, Default::default()),
            qr_solve::solve_lstsq_in_place_scratch::<f64>(m + n, n, bs, 1, par),
            qr_factor::qr_in_place_scratch::<f64>(n, m, bs_t, par, Default::default()),
            householder::apply_block_householder_sequence_on_the_left_in_place_scratch::<f64>(
                n, bs_t, 1,
            ),
        ]);
        Self {
            m,
            n,
            lu: Mat::zeros(n, n),
            perm: vec![0; n],
            perm_inv: vec![0; n],
            qr: Mat::zeros(m + n, n),
            qr_coeff: Mat::zeros(bs, n),
            qrt: Mat::zeros(n, m),
            qrt_coeff: Mat::zeros(bs_t, m.min(n)),
            rhs: Mat::zeros(m + n, 1),
            buffer: MemBuffer::new(req),
        }
    }
}

/// Pivot-ratio rank test on the diagonal of a triangular factor.
fn full_rank(t: MatRef<'_, f64>, size: usize, rank_tolerance: f64) -> bool {
    let mut max = 0.0_f64;
    let mut min = f64::INFINITY;
    for k in 0..size {
        let v = t[(k, k)].abs();
        max = max.max(v);
        min = min.min(v);
    }
    min > rank_tolerance * max
}

fn copy_in(dst: MatMut<'_, f64>, a: &[f64], m: usize, transpose: bool) {
    let mut dst = dst;
    let n = a.len() / m.max(1);
    for j in 0..n {
        for i in 0..m {
            if transpose {
                dst[(j, i)] = a[j * m + i];
            } else {
                dst[(i, j)] = a[j * m + i];
            }
        }
    }
}

impl Kernel for DenseKernel {
    fn solve(
        &mut self,
        a: &[f64],
        b: &[f64],
        lambda: f64,
        d: &[f64],
        rank_tolerance: f64,
        x: &mut [f64],
    ) -> Result<(), Singular> {
        let (m, n) = (self.m, self.n);
        if a.len() != m * n || b.len() != m || d.len() != n || x.len() != n {
            return Err(Singular);
        }
        let par = Par::Seq;
        let stack = MemStack::new(&mut self.buffer);
        if lambda == 0.0 && m == n {
            copy_in(self.lu.as_mut(), a, m, false);
            let (_, perm) = lu_factor::lu_in_place(
                self.lu.as_mut(),
                &mut self.perm,
                &mut self.perm_inv,
                par,
                stack,
                Default::default(),
            );
            if !full_rank(self.lu.as_ref(), n, rank_tolerance) {
                return Err(Singular);
            }
            let perm: PermRef<'_, usize> = perm;
            let mut rhs = self.rhs.as_mut().subrows_mut(0, n);
            for i in 0..n {
                rhs[(i, 0)] = b[i];
            }
            lu_solve::solve_in_place(
                self.lu.as_ref(),
                self.lu.as_ref(),
                perm,
                rhs.rb_mut(),
                par,
                stack,
            );
            for (i, xi) in x.iter_mut().enumerate() {
                *xi = rhs[(i, 0)];
            }
        } else if lambda == 0.0 && m < n {
            // (WJ)ᵀ = Q R  ⇒  x = Q [R⁻ᵀ b; 0].
            copy_in(self.qrt.as_mut(), a, m, true);
            qr_factor::qr_in_place(
                self.qrt.as_mut(),
                self.qrt_coeff.as_mut(),
                par,
                stack,
                Default::default(),
            );
            let r = self.qrt.as_ref().subrows(0, m);
            if !full_rank(r, m, rank_tolerance) {
                return Err(Singular);
            }
            let mut rhs = self.rhs.as_mut().subrows_mut(0, n);
            for i in 0..n {
                rhs[(i, 0)] = if i < m { b[i] } else { 0.0 };
            }
            triangular_solve::solve_lower_triangular_in_place(
                r.transpose(),
                rhs.rb_mut().subrows_mut(0, m),
                par,
            );
            householder::apply_block_householder_sequence_on_the_left_in_place_with_conj(
                self.qrt.as_ref(),
                self.qrt_coeff.as_ref(),
                Conj::No,
                rhs.rb_mut(),
                par,
                stack,
            );
            for (i, xi) in x.iter_mut().enumerate() {
                *xi = rhs[(i, 0)];
            }
        } else {
            // Least squares on WJ, or on [WJ; √λ D] when damped.
            let rows = if lambda > 0.0 { m + n } else { m };
            let mut q = self.qr.as_mut().subrows_mut(0, rows);
            copy_in(q.rb_mut().subrows_mut(0, m), a, m, false);
            if lambda > 0.0 {
                let s = lambda.sqrt();
                for j in 0..n {
                    for i in 0..n {
                        q[(m + i, j)] = if i == j { s * d[j] } else { 0.0 };
                    }
                }
            }
            qr_factor::qr_in_place(
                q.rb_mut(),
                self.qr_coeff.as_mut(),
                par,
                stack,
                Default::default(),
            );
            if !full_rank(q.rb(), n, rank_tolerance) {
                return Err(Singular);
            }
            let mut rhs = self.rhs.as_mut().subrows_mut(0, rows);
            for i in 0..rows {
                rhs[(i, 0)] = if i < m { b[i] } else { 0.0 };
            }
            qr_solve::solve_lstsq_in_place(
                q.rb(),
                self.qr_coeff.as_ref(),
                q.rb(),
                rhs.rb_mut(),
                par,
                stack,
            );
            for (i, xi) in x.iter_mut().enumerate() {
                *xi = rhs[(i, 0)];
            }
        }
        Ok(())
    }
}
