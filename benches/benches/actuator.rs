//! Criterion benchmarks for roughtraj-actuator: one `Actuation::step` of the Rocky 7 preset.
#![allow(missing_docs, clippy::unwrap_used)]
use criterion::{Criterion, criterion_group, criterion_main};
use roughtraj_actuator::{
    Actuation, ActuationModel, Attitude, BodyVelocity, Rocky7Actuation, SlipSpec,
};
use std::hint::black_box;

fn bench_model(c: &mut Criterion, name: &str, mut model: Actuation) {
    model.reset(BodyVelocity::new(0.5, 0.0)).unwrap();
    let mut k = 0_u32;
    c.bench_function(name, |b| {
        b.iter(|| {
            // A slowly varying command keeps the steering and drive lags busy, and the attitude
            // changes every step as it does on rough terrain (no cached slip).
            k = k.wrapping_add(1);
            let phase = f64::from(k % 64) / 64.0;
            let omega = 0.5 * phase;
            let command = BodyVelocity::new(0.5, omega);
            let attitude = Attitude::new(0.05 + 0.02 * phase, -0.1 + 0.03 * phase);
            black_box(
                model
                    .step(black_box(0.01), black_box(command), attitude)
                    .unwrap(),
            )
        });
    });
}

fn actuation_step(c: &mut Criterion) {
    let default = Actuation::rocky7(&Rocky7Actuation::default()).unwrap();
    bench_model(c, "actuator/rocky7_step_default", default);
    let delayed_slope = Actuation::rocky7(&Rocky7Actuation {
        delay_s: 0.05,
        slip: SlipSpec::Slope {
            k: 1.0,
            n: 2.0,
            c: 0.1,
        },
        ..Default::default()
    })
    .unwrap();
    bench_model(
        c,
        "actuator/rocky7_step_delay50ms_slope_slip",
        delayed_slope,
    );
    bench_model(c, "actuator/rocky7_step_ideal", Actuation::rocky7_ideal());
}

criterion_group!(benches, actuation_step);
criterion_main!(benches);
