//! Forward and inverse rate kinematics.

use proptest::prelude::*;
use roughtraj_actuator::{
    ActuatorError, BodyVelocity, Wheel, WheelDemand, WheelLayout, WheelMotion,
};

const L: f64 = 0.40875; // Rocky 7 front axle ahead of the bogie-pivot line (m)
const W: f64 = 0.2; // half track (m)

fn forward(layout: &WheelLayout, body: BodyVelocity) -> Vec<WheelDemand> {
    let mut out = vec![WheelDemand::default(); layout.len()];
    layout.forward(body, &mut out).unwrap();
    out
}

fn motions(demands: &[WheelDemand]) -> Vec<WheelMotion> {
    demands
        .iter()
        .map(|d| WheelMotion {
            speed_mps: d.speed_mps,
            steer_rad: d.steer_rad,
        })
        .collect()
}

/// Sum of squared wheel-equation residuals at (v, ω), written out independently of the crate.
fn sum_sq(layout: &WheelLayout, m: &[WheelMotion], v: f64, omega: f64) -> f64 {
    layout
        .wheels()
        .iter()
        .zip(m)
        .map(|(w, m)| {
            let ex = v - omega * w.y_m;
            let ey = omega * w.x_m;
            if w.steered {
                (ex - m.speed_mps * m.steer_rad.cos()).powi(2)
                    + (ey - m.speed_mps * m.steer_rad.sin()).powi(2)
            } else {
                (ex - m.speed_mps).powi(2)
            }
        })
        .sum()
}

#[test]
fn rocky7_turn_matches_ackermann_about_the_bogie_pivot_line() {
    // rocky7.md: turn of radius R to the left, centre on the bogie-pivot line (body x = 0).
    let layout = WheelLayout::rocky7();
    for &(radius, omega) in &[(1.0, 0.5), (2.5, -0.2), (0.7, 1.3)] {
        let d = forward(&layout, BodyVelocity::new(omega * radius, omega));
        let sign = omega.signum();
        let (lf, rf) = (d[0], d[3]);
        assert!((lf.steer_rad - (L / (radius - W)).atan()).abs() < 1e-14);
        assert!((rf.steer_rad - (L / (radius + W)).atan()).abs() < 1e-14);
        let lf_speed = sign * omega.abs() * ((radius - W).powi(2) + L * L).sqrt();
        let rf_speed = sign * omega.abs() * ((radius + W).powi(2) + L * L).sqrt();
        assert!((lf.speed_mps - lf_speed).abs() < 1e-14);
        assert!((rf.speed_mps - rf_speed).abs() < 1e-14);
        for i in [1, 2] {
            assert!((d[i].speed_mps - omega * (radius - W)).abs() < 1e-14);
            assert!((d[i + 3].speed_mps - omega * (radius + W)).abs() < 1e-14);
        }
        // Fixed wheels skid laterally at ω·x, steered wheels do not skid.
        assert!((d[1].skid_mps - omega * 0.068_996_5).abs() < 1e-15);
        assert!((d[2].skid_mps + omega * 0.069_003_5).abs() < 1e-15);
        assert_eq!(lf.skid_mps, 0.0);
    }
}

#[test]
fn reversing_steers_the_short_way_with_negative_speed() {
    let layout = WheelLayout::rocky7();
    // Backing up while turning: the front wheels' velocity points backwards.
    let (v, omega) = (-0.5, 0.5);
    let d = forward(&layout, BodyVelocity::new(v, omega));
    let (vx, vy) = (v - omega * W, omega * L);
    assert!(d[0].speed_mps < 0.0);
    assert!((d[0].speed_mps + vx.hypot(vy)).abs() < 1e-15);
    assert!((d[0].steer_rad - (vy / vx).atan()).abs() < 1e-15);
    assert!(d[0].steer_rad.abs() < std::f64::consts::FRAC_PI_2);
    // Rolling backwards along that direction reproduces the contact velocity.
    assert!((d[0].speed_mps * d[0].steer_rad.cos() - vx).abs() < 1e-15);
    assert!((d[0].speed_mps * d[0].steer_rad.sin() - vy).abs() < 1e-15);
}

#[test]
fn zero_velocity_demands_zero_speed_and_zero_steer() {
    let d = forward(&WheelLayout::rocky7(), BodyVelocity::default());
    assert!(d.iter().all(|d| d.speed_mps == 0.0 && d.steer_rad == 0.0));
}

proptest! {
    #[test]
    fn inverse_of_forward_is_identity_with_zero_residual(v in -3.0..3.0f64, omega in -3.0..3.0f64) {
        let layout = WheelLayout::rocky7();
        let m = motions(&forward(&layout, BodyVelocity::new(v, omega)));
        let sol = layout.inverse(&m).unwrap();
        let scale = 1.0 + v.abs() + omega.abs();
        prop_assert!((sol.velocity.v - v).abs() < 1e-14 * scale);
        prop_assert!((sol.velocity.omega - omega).abs() < 1e-14 * scale);
        prop_assert!(sol.residual_mps < 1e-14 * scale);
    }

    #[test]
    fn inverse_is_the_least_squares_optimum_for_inconsistent_wheels(
        v in -2.0..2.0f64, omega in -2.0..2.0f64,
        dv in proptest::collection::vec(-0.3..0.3f64, 6),
        ds in proptest::collection::vec(-0.2..0.2f64, 6),
    ) {
        let layout = WheelLayout::rocky7();
        let mut m = motions(&forward(&layout, BodyVelocity::new(v, omega)));
        for ((m, dv), ds) in m.iter_mut().zip(&dv).zip(&ds) {
            m.speed_mps += dv;
            m.steer_rad += ds;
        }
        let sol = layout.inverse(&m).unwrap();
        let (sv, so) = (sol.velocity.v, sol.velocity.omega);
        let best = sum_sq(&layout, &m, sv, so);
        // The reported residual is the root of the sum of squares at the solution …
        prop_assert!((sol.residual_mps - best.sqrt()).abs() < 1e-12);
        // … it is positive for these non-rigid wheel motions …
        prop_assert!(sol.residual_mps > 0.0);
        // … and no nearby (v, ω) does better (the gradient vanishes there).
        let h = 1e-4;
        for (a, b) in [(h, 0.0), (-h, 0.0), (0.0, h), (0.0, -h), (h, h), (-h, h)] {
            prop_assert!(sum_sq(&layout, &m, sv + a, so + b) >= best - 1e-15);
        }
    }
}

#[test]
fn a_single_inconsistent_wheel_gives_a_positive_residual() {
    let layout = WheelLayout::rocky7();
    let mut m = motions(&forward(&layout, BodyVelocity::new(1.0, 0.3)));
    m[2].speed_mps += 0.1; // left rear wheel spins faster than its mates
    let sol = layout.inverse(&m).unwrap();
    assert!(sol.residual_mps > 0.01, "residual {}", sol.residual_mps);
}

#[test]
fn bicycle_layout_recovers_yaw_rate_from_the_steering_angle() {
    // Fixed rear wheel at the origin, steered front wheel 1 m ahead: only the lateral equation
    // of the steered wheel carries ω.
    let layout = WheelLayout::new(vec![Wheel::fixed(0.0, 0.0), Wheel::steered(1.0, 0.0)]).unwrap();
    let (v, delta) = (2.0, 0.3_f64);
    // Kinematic bicycle: ω = v·tan δ / wheelbase, front wheel speed v / cos δ.
    let m = [
        WheelMotion {
            speed_mps: v,
            steer_rad: 0.0,
        },
        WheelMotion {
            speed_mps: v / delta.cos(),
            steer_rad: delta,
        },
    ];
    let sol = layout.inverse(&m).unwrap();
    assert!((sol.velocity.v - v).abs() < 1e-14);
    assert!((sol.velocity.omega - v * delta.tan()).abs() < 1e-14);
    assert!(sol.residual_mps < 1e-14);
}

#[test]
fn layouts_that_cannot_determine_yaw_rate_are_rejected() {
    let same_line = vec![Wheel::fixed(0.3, 0.0), Wheel::fixed(-0.3, 0.0)];
    assert!(matches!(
        WheelLayout::new(same_line),
        Err(ActuatorError::Unobservable { .. })
    ));
    assert_eq!(WheelLayout::new(vec![]), Err(ActuatorError::EmptyLayout));
    assert!(matches!(
        WheelLayout::new(vec![Wheel::fixed(f64::NAN, 0.2), Wheel::fixed(0.0, -0.2)]),
        Err(ActuatorError::NonFiniteWheelPosition { index: 0, .. })
    ));
    // A differential drive is fine.
    assert!(WheelLayout::new(vec![Wheel::fixed(0.0, 0.2), Wheel::fixed(0.0, -0.2)]).is_ok());
}

#[test]
fn slices_of_the_wrong_length_are_an_error() {
    let layout = WheelLayout::rocky7();
    let mut out = vec![WheelDemand::default(); 5];
    assert_eq!(
        layout.forward(BodyVelocity::new(1.0, 0.0), &mut out),
        Err(ActuatorError::WheelCountMismatch {
            expected: 6,
            got: 5
        })
    );
    assert!(layout.inverse(&[WheelMotion::default(); 7]).is_err());
}
