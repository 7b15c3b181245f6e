//! The whole actuation model: identity, steady states, lags through the kinematics, slip,
//! determinism, errors.

use proptest::prelude::*;
use roughtraj_actuator::{
    Actuation, ActuationModel, ActuatorError, Attitude, BodyVelocity, Dynamics, Hold,
    Rocky7Actuation, Saturation, Slip, SlipSpec, Stage, WheelLayout,
};

const L: f64 = 0.40875;
const W: f64 = 0.2;

fn command_strategy() -> impl Strategy<Value = Vec<(f64, f64, f64)>> {
    proptest::collection::vec((-3.0..3.0f64, -4.0..4.0f64, 1e-4..0.5f64), 1..40)
}

proptest! {
    #[test]
    fn ideal_actuators_without_slip_return_the_command_bit_for_bit(
        v0 in -2.0..2.0f64, w0 in -2.0..2.0f64, steps in command_strategy(),
        roll in -0.5..0.5f64, pitch in -0.5..0.5f64,
    ) {
        let mut model = Actuation::rocky7_ideal();
        prop_assert!(model.is_identity());
        model.reset(BodyVelocity::new(v0, w0)).unwrap();
        for (v, omega, dt) in steps {
            let command = BodyVelocity::new(v, omega);
            let achieved = model.step(dt, command, Attitude::new(roll, pitch)).unwrap();
            prop_assert_eq!(achieved.v.to_bits(), v.to_bits());
            prop_assert_eq!(achieved.omega.to_bits(), omega.to_bits());
        }
    }

    #[test]
    fn identity_actuators_through_the_kinematics_reproduce_the_command(
        steps in command_strategy(),
    ) {
        // Saturation at ±1e300 acts as the identity but is not flagged as one, so the full
        // forward → inverse round trip runs.
        let wide = Dynamics::new(vec![Stage::Saturation(Saturation::symmetric(1e300).unwrap())]);
        let mut model = Actuation::new(WheelLayout::rocky7(), wide.clone(), wide, Slip::None);
        prop_assert!(!model.is_identity());
        for (v, omega, dt) in steps {
            let a = model.step(dt, BodyVelocity::new(v, omega), Attitude::default()).unwrap();
            let scale = 1.0 + v.abs() + omega.abs();
            prop_assert!((a.v - v).abs() < 1e-14 * scale);
            prop_assert!((a.omega - omega).abs() < 1e-14 * scale);
            prop_assert!(model.last_solution().residual_mps < 1e-14 * scale);
        }
    }

    #[test]
    fn constant_slip_scales_achieved_velocity(s in 0.0..0.95f64, v in -2.0..2.0f64,
                                              omega in -2.0..2.0f64) {
        let layout = WheelLayout::rocky7();
        let mut model = Actuation::new(layout, Dynamics::ideal(), Dynamics::ideal(),
                                       Slip::constant(s).unwrap());
        let a = model.step(0.01, BodyVelocity::new(v, omega), Attitude::default()).unwrap();
        let scale = 1.0 + v.abs() + omega.abs();
        prop_assert!((a.v - (1.0 - s) * v).abs() < 1e-14 * scale);
        prop_assert!((a.omega - (1.0 - s) * omega).abs() < 1e-14 * scale);
    }
}

#[test]
fn reset_is_a_steady_state_of_the_lagged_rocky7() {
    let mut model = Actuation::rocky7(&Rocky7Actuation {
        delay_s: 0.05,
        ..Default::default()
    })
    .unwrap();
    let initial = BodyVelocity::new(0.6, -0.4);
    model.reset(initial).unwrap();
    for _ in 0..50 {
        let a = model.step(0.01, initial, Attitude::default()).unwrap();
        assert!((a.v - initial.v).abs() < 1e-14 && (a.omega - initial.omega).abs() < 1e-14);
    }
}

/// The lag's response at t = k·dt to a command that jumps from 0 to 1 at the first step: with
/// the linear hold the lag sees the command ramp over [0, dt] and then hold, so
/// y(dt) = 1 − (τ/dt)(1 − e^(−dt/τ)) and y(t) = 1 − (1 − y(dt)) e^(−(t − dt)/τ) after.
fn linear_hold_step_response(t: f64, dt: f64, tau: f64) -> f64 {
    let y1 = 1.0 + (tau / dt) * (-dt / tau).exp_m1();
    1.0 - (1.0 - y1) * (-(t - dt) / tau).exp()
}

#[test]
fn steering_angle_lags_toward_the_ackermann_angle() {
    // (A jump in the command: the linear hold's response is the closed form below.)
    let settings = Rocky7Actuation {
        lag_hold: Hold::Linear,
        ..Default::default()
    };
    let mut model = Actuation::rocky7(&settings).unwrap();
    model.reset(BodyVelocity::new(0.5, 0.0)).unwrap();
    let radius = 1.0;
    let command = BodyVelocity::new(0.5, 0.5 / radius);
    let (target_l, target_r) = ((L / (radius - W)).atan(), (L / (radius + W)).atan());
    let dt = 0.01;
    let mut angles = [0.0; 6];
    for k in 1..=200 {
        model.step(dt, command, Attitude::default()).unwrap();
        model.steering_angles(&mut angles);
        let fraction = linear_hold_step_response(f64::from(k) * dt, dt, settings.steer_tau_s);
        assert!((angles[0] - target_l * fraction).abs() < 1e-13, "k = {k}");
        assert!((angles[3] - target_r * fraction).abs() < 1e-13, "k = {k}");
        assert!([1, 2, 4, 5].iter().all(|&i| angles[i] == 0.0));
    }
}

#[test]
fn drive_lag_shapes_the_achieved_speed() {
    // Straight-line acceleration: every wheel's speed, hence v, follows the lag's response to
    // the command's jump (ramped over the first step by the linear hold).
    let settings = Rocky7Actuation {
        drive_tau_s: 0.15,
        lag_hold: Hold::Linear,
        ..Default::default()
    };
    let mut model = Actuation::rocky7(&settings).unwrap();
    let dt = 0.005;
    for k in 1..=200 {
        let a = model
            .step(dt, BodyVelocity::new(1.0, 0.0), Attitude::default())
            .unwrap();
        let expected = linear_hold_step_response(f64::from(k) * dt, dt, 0.15);
        assert!(
            (a.v - expected).abs() < 1e-13 && a.omega.abs() < 1e-15,
            "k = {k}"
        );
    }
}

#[test]
fn steering_is_limited_to_sixty_degrees() {
    let mut model = Actuation::rocky7(&Rocky7Actuation::default()).unwrap();
    // Turning almost in place: the left front wheel's contact velocity (0.05 − 0.2, 0.40875)
    // points backwards, so it rolls backwards steered atan(0.40875 / −0.15) ≈ −69.8°.
    let command = BodyVelocity::new(0.05, 1.0);
    let mut angles = [0.0; 6];
    for _ in 0..500 {
        model.step(0.01, command, Attitude::default()).unwrap();
        model.steering_angles(&mut angles);
        assert!(
            angles
                .iter()
                .all(|a| a.abs() <= std::f64::consts::FRAC_PI_3 + 1e-15)
        );
    }
    assert!(
        (angles[0] + std::f64::consts::FRAC_PI_3).abs() < 1e-9,
        "{}",
        angles[0]
    );
    // With the wheel unable to follow, the vehicle does not achieve the command exactly.
    let a = model.step(0.01, command, Attitude::default()).unwrap();
    assert!((a.omega - 1.0).abs() > 1e-3);
    assert!(model.last_solution().residual_mps > 1e-3);
}

#[test]
fn stopping_holds_the_last_steering_angle() {
    let mut model = Actuation::rocky7(&Rocky7Actuation::default()).unwrap();
    for _ in 0..300 {
        model
            .step(0.01, BodyVelocity::new(0.5, 0.5), Attitude::default())
            .unwrap();
    }
    let mut before = [0.0; 6];
    model.steering_angles(&mut before);
    let mut after = [0.0; 6];
    for _ in 0..100 {
        model
            .step(0.01, BodyVelocity::default(), Attitude::default())
            .unwrap();
    }
    model.steering_angles(&mut after);
    let target = (L / (1.0 - W)).atan();
    assert!((before[0] - target).abs() < 1e-5 && (after[0] - before[0]).abs() < 1e-6);
}

#[test]
fn slope_slip_slows_the_vehicle_on_a_slope() {
    let settings = Rocky7Actuation {
        drive_tau_s: 0.0,
        steer_tau_s: 0.0,
        slip: SlipSpec::Slope {
            k: 1.0,
            n: 2.0,
            c: 0.1,
        },
        ..Default::default()
    };
    let mut model = Actuation::rocky7(&settings).unwrap();
    let a = model
        .step(
            0.01,
            BodyVelocity::new(1.0, 0.2),
            Attitude::new(0.0, 20f64.to_radians()),
        )
        .unwrap();
    // s = 1e-3 · 20² + 0.1 = 0.5.
    assert!((a.v - 0.5).abs() < 1e-12 && (a.omega - 0.1).abs() < 1e-12);
}

#[test]
fn clones_and_resets_replay_bit_for_bit() {
    let settings = Rocky7Actuation {
        delay_s: 0.025,
        ..Default::default()
    };
    let mut model = Actuation::rocky7(&settings).unwrap();
    model.reset(BodyVelocity::new(0.3, 0.1)).unwrap();
    let mut copy = model.clone();
    let run = |m: &mut Actuation| -> Vec<BodyVelocity> {
        (0..120)
            .map(|k| {
                let t = f64::from(k) * 0.01;
                let c = BodyVelocity::new(0.5 + 0.2 * t, 0.8 * (3.0 * t).sin());
                m.step(0.01, c, Attitude::new(0.05, -0.1)).unwrap()
            })
            .collect()
    };
    let first = run(&mut model);
    assert_eq!(run(&mut copy), first);
    model.reset(BodyVelocity::new(0.3, 0.1)).unwrap();
    assert_eq!(run(&mut model), first);
}

#[test]
fn bad_inputs_are_typed_errors() {
    let mut model = Actuation::rocky7(&Rocky7Actuation::default()).unwrap();
    let ok = BodyVelocity::new(1.0, 0.0);
    let flat = Attitude::default();
    for dt in [0.0, -0.1, f64::NAN] {
        assert!(matches!(
            model.step(dt, ok, flat),
            Err(ActuatorError::InvalidTimeStep { .. })
        ));
    }
    assert!(matches!(
        model.step(0.01, BodyVelocity::new(f64::NAN, 0.0), flat),
        Err(ActuatorError::NonFiniteCommand { quantity: "v", .. })
    ));
    assert!(matches!(
        model.step(0.01, BodyVelocity::new(0.0, f64::INFINITY), flat),
        Err(ActuatorError::NonFiniteCommand {
            quantity: "omega",
            ..
        })
    ));
    assert!(matches!(
        model.step(0.01, ok, Attitude::new(f64::NAN, 0.0)),
        Err(ActuatorError::NonFiniteAttitude { .. })
    ));
    assert!(model.reset(BodyVelocity::new(f64::NAN, 0.0)).is_err());

    let bad = |s: Rocky7Actuation| Actuation::rocky7(&s).unwrap_err();
    let base = Rocky7Actuation::default();
    assert!(matches!(
        bad(Rocky7Actuation {
            drive_tau_s: -0.1,
            ..base.clone()
        }),
        ActuatorError::InvalidTimeConstant { .. }
    ));
    assert!(matches!(
        bad(Rocky7Actuation {
            steer_tau_s: f64::NAN,
            ..base.clone()
        }),
        ActuatorError::InvalidTimeConstant { .. }
    ));
    assert!(matches!(
        bad(Rocky7Actuation {
            delay_s: -0.01,
            ..base.clone()
        }),
        ActuatorError::InvalidDelay { .. }
    ));
    assert!(matches!(
        bad(Rocky7Actuation {
            steer_limit_rad: 0.0,
            ..base.clone()
        }),
        ActuatorError::InvalidSteeringLimit { .. }
    ));
    assert!(matches!(
        bad(Rocky7Actuation {
            slip: SlipSpec::Constant { fraction: 1.0 },
            ..base
        }),
        ActuatorError::InvalidSlip { .. }
    ));
}

#[test]
fn identity_flag_matches_the_settings() {
    assert!(Actuation::rocky7_ideal().is_identity());
    assert!(
        !Actuation::rocky7(&Rocky7Actuation::default())
            .unwrap()
            .is_identity()
    );
    let none = Rocky7Actuation {
        drive_tau_s: 0.0,
        steer_tau_s: 0.0,
        steer_limit_rad: std::f64::consts::FRAC_PI_2,
        ..Default::default()
    };
    let model = Actuation::rocky7(&none).unwrap();
    assert!(model.is_identity());
    assert_eq!(model.wheel_count(), 6);
}
