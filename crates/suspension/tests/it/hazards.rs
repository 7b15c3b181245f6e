//! Hazard measures: closed forms on planes (the tip-over slope), invariance under rotations of
//! the whole scene, clearance over a bump of known height, joint margins and wheel gaps of
//! hand-set configurations.

use nalgebra::Vector3;
use roughtraj_suspension::hazard::{
    self, BodyGeometry, CollisionBox, HazardOptions, box_clearance, stability_margin,
};
use roughtraj_suspension::{
    Configuration, ContactModel, PlanarPose, RigidChassis, RockerBogie, SettleOptions, Settler,
    Suspension,
};
use roughtraj_terrain::{Bump, Domain, Plane, Sum, Terrain, Transformed};

use crate::common::{Waves, attitude, brute_force_contact, rocky7_world_wheels};
use roughtraj_testkit::SeededRng;

/// A rigid rectangular chassis: wheelbase 0.6 m, track 0.5 m, wheels of radius 0.1 m with their
/// centres at the body origin's height; the centre of mass `com` (body frame).
fn chassis(com: [f64; 3]) -> (RigidChassis, BodyGeometry) {
    let chassis = RigidChassis::four_wheeled(0.6, 0.5, 0.0, 0.1).unwrap();
    let body = BodyGeometry {
        mass_kg: 50.0,
        com_m: com,
        collision_boxes: vec![],
    };
    (chassis, body)
}

fn settle_on<S: Suspension + Clone>(
    suspension: &S,
    terrain: &impl Terrain,
    pose: PlanarPose,
) -> Configuration {
    let mut settler = Settler::new(
        suspension.clone(),
        ContactModel::Disc,
        SettleOptions::default(),
    )
    .unwrap();
    settler.settle_cold(terrain, pose).unwrap()
}

#[test]
fn side_slope_margin_is_atan_half_track_over_height_minus_the_slope() {
    // Centre of mass 0.3 m above the axles, so h = 0.3 + r = 0.4 m above the plane of the
    // contacts; half track w = 0.25 m; tip-over (downhill, right side) at atan(w/h) = 32.0°.
    let (c, body) = chassis([0.0, 0.0, 0.3]);
    let (w, h) = (0.25_f64, 0.4_f64);
    let tip = (w / h).atan();
    let mut previous = f64::INFINITY;
    for alpha in [0.0, 0.1, 0.3, tip - 0.01, tip, tip + 0.05] {
        let ground = Plane {
            height: 0.3,
            slope_x: 0.0,
            slope_y: alpha.tan(), // rises to the left: the right side is downhill
        };
        let config = settle_on(
            &c,
            &ground,
            PlanarPose {
                x: 1.0,
                y: -2.0,
                yaw: 0.0,
            },
        );
        let s = hazard::evaluate(&c, &ground, &body, &config, &HazardOptions::default()).unwrap();
        let expected = tip - alpha;
        assert!(
            (s.stability.angle_rad - expected).abs() < 1e-8,
            "slope {alpha}: margin {} vs the closed form {expected}",
            s.stability.angle_rad
        );
        // The critical axis is the right (downhill) side: wheels rf, rr (2, 3) on a slope.
        if alpha > 0.0 {
            let (i, j) = s.stability.axis.unwrap();
            assert!([i, j].iter().all(|k| [2, 3].contains(k)), "axis {i}, {j}");
        }
        assert!(s.stability.angle_rad < previous);
        previous = s.stability.angle_rad;
        assert_eq!(s.lifted_count(), 0);
        assert!((s.roll_rad - alpha).abs() < 1e-8, "roll {}", s.roll_rad); // left side up
    }
    // Exactly at the analytic tip-over slope the margin is 0 (to the settle's precision).
    let ground = Plane {
        height: 0.0,
        slope_x: 0.0,
        slope_y: w / h,
    };
    let config = settle_on(&c, &ground, PlanarPose::default());
    let s = hazard::evaluate(&c, &ground, &body, &config, &HazardOptions::default()).unwrap();
    assert!(
        s.stability.angle_rad.abs() < 1e-8,
        "{}",
        s.stability.angle_rad
    );
}

#[test]
fn fore_aft_slope_margin_matches_the_closed_form_for_an_offset_centre_of_mass() {
    // Centre of mass 0.1 m ahead of the middle: 0.4 m to the rear axle, 0.2 m to the front one.
    let (c, body) = chassis([0.1, 0.0, 0.2]);
    let h = 0.3_f64;
    for alpha in [-0.4_f64, -0.1, 0.0, 0.2, 0.5, 0.9] {
        let ground = Plane {
            height: 0.0,
            slope_x: alpha.tan(), // uphill ahead: the rear is downhill
            slope_y: 0.0,
        };
        let config = settle_on(&c, &ground, PlanarPose::default());
        let s = hazard::evaluate(&c, &ground, &body, &config, &HazardOptions::default()).unwrap();
        let expected = [
            (0.4 / h).atan() - alpha, // backwards over the rear axle
            (0.2 / h).atan() + alpha, // forwards over the front axle
            (0.25 / h).atan(),        // sideways
        ]
        .into_iter()
        .fold(f64::INFINITY, f64::min);
        assert!(
            (s.stability.angle_rad - expected).abs() < 1e-8,
            "slope {alpha}: {} vs {expected}",
            s.stability.angle_rad
        );
    }
}

#[test]
fn stability_margin_of_hand_placed_points_is_signed_and_independent_of_order() {
    // Unit square at z = 0, centre of mass 1 m up: atan(0.5) about every edge.
    let pts = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 1.0, 0.0),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.0, 1.0, 0.0),
        Vector3::new(0.5, 0.5, 0.0), // inside: not on the hull
    ];
    let inside = stability_margin(&Vector3::new(0.5, 0.5, 1.0), &pts, &[]);
    assert!((inside.angle_rad - 0.5_f64.atan()).abs() < 1e-15);
    // Centre of mass over the edge x = 1: 0; beyond it, negative (−atan(0.2)).
    let edge = stability_margin(&Vector3::new(1.0, 0.5, 1.0), &pts, &[]);
    assert!(edge.angle_rad.abs() < 1e-15);
    let (i, j) = edge.axis.unwrap();
    assert!([i, j].iter().all(|k| [1, 2].contains(k)));
    let out = stability_margin(&Vector3::new(1.2, 0.5, 1.0), &pts, &[]);
    assert!((out.angle_rad + 0.2_f64.atan()).abs() < 1e-15);
    // Only some points used: the triangle (0,0), (1,0), (0,1), whose hypotenuse passes right
    // under the centre of mass over (0.5, 0.5): margin 0.
    let tri = stability_margin(
        &Vector3::new(0.5, 0.5, 1.0),
        &pts,
        &[true, false, true, true, false],
    );
    assert!(tri.angle_rad.abs() < 1e-15, "{}", tri.angle_rad);
    // One point: no polygon.
    let one = stability_margin(&Vector3::zeros(), &pts, &[true, false, false, false, false]);
    assert_eq!(one.angle_rad, f64::NEG_INFINITY);
    assert!(one.axis.is_none());
    // Two points: an axis the vehicle tips about one way or the other.
    let two = stability_margin(
        &Vector3::new(0.5, 0.2, 1.0),
        &pts,
        &[true, false, true, false, false],
    );
    assert!(
        (two.angle_rad + 0.2_f64.atan()).abs() < 1e-15,
        "{}",
        two.angle_rad
    );
}

/// Hazards of Rocky 7 settled at `pose` on `terrain`.
fn rocky7_hazards(
    terrain: &impl Terrain,
    pose: PlanarPose,
) -> (Configuration, hazard::HazardSample) {
    let rb = RockerBogie::rocky7();
    let config = settle_on(&rb, terrain, pose);
    let s = hazard::evaluate(
        &rb,
        terrain,
        &BodyGeometry::rocky7(),
        &config,
        &HazardOptions::default(),
    )
    .unwrap();
    (config, s)
}

#[test]
fn measures_do_not_change_when_the_whole_scene_turns_and_moves() {
    let mut rng = SeededRng::new(13);
    for _ in 0..4 {
        let waves = Waves::random(rng.next_u64());
        let pose = PlanarPose {
            x: rng.uniform(-2.0, 2.0),
            y: rng.uniform(-2.0, 2.0),
            yaw: rng.uniform(-3.0, 3.0),
        };
        let (gamma, dx, dy) = (
            rng.uniform(-3.0, 3.0),
            rng.uniform(-5.0, 5.0),
            rng.uniform(-5.0, 5.0),
        );
        let moved = Transformed::new(waves.clone(), dx, dy, gamma).unwrap();
        let (sg, cg) = gamma.sin_cos();
        let moved_pose = PlanarPose {
            x: cg * pose.x - sg * pose.y + dx,
            y: sg * pose.x + cg * pose.y + dy,
            yaw: pose.yaw + gamma,
        };
        let (_, a) = rocky7_hazards(&waves, pose);
        let (_, b) = rocky7_hazards(&moved, moved_pose);
        for (what, u, v) in [
            ("margin", a.stability.angle_rad, b.stability.angle_rad),
            ("clearance", a.clearance_m, b.clearance_m),
            ("joint margin", a.joint_margin_rad, b.joint_margin_rad),
            ("roll", a.roll_rad, b.roll_rad),
            ("pitch", a.pitch_rad, b.pitch_rad),
        ] {
            assert!((u - v).abs() < 1e-8, "{what}: {u} vs {v}");
        }
        assert_eq!(a.stability.axis, b.stability.axis);
        for (u, v) in a.wheel_gaps_m().iter().zip(b.wheel_gaps_m()) {
            assert!((u - v).abs() < 1e-8);
        }
    }
}

#[test]
fn clearance_over_a_bump_is_the_underside_height_minus_the_bump() {
    // Rocky 7's box underside is 0.09 m above the reference point, over x ∈ [−0.08, 0.32] m,
    // y ∈ [−0.15, 0.15] m. A narrow bump (σ = 3 cm) under it, off the sampling grid and more
    // than 0.2 m (7σ) from every wheel: the settle does not feel it, and the least gap is
    // the underside's height minus the bump's peak.
    let pose = PlanarPose {
        x: 2.0,
        y: 1.0,
        yaw: 0.6,
    };
    let (s, c) = pose.yaw.sin_cos();
    let under = (0.163, 0.031); // body frame, between grid points
    let peak = (
        pose.x + c * under.0 - s * under.1,
        pose.y + s * under.0 + c * under.1,
    );
    for amplitude in [0.02, 0.1, 0.2] {
        let terrain: Sum<Box<dyn Terrain>> = Sum::new(vec![
            Box::new(Plane::FLAT),
            Box::new(Bump::new(amplitude, peak.0, peak.1, 0.03).unwrap()),
        ]);
        let (config, hz) = rocky7_hazards(&terrain, pose);
        assert!(config.roll.abs() < 1e-9 && (config.pitch + 7.475e-5).abs() < 1e-7);
        // The underside point over the peak, from the configuration's own attitude.
        let r = attitude(pose.yaw, config.pitch, config.roll);
        let p = Vector3::new(pose.x, pose.y, config.z) + r * Vector3::new(under.0, under.1, 0.09);
        let expected = p.z - amplitude;
        assert!(
            (hz.clearance_m - expected).abs() < 1e-7,
            "bump {amplitude}: clearance {} vs {expected}",
            hz.clearance_m
        );
        assert!(
            (hz.clearance_m - (0.0849694 + 0.09 - amplitude)).abs() < 1e-4,
            "{}",
            hz.clearance_m
        );
    }
}

#[test]
fn clearance_on_a_plane_is_the_lowest_underside_corner() {
    let ground = Plane {
        height: 0.1,
        slope_x: -0.15,
        slope_y: 0.25,
    };
    let pose = PlanarPose {
        x: 0.5,
        y: 0.2,
        yaw: 2.0,
    };
    let (config, hz) = rocky7_hazards(&ground, pose);
    let r = attitude(pose.yaw, config.pitch, config.roll);
    let o = Vector3::new(pose.x, pose.y, config.z);
    let mut least = f64::INFINITY;
    for (x, y) in [(-0.08, -0.15), (-0.08, 0.15), (0.32, -0.15), (0.32, 0.15)] {
        let p = o + r * Vector3::new(x, y, 0.09);
        least = least.min(p.z - (0.1 - 0.15 * p.x + 0.25 * p.y));
    }
    assert!(
        (hz.clearance_m - least).abs() < 1e-12,
        "{} vs {least}",
        hz.clearance_m
    );
    // The same from box_clearance alone, with a coarse grid: corners are always sampled.
    let b = CollisionBox {
        centre_m: [0.12, 0.0, 0.14],
        half_extents_m: [0.2, 0.15, 0.05],
    };
    let c = box_clearance(&ground, &b, &o, &r, 2).unwrap();
    assert!((c - least).abs() < 1e-12);
}

#[test]
fn joint_margins_of_hand_set_configurations() {
    use std::f64::consts::{FRAC_PI_3, FRAC_PI_4};
    let rb = RockerBogie::rocky7(); // rockers ±45°, bogies ±60°
    let body = BodyGeometry::rocky7();
    let ground = Plane {
        height: -1.0,
        slope_x: 0.0,
        slope_y: 0.0,
    };
    let config = Configuration::from_state(0.0, 0.0, 0.0, &[0.3, -0.3, -0.5, 1.0]).unwrap();
    let s = hazard::evaluate(&rb, &ground, &body, &config, &HazardOptions::default()).unwrap();
    let expected = [
        FRAC_PI_4 - 0.3,
        FRAC_PI_4 - 0.3,
        FRAC_PI_3 - 0.5,
        FRAC_PI_3 - 1.0,
    ];
    for (m, e) in s.joint_margins().iter().zip(expected) {
        assert!((m - e).abs() < 1e-15, "{m} vs {e}");
    }
    assert_eq!(s.critical_joint, Some(3));
    assert!((s.joint_margin_rad - (FRAC_PI_3 - 1.0)).abs() < 1e-15);
    // Past a limit the margin is negative: the rocker at −50° is 5° beyond its −45° stop.
    let config = Configuration::from_state(
        0.0,
        0.0,
        0.0,
        &[-50f64.to_radians(), 50f64.to_radians(), 0.0, 0.0],
    )
    .unwrap();
    let s = hazard::evaluate(&rb, &ground, &body, &config, &HazardOptions::default()).unwrap();
    assert!((s.joint_margin_rad + 5f64.to_radians()).abs() < 1e-12);
    assert_eq!(s.critical_joint, Some(0));
    // A metre above the ground every wheel is lifted and nothing supports the vehicle.
    assert_eq!(s.lifted_count(), 6);
    assert_eq!(s.stability.angle_rad, f64::NEG_INFINITY);
    // A rigid chassis has no joints: no joint margin.
    let (c, body) = chassis([0.0, 0.0, 0.1]);
    let config = settle_on(&c, &Plane::FLAT, PlanarPose::default());
    let s = hazard::evaluate(&c, &Plane::FLAT, &body, &config, &HazardOptions::default()).unwrap();
    assert_eq!(s.joint_margin_rad, f64::INFINITY);
    assert!(s.critical_joint.is_none() && s.joint_margins().is_empty());
    assert_eq!(s.clearance_m, f64::INFINITY); // no collision boxes
}

#[test]
fn wheel_gaps_match_a_brute_force_rim_search_and_lift_above_the_tolerance() {
    let waves = Waves::oracle();
    let rb = RockerBogie::rocky7();
    let body = BodyGeometry::rocky7();
    // Configuration::from_state stands at the origin with yaw 0: settle there, then raise the
    // settled state by 4 mm and roll it by 0.03 rad (±6 mm at the wheels), by hand (no contacts: the rims are
    // searched).
    let settled = settle_on(&rb, &waves, PlanarPose::default());
    let mut joints = [0.0; 4];
    joints.copy_from_slice(settled.joints());
    let (z, roll, pitch) = (settled.z + 0.004, settled.roll + 0.03, settled.pitch);
    let raised = Configuration::from_state(z, roll, pitch, &joints).unwrap();
    let s = hazard::evaluate(&rb, &waves, &body, &raised, &HazardOptions::default()).unwrap();
    let wheels = rocky7_world_wheels((0.0, 0.0, 0.0), z, roll, pitch, &joints, [0.0; 6]);
    let mut lifted = 0;
    for (gap, wheel) in s.wheel_gaps_m().iter().zip(&wheels) {
        let (expected, _) = brute_force_contact(&waves, wheel);
        assert!(
            (gap - expected).abs() < 1e-9,
            "gap {gap} vs brute force {expected}"
        );
        lifted += usize::from(expected > 1e-3);
    }
    assert_eq!(s.lifted_count(), lifted);
    assert_eq!(lifted, 3, "the left side is lifted, the right one sunk");
    assert!(s.lifted()[..3].iter().all(|l| *l));
    // The settled configuration (contacts known): every gap is the settle's residual, ≈ 0.
    let s = hazard::evaluate(&rb, &waves, &body, &settled, &HazardOptions::default()).unwrap();
    assert!(
        s.wheel_gaps_m().iter().all(|g| g.abs() < 1e-8),
        "{:?}",
        s.wheel_gaps_m()
    );
    assert_eq!(s.lifted_count(), 0);
    assert!(s.stability.angle_rad > 0.5);
    // A tolerance above the lift makes no wheel lifted.
    let loose = HazardOptions {
        lift_tolerance_m: 0.05,
        ..HazardOptions::default()
    };
    let s = hazard::evaluate(&rb, &waves, &body, &raised, &loose).unwrap();
    assert_eq!(s.lifted_count(), 0);
}

#[test]
fn invalid_inputs_are_typed_errors() {
    let rb = RockerBogie::rocky7();
    let body = BodyGeometry::rocky7();
    let wrong = Configuration::from_state(0.0, 0.0, 0.0, &[0.0; 3]).unwrap();
    let e =
        hazard::evaluate(&rb, &Plane::FLAT, &body, &wrong, &HazardOptions::default()).unwrap_err();
    assert!(e.to_string().contains("joint count"), "{e}");
    let ok = Configuration::from_state(0.1, 0.0, 0.0, &[0.0; 4]).unwrap();
    let bad = HazardOptions {
        lift_tolerance_m: f64::NAN,
        ..HazardOptions::default()
    };
    let e = hazard::evaluate(&rb, &Plane::FLAT, &body, &ok, &bad).unwrap_err();
    assert!(e.to_string().contains("lift_tolerance_m"), "{e}");
    let mut heavy = body.clone();
    heavy.mass_kg = 0.0;
    let e =
        hazard::evaluate(&rb, &Plane::FLAT, &heavy, &ok, &HazardOptions::default()).unwrap_err();
    assert!(e.to_string().contains("mass_kg"), "{e}");
    // A terrain that does not reach under the vehicle.
    let far = Waves {
        domain: Domain::Rect {
            x_min: 10.0,
            x_max: 11.0,
            y_min: 0.0,
            y_max: 1.0,
        },
        ..Waves::oracle()
    };
    let e = hazard::evaluate(&rb, &far, &body, &ok, &HazardOptions::default()).unwrap_err();
    assert!(matches!(e, hazard::HazardError::Terrain { .. }), "{e}");
    let cause = std::error::Error::source(&e).map(ToString::to_string);
    assert!(
        cause
            .as_deref()
            .is_some_and(|c| c.contains("outside the terrain")),
        "{e}: {cause:?}"
    );
}
