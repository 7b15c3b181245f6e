//! Criterion benchmarks for roughtraj-inverse: a flat planar solve of a typical goal (8 m ahead,
//! 3 m left, yaw 0.5 rad) on each flat model, the 150-goal planar grid (`inverse/planar/...`),
//! and the full §6.1 crater generation (2D seed + 3D solve) with ideal actuators and with lag
//! (0.1 s / 0.2 s) and 5% slip. Iteration counts are printed at set-up.
use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use roughtraj_benches::planar;
use roughtraj_benches::setup::{ActuatorVariant, crater, crater_goal, origin, rocky7_generator};
use roughtraj_inverse::{FlatModel, Goal};

fn inverse(c: &mut Criterion) {
    let start = origin(1.0);
    let planar_goal = Goal {
        x: 8.0,
        y: 3.0,
        yaw: 0.5,
        v: 1.0,
        omega: 0.0,
    };
    let mut generator =
        rocky7_generator(ActuatorVariant::Ideal.actuation().expect("ideal")).expect("generator");
    let stage = generator
        .solve_flat(&start, &planar_goal)
        .expect("flat solve");
    eprintln!(
        "inverse/flat_8m_3m: {} iterations, {} simulations",
        stage.iterations, stage.simulations
    );
    c.bench_function("inverse/flat_8m_3m", |b| {
        b.iter(|| black_box(generator.solve_flat(&start, black_box(&planar_goal))))
    });
    let mut fast = roughtraj_benches::planar::generator(FlatModel::Simulated).expect("generator");
    let stage = fast.solve_flat(&start, &planar_goal).expect("flat solve");
    eprintln!(
        "inverse/flat_8m_3m_rk4_20cm: {} iterations, {} simulations",
        stage.iterations, stage.simulations
    );
    c.bench_function("inverse/flat_8m_3m_rk4_20cm", |b| {
        b.iter(|| black_box(fast.solve_flat(&start, black_box(&planar_goal))))
    });

    // The planar solve on the closed-form flat model (GeneratorOptions::fast_flat) and the
    // 150-goal grid on both flat models (one iteration = 150 solves).
    let mut group = c.benchmark_group("inverse/planar");
    let mut closed = planar::generator(FlatModel::ClosedForm).expect("generator");
    let stage = closed.solve_flat(&start, &planar_goal).expect("flat solve");
    eprintln!(
        "inverse/planar/closed_form_8m_3m: {} iterations, {} evaluations",
        stage.iterations, stage.simulations
    );
    group.bench_function("closed_form_8m_3m", |b| {
        b.iter(|| black_box(closed.solve_flat(&start, black_box(&planar_goal))))
    });
    let goals = planar::grid();
    for (name, model) in [
        ("grid_closed_form", FlatModel::ClosedForm),
        ("grid_rk4_20cm", FlatModel::Simulated),
    ] {
        let mut generator = planar::generator(model).expect("generator");
        group.bench_function(name, |b| {
            b.iter(|| {
                for g in &goals {
                    let _ = black_box(generator.solve_flat(&start, black_box(g)));
                }
            })
        });
    }
    group.finish();

    let terrain = crater().expect("crater");
    let goal = crater_goal().expect("the crater example");
    let mut group = c.benchmark_group("inverse/crater");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(4));
    for variant in [ActuatorVariant::Ideal, ActuatorVariant::LagAndSlip] {
        let mut generator =
            rocky7_generator(variant.actuation().expect("actuation")).expect("generator");
        let s = generator
            .generate(&terrain, &start, &goal)
            .expect("converges");
        eprintln!(
            "inverse/crater/{variant:?}: flat {} iterations, 3D {} iterations, {} simulations",
            s.flat.iterations, s.stage.iterations, s.stage.simulations
        );
        group.bench_function(format!("{variant:?}"), |b| {
            b.iter(|| black_box(generator.generate(&terrain, &start, black_box(&goal))))
        });
    }
    group.finish();
}

criterion_group!(benches, inverse);
criterion_main!(benches);
