//! Criterion benchmarks for roughtraj-newton: one-step solves of linear systems (analytic
//! Jacobian) through the dense faer path and the fixed-size path, at 4×4, 4×5 (minimum norm)
//! and 6×6, plus nalgebra's fixed-size LU as a reference for the bare factor-and-solve.
#![allow(clippy::unwrap_used, clippy::panic)]
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{SMatrix, SVector};
use roughtraj_newton::{FixedSolver, JacobianMut, Problem, Solver, SolverOptions};
use std::convert::Infallible;
use std::hint::black_box;

/// r = A p − b, A (m×n, row-major), analytic Jacobian.
struct Linear {
    a: Vec<f64>,
    b: Vec<f64>,
    n: usize,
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
        for i in 0..self.b.len() {
            for k in 0..self.n {
                j.set(i, k, self.a[i * self.n + k]);
            }
        }
        Ok(true)
    }
}

fn linear(m: usize, n: usize) -> Linear {
    let a = (0..m * n)
        .map(|k| {
            let (i, j) = (k / n, k % n);
            if i == j {
                8.0 + i as f64
            } else {
                ((i * 7 + j * 3) % 5) as f64 - 2.0
            }
        })
        .collect();
    Linear {
        a,
        b: (0..m).map(|i| 1.0 + i as f64).collect(),
        n,
    }
}

fn bench_size<const N: usize, const M: usize>(c: &mut Criterion, name: &str) {
    let mut prob = linear(M, N);
    let opts = SolverOptions::uniform(M, 1e-9);
    let mut dense = Solver::new(N, M, opts.clone()).unwrap_or_else(|e| panic!("{e}"));
    let mut fixed = FixedSolver::<N, M>::new(&opts).unwrap_or_else(|e| panic!("{e}"));
    c.bench_function(&format!("newton/{name}/dense_faer_solve"), |bch| {
        bch.iter(|| {
            let mut p = [0.0; N];
            let rep = dense.solve(&mut prob, black_box(&mut p));
            black_box((rep.is_ok(), p))
        })
    });
    c.bench_function(&format!("newton/{name}/fixed_solve"), |bch| {
        bch.iter(|| {
            let mut p = [0.0; N];
            let rep = fixed.solve(&mut prob, black_box(&mut p));
            black_box((rep.is_ok(), p))
        })
    });
}

fn nalgebra_reference(c: &mut Criterion) {
    let prob = linear(6, 6);
    let a = SMatrix::<f64, 6, 6>::from_row_slice(&prob.a);
    let b = SVector::<f64, 6>::from_column_slice(&prob.b);
    c.bench_function("newton/6x6/nalgebra_lu_factor_solve_only", |bch| {
        bch.iter(|| black_box(black_box(a).lu().solve(&black_box(b))))
    });
    let prob = linear(4, 5);
    let j = SMatrix::<f64, 4, 5>::from_row_slice(&prob.a);
    let e = SVector::<f64, 4>::from_column_slice(&prob.b);
    c.bench_function("newton/4x5/nalgebra_cholesky_min_norm_only", |bch| {
        bch.iter(|| {
            let j = black_box(j);
            let y = (j * j.transpose())
                .cholesky()
                .map(|ch| ch.solve(&black_box(e)));
            black_box(y.map(|y| j.transpose() * y))
        })
    });
}

fn benches(c: &mut Criterion) {
    bench_size::<4, 4>(c, "4x4");
    bench_size::<5, 4>(c, "4x5_min_norm");
    bench_size::<6, 6>(c, "6x6");
    nalgebra_reference(c);
}

criterion_group!(newton, benches);
criterion_main!(newton);
