//! The steering models: Ackermann angles, skid steering's effective track, the steering limits.

use std::path::Path;

use roughtraj_actuator::{ActuationModel, Attitude, BodyVelocity};
use roughtraj_vehicle::{Format, SteeringKind, from_path, from_text, preset};

fn my_rover_path() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/my-rover.toml")
}

#[test]
fn ackermann_wheels_point_at_the_turning_centre_on_the_rear_axle() {
    let v = from_path(&my_rover_path()).unwrap();
    assert_eq!(v.steering, SteeringKind::Ackermann);
    let mut act = v.actuation.clone();
    // A left turn of radius R = v/ω = 2.5 m.
    let (speed, omega) = (1.0, 0.4);
    act.reset(BodyVelocity::new(speed, omega)).unwrap();
    let mut steer = [0.0; 4];
    act.steering_angles(&mut steer);
    let (l, w, r) = (0.6_f64, 0.25_f64, speed / omega);
    // Wheel order lf, rf, lr, rr: the left (inner) wheel turns more.
    assert!((steer[0] - (l / (r - w)).atan()).abs() < 1e-12, "{steer:?}");
    assert!((steer[1] - (l / (r + w)).atan()).abs() < 1e-12, "{steer:?}");
    assert_eq!(&steer[2..], &[0.0, 0.0]);
}

#[test]
fn ackermann_needs_the_reference_point_on_the_fixed_axle() {
    let text = std::fs::read_to_string(my_rover_path())
        .unwrap()
        .replace("[0.6, 0.25, 0.0]", "[0.9, 0.25, 0.0]")
        .replace("[0.6, -0.25, 0.0]", "[0.9, -0.25, 0.0]")
        .replace("[0.0, 0.25, 0.0]", "[0.3, 0.25, 0.0]")
        .replace("[0.0, -0.25, 0.0]", "[0.3, -0.25, 0.0]");
    let e = from_text(&text, Format::Toml, Path::new("r.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("put the reference point"), "{e}");
}

#[test]
fn steering_limits_bound_the_achieved_angle_when_actuators_are_modelled() {
    let v = from_path(&my_rover_path()).unwrap();
    let mut act = v.actuation.clone();
    act.reset(BodyVelocity::new(0.5, 0.0)).unwrap();
    // A tight turn asks for more than 0.6 rad at the inner wheel.
    let mut steer = [0.0; 4];
    let mut worst_rate = 0.0_f64;
    let mut last = 0.0;
    let dt = 0.01;
    for _ in 0..300 {
        act.step(dt, BodyVelocity::new(0.5, 2.0), Attitude::default())
            .unwrap();
        act.steering_angles(&mut steer);
        worst_rate = worst_rate.max((steer[0] - last).abs() / dt);
        last = steer[0];
        assert!(steer[0].abs() <= 0.6 + 1e-12 && steer[1].abs() <= 0.6 + 1e-12);
    }
    assert!((steer[0] - 0.6).abs() < 1e-6, "{steer:?}");
    assert!(worst_rate <= 2.0 + 1e-9, "{worst_rate}");
}

#[test]
fn skid_steering_turns_at_the_wheel_speed_difference_over_the_effective_track() {
    let v = preset("husky").unwrap();
    assert_eq!(v.steering, SteeringKind::Skid);
    assert!(v.wheels.iter().all(|w| !w.steered));
    assert!(v.actuation.is_identity());
    // The layout places each wheel at 1.875 × its lateral position.
    for (w, info) in v.layout().wheels().iter().zip(&v.wheels) {
        assert_eq!(w.y_m, 1.875 * info.centre_m[1]);
    }
    // Wheel speeds for a command (v, ω), through a non-ideal model on the same layout.
    let settings = roughtraj_actuator::Rocky7Actuation {
        drive_tau_s: 0.05,
        ..Default::default()
    };
    let mut act = v.actuation_with(&settings).unwrap();
    let command = BodyVelocity::new(0.8, 0.5);
    act.reset(command).unwrap();
    let mut speeds = [0.0; 4];
    act.wheel_speeds(&mut speeds);
    // Order lf, lr, rf, rr.
    let (v_left, v_right) = (speeds[0], speeds[2]);
    assert_eq!(speeds[0], speeds[1]);
    let track = 2.0 * 0.2854;
    let omega = (v_right - v_left) / (1.875 * track);
    assert!((omega - 0.5).abs() < 1e-12, "{omega}");
    assert!((0.5 * (v_left + v_right) - 0.8).abs() < 1e-12);
}
