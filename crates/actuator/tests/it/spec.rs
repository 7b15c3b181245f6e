//! Settings files: serde round trips, defaults, unknown fields.

use roughtraj_actuator::{
    Actuation, ActuationModel, ActuationSpec, Attitude, BodyVelocity, DynamicsSpec,
    Rocky7Actuation, SlipSpec, StageSpec,
};

#[test]
fn rocky7_settings_round_trip_and_fill_defaults() {
    let s = Rocky7Actuation {
        delay_s: 0.04,
        slip: SlipSpec::Constant { fraction: 0.2 },
        ..Default::default()
    };
    let json = serde_json::to_string(&s).unwrap();
    assert_eq!(serde_json::from_str::<Rocky7Actuation>(&json).unwrap(), s);
    let partial: Rocky7Actuation = serde_json::from_str(r#"{"steer_tau_s": 0.3}"#).unwrap();
    assert_eq!(
        partial,
        Rocky7Actuation {
            steer_tau_s: 0.3,
            ..Default::default()
        }
    );
}

#[test]
fn unknown_fields_are_rejected() {
    assert!(serde_json::from_str::<Rocky7Actuation>(r#"{"steer_tau": 0.3}"#).is_err());
    assert!(serde_json::from_str::<StageSpec>(r#"{"kind": "lag", "tau": 0.3}"#).is_err());
    assert!(serde_json::from_str::<SlipSpec>(r#"{"kind": "constant", "s": 0.3}"#).is_err());
}

#[test]
fn a_general_spec_builds_a_working_model() {
    let json = r#"{
        "wheels": [
            {"x_m": 0.0, "y_m": 0.25},
            {"x_m": 0.0, "y_m": -0.25},
            {"x_m": 0.5, "y_m": 0.0, "steered": true}
        ],
        "drive": [{"kind": "delay", "delay_s": 0.02, "min_dt_s": 0.01}, {"kind": "lag", "tau_s": 0.1}],
        "steer": [{"kind": "saturation", "min": -0.5, "max": 0.5}, {"kind": "rate_limit", "max_rate": 2.0}],
        "slip": {"kind": "table", "slope_rad": [0.0, 0.5], "slip": [0.0, 0.5]}
    }"#;
    let spec: ActuationSpec = serde_json::from_str(json).unwrap();
    assert_eq!(spec.drive.stages.len(), 2);
    let mut model = Actuation::from_spec(&spec).unwrap();
    assert!(!model.is_identity());
    let mut last = BodyVelocity::default();
    for _ in 0..400 {
        last = model
            .step(0.01, BodyVelocity::new(1.0, 0.4), Attitude::default())
            .unwrap();
    }
    assert!(
        (last.v - 1.0).abs() < 1e-9 && (last.omega - 0.4).abs() < 1e-9,
        "{last:?}"
    );
    // 0.25 rad of pitch: half of the table's 0.5 slip at 0.5 rad.
    let mut sloped = BodyVelocity::default();
    for _ in 0..400 {
        sloped = model
            .step(0.01, BodyVelocity::new(1.0, 0.4), Attitude::new(0.0, 0.25))
            .unwrap();
    }
    assert!((sloped.v - 0.75).abs() < 1e-9, "{sloped:?}");
}

#[test]
fn rocky7_settings_expand_to_the_documented_pipelines() {
    let spec = Rocky7Actuation {
        delay_s: 0.1,
        ..Default::default()
    }
    .spec()
    .unwrap();
    assert_eq!(spec.wheels.len(), 6);
    assert_eq!(spec.wheels.iter().filter(|w| w.steered).count(), 2);
    let delay = StageSpec::Delay {
        delay_s: 0.1,
        min_dt_s: 1e-3,
    };
    assert_eq!(
        spec.drive,
        DynamicsSpec {
            stages: vec![
                delay.clone(),
                StageSpec::Lag {
                    tau_s: 0.1,
                    hold: roughtraj_actuator::Hold::Cubic,
                }
            ]
        }
    );
    let limit = std::f64::consts::FRAC_PI_3;
    assert_eq!(
        spec.steer,
        DynamicsSpec {
            stages: vec![
                delay,
                StageSpec::Saturation {
                    min: Some(-limit),
                    max: Some(limit)
                },
                StageSpec::Lag {
                    tau_s: 0.2,
                    hold: roughtraj_actuator::Hold::Cubic,
                },
            ]
        }
    );
}
