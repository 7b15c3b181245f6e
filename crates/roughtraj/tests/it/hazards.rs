//! Hazards along planned trajectories: unchanged plans without limits, violations found where
//! the trajectory's own samples say, and `reject_hazards` turning them into the typed error.

use std::path::Path;

use roughtraj::hazards::HazardMeasure;
use roughtraj::suspension::hazard::HazardLimits;
use roughtraj::{PlanError, Planner, Scenario};

/// The crater demo's planner, with `limits` on the vehicle and `reject_hazards` as given.
fn crater_planner(limits: HazardLimits, reject: bool) -> (Scenario, Planner) {
    let mut scenario = Scenario::crater_demo();
    scenario.solver.reject_hazards = reject;
    let terrain = scenario.terrain.build(Path::new(".")).unwrap();
    let mut vehicle = scenario.vehicle.build().unwrap();
    vehicle.limits = limits;
    let planner = Planner::new(terrain, vehicle, scenario.solver.clone()).unwrap();
    (scenario, planner)
}

#[test]
fn without_limits_the_checked_plan_is_the_plan_and_reports_no_violation() {
    let (scenario, mut planner) = crater_planner(HazardLimits::default(), true);
    let plain = planner.plan_scenario(&scenario).unwrap();
    let checked = planner.plan_checked(&scenario.request()).unwrap();
    assert_eq!(checked.solution.trajectory, plain.trajectory);
    assert_eq!(checked.solution.controls(), plain.controls());
    assert_eq!(checked.solution.stage.iterations, 3);
    let h = &checked.hazards;
    assert!(h.violations.is_empty());
    assert_eq!(h.samples.len(), plain.trajectory.samples.len());
    assert!(h.samples.iter().all(Option::is_some));
    // The worst roll and pitch are the trajectory's own largest magnitudes, where they are.
    for (measure, values) in [
        (
            HazardMeasure::Roll,
            plain
                .trajectory
                .samples
                .iter()
                .map(|s| s.roll.abs())
                .collect::<Vec<f64>>(),
        ),
        (
            HazardMeasure::Pitch,
            plain
                .trajectory
                .samples
                .iter()
                .map(|s| s.pitch.abs())
                .collect(),
        ),
    ] {
        let (index, largest) = values
            .into_iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        let worst = h.summary(measure).unwrap().worst.unwrap();
        assert_eq!((worst.sample, worst.value), (index, largest));
        let s = &plain.trajectory.samples[index];
        assert_eq!((worst.t_s, worst.x_m, worst.y_m), (s.t, s.x, s.y));
    }
    // On the crater walls Rocky 7 stays stable, above the ground, within its joint limits,
    // with every wheel on the ground.
    let margin = h
        .summary(HazardMeasure::StabilityMargin)
        .unwrap()
        .worst
        .unwrap();
    assert!(margin.value > 0.2 && margin.value < 1.0, "{}", margin.value);
    let clearance = h.summary(HazardMeasure::Clearance).unwrap().worst.unwrap();
    assert!(
        clearance.value > 0.05 && clearance.value < 0.175,
        "{}",
        clearance.value
    );
    assert!(
        h.summary(HazardMeasure::JointMargin)
            .unwrap()
            .worst
            .unwrap()
            .value
            > 0.0
    );
    assert_eq!(
        h.summary(HazardMeasure::LiftedWheels)
            .unwrap()
            .worst
            .unwrap()
            .value,
        0.0
    );
    assert!((0..h.samples.len()).all(|i| h.flags(i) == 0));
}

#[test]
fn a_tight_pitch_limit_is_reported_where_the_trajectory_exceeds_it() {
    let limit = 0.15;
    let (scenario, mut planner) = crater_planner(
        HazardLimits {
            max_pitch_rad: Some(limit),
            ..HazardLimits::default()
        },
        false,
    );
    let checked = planner.plan_checked(&scenario.request()).unwrap();
    let samples = &checked.solution.trajectory.samples;
    let over: Vec<usize> = (0..samples.len())
        .filter(|&i| samples[i].pitch.abs() > limit)
        .collect();
    assert!(
        !over.is_empty(),
        "the crater wall pitches Rocky 7 beyond 0.15 rad"
    );
    let v = &checked.hazards.violations;
    assert_eq!(v.len(), 1);
    assert_eq!(v[0].measure, HazardMeasure::Pitch);
    assert_eq!(v[0].limit, limit);
    assert_eq!(v[0].first.sample, over[0]);
    assert_eq!(v[0].samples, over.len());
    for i in 0..samples.len() {
        assert_eq!(
            checked.hazards.flags(i),
            if over.contains(&i) { 2 } else { 0 }
        );
    }
    assert!(v[0].to_string().contains("pitch"), "{}", v[0]);
}

#[test]
fn reject_hazards_turns_a_violation_into_the_typed_error() {
    let limits = HazardLimits {
        max_pitch_rad: Some(0.15),
        min_clearance_m: Some(0.17),
        ..HazardLimits::default()
    };
    let (scenario, mut planner) = crater_planner(limits, true);
    let Err(PlanError::HazardLimit(r)) = planner.plan_checked(&scenario.request()) else {
        panic!("expected the hazard rejection");
    };
    // The offending sample is the first one violating either limit, from its own numbers.
    let samples = &r.solution.trajectory.samples;
    let first = r
        .report
        .violations
        .iter()
        .map(|v| v.first.sample)
        .min()
        .unwrap();
    assert_eq!(r.sample, first);
    let s = &samples[r.sample];
    assert_eq!((r.t_s, r.x_m, r.y_m), (s.t, s.x, s.y));
    match r.measure {
        HazardMeasure::Pitch => {
            assert_eq!(r.limit, 0.15);
            assert_eq!(r.value, s.pitch.abs());
            assert!(samples[..r.sample].iter().all(|s| s.pitch.abs() <= 0.15));
        }
        HazardMeasure::Clearance => {
            assert_eq!(r.limit, 0.17);
            assert!(r.value < 0.17);
        }
        other => panic!("unexpected measure {other}"),
    }
    assert!(r.solution.converged());
    let message = r.to_string();
    assert!(
        message.contains(&format!("sample {}", r.sample)) && message.contains(r.measure.name()),
        "{message}"
    );
    // The scenario's `[solver] reject_hazards` is the switch.
    let text = Scenario::crater_demo().to_toml_string().unwrap();
    assert!(text.contains("reject_hazards = false"), "{text}");
    let text = text.replace("reject_hazards = false", "reject_hazards = true");
    let parsed = Scenario::from_toml_str(&text, Path::new("s.toml")).unwrap();
    assert!(parsed.solver.reject_hazards);
}
