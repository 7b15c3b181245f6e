//! Fixed-size step kernels on stack arrays: LU with partial pivoting (square), Cholesky of the
//! normal equations (over-determined, damped) or of J Jᵀ (under-determined, minimum norm).

// Index loops mirror the matrix formulas (several arrays indexed together).
#![allow(clippy::needless_range_loop)]

use crate::engine::{Kernel, Singular};

/// Solve a x = b in place (b ← x) by LU with partial pivoting; `a` is column-major
/// (`a[col][row]`) and is overwritten. Singular when min |u_kk| ≤ tol · max |u_kk|.
pub(crate) fn lu_solve<const K: usize>(
    a: &mut [[f64; K]; K],
    b: &mut [f64; K],
    rank_tolerance: f64,
) -> Result<(), Singular> {
    // Every loop runs over the full constant range 0..K with the triangular bound as a
    // condition: with constant trip counts the compiler unrolls the whole factorisation and
    // folds the conditions away (a `k + 1..K` range defeats that and costs about twice the
    // instructions at K = 6).
    let mut max_pivot = 0.0_f64;
    let mut min_pivot = f64::INFINITY;
    for k in 0..K {
        let mut piv = k;
        let mut best = a[k][k].abs();
        for i in 0..K {
            let v = a[k][i].abs();
            if i > k && v > best {
                best = v;
                piv = i;
            }
        }
        if piv != k {
            for col in a.iter_mut() {
                col.swap(k, piv);
            }
            b.swap(k, piv);
        }
        let d = a[k][k];
        max_pivot = max_pivot.max(d.abs());
        min_pivot = min_pivot.min(d.abs());
        if d == 0.0 {
            return Err(Singular);
        }
        let inv = 1.0 / d;
        let bk = b[k];
        for i in 0..K {
            if i > k {
                a[k][i] *= inv;
                b[i] -= a[k][i] * bk;
            }
        }
        // Below-diagonal entries of column k are the multipliers l_ik; update the trailing
        // block. (An exactly zero u_kj subtracts exact zeros from finite entries.)
        for j in 0..K {
            if j > k {
                let ukj = a[j][k];
                for i in 0..K {
                    if i > k {
                        a[j][i] -= a[k][i] * ukj;
                    }
                }
            }
        }
    }
    if min_pivot.is_nan() || min_pivot <= rank_tolerance * max_pivot {
        return Err(Singular);
    }
    for k in (0..K).rev() {
        let mut s = b[k];
        for j in 0..K {
            if j > k {
                s -= a[j][k] * b[j];
            }
        }
        b[k] = s / a[k][k];
    }
    Ok(())
}

/// Solve the symmetric positive definite system a x = b in place by Cholesky (lower factor,
/// `a[col][row]`, only the lower triangle is read). The matrix is a Gram matrix AᵀA or AAᵀ, so
/// singular when a pivot l_jj² ≤ max(tol², 100 ε) · max_i a_ii (its rounding floor).
pub(crate) fn cholesky_solve<const K: usize>(
    a: &mut [[f64; K]; K],
    b: &mut [f64; K],
    rank_tolerance: f64,
) -> Result<(), Singular> {
    let max_diag = (0..K).map(|i| a[i][i]).fold(0.0_f64, f64::max);
    let floor = (rank_tolerance * rank_tolerance).max(100.0 * f64::EPSILON) * max_diag;
    for j in 0..K {
        let mut d = a[j][j];
        for k in 0..j {
            d -= a[k][j] * a[k][j];
        }
        if d.is_nan() || d <= floor {
            return Err(Singular);
        }
        let l = d.sqrt();
        a[j][j] = l;
        for i in j + 1..K {
            let mut s = a[j][i];
            for k in 0..j {
                s -= a[k][i] * a[k][j];
            }
            a[j][i] = s / l;
        }
    }
    for i in 0..K {
        let mut s = b[i];
        for k in 0..i {
            s -= a[k][i] * b[k];
        }
        b[i] = s / a[i][i];
    }
    for i in (0..K).rev() {
        let mut s = b[i];
        for k in i + 1..K {
            s -= a[i][k] * b[k];
        }
        b[i] = s / a[i][i];
    }
    Ok(())
}

/// Step kernel for N parameters and M residuals, on the stack.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FixedKernel<const N: usize, const M: usize> {
    nn: [[f64; N]; N],
    mm: [[f64; M]; M],
    xn: [f64; N],
    ym: [f64; M],
}

impl<const N: usize, const M: usize> FixedKernel<N, M> {
    pub(crate) fn new() -> Self {
        Self {
            nn: [[0.0; N]; N],
            mm: [[0.0; M]; M],
            xn: [0.0; N],
            ym: [0.0; M],
        }
    }
}

impl<const N: usize, const M: usize> Kernel for FixedKernel<N, M> {
    fn solve(
        &mut self,
        a: &[f64],
        b: &[f64],
        lambda: f64,
        d: &[f64],
        rank_tolerance: f64,
        x: &mut [f64],
    ) -> Result<(), Singular> {
        if a.len() != M * N || b.len() != M || d.len() != N || x.len() != N {
            return Err(Singular);
        }
        if lambda == 0.0 && M == N {
            for j in 0..N {
                self.nn[j].copy_from_slice(&a[j * M..j * M + N]);
            }
            self.xn.copy_from_slice(&b[..N]);
            lu_solve(&mut self.nn, &mut self.xn, rank_tolerance)?;
            x.copy_from_slice(&self.xn);
        } else if lambda == 0.0 && M < N {
            // Minimum norm: x = Aᵀ (A Aᵀ)⁻¹ b.
            for i in 0..M {
                for k in 0..=i {
                    let mut s = 0.0;
                    for j in 0..N {
                        s += a[j * M + i] * a[j * M + k];
                    }
                    self.mm[k][i] = s;
                }
            }
            self.ym.copy_from_slice(b);
            cholesky_solve(&mut self.mm, &mut self.ym, rank_tolerance)?;
            for (j, xj) in x.iter_mut().enumerate() {
                let col = &a[j * M..(j + 1) * M];
                *xj = col.iter().zip(&self.ym).map(|(a, y)| a * y).sum();
            }
        } else {
            // Least squares (and damping): (AᵀA + λ D²) x = Aᵀ b.
            for j in 0..N {
                let cj = &a[j * M..(j + 1) * M];
                for k in j..N {
                    let ck = &a[k * M..(k + 1) * M];
                    self.nn[j][k] = cj.iter().zip(ck).map(|(p, q)| p * q).sum();
                }
                self.nn[j][j] += lambda * d[j] * d[j];
                self.xn[j] = cj.iter().zip(b).map(|(p, q)| p * q).sum();
            }
            cholesky_solve(&mut self.nn, &mut self.xn, rank_tolerance)?;
            x.copy_from_slice(&self.xn);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// ‖A x − b‖∞ for column-major `a`.
    fn residual<const K: usize>(a: &[[f64; K]; K], x: &[f64; K], b: &[f64; K]) -> f64 {
        (0..K)
            .map(|i| ((0..K).map(|j| a[j][i] * x[j]).sum::<f64>() - b[i]).abs())
            .fold(0.0, f64::max)
    }

    proptest! {
        /// Diagonally dominated random 6×6 systems (well conditioned): the solution satisfies
        /// A x = b to rounding.
        #[test]
        fn lu_solves_random_six_by_six_systems(
            entries in proptest::collection::vec(-1.0..1.0f64, 36),
            rhs in proptest::collection::vec(-1.0..1.0f64, 6),
            dominance in 0.0..8.0f64,
        ) {
            let mut a = [[0.0; 6]; 6];
            for (k, v) in entries.iter().enumerate() {
                a[k / 6][k % 6] = *v;
            }
            for (i, col) in a.iter_mut().enumerate() {
                col[i] += if i % 2 == 0 { dominance } else { -dominance } + 3.0;
            }
            let mut b = [0.0; 6];
            b.copy_from_slice(&rhs);
            let (a0, b0) = (a, b);
            lu_solve(&mut a, &mut b, 1e-12).unwrap();
            prop_assert!(residual(&a0, &b, &b0) <= 1e-12, "residual {}", residual(&a0, &b, &b0));
        }
    }

    #[test]
    fn lu_pivots_past_a_zero_leading_entry() {
        // A permutation-like matrix with a zero (1,1) entry: needs row exchanges.
        // Columns: a[col][row].
        let a0 = [
            [0.0, 2.0, 0.0, 1.0],
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 3.0, 0.0],
            [4.0, 1.0, 0.0, 0.0],
        ];
        let x_true = [1.0, -2.0, 0.5, 3.0];
        let mut b = [0.0; 4];
        for (i, bi) in b.iter_mut().enumerate() {
            *bi = (0..4).map(|j| a0[j][i] * x_true[j]).sum();
        }
        let mut a = a0;
        lu_solve(&mut a, &mut b, 1e-12).unwrap();
        for (x, t) in b.iter().zip(x_true) {
            assert!((x - t).abs() <= 1e-14, "{x} vs {t}");
        }
    }

    #[test]
    fn lu_reports_a_singular_matrix() {
        // Third column = first + second.
        let mut a = [[1.0, 2.0, 3.0], [0.5, -1.0, 2.0], [1.5, 1.0, 5.0]];
        let mut b = [1.0, 2.0, 3.0];
        assert!(lu_solve(&mut a, &mut b, 1e-12).is_err());
        let mut z = [[0.0; 2]; 2];
        let mut b = [1.0, 1.0];
        assert!(lu_solve(&mut z, &mut b, 1e-12).is_err());
    }
}
