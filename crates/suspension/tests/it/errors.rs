//! Errors instead of panics: off the map, joint limits, no convergence, bad inputs.

use nalgebra::Vector3;
use proptest::prelude::*;
use roughtraj_suspension::{
    Configuration, ContactModel, GeometryError, JointLimit, PlanarPose, RigidChassis, RockerBogie,
    RockerBogieGeometry, SettleError, SettleOptions, Settler, StopReason, Suspension,
};
use roughtraj_terrain::{Domain, Plane, Terrain, TerrainError, TerrainSample};

use crate::common::Waves;

#[test]
fn a_wheel_beyond_the_map_edge_is_off_terrain() {
    let mut terrain = Waves::oracle();
    terrain.domain = Domain::Rect {
        x_min: -1.0,
        x_max: 1.0,
        y_min: -1.0,
        y_max: 1.0,
    };
    let mut settler = Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Disc,
        SettleOptions::default(),
    );
    // Front wheels at x ≈ 0.41 + 0.7 = 1.11 > 1.
    match settler.settle(
        &terrain,
        PlanarPose {
            x: 0.7,
            y: 0.0,
            yaw: 0.0,
        },
        None,
        &[],
    ) {
        Err(SettleError::OffTerrain {
            wheel,
            source: TerrainError::OutOfBounds { .. },
        }) => {
            assert!(wheel == "lf" || wheel == "rf", "{wheel}")
        }
        other => panic!("expected OffTerrain, got {other:?}"),
    }
    assert!(
        settler
            .settle(
                &terrain,
                PlanarPose {
                    x: 0.0,
                    y: 0.0,
                    yaw: 0.0
                },
                None,
                &[]
            )
            .is_ok()
    );
}

#[test]
fn a_pose_needing_more_joint_travel_than_allowed_locks_the_joints_and_lifts_wheels() {
    // Was an error (`SettleError::JointLimit`) before joint limits became physical stops.
    let mut geometry = RockerBogieGeometry::rocky7();
    geometry.bogie_limit = JointLimit::symmetric(1e-3);
    let mut settler = Settler::new(
        RockerBogie::new(geometry).unwrap(),
        ContactModel::Disc,
        SettleOptions::default(),
    );
    let pose = PlanarPose {
        x: 0.931,
        y: 1.122,
        yaw: -1.526,
    };
    // The oracle settles (almost) this pose with bogies at 0.0353 and 0.0367 rad: both stop at
    // 1e-3 rad and each side lifts a wheel.
    let c = settler.settle(&Waves::oracle(), pose, None, &[]).unwrap();
    for k in [2, 3] {
        assert!(c.joint_at_limit(k));
        assert_eq!(c.joints()[k].abs(), 1e-3);
    }
    assert_eq!(c.wheels_in_contact(), 4);
    assert!(c.max_residual <= 1e-9);
    settler.set_options(SettleOptions {
        check_joint_limits: false,
        ..SettleOptions::default()
    });
    let free = settler.settle(&Waves::oracle(), pose, None, &[]).unwrap();
    assert!(free.joints()[2].abs() > 1e-3 && free.wheels_in_contact() == 6);
}

#[test]
fn too_few_iterations_is_not_converged_with_the_best_configuration() {
    let options = SettleOptions {
        max_iterations: 1,
        ..SettleOptions::default()
    };
    let mut settler = Settler::new(RockerBogie::rocky7(), ContactModel::Disc, options);
    let pose = PlanarPose {
        x: 0.712,
        y: 1.258,
        yaw: -2.404,
    };
    match settler.settle(&Waves::oracle(), pose, None, &[]) {
        Err(SettleError::NotConverged {
            best,
            max_residual,
            reason,
        }) => {
            assert_eq!(reason, StopReason::MaxIterations);
            assert!(
                max_residual > 1e-6 && max_residual < 1e-2,
                "{max_residual:e}"
            );
            assert_eq!(best.max_residual, max_residual);
            assert_eq!(best.contacts().len(), 6);
            // The best configuration is a good seed: Newton converges quadratically from it.
            let c = settler
                .settle(&Waves::oracle(), pose, Some(&best), &[])
                .unwrap();
            assert_eq!(c.iterations, 1);
            assert!(c.max_residual < 1e-6);
        }
        other => panic!("expected NotConverged, got {other:?}"),
    }
}

#[derive(Debug)]
struct NanTerrain;
impl Terrain for NanTerrain {
    fn sample(&self, _x: f64, _y: f64) -> Result<TerrainSample, TerrainError> {
        Ok(TerrainSample {
            height: f64::NAN,
            dz_dx: 0.0,
            dz_dy: 0.0,
        })
    }
    fn domain(&self) -> Domain {
        Domain::Unbounded
    }
}

#[test]
fn non_finite_inputs_and_bad_shapes_are_reported() {
    let mut settler = Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Disc,
        SettleOptions::default(),
    );
    let flat = Plane::FLAT;
    for pose in [
        PlanarPose {
            x: f64::NAN,
            y: 0.0,
            yaw: 0.0,
        },
        PlanarPose {
            x: 0.0,
            y: f64::INFINITY,
            yaw: 0.0,
        },
        PlanarPose {
            x: 0.0,
            y: 0.0,
            yaw: f64::NAN,
        },
    ] {
        assert!(matches!(
            settler.settle(&flat, pose, None, &[]),
            Err(SettleError::NonFinite { .. })
        ));
    }
    let origin = PlanarPose::default();
    assert!(matches!(
        settler.settle(&flat, origin, None, &[0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]),
        Err(SettleError::NonFinite {
            what: "steering angle",
            ..
        })
    ));
    assert!(matches!(
        settler.settle(&flat, origin, None, &[0.1, 0.1]),
        Err(SettleError::SteeringLength { got: 2, wheels: 6 })
    ));
    assert!(matches!(
        settler.settle(&NanTerrain, origin, None, &[]),
        Err(SettleError::NonFinite { .. })
    ));
    let seed = Configuration::from_state(0.08, 0.0, 0.0, &[0.0; 2]).unwrap();
    assert!(matches!(
        settler.settle(&flat, origin, Some(&seed), &[]),
        Err(SettleError::InvalidSuspension { .. })
    ));
    assert!(Configuration::from_state(f64::NAN, 0.0, 0.0, &[]).is_err());
    settler.set_options(SettleOptions {
        tolerance_m: 0.0,
        ..SettleOptions::default()
    });
    assert!(matches!(
        settler.settle(&flat, origin, None, &[]),
        Err(SettleError::InvalidOptions { .. })
    ));
}

#[test]
fn invalid_geometries_are_rejected() {
    let v = Vector3::new;
    assert!(matches!(
        RigidChassis::new(&[("a", v(0.0, 0.0, 0.0), 0.1), ("b", v(1.0, 0.0, 0.0), 0.1)]),
        Err(GeometryError::WheelCount { count: 2, .. })
    ));
    assert_eq!(
        RigidChassis::new(&[
            ("a", v(0.0, 0.0, 0.0), 0.1),
            ("b", v(1.0, 0.0, 0.0), 0.1),
            ("c", v(2.0, 0.0, 0.5), 0.1)
        ]),
        Err(GeometryError::Collinear)
    );
    assert!(matches!(
        RigidChassis::new(&[
            ("a", v(0.0, 0.0, 0.0), 0.1),
            ("b", v(1.0, 0.0, 0.0), -0.1),
            ("c", v(0.0, 1.0, 0.0), 0.1)
        ]),
        Err(GeometryError::BadRadius { wheel: "b", .. })
    ));
    let mut g = RockerBogieGeometry::rocky7();
    g.left.front_wheel_m[0] = f64::NAN;
    assert!(matches!(
        RockerBogie::new(g),
        Err(GeometryError::NonFinite { .. })
    ));
}

#[test]
fn names_serde_and_boxed_suspensions() {
    let rocky = RockerBogie::rocky7();
    assert_eq!(
        rocky.joint_names(),
        ["rocker_left", "rocker_right", "bogie_left", "bogie_right"]
    );
    assert_eq!(rocky.wheel_names(), ["lf", "lm", "lr", "rf", "rm", "rr"]);
    assert_eq!(
        serde_json::to_string(&ContactModel::Disc).unwrap(),
        "\"disc\""
    );
    assert_eq!(
        serde_json::from_str::<ContactModel>("\"vertical\"").unwrap(),
        ContactModel::Vertical
    );
    assert_eq!(ContactModel::default(), ContactModel::Disc);
    let boxed: Box<dyn Suspension> = Box::new(rocky.clone());
    let mut a = Settler::new(boxed, ContactModel::Disc, SettleOptions::default());
    let mut b = Settler::new(rocky, ContactModel::Disc, SettleOptions::default()).clone();
    let pose = PlanarPose {
        x: 0.2,
        y: 0.1,
        yaw: 0.3,
    };
    assert_eq!(
        a.settle(&Waves::oracle(), pose, None, &[]).unwrap(),
        b.settle(&Waves::oracle(), pose, None, &[]).unwrap()
    );
    fn is_send<T: Send + Clone>(_: &T) {}
    is_send(&b);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]
    /// Whatever the pose, slope, seed and steering, settle returns (never panics), and a
    /// success means every residual within tolerance.
    #[test]
    fn settle_never_panics(
        x in prop_oneof![-10.0..10.0, Just(1e300), Just(-1e300)],
        y in -10.0..10.0f64,
        yaw in prop_oneof![-10.0..10.0, Just(1e12)],
        slope_x in prop_oneof![-2.0..2.0, Just(1e6)],
        slope_y in -2.0..2.0f64,
        seed_z in prop_oneof![-1.0..1.0, Just(1e10)],
        seed_angle in prop_oneof![-4.0..4.0, Just(1e8)],
        steer in -4.0..4.0f64,
        vertical in any::<bool>(),
    ) {
        let model = if vertical { ContactModel::Vertical } else { ContactModel::Disc };
        let mut settler = Settler::new(RockerBogie::rocky7(), model, SettleOptions::default());
        let plane = Plane { height: 0.0, slope_x, slope_y };
        let seed = Configuration::from_state(seed_z, seed_angle, -seed_angle, &[seed_angle, -seed_angle, 0.1, seed_angle]).unwrap();
        for s in [None, Some(&seed)] {
            let waves = Waves::oracle();
            for result in [
                settler.settle(&plane, PlanarPose { x, y, yaw }, s, &[steer, 0.0, 0.0, -steer, 0.0, 0.0]),
                settler.settle(&waves, PlanarPose { x, y, yaw }, s, &[]),
            ]
            .into_iter()
            .flatten()
            {
                prop_assert!(result.max_residual <= 1e-6);
                prop_assert!(result.roll.abs() <= std::f64::consts::PI && result.pitch.abs() <= std::f64::consts::PI);
            }
        }
        let mut rigid = Settler::new(RigidChassis::four_wheeled(0.5, 0.4, 0.0, 0.1).unwrap(), model, SettleOptions::default());
        let _ = rigid.settle(&plane, PlanarPose { x, y, yaw }, None, &[steer; 4]);
    }
}
