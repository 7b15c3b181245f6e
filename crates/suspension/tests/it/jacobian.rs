//! The analytic Jacobian against central finite differences of the residuals.

use nalgebra::Vector3;
use roughtraj_suspension::{
    ContactModel, PlanarPose, RigidChassis, RockerBogie, SettleOptions, Settler, Suspension,
    SuspensionState,
};
use roughtraj_testkit::SeededRng;

use crate::common::Waves;

fn check_jacobian<S: Suspension>(suspension: S, steerable: &[usize], seed: u64) {
    let mut rng = SeededRng::new(seed);
    for model in [ContactModel::Vertical, ContactModel::Disc] {
        let settler = Settler::new(
            &suspension,
            model,
            SettleOptions {
                contact_tolerance_m: 1e-13,
                ..SettleOptions::default()
            },
        )
        .unwrap();
        for case in 0..25 {
            let terrain = Waves::random(seed * 1000 + case);
            let pose = PlanarPose {
                x: rng.uniform(-3.0, 3.0),
                y: rng.uniform(-3.0, 3.0),
                yaw: rng.uniform(-3.1, 3.1),
            };
            let mut coordinates = [0.0; roughtraj_suspension::MAX_JOINTS];
            for c in coordinates.iter_mut().take(suspension.coordinate_count()) {
                *c = rng.uniform(-0.3, 0.3);
            }
            let state = SuspensionState {
                z: rng.uniform(0.0, 0.3),
                roll: rng.uniform(-0.3, 0.3),
                pitch: rng.uniform(-0.3, 0.3),
                coordinates,
            };
            let mut steering = vec![0.0; suspension.wheel_count()];
            for &i in steerable {
                steering[i] = rng.uniform(-1.0, 1.0);
            }
            let eval = settler.evaluate(&terrain, pose, &state, &steering).unwrap();
            let n = 3 + suspension.coordinate_count();
            assert_eq!((eval.rows, eval.cols), (suspension.wheel_count(), n));
            for j in 0..n {
                let h = 1e-6;
                let shifted = |d: f64| {
                    let mut s = state;
                    match j {
                        0 => s.z += d,
                        1 => s.roll += d,
                        2 => s.pitch += d,
                        _ => s.coordinates[j - 3] += d,
                    }
                    settler
                        .evaluate(&terrain, pose, &s, &steering)
                        .unwrap()
                        .residuals_m
                };
                let fd = (shifted(h) - shifted(-h)) / (2.0 * h);
                for i in 0..eval.rows {
                    let a = eval.jacobian[(i, j)];
                    assert!(
                        (a - fd[i]).abs() < 1e-6 * (1.0 + a.abs()),
                        "{model:?} case {case}: d e_{i} / d u_{j}: analytic {a}, finite difference {}",
                        fd[i]
                    );
                }
            }
        }
    }
}

#[test]
fn rocker_bogie_jacobian_matches_finite_differences_with_steered_front_wheels() {
    check_jacobian(RockerBogie::rocky7(), &[0, 3], 11);
}

#[test]
fn rigid_chassis_jacobian_matches_finite_differences_with_steering() {
    let chassis = RigidChassis::new(&[
        ("a", Vector3::new(0.4, 0.25, -0.1), 0.12),
        ("b", Vector3::new(-0.3, 0.3, 0.0), 0.1),
        ("c", Vector3::new(0.1, -0.3, 0.05), 0.08),
        ("d", Vector3::new(-0.35, -0.25, -0.02), 0.1),
    ])
    .unwrap();
    check_jacobian(chassis, &[0, 1, 2, 3], 12);
}
