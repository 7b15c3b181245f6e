//! Flat and tilted planes: closed forms.

use nalgebra::Vector3;
use roughtraj_suspension::{
    ContactModel, PlanarPose, RigidChassis, RockerBogie, SettleOptions, Settler,
};
use roughtraj_terrain::Plane;

use crate::common::{attitude, brute_force_contact, rocky7_world_wheels};

/// Rocky 7 on flat ground, from rocky7.md alone: by symmetry roll = 0 and the rockers are 0;
/// both bogies must be level in the world (bogie = −pitch) and the front axle at the bogie
/// axles' height: −sin θ·Dx + cos θ·Dz = −0.02 with D = front centre − bogie pivot (rocker frame).
fn rocky7_flat_closed_form() -> (f64, f64) {
    let (s49, c49) = 49f64.to_radians().sin_cos();
    let bogie_pivot = Vector3::new(-0.16 * s49, 0.0, -0.16 * c49);
    let d = Vector3::new(0.288, 0.0, -0.125) - bogie_pivot;
    // R cos(θ + φ) = −0.02 with R = |D|, φ = atan2(Dx, Dz); take the root nearest 0.
    let (r, phi) = (d.x.hypot(d.z), d.x.atan2(d.z));
    let a = (-0.02 / r).acos();
    let pitch = [a - phi, -a - phi]
        .into_iter()
        .min_by(|x, y| x.abs().total_cmp(&y.abs()))
        .unwrap();
    // Bogie pivot in the body (rocker at 0), rotated by pitch; bogie wheels 0.02 below it.
    let pivot_body = Vector3::new(0.12075, 0.2, 0.105) + bogie_pivot;
    let pivot_z = -pitch.sin() * pivot_body.x + pitch.cos() * pivot_body.z;
    let z = 0.065 + 0.02 - pivot_z;
    (pitch, z)
}

#[test]
fn rocker_bogie_on_flat_ground_matches_the_closed_form() {
    let (pitch, z) = rocky7_flat_closed_form();
    // The numbers quoted in rocky7.md.
    assert!(
        (pitch + 7.475e-5).abs() < 5e-8,
        "closed form pitch {pitch:e}"
    );
    assert!((z - 0.0849694).abs() < 1e-7, "closed form z {z}");
    for model in [ContactModel::Vertical, ContactModel::Disc] {
        let mut settler =
            Settler::new(RockerBogie::rocky7(), model, SettleOptions::default()).unwrap();
        for (height, pose) in [
            (
                0.0,
                PlanarPose {
                    x: 0.0,
                    y: 0.0,
                    yaw: 0.0,
                },
            ),
            (
                1.5,
                PlanarPose {
                    x: -3.0,
                    y: 7.0,
                    yaw: 2.0,
                },
            ),
            (
                -0.3,
                PlanarPose {
                    x: 10.0,
                    y: -4.0,
                    yaw: -3.0,
                },
            ),
        ] {
            let ground = Plane {
                height,
                slope_x: 0.0,
                slope_y: 0.0,
            };
            let c = settler.settle_cold(&ground, pose).unwrap();
            assert!(
                (c.z - height - z).abs() < 1e-8,
                "{model:?}: z {} vs {}",
                c.z - height,
                z
            );
            assert!(
                (c.pitch - pitch).abs() < 1e-8,
                "{model:?}: pitch {:e}",
                c.pitch
            );
            assert!(c.roll.abs() < 1e-9);
            let j = c.joints();
            assert!(j[0].abs() < 1e-9 && j[1].abs() < 1e-9, "rockers {j:?}");
            assert!(
                (j[2] + pitch).abs() < 1e-8 && (j[3] + pitch).abs() < 1e-8,
                "bogies {j:?}"
            );
            for contact in c.contacts() {
                assert!((contact.point.z - height).abs() < 1e-6);
                assert!((contact.normal - Vector3::z()).norm() < 1e-12);
            }
        }
    }
}

/// Roll and pitch that put the body's z axis on the plane's normal at heading `yaw`:
/// R e_z = Rz(yaw)·(sinθ cosφ, −sinφ, cosθ cosφ).
fn plane_attitude(plane: &Plane, yaw: f64) -> (f64, f64) {
    let n = Vector3::new(-plane.slope_x, -plane.slope_y, 1.0).normalize();
    let local = attitude(-yaw, 0.0, 0.0) * n;
    ((-local.y).asin(), local.x.atan2(local.z))
}

#[test]
fn rigid_chassis_on_a_tilted_plane_takes_the_plane_attitude_exactly() {
    let four = RigidChassis::four_wheeled(0.5, 0.4, -0.05, 0.1).unwrap();
    let three = RigidChassis::new(&[
        ("front", Vector3::new(0.4, 0.0, 0.0), 0.08),
        ("rl", Vector3::new(-0.2, 0.3, 0.0), 0.08),
        ("rr", Vector3::new(-0.2, -0.3, 0.0), 0.08),
    ])
    .unwrap();
    let six = RigidChassis::new(&[
        ("a", Vector3::new(0.4, 0.3, 0.1), 0.1),
        ("b", Vector3::new(0.0, 0.3, 0.1), 0.1),
        ("c", Vector3::new(-0.4, 0.3, 0.1), 0.1),
        ("d", Vector3::new(0.4, -0.3, 0.1), 0.1),
        ("e", Vector3::new(0.0, -0.3, 0.1), 0.1),
        ("f", Vector3::new(-0.4, -0.3, 0.1), 0.1),
    ])
    .unwrap();
    let planes = [
        Plane {
            height: 0.2,
            slope_x: 0.3,
            slope_y: -0.1,
        },
        Plane {
            height: -1.0,
            slope_x: -0.05,
            slope_y: 0.4,
        },
        Plane {
            height: 0.0,
            slope_x: 0.7,
            slope_y: 0.6,
        },
    ];
    for chassis in [four, three, six] {
        for model in [ContactModel::Vertical, ContactModel::Disc] {
            let mut settler =
                Settler::new(chassis.clone(), model, SettleOptions::default()).unwrap();
            for plane in &planes {
                for yaw in [0.0, 0.7, -2.5, std::f64::consts::PI] {
                    let pose = PlanarPose {
                        x: 1.0,
                        y: -2.0,
                        yaw,
                    };
                    let c = settler.settle_cold(plane, pose).unwrap();
                    let (roll, pitch) = plane_attitude(plane, yaw);
                    assert!(
                        (c.roll - roll).abs() < 1e-9,
                        "{model:?} {plane:?} yaw {yaw}: roll {} vs {roll}",
                        c.roll
                    );
                    assert!(
                        (c.pitch - pitch).abs() < 1e-9,
                        "pitch {} vs {pitch}",
                        c.pitch
                    );
                    assert!(c.max_residual < 1e-9, "residual {:e}", c.max_residual);
                    assert!(c.joints().is_empty());
                }
            }
        }
    }
}

#[test]
fn rocky7_on_a_tilted_plane_puts_every_wheel_on_the_plane() {
    for model in [ContactModel::Vertical, ContactModel::Disc] {
        let mut settler =
            Settler::new(RockerBogie::rocky7(), model, SettleOptions::default()).unwrap();
        for plane in [
            Plane {
                height: 0.1,
                slope_x: 0.25,
                slope_y: 0.0,
            },
            Plane {
                height: 0.0,
                slope_x: -0.2,
                slope_y: 0.3,
            },
            Plane {
                height: 2.0,
                slope_x: 0.0,
                slope_y: -0.35,
            },
        ] {
            for yaw in [0.0, 1.0, -2.0] {
                let pose = PlanarPose {
                    x: 0.5,
                    y: 0.25,
                    yaw,
                };
                let c = settler.settle_cold(&plane, pose).unwrap();
                assert!(c.max_residual < 1e-6);
                let wheels = rocky7_world_wheels(
                    (pose.x, pose.y, yaw),
                    c.z,
                    c.roll,
                    c.pitch,
                    c.joints(),
                    [0.0; 6],
                );
                for (w, contact) in wheels.iter().zip(c.contacts()) {
                    let expected = match model {
                        // Straight below the centre.
                        ContactModel::Vertical => {
                            let p = w.centre - Vector3::new(0.0, 0.0, w.radius);
                            (
                                p.z - (plane.height + plane.slope_x * p.x + plane.slope_y * p.y),
                                p,
                            )
                        }
                        ContactModel::Disc => brute_force_contact(&plane, w),
                    };
                    assert!(
                        expected.0.abs() < 1e-6,
                        "{model:?}: clearance {:e}",
                        expected.0
                    );
                    assert!((expected.1 - contact.point).norm() < 1e-6);
                    let n = Vector3::new(-plane.slope_x, -plane.slope_y, 1.0).normalize();
                    assert!((contact.normal - n).norm() < 1e-12);
                }
                // On a plane the rover's body is not level across the slope: the wheels are
                // coplanar, so the rockers stay nearly symmetric and roll follows the slope.
                let (roll, _) = plane_attitude(&plane, yaw);
                assert!(
                    (c.roll - roll).abs() < 1e-6,
                    "roll {} vs plane {roll}",
                    c.roll
                );
            }
        }
    }
}
