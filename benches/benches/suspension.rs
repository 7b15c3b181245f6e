//! Criterion benchmarks for roughtraj-suspension: Rocky 7 settles with the disc contact model,
//! cold (no seed: best-fit-plane guess) and warm (seeded from the configuration settled 2 cm
//! away), on the oracle's two-wave analytic terrain and on a bicubic grid sampled from it; and the
//! forward simulator's pattern, a chain of settles 2.5 cm apart each seeded by the previous one;
//! and the sensitivity (implicit-function-theorem derivatives) of a settled configuration; and
//! the active-set settle when a joint limit is hit (a bogie at its stop on a step, its rear
//! wheel lifted), cold and warm.
use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use roughtraj_suspension::{
    Configuration, ContactModel, JointLimit, PlanarPose, RockerBogie, RockerBogieGeometry,
    SettleOptions, Settler,
};
use roughtraj_terrain::{
    Domain, Grid, GridGeometry, GridTerrain, Interpolation, Terrain, TerrainError, TerrainSample,
};
use roughtraj_testkit::{SeededRng, oracle_waves};

const N: usize = 64;

/// N pseudo-random poses in [−1.4, 1.4]² × (−π, π) (roughtraj-testkit's generator, fixed
/// seed).
fn poses() -> Vec<PlanarPose> {
    let mut rng = SeededRng::new(0x9E37_79B9_7F4A_7C15);
    (0..N)
        .map(|_| PlanarPose {
            x: rng.uniform(-1.4, 1.4),
            y: rng.uniform(-1.4, 1.4),
            yaw: rng.uniform(-std::f64::consts::PI, std::f64::consts::PI),
        })
        .collect()
}

fn bench_terrain<T: Terrain>(c: &mut Criterion, name: &str, terrain: &T) {
    let poses = poses();
    let mut settler = Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Disc,
        SettleOptions::default(),
    )
    .expect("Rocky 7 with the default options is a valid settler");
    // Seeds: each pose's configuration settled 2 cm behind it along its heading.
    let seeds: Vec<Configuration> = poses
        .iter()
        .map(|p| {
            let behind = PlanarPose {
                x: p.x - 0.02 * p.yaw.cos(),
                y: p.y - 0.02 * p.yaw.sin(),
                yaw: p.yaw,
            };
            settler.settle(terrain, behind, None, &[]).expect("settles")
        })
        .collect();
    let mut k = 0usize;
    c.bench_function(&format!("suspension/rocky7_disc_cold/{name}"), |b| {
        b.iter(|| {
            k = (k + 1) % N;
            black_box(settler.settle(terrain, black_box(poses[k]), None, &[]))
        })
    });
    c.bench_function(&format!("suspension/rocky7_disc_warm_2cm/{name}"), |b| {
        b.iter(|| {
            k = (k + 1) % N;
            black_box(settler.settle(terrain, black_box(poses[k]), Some(&seeds[k]), &[]))
        })
    });
    // The implicit-function-theorem sensitivity of a settled configuration (what an exact
    // trajectory Jacobian needs per settle), next to the warm settle it follows.
    let settled: Vec<Configuration> = poses
        .iter()
        .zip(&seeds)
        .map(|(p, s)| settler.settle(terrain, *p, Some(s), &[]).expect("settles"))
        .collect();
    c.bench_function(&format!("suspension/rocky7_disc_sensitivity/{name}"), |b| {
        b.iter(|| {
            k = (k + 1) % N;
            black_box(settler.sensitivity(terrain, black_box(&settled[k]), &[]))
        })
    });
    // The forward simulator's pattern: 2.5 cm steps along a gentle curve, each settle seeded
    // by the previous configuration (the path wraps around after 200 steps).
    let path: Vec<PlanarPose> = {
        let mut pose = PlanarPose {
            x: -1.2,
            y: -0.9,
            yaw: 0.6,
        };
        (0..200)
            .map(|_| {
                pose.x += 0.025 * pose.yaw.cos();
                pose.y += 0.025 * pose.yaw.sin();
                pose.yaw += 0.004;
                pose
            })
            .collect()
    };
    let mut step = 0usize;
    let mut previous = settler
        .settle(terrain, path[0], None, &[])
        .expect("settles");
    c.bench_function(&format!("suspension/rocky7_disc_chain_2p5cm/{name}"), |b| {
        b.iter(|| {
            step = (step + 1) % path.len();
            let seed = if step == 0 { None } else { Some(&previous) };
            if let Ok(next) = settler.settle(terrain, black_box(path[step]), seed, &[]) {
                previous = next;
            }
            black_box(previous.z)
        })
    });
    let mut vertical = Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Vertical,
        SettleOptions::default(),
    )
    .expect("Rocky 7 with the default options is a valid settler");
    c.bench_function(
        &format!("suspension/rocky7_vertical_warm_2cm/{name}"),
        |b| {
            b.iter(|| {
                k = (k + 1) % N;
                black_box(vertical.settle(terrain, black_box(poses[k]), Some(&seeds[k]), &[]))
            })
        },
    );
}

/// A smooth 6 cm step on the left half: `h = H·σ(x/w)·σ(y/w_y)`, `σ(u) = (1 + tanh u)/2`
/// (w = 5 cm, w_y = 4 cm), as in the suspension crate's limit tests.
#[derive(Debug, Clone, Copy)]
struct LeftStep;

impl Terrain for LeftStep {
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        let (h, w, wy) = (0.06, 0.05, 0.04);
        let (tx, ty) = ((x / w).tanh(), (y / wy).tanh());
        let (sx, sy) = (0.5 * (1.0 + tx), 0.5 * (1.0 + ty));
        Ok(TerrainSample {
            height: h * sx * sy,
            dz_dx: h * sy * 0.5 * (1.0 - tx * tx) / w,
            dz_dy: h * sx * 0.5 * (1.0 - ty * ty) / wy,
        })
    }
    fn domain(&self) -> Domain {
        Domain::Unbounded
    }
}

/// Rocky 7 with ±0.2 rad bogie stops on the step: poses from 3 cm behind to 3 cm ahead of the
/// step's middle, where the left bogie rests on its stop and the rear wheel hangs. Cold (one
/// set change per settle: the lock and the lift) and warm from the locked configuration 1 cm
/// behind (the seed's set holds: no change).
fn bench_limits(c: &mut Criterion) {
    let mut geometry = RockerBogieGeometry::rocky7();
    geometry.bogie_limit = JointLimit::symmetric(0.2);
    let mut settler = Settler::new(
        RockerBogie::new(geometry).expect("valid geometry"),
        ContactModel::Disc,
        SettleOptions::default(),
    )
    .expect("Rocky 7 with the default options is a valid settler");
    let poses: Vec<PlanarPose> = (0..N)
        .map(|i| PlanarPose {
            x: -0.03 + 0.06 * i as f64 / N as f64,
            y: 0.0,
            yaw: 0.0,
        })
        .collect();
    let seeds: Vec<Configuration> = poses
        .iter()
        .map(|p| {
            let behind = PlanarPose {
                x: p.x - 0.01,
                ..*p
            };
            let s = settler
                .settle(&LeftStep, behind, None, &[])
                .expect("settles");
            assert!(
                s.joint_at_limit(2) && !s.wheel_in_contact(2),
                "the bogie is at its stop"
            );
            s
        })
        .collect();
    let mut k = 0usize;
    c.bench_function("suspension/rocky7_disc_cold_bogie_at_limit/step", |b| {
        b.iter(|| {
            k = (k + 1) % N;
            black_box(settler.settle(&LeftStep, black_box(poses[k]), None, &[]))
        })
    });
    c.bench_function("suspension/rocky7_disc_warm_1cm_bogie_at_limit/step", |b| {
        b.iter(|| {
            k = (k + 1) % N;
            black_box(settler.settle(&LeftStep, black_box(poses[k]), Some(&seeds[k]), &[]))
        })
    });
}

fn benches(c: &mut Criterion) {
    let analytic = oracle_waves().expect("finite waves");
    bench_terrain(c, "two_waves", &analytic);
    // 2 cm bicubic grid over [−2.5, 2.5]² sampled from the same surface.
    let geometry = GridGeometry {
        origin_x: -2.5,
        origin_y: -2.5,
        spacing_x: 0.02,
        spacing_y: 0.02,
        ncols: 251,
        nrows: 251,
    };
    let grid = Grid::sample_terrain(&analytic, geometry).expect("grid");
    bench_terrain(
        c,
        "bicubic_grid_2cm",
        &GridTerrain::new(grid, Interpolation::Bicubic),
    );
    bench_limits(c);
}

criterion_group!(suspension, benches);
criterion_main!(suspension);
