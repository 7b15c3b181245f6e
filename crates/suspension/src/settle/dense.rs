//! A small dense solve on the stack, for the sensitivity and active-set systems.

use super::MAX_UNKNOWNS;
use crate::MAX_WHEELS;

/// Right-hand sides of the sensitivity system: x, y, yaw and one per wheel's steering.
pub(super) const SENSITIVITY_INPUTS: usize = 3 + MAX_WHEELS;

/// Solves `A X = B` in place (`n` unknowns, `k` right-hand sides, the solution left in `b`) by
/// Gaussian elimination with partial pivoting; `false` if a pivot is below `1e-13` times the
/// largest entry of `A` (numerically singular).
///
/// Hand-written rather than nalgebra's fixed-size LU because the size is only known at run
/// time (3 + the suspension's coordinates) and the arrays must stay on the stack; at ≤ 11
/// unknowns partial pivoting is as stable as anything fancier.
#[allow(clippy::needless_range_loop)]
pub(super) fn solve_in_place(
    a: &mut [[f64; MAX_UNKNOWNS]; MAX_UNKNOWNS],
    b: &mut [[f64; SENSITIVITY_INPUTS]; MAX_UNKNOWNS],
    n: usize,
    k: usize,
) -> bool {
    let n = n.min(MAX_UNKNOWNS);
    let k = k.min(SENSITIVITY_INPUTS);
    let scale = a
        .iter()
        .take(n)
        .flat_map(|row| row.iter().take(n))
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    if !(scale > 0.0 && scale.is_finite()) {
        return false;
    }
    for col in 0..n {
        let mut pivot = col;
        for row in col + 1..n {
            if a[row][col].abs() > a[pivot][col].abs() {
                pivot = row;
            }
        }
        if a[pivot][col].abs() <= 1e-13 * scale {
            return false;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        let inv = 1.0 / a[col][col];
        for row in col + 1..n {
            let f = a[row][col] * inv;
            if f != 0.0 {
                for j in col..n {
                    a[row][j] -= f * a[col][j];
                }
                for j in 0..k {
                    b[row][j] -= f * b[col][j];
                }
            }
        }
    }
    for col in (0..n).rev() {
        let inv = 1.0 / a[col][col];
        for j in 0..k {
            let mut v = b[col][j];
            for c in col + 1..n {
                v -= a[col][c] * b[c][j];
            }
            b[col][j] = v * inv;
        }
    }
    true
}
