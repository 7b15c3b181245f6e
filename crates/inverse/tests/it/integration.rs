//! Every solution's integration-error estimate, against a fine-step reference of the same
//! controls; the option that turns a large one into an error.

use roughtraj_actuator::{Actuation, Rocky7Actuation};
use roughtraj_forward::{Controls, Integrator, SimOptions, Simulator, StartState};
use roughtraj_inverse::{Generator, GeneratorOptions, InverseError, Plan};
use roughtraj_suspension::{ContactModel, RockerBogie, SettleOptions, Settler};

use crate::common::{CRATER_GOAL as GOAL, crater, origin};

fn settler() -> Settler<RockerBogie> {
    Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Disc,
        SettleOptions::default(),
    )
    .unwrap()
}

fn generator(
    actuation: &Actuation,
    sim: SimOptions,
    options: GeneratorOptions,
) -> Generator<RockerBogie, Actuation> {
    Generator::new(settler(), actuation.clone(), sim, options).unwrap()
}

/// The true integration error of the solution's controls: its terminal position against RK4
/// with 2 mm / 2 ms steps (fixed steps, no step rule, every stage settled).
fn true_error(actuation: &Actuation, solution: &Plan, start: &StartState) -> f64 {
    let fine = SimOptions {
        integrator: Integrator::Rk4,
        max_ds_m: 0.002,
        max_dt_s: 0.002,
        predict_third_stage: false,
        ..SimOptions::default()
    };
    let mut sim = Simulator::new(settler(), actuation.clone(), fine).unwrap();
    let r = sim
        .simulate_terminal(&crater(), start, solution.controls(), None)
        .unwrap();
    let end = solution.trajectory.terminal().unwrap();
    (end.x - r.x).hypot(end.y - r.y)
}

#[test]
fn the_estimate_matches_the_true_integration_error() {
    let lag = Actuation::rocky7(&Rocky7Actuation::default()).unwrap();
    let ideal = Actuation::rocky7_ideal();
    let paper_steps = SimOptions::paper();
    for (name, actuation, sim) in [
        ("euler 2.5 cm, ideal", &ideal, paper_steps),
        ("default, ideal", &ideal, SimOptions::default()),
        ("default, lag", &lag, SimOptions::default()),
        (
            "rk4 10 cm, lag",
            &lag,
            SimOptions {
                max_ds_m: 0.1,
                max_dt_s: 0.1,
                actuator_step_fraction: 1e9,
                ..SimOptions::default()
            },
        ),
    ] {
        let mut g = generator(actuation, sim, GeneratorOptions::default());
        let start = origin(1.0);
        let solution = match g.generate(&crater(), &start, &GOAL) {
            Ok(s) => s,
            Err(e) => panic!("{name}: {e}"),
        };
        let estimate = solution.integration.expect("estimated");
        let truth = true_error(actuation, &solution, &start);
        let ratio = estimate.position_m / truth;
        assert!(
            (0.6..1.6).contains(&ratio),
            "{name}: estimate {:.3e} m, true {truth:.3e} m",
            estimate.position_m
        );
        assert_eq!(estimate.steps + 1, solution.trajectory.samples.len());
    }
}

#[test]
fn the_default_model_is_true_to_a_quarter_of_the_tolerance_on_the_crater() {
    let lag = Actuation::rocky7(&Rocky7Actuation::default()).unwrap();
    for actuation in [Actuation::rocky7_ideal(), lag] {
        let mut g = generator(
            &actuation,
            SimOptions::default(),
            GeneratorOptions::default(),
        );
        let start = origin(1.0);
        let solution = g.generate(&crater(), &start, &GOAL).unwrap();
        let truth = true_error(&actuation, &solution, &start);
        assert!(truth < 0.25e-3, "integration error {truth:e} m");
        let estimate = solution.integration.unwrap();
        assert!(estimate.within_tolerance && estimate.position_m < 0.25e-3);
    }
}

#[test]
fn the_papers_euler_steps_are_flagged_and_can_be_refused() {
    let ideal = Actuation::rocky7_ideal();
    let mut g = generator(&ideal, SimOptions::paper(), GeneratorOptions::default());
    let solution = g.generate(&crater(), &origin(1.0), &GOAL).unwrap();
    let estimate = solution.integration.unwrap();
    // The plan meets 1 mm in its own model, but that model is ~3 cm off the continuous one.
    assert!(solution.converged());
    assert!(!estimate.within_tolerance, "{estimate:?}");
    assert!(estimate.position_m > 0.01);

    let strict = GeneratorOptions {
        reject_integration_error: true,
        ..GeneratorOptions::default()
    };
    let mut g = generator(&ideal, SimOptions::paper(), strict);
    match g.generate(&crater(), &origin(1.0), &GOAL) {
        Err(InverseError::IntegrationError { estimate, solution }) => {
            assert!(!estimate.within_tolerance);
            assert!(solution.converged());
            assert!(
                InverseError::IntegrationError { estimate, solution }
                    .to_string()
                    .contains("integration error")
            );
        }
        other => panic!("expected IntegrationError, got {other:?}"),
    }

    let unchecked = GeneratorOptions {
        check_integration: false,
        ..GeneratorOptions::default()
    };
    let mut g = generator(&ideal, SimOptions::default(), unchecked);
    let solution = g.generate(&crater(), &origin(1.0), &GOAL).unwrap();
    assert!(solution.integration.is_none());
}

#[test]
fn flat_and_full_models_agree_on_flat_ground() {
    // The default flat (2D) model and the 3D model integrate alike (same integrator, same
    // steps). On flat ground Rocky 7 sits at a constant attitude (θ₀ ≈ −7.5e-5 rad, φ₀ ≈ 0):
    // the 3D model's motion is the flat model's with v scaled by cos θ₀ and ω by cos φ₀/cos θ₀,
    // so with the controls scaled so, the two must agree to 1e-9 m. (Unscaled they differ by
    // (1 − cos θ₀) ≈ 2.8e-9 of the distance, the rover's physical tilt.)
    let ideal = Actuation::rocky7_ideal();
    let mut g = generator(&ideal, SimOptions::default(), GeneratorOptions::default());
    let flat = g.solve_flat(&origin(1.0), &GOAL).unwrap();
    let plane = roughtraj_terrain::Plane::FLAT;
    let start = origin(1.0);
    let c = &flat.controls;
    let (p, t_f) = (c.params(), c.duration());
    let d = (GOAL.v - c.v0()) / t_f;
    let original = roughtraj_forward::PolynomialControls::cubic_linear(
        c.v0(),
        0.0,
        [p[0], p[1], p[2], d],
        t_f,
    )
    .unwrap();
    let n = g.simulator().step_count(&plane, &original).unwrap();
    let three_d = g
        .simulator()
        .simulate_terminal(&plane, &start, &original, Some(n))
        .unwrap();
    let (cp, cr) = (three_d.pitch.cos(), three_d.roll.cos());
    assert!(three_d.pitch.abs() < 1e-4 && three_d.roll.abs() < 1e-6);
    let k = cr / cp;
    let scaled = roughtraj_forward::PolynomialControls::cubic_linear(
        cp * c.v0(),
        0.0,
        [k * p[0], k * p[1], k * p[2], cp * d],
        t_f,
    )
    .unwrap();
    let scaled_start = StartState::new(start.pose, roughtraj_actuator::BodyVelocity::new(cp, 0.0));
    let two_d = g
        .flat_simulator()
        .simulate_terminal(&plane, &scaled_start, &scaled, Some(n))
        .unwrap();
    let e = (two_d.x - three_d.x).hypot(two_d.y - three_d.y);
    assert!(e <= 1e-9, "flat vs 3D on flat ground: {e:e} m");
    assert!((two_d.yaw - three_d.yaw).abs() <= 1e-9);
}
