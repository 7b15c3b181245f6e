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
    )
    .unwrap();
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
    )
    .unwrap();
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
    settler
        .set_options(SettleOptions {
            check_joint_limits: false,
            ..SettleOptions::default()
        })
        .unwrap();
    let free = settler.settle(&Waves::oracle(), pose, None, &[]).unwrap();
    assert!(free.joints()[2].abs() > 1e-3 && free.wheels_in_contact() == 6);
}

#[test]
fn too_few_iterations_is_not_converged_with_the_best_configuration() {
    let options = SettleOptions {
        max_iterations: 1,
        ..SettleOptions::default()
    };
    let mut settler = Settler::new(RockerBogie::rocky7(), ContactModel::Disc, options).unwrap();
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
    )
    .unwrap();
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
            settler.settle_cold(&flat, pose),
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
        settler.settle_cold(&NanTerrain, origin),
        Err(SettleError::NonFinite { .. })
    ));
    let seed = Configuration::from_state(0.08, 0.0, 0.0, &[0.0; 2]).unwrap();
    assert!(matches!(
        settler.settle_from(&flat, origin, &seed),
        Err(SettleError::InvalidSuspension { .. })
    ));
    assert!(Configuration::from_state(f64::NAN, 0.0, 0.0, &[]).is_err());
    // Bad options are refused when set, naming the field; the old ones stay.
    assert!(matches!(
        settler.set_options(SettleOptions {
            tolerance_m: 0.0,
            ..SettleOptions::default()
        }),
        Err(SettleError::InvalidOptions {
            field: "tolerance_m",
            ..
        })
    ));
    assert_eq!(settler.options(), &SettleOptions::default());
    assert!(settler.settle_cold(&flat, origin).is_ok());
}

/// Was: `Settler::new` could not fail, and any bad option surfaced at the first settle as
/// `InvalidOptions { field: "tolerance_m" }` whatever the field.
#[test]
fn bad_options_at_construction_name_the_field_actually_wrong() {
    let good = SettleOptions::default();
    let cases = [
        (
            SettleOptions {
                tolerance_m: f64::NAN,
                ..good
            },
            "tolerance_m",
        ),
        (
            SettleOptions {
                tolerance_m: -1e-9,
                ..good
            },
            "tolerance_m",
        ),
        (
            SettleOptions {
                max_iterations: 0,
                ..good
            },
            "max_iterations",
        ),
        (
            SettleOptions {
                contact_tolerance_m: f64::INFINITY,
                ..good
            },
            "contact_tolerance_m",
        ),
        (
            SettleOptions {
                contact_tolerance_m: 0.0,
                ..good
            },
            "contact_tolerance_m",
        ),
        (
            SettleOptions {
                max_contact_iterations: 0,
                ..good
            },
            "max_contact_iterations",
        ),
    ];
    for (options, expected) in cases {
        match Settler::new(RockerBogie::rocky7(), ContactModel::Disc, options) {
            Err(e @ SettleError::InvalidOptions { field, .. }) => {
                assert_eq!(field, expected, "{options:?}");
                assert!(e.to_string().contains(expected), "{e}");
            }
            other => panic!("{options:?}: expected InvalidOptions {{ {expected} }}, got {other:?}"),
        }
    }
    // The value reported is the one given.
    let Err(SettleError::InvalidOptions { value, .. }) = Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Vertical,
        SettleOptions {
            tolerance_m: -2.5,
            ..good
        },
    ) else {
        panic!("expected InvalidOptions");
    };
    assert_eq!(value, -2.5);
    assert!(Settler::new(RockerBogie::rocky7(), ContactModel::Disc, good).is_ok());
}

/// A suspension that misreports its sizes.
#[derive(Debug, Clone)]
struct Misreported {
    inner: RockerBogie,
    wheels: usize,
    coordinates: usize,
}

impl Suspension for Misreported {
    fn joint_names(&self) -> &[&'static str] {
        self.inner.joint_names()
    }
    fn wheel_names(&self) -> &[&'static str] {
        self.inner.wheel_names()
    }
    fn wheel_count(&self) -> usize {
        self.wheels
    }
    fn coordinate_count(&self) -> usize {
        self.coordinates
    }
    fn joint_limits(&self) -> &[JointLimit] {
        self.inner.joint_limits()
    }
    fn joints_from_coordinates(&self, coordinates: &[f64; 8]) -> [f64; 8] {
        self.inner.joints_from_coordinates(coordinates)
    }
    fn coordinates_from_joints(&self, joints: &[f64; 8]) -> [f64; 8] {
        self.inner.coordinates_from_joints(joints)
    }
    fn wheel_frames(
        &self,
        coordinates: &[f64; 8],
        steering_rad: &[f64; 8],
        frames: &mut [roughtraj_suspension::WheelFrame; 8],
    ) {
        self.inner.wheel_frames(coordinates, steering_rad, frames)
    }
}

#[test]
fn a_suspension_that_does_not_fit_is_refused_at_construction() {
    let inner = RockerBogie::rocky7();
    for (wheels, coordinates, expected) in [
        (9, 3, "MAX_WHEELS"),
        (0, 3, "MAX_WHEELS"),
        (5, 3, "wheel_names"),
        (6, 9, "MAX_JOINTS"),
        (6, 4, "under-determined"),
    ] {
        let s = Misreported {
            inner: inner.clone(),
            wheels,
            coordinates,
        };
        match Settler::new(s, ContactModel::Disc, SettleOptions::default()) {
            Err(SettleError::InvalidSuspension { reason }) => {
                assert!(reason.contains(expected), "{wheels} wheels: {reason}")
            }
            other => panic!("{wheels} wheels, {coordinates} coordinates: got {other:?}"),
        }
    }
    let honest = Misreported {
        inner,
        wheels: 6,
        coordinates: 3,
    };
    assert!(Settler::new(honest, ContactModel::Disc, SettleOptions::default()).is_ok());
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
    let mut a = Settler::new(boxed, ContactModel::Disc, SettleOptions::default()).unwrap();
    let mut b = Settler::new(rocky, ContactModel::Disc, SettleOptions::default())
        .unwrap()
        .clone();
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
        let mut settler = Settler::new(RockerBogie::rocky7(), model, SettleOptions::default()).unwrap();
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
        let mut rigid = Settler::new(RigidChassis::four_wheeled(0.5, 0.4, 0.0, 0.1).unwrap(), model, SettleOptions::default()).unwrap();
        let _ = rigid.settle(&plane, PlanarPose { x, y, yaw }, None, &[steer; 4]);
    }
}

/// Was: a non-finite state or seed was reported as `value: NaN` whatever the value.
#[test]
fn a_non_finite_state_reports_its_actual_value() {
    let settler = Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Disc,
        SettleOptions::default(),
    )
    .unwrap();
    let flat = Plane {
        height: 0.0,
        slope_x: 0.0,
        slope_y: 0.0,
    };
    let mut state = roughtraj_suspension::SuspensionState {
        z: 0.2,
        roll: 0.0,
        pitch: 0.0,
        coordinates: [0.0; 8],
    };
    state.coordinates[1] = f64::NEG_INFINITY;
    match settler.evaluate(&flat, PlanarPose::default(), &state, &[]) {
        Err(SettleError::NonFinite {
            what: "state",
            value,
        }) => assert_eq!(value, f64::NEG_INFINITY),
        other => panic!("expected NonFinite, got {other:?}"),
    }
}
