//! The shipped presets: Rocky 7 bit for bit, every layout tied to its suspension, the OSR's
//! front bogie, the shared Rocky 7 oracle through the file.

use roughtraj_actuator::{ActuationModel, WheelLayout};
use roughtraj_suspension::{
    ContactModel, MAX_JOINTS, MAX_WHEELS, PlanarPose, RockerBogie, RockerBogieGeometry,
    SettleOptions, Settler, Suspension, WheelFrame,
};
use roughtraj_terrain::TerrainSpec;
use roughtraj_vehicle::{LAYOUT_TOLERANCE_M, SteeringKind, preset, presets};

fn frames(s: &dyn Suspension, q: [f64; 3], steer: [f64; 6]) -> [WheelFrame; MAX_WHEELS] {
    let mut c = [0.0; MAX_JOINTS];
    c[..3].copy_from_slice(&q);
    let mut st = [0.0; MAX_WHEELS];
    st[..6].copy_from_slice(&steer);
    let mut out = [WheelFrame::ZERO; MAX_WHEELS];
    s.wheel_frames(&c, &st, &mut out);
    out
}

#[test]
fn rocky7_file_reproduces_the_built_in_geometry_and_actuation_bit_for_bit() {
    let v = preset("rocky7").unwrap();
    assert_eq!(v.rocker_bogie, Some(RockerBogieGeometry::rocky7()));
    assert_eq!(v.layout(), &WheelLayout::rocky7());
    assert!(v.actuation.is_identity());
    assert_eq!(v.steering, SteeringKind::Explicit);
    assert_eq!(
        v.body(),
        &roughtraj_suspension::hazard::BodyGeometry::rocky7()
    );
    // The suspension behaves identically (bitwise) at arbitrary coordinates and steering.
    let reference = RockerBogie::rocky7();
    for (q, steer) in [
        ([0.0, 0.0, 0.0], [0.0; 6]),
        ([0.1, -0.3, 0.2], [0.2, 0.0, 0.0, -0.1, 0.0, 0.0]),
    ] {
        assert_eq!(
            frames(v.suspension.as_ref(), q, steer),
            frames(&reference, q, steer)
        );
    }
    assert_eq!(v.suspension.joint_limits(), reference.joint_limits());
}

#[test]
fn every_layout_is_the_suspension_s_wheel_centres_at_zero_joint_angles() {
    for name in presets::names() {
        let v = preset(name).unwrap();
        let f = frames(v.suspension.as_ref(), [0.0; 3], [0.0; 6]);
        let multiplier = match &v.file.steering {
            roughtraj_vehicle::SteeringSpec::Skid(s) => s.track_multiplier,
            _ => 1.0,
        };
        assert_eq!(v.layout().len(), v.suspension.wheel_count(), "{name}");
        for (k, (w, frame)) in v.layout().wheels().iter().zip(&f).enumerate() {
            let (dx, dy) = (
                w.x_m - frame.centre_m.x,
                w.y_m - multiplier * frame.centre_m.y,
            );
            let off = dx.hypot(dy);
            if v.file.layout.is_none() {
                assert_eq!(off, 0.0, "{name} wheel {k}: derived layout");
            } else {
                assert!(off <= LAYOUT_TOLERANCE_M, "{name} wheel {k}: {off}");
            }
            assert_eq!(w.steered, v.wheels[k].steered);
        }
    }
    // Rocky 7's rounded positions are 3.3e-8 m from the derived ones.
    let v = preset("rocky7").unwrap();
    let f = frames(v.suspension.as_ref(), [0.0; 3], [0.0; 6]);
    for (w, frame) in v.layout().wheels().iter().zip(&f) {
        assert!((w.x_m - frame.centre_m.x).abs() < 4e-8);
        assert_eq!(w.y_m, frame.centre_m.y);
    }
}

#[test]
fn every_preset_settles_level_on_flat_ground_with_every_wheel_touching() {
    let flat = TerrainSpec::Plane {
        height: 0.0,
        slope_x: 0.0,
        slope_y: 0.0,
    }
    .build(std::path::Path::new("."))
    .unwrap();
    for name in presets::names() {
        let v = preset(name).unwrap();
        let mut settler = Settler::new(
            v.suspension.clone(),
            ContactModel::Disc,
            SettleOptions::default(),
        )
        .unwrap();
        let c = settler
            .settle(flat.as_ref(), PlanarPose::default(), None, &[])
            .unwrap();
        assert!(c.max_residual <= 1e-9, "{name}");
        for contact in c.contacts() {
            assert!(contact.point.z.abs() < 1e-8, "{name}: {contact:?}");
        }
        // Body within a few degrees of level, and the chassis box above the ground.
        assert!(c.roll.abs() < 1e-9 && c.pitch.abs() < 0.1, "{name}: {c:?}");
        let lowest_box = v
            .body()
            .collision_boxes
            .iter()
            .map(|b| b.centre_m[2] - b.half_extents_m[2])
            .fold(f64::INFINITY, f64::min);
        assert!(c.z + lowest_box > 0.0, "{name}: box below ground");
    }
}

#[test]
fn osr_bogie_is_at_the_front_and_its_wheels_are_named_front_to_back() {
    let v = preset("osr").unwrap();
    let names = v.suspension.wheel_names();
    assert_eq!(names, ["lf", "lm", "lr", "rf", "rm", "rr"]);
    // O1's wheel xy (origin on the middle axle).
    let expected = [
        [0.274, 0.177],
        [0.0, 0.253],
        [-0.310, 0.177],
        [0.274, -0.177],
        [0.0, -0.253],
        [-0.310, -0.177],
    ];
    for (w, e) in v.wheels.iter().zip(expected) {
        assert!(
            (w.centre_m[0] - e[0]).abs() < 1e-12 && (w.centre_m[1] - e[1]).abs() < 1e-12,
            "{w:?}"
        );
    }
    // Turning the left bogie (coordinate 1) moves lf and lm, not the rocker's rear wheel lr;
    // a positive angle puts the bogie's front end (lf) down and lifts lm.
    let zero = frames(v.suspension.as_ref(), [0.0; 3], [0.0; 6]);
    let turned = frames(v.suspension.as_ref(), [0.0, 0.1, 0.0], [0.0; 6]);
    assert!(turned[0].centre_m.z < zero[0].centre_m.z);
    assert!(turned[1].centre_m.z > zero[1].centre_m.z);
    assert_eq!(turned[2].centre_m, zero[2].centre_m);
    // Derivatives: the bogie coordinate moves lf (front bogie wheel), not lr.
    assert!(turned[0].d_centre[1].norm() > 0.0 && turned[2].d_centre[1].norm() == 0.0);
    // Steering is applied to the named wheel: steering lr turns the rear-corner frame.
    let steered = frames(
        v.suspension.as_ref(),
        [0.0; 3],
        [0.0, 0.0, 0.3, 0.0, 0.0, 0.0],
    );
    assert!((steered[2].rotation - zero[2].rotation).norm() > 0.1);
    assert_eq!(steered[0].rotation, zero[0].rotation);
    // The rocker angle rotates lr about the rocker pivot (independent check of the chain).
    let rho = 0.05;
    let rocked = frames(v.suspension.as_ref(), [rho, 0.0, 0.0], [0.0; 6]);
    let pivot = nalgebra::Vector3::from(v.rocker_bogie.unwrap().left.rocker_pivot_m);
    let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::y_axis(), rho);
    let expect = pivot + r * (zero[2].centre_m - pivot);
    assert!((rocked[2].centre_m - expect).norm() < 1e-15);
}

/// The shared oracle (wmrde's Rocky 7 on two waves, crates/suspension/tests/data), settled with
/// the suspension built from vehicles/rocky7.toml.
#[test]
fn the_rocky7_oracle_passes_through_the_file() {
    let text = include_str!("../../../suspension/tests/data/oracle-rocky7-settle-A.csv");
    let terrain = TerrainSpec::Sum {
        terms: vec![
            TerrainSpec::Wave {
                amplitude: 0.08,
                kx: 1.3,
                ky: 0.9,
                phase_x: 0.5,
                phase_y: -0.2,
            },
            TerrainSpec::Wave {
                amplitude: 0.04,
                kx: 0.0,
                ky: 2.7,
                phase_x: std::f64::consts::FRAC_PI_2,
                phase_y: 1.1,
            },
        ],
    }
    .build(std::path::Path::new("."))
    .unwrap();
    let v = preset("rocky7").unwrap();
    let mut settler =
        Settler::new(v.suspension, ContactModel::Disc, SettleOptions::default()).unwrap();
    let mut rows = 0;
    for line in text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .skip(1)
    {
        let r: Vec<f64> = line.split(',').map(|f| f.trim().parse().unwrap()).collect();
        let pose = PlanarPose {
            x: r[0],
            y: r[1],
            yaw: r[2],
        };
        let c = settler.settle(terrain.as_ref(), pose, None, &[]).unwrap();
        let state = [c.z, c.roll, c.pitch]
            .into_iter()
            .chain(c.joints().iter().copied());
        for (got, want) in state.zip(&r[3..10]) {
            assert!((got - want).abs() < 1e-7, "pose {pose:?}: {got} vs {want}");
        }
        for (w, contact) in c.contacts().iter().enumerate() {
            let want = nalgebra::Vector3::new(r[10 + 3 * w], r[11 + 3 * w], r[12 + 3 * w]);
            assert!((contact.point - want).norm() < 1e-7);
        }
        rows += 1;
    }
    assert_eq!(rows, 60);
}
