//! Random smooth terrains: tangency checked by brute force, warm and cold starts agree.

use std::f64::consts::PI;

use nalgebra::Vector3;
use roughtraj_suspension::{
    ContactModel, PlanarPose, RigidChassis, RockerBogie, SettleOptions, Settler,
};
use roughtraj_testkit::SeededRng;

use crate::common::{Waves, WorldWheel, attitude, brute_force_contact, rocky7_world_wheels};

#[test]
fn rocky7_disc_contacts_are_tangent_on_random_terrains_with_steering() {
    let mut rng = SeededRng::new(5);
    let mut settler = Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Disc,
        SettleOptions::default(),
    )
    .unwrap();
    for case in 0..40 {
        let terrain = Waves::random(case);
        let pose = PlanarPose {
            x: rng.uniform(-5.0, 5.0),
            y: rng.uniform(-5.0, 5.0),
            yaw: rng.uniform(-PI, PI),
        };
        let mut steering = [0.0; 6];
        if case % 2 == 1 {
            steering[0] = rng.uniform(-1.0, 1.0);
            steering[3] = rng.uniform(-1.0, 1.0);
        }
        let c = settler.settle(&terrain, pose, None, &steering).unwrap();
        assert!(c.max_residual <= 1e-9);
        let wheels = rocky7_world_wheels(
            (pose.x, pose.y, pose.yaw),
            c.z,
            c.roll,
            c.pitch,
            c.joints(),
            steering,
        );
        for (w, contact) in wheels.iter().zip(c.contacts()) {
            let (clearance, point) = brute_force_contact(&terrain, w);
            assert!(
                clearance.abs() <= 1e-9,
                "case {case}: brute-force clearance {clearance:e}"
            );
            assert!(
                (point - contact.point).norm() < 1e-5,
                "case {case}: contact point off by {:e}",
                (point - contact.point).norm()
            );
            let (_, hx, hy) = terrain.eval(point.x, point.y);
            assert!((contact.normal - Vector3::new(-hx, -hy, 1.0).normalize()).norm() < 1e-5);
        }
    }
}

#[test]
fn rocky7_vertical_contacts_are_a_radius_below_the_centres_on_random_terrains() {
    let mut rng = SeededRng::new(6);
    let mut settler = Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Vertical,
        SettleOptions::default(),
    )
    .unwrap();
    for case in 0..40 {
        let terrain = Waves::random(100 + case);
        let pose = PlanarPose {
            x: rng.uniform(-5.0, 5.0),
            y: rng.uniform(-5.0, 5.0),
            yaw: rng.uniform(-PI, PI),
        };
        let c = settler.settle_cold(&terrain, pose).unwrap();
        let wheels = rocky7_world_wheels(
            (pose.x, pose.y, pose.yaw),
            c.z,
            c.roll,
            c.pitch,
            c.joints(),
            [0.0; 6],
        );
        for (w, contact) in wheels.iter().zip(c.contacts()) {
            let (h, _, _) = terrain.eval(w.centre.x, w.centre.y);
            assert!((w.centre.z - w.radius - h).abs() <= 1e-9);
            assert!((contact.point - (w.centre - Vector3::new(0.0, 0.0, w.radius))).norm() < 1e-9);
        }
    }
}

#[test]
fn warm_start_from_a_nearby_configuration_agrees_with_cold_start() {
    let mut rng = SeededRng::new(7);
    // At a 1 µm residual tolerance the state is determined to a few µm / µrad (the inverse
    // Jacobian amplifies residuals); at the default 1e-9 m and at 1e-10 m both starts must
    // agree to 1e-8.
    for (tolerance_m, agreement) in [(1e-6, 1e-5), (1e-9, 1e-8), (1e-10, 1e-8)] {
        let options = SettleOptions {
            tolerance_m,
            ..SettleOptions::default()
        };
        for model in [ContactModel::Vertical, ContactModel::Disc] {
            let mut settler = Settler::new(RockerBogie::rocky7(), model, options).unwrap();
            for case in 0..30 {
                let terrain = Waves::random(200 + case);
                let pose = PlanarPose {
                    x: rng.uniform(-5.0, 5.0),
                    y: rng.uniform(-5.0, 5.0),
                    yaw: rng.uniform(-PI, PI),
                };
                let near = PlanarPose {
                    x: pose.x + 0.02 * pose.yaw.cos(),
                    y: pose.y + 0.02 * pose.yaw.sin(),
                    yaw: pose.yaw + 0.01,
                };
                let previous = settler.settle_cold(&terrain, near).unwrap();
                let warm = settler.settle_from(&terrain, pose, &previous).unwrap();
                let cold = settler.settle_cold(&terrain, pose).unwrap();
                let diff = [
                    warm.z - cold.z,
                    warm.roll - cold.roll,
                    warm.pitch - cold.pitch,
                ]
                .into_iter()
                .chain(warm.joints().iter().zip(cold.joints()).map(|(a, b)| a - b))
                .fold(0.0_f64, |m, d| m.max(d.abs()));
                assert!(
                    diff < agreement,
                    "{model:?} case {case}: warm and cold differ by {diff:e}"
                );
                assert!(warm.max_residual <= tolerance_m && cold.max_residual <= tolerance_m);
                assert!(
                    warm.iterations <= cold.iterations.max(3),
                    "warm {} cold {}",
                    warm.iterations,
                    cold.iterations
                );
                // Seeding with the solution itself converges without a step.
                let again = settler.settle_from(&terrain, pose, &warm).unwrap();
                assert_eq!(again.iterations, 0);
                assert_eq!(again.z, warm.z);
            }
        }
    }
}

#[test]
fn three_wheeled_rigid_chassis_touches_random_terrains() {
    let wheels_body = [
        Vector3::new(0.5, 0.0, 0.0),
        Vector3::new(-0.3, 0.35, 0.0),
        Vector3::new(-0.3, -0.35, 0.0),
    ];
    let chassis = RigidChassis::new(&[
        ("n", wheels_body[0], 0.1),
        ("l", wheels_body[1], 0.1),
        ("r", wheels_body[2], 0.1),
    ])
    .unwrap();
    let mut settler = Settler::new(chassis, ContactModel::Disc, SettleOptions::default()).unwrap();
    let mut rng = SeededRng::new(8);
    for case in 0..30 {
        let terrain = Waves::random(300 + case);
        let pose = PlanarPose {
            x: rng.uniform(-5.0, 5.0),
            y: rng.uniform(-5.0, 5.0),
            yaw: rng.uniform(-PI, PI),
        };
        let c = settler.settle_cold(&terrain, pose).unwrap();
        let r = attitude(pose.yaw, c.pitch, c.roll);
        for (b, contact) in wheels_body.iter().zip(c.contacts()) {
            let w = WorldWheel {
                centre: Vector3::new(pose.x, pose.y, c.z) + r * b,
                forward: r.column(0).into(),
                up: r.column(2).into(),
                radius: 0.1,
            };
            let (clearance, point) = brute_force_contact(&terrain, &w);
            assert!(
                clearance.abs() <= 1e-9,
                "case {case}: clearance {clearance:e}"
            );
            assert!((point - contact.point).norm() < 1e-5);
        }
    }
}

#[test]
fn four_wheeled_rigid_chassis_rests_on_three_wheels_on_a_twisted_surface() {
    // Was a least-squares fit of all four wheels (physically wrong: it rests on three).
    let chassis = RigidChassis::four_wheeled(0.6, 0.5, 0.0, 0.1).unwrap();
    let mut settler =
        Settler::new(chassis, ContactModel::Vertical, SettleOptions::default()).unwrap();
    let terrain = Waves::oracle();
    let pose = PlanarPose {
        x: 0.3,
        y: -0.4,
        yaw: 0.8,
    };
    let c = settler.settle_cold(&terrain, pose).unwrap();
    assert!(c.max_residual <= 1e-9);
    assert_eq!(c.wheels_in_contact(), 3);
    // Independent clearances: vertical clearance of each centre minus the radius.
    let r = attitude(pose.yaw, c.pitch, c.roll);
    for (i, &(x, y)) in [(0.3, 0.25), (-0.3, 0.25), (0.3, -0.25), (-0.3, -0.25)]
        .iter()
        .enumerate()
    {
        let centre = Vector3::new(pose.x, pose.y, c.z) + r * Vector3::new(x, y, 0.0);
        let e = centre.z - 0.1 - terrain.eval(centre.x, centre.y).0;
        if c.wheel_in_contact(i) {
            assert!(e.abs() < 1e-9, "wheel {i}: {e:e}");
        } else {
            assert!(e > 1e-4, "a twisted surface lifts the fourth wheel: {e:e}");
            assert!((e - c.wheel_gap_m(i)).abs() < 1e-9);
        }
    }
}
