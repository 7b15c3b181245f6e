//! Criterion benchmarks for roughtraj-forward: a Rocky 7 forward simulation of about 7 m over
//! the §6.1 crater (the converged 3D solution's controls), terminal-only, Euler and RK4, at
//! distance steps of 2.5 cm and 2 cm. Throughput is reported in simulation steps.
use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use roughtraj_actuator::Actuation;
use roughtraj_benches::setup::{
    ActuatorVariant, crater, crater_goal, origin, rocky7_generator, rocky7_settler,
};
use roughtraj_forward::{Controls, Integrator, SimOptions, Simulator};

fn forward_crater(c: &mut Criterion) {
    let terrain = crater().expect("valid crater");
    let goal = crater_goal().expect("the crater example");
    let start = origin(1.0);
    let solution = rocky7_generator(Actuation::rocky7_ideal())
        .expect("generator")
        .generate(&terrain, &start, &goal)
        .expect("the crater solve converges");
    let controls = *solution.controls();
    let mut group = c.benchmark_group("forward/crater_7m");
    for (name, integrator, ds) in [
        ("euler_2.5cm", Integrator::Euler, 0.025),
        ("euler_2cm", Integrator::Euler, 0.02),
        ("rk4_2.5cm", Integrator::Rk4, 0.025),
    ] {
        let options = SimOptions {
            integrator,
            max_ds_m: ds,
            ..SimOptions::default()
        };
        let mut sim =
            Simulator::new(rocky7_settler(), Actuation::rocky7_ideal(), options).expect("sim");
        let steps = sim.step_count(&terrain, &controls).expect("steps");
        let end = sim
            .simulate_terminal(&terrain, &start, &controls, None)
            .expect("simulates");
        eprintln!(
            "forward/crater_7m/{name}: {steps} steps, arc {:.3} m",
            end.arc_length
        );
        group.throughput(Throughput::Elements(steps as u64));
        group.bench_function(name, |b| {
            b.iter(|| {
                black_box(sim.simulate_terminal(&terrain, &start, black_box(&controls), None))
            })
        });
    }
    group.finish();
}

/// The default model (RK4) with and without exact derivatives (tangent propagation), ideal
/// actuators and lag + slip: the cost of one `simulate_terminal_jacobian` against one
/// `simulate_terminal` of the same controls and step count.
fn forward_crater_jacobian(c: &mut Criterion) {
    let terrain = crater().expect("valid crater");
    let start = origin(1.0);
    let solution = rocky7_generator(Actuation::rocky7_ideal())
        .expect("generator")
        .generate(
            &terrain,
            &start,
            &crater_goal().expect("the crater example"),
        )
        .expect("the crater solve converges");
    let controls = *solution.controls();
    let mut group = c.benchmark_group("forward/crater_default");
    for variant in [ActuatorVariant::Ideal, ActuatorVariant::LagAndSlip] {
        let actuation = variant.actuation().expect("actuation");
        let mut sim =
            Simulator::new(rocky7_settler(), actuation, SimOptions::default()).expect("sim");
        let steps = sim.step_count(&terrain, &controls).expect("steps");
        eprintln!(
            "forward/crater_default/{variant:?}: {steps} steps, {} parameters",
            controls.params().len()
        );
        group.throughput(Throughput::Elements(steps as u64));
        group.bench_function(format!("{variant:?}/terminal"), |b| {
            b.iter(|| {
                black_box(sim.simulate_terminal(
                    &terrain,
                    &start,
                    black_box(&controls),
                    Some(steps),
                ))
            })
        });
        group.bench_function(format!("{variant:?}/terminal_jacobian"), |b| {
            b.iter(|| {
                black_box(sim.simulate_terminal_jacobian(
                    &terrain,
                    &start,
                    black_box(&controls),
                    Some(steps),
                ))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, forward_crater, forward_crater_jacobian);
criterion_main!(benches);
