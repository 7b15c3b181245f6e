//! Shared test problems.
use roughtraj_newton::{JacobianMut, Problem};
use std::convert::Infallible;

/// Error for problems that can fail.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("left the domain at p = {0}")]
pub struct OffMap(pub f64);

/// Linear residuals r = A p − b with A (m×n, row-major in `a`).
#[derive(Debug, Clone)]
pub struct Linear {
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub n: usize,
    pub analytic: bool,
}

impl Problem for Linear {
    type Error = Infallible;
    fn num_params(&self) -> usize {
        self.n
    }
    fn num_residuals(&self) -> usize {
        self.b.len()
    }
    fn residuals(&mut self, p: &[f64], r: &mut [f64]) -> Result<(), Infallible> {
        for (i, ri) in r.iter_mut().enumerate() {
            *ri = (0..self.n)
                .map(|j| self.a[i * self.n + j] * p[j])
                .sum::<f64>()
                - self.b[i];
        }
        Ok(())
    }
    fn jacobian(&mut self, _p: &[f64], mut j: JacobianMut<'_>) -> Result<bool, Infallible> {
        if !self.analytic {
            return Ok(false);
        }
        for i in 0..self.b.len() {
            for k in 0..self.n {
                j.set(i, k, self.a[i * self.n + k]);
            }
        }
        Ok(true)
    }
}

/// Intersection of circles |p − c1| = r1 and |p − c2| = r2.
#[derive(Debug, Clone, Copy)]
pub struct Circles {
    pub c1: [f64; 2],
    pub r1: f64,
    pub c2: [f64; 2],
    pub r2: f64,
    pub analytic: bool,
}

impl Problem for Circles {
    type Error = Infallible;
    fn num_params(&self) -> usize {
        2
    }
    fn num_residuals(&self) -> usize {
        2
    }
    fn residuals(&mut self, p: &[f64], r: &mut [f64]) -> Result<(), Infallible> {
        r[0] = (p[0] - self.c1[0]).powi(2) + (p[1] - self.c1[1]).powi(2) - self.r1 * self.r1;
        r[1] = (p[0] - self.c2[0]).powi(2) + (p[1] - self.c2[1]).powi(2) - self.r2 * self.r2;
        Ok(())
    }
    fn jacobian(&mut self, p: &[f64], mut j: JacobianMut<'_>) -> Result<bool, Infallible> {
        if !self.analytic {
            return Ok(false);
        }
        j.set(0, 0, 2.0 * (p[0] - self.c1[0]));
        j.set(0, 1, 2.0 * (p[1] - self.c1[1]));
        j.set(1, 0, 2.0 * (p[0] - self.c2[0]));
        j.set(1, 1, 2.0 * (p[1] - self.c2[1]));
        Ok(true)
    }
}

/// A well-conditioned 6×6 matrix (diagonally dominant, non-symmetric), row-major.
pub fn matrix6() -> Vec<f64> {
    let mut a = vec![0.0; 36];
    for i in 0..6 {
        for j in 0..6 {
            a[i * 6 + j] = if i == j {
                8.0 + i as f64
            } else {
                ((i * 7 + j * 3) % 5) as f64 - 2.0
            };
        }
    }
    a
}

/// Row-major matrix–vector product.
pub fn matvec(a: &[f64], x: &[f64]) -> Vec<f64> {
    let n = x.len();
    (0..a.len() / n)
        .map(|i| (0..n).map(|j| a[i * n + j] * x[j]).sum())
        .collect()
}
