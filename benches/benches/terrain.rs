//! Criterion benchmarks for roughtraj-terrain: one height+gradient query (`Terrain::sample`) at
//! random precomputed points, for each surface type and both grid interpolants.
use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use roughtraj_terrain::{
    Analytic, Bump, Crater, Grid, GridGeometry, GridTerrain, Interpolation, Plane, Sum, Terrain,
    Wave,
};

const N: usize = 1024;

/// N pseudo-random points in [lo, hi]² (fixed LCG seed, so runs are comparable).
fn points(lo: f64, hi: f64) -> Vec<(f64, f64)> {
    let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((s >> 11) as f64 / (1u64 << 53) as f64)
    };
    (0..N).map(|_| (next(), next())).collect()
}

fn bench_one<T: Terrain>(c: &mut Criterion, name: &str, terrain: &T, pts: &[(f64, f64)]) {
    let mut k = 0usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            k = (k + 1) & (N - 1);
            let (x, y) = pts[k];
            black_box(terrain.sample(black_box(x), black_box(y)))
        })
    });
}

fn terrain_queries(c: &mut Criterion) {
    let pts = points(-9.0, 9.0);
    let plane = Plane::new(0.1, 0.05, -0.02).expect("valid plane");
    let wave = Wave::new(0.1, 1.3, 0.9, 0.4, 0.0).expect("valid wave");
    let crater = Crater::new(0.0, 0.0, 4.0, 0.6, 0.3, 1.5).expect("valid crater");
    bench_one(c, "terrain/plane", &plane, &pts);
    bench_one(c, "terrain/wave", &wave, &pts);
    // Constant along x (kx = 0, a corrugation): one sin_cos per sample instead of two.
    let ridge = Wave::new(0.04, 0.0, 2.7, std::f64::consts::FRAC_PI_2, 1.1).expect("valid wave");
    bench_one(c, "terrain/wave_kx0", &ridge, &pts);
    bench_one(c, "terrain/crater", &crater, &pts);

    let mut terms: Vec<Analytic> = Vec::new();
    for k in 0..3 {
        let kf = k as f64;
        terms.push(
            Wave::new(0.05, 0.7 + kf, 1.1 - 0.3 * kf, kf, 0.5)
                .expect("valid wave")
                .into(),
        );
        terms.push(
            Bump::new(0.2, 3.0 * kf - 3.0, 2.0 - kf, 0.8)
                .expect("valid bump")
                .into(),
        );
    }
    let sum_enum: Sum<Analytic> = Sum::new(terms.clone());
    let sum_boxed: Sum = terms
        .iter()
        .map(|t| Box::new(*t) as Box<dyn Terrain>)
        .collect();
    bench_one(c, "terrain/sum_3waves_3bumps_enum", &sum_enum, &pts);
    bench_one(c, "terrain/sum_3waves_3bumps_boxed", &sum_boxed, &pts);

    // 20 m × 20 m DEM at 5 cm (401 × 401 nodes, 1.3 MB: random queries miss the caches).
    let geometry = GridGeometry {
        origin_x: -10.0,
        origin_y: -10.0,
        spacing_x: 0.05,
        spacing_y: 0.05,
        ncols: 401,
        nrows: 401,
    };
    let scene: Sum = Sum::new(vec![Box::new(crater) as Box<dyn Terrain>, Box::new(wave)]);
    let grid = Grid::sample_terrain(&scene, geometry).expect("valid grid");
    let bilinear = GridTerrain::new(grid.clone(), Interpolation::Bilinear);
    let bicubic = GridTerrain::new(grid, Interpolation::Bicubic);
    bench_one(c, "terrain/grid_bilinear", &bilinear, &pts);
    bench_one(c, "terrain/grid_bicubic", &bicubic, &pts);

    // The same scene on a 101 × 101 grid (80 kB, cache-resident): interpolation cost alone.
    let small = GridGeometry {
        spacing_x: 0.2,
        spacing_y: 0.2,
        ncols: 101,
        nrows: 101,
        ..geometry
    };
    let grid = Grid::sample_terrain(&scene, small).expect("valid grid");
    let bilinear = GridTerrain::new(grid.clone(), Interpolation::Bilinear);
    let bicubic = GridTerrain::new(grid, Interpolation::Bicubic);
    bench_one(c, "terrain/grid_small_bilinear", &bilinear, &pts);
    bench_one(c, "terrain/grid_small_bicubic", &bicubic, &pts);
}

criterion_group!(benches, terrain_queries);
criterion_main!(benches);
