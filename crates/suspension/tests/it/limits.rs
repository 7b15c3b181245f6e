//! Joint limits that lift wheels, and rigid chassis that rest on three wheels: the active-set
//! settle. A bogie on a step stops at its limit and a wheel lifts; a rigid four-wheeled
//! chassis on a twisted (saddle) surface rests on the three wheels derived by hand, the fourth
//! hanging by the closed-form gap; a proptest over random terrains and poses checks by
//! brute-force rim sampling (720 angles per wheel, with the independent Rocky 7 model) that no
//! wheel ever penetrates and every joint stays within its limits; the sensitivity with a locked
//! joint matches central differences of settles.

use nalgebra::Vector3;
use proptest::prelude::*;
use roughtraj_suspension::{
    Configuration, ContactModel, JointLimit, PlanarPose, RigidChassis, RockerBogie,
    RockerBogieGeometry, SettleOptions, Settler, Suspension,
};
use roughtraj_terrain::{Domain, Terrain, TerrainError, TerrainSample};

use crate::common::{Waves, WorldWheel, attitude, rocky7_world_wheels};

/// A smooth step on the left (+y) half of the world: `h = H·σ((x − x0)/w)·σ(y/w_y)` with
/// `σ(u) = (1 + tanh u)/2` — ground level behind `x0` and on the right, `H` ahead on the left.
#[derive(Debug, Clone, Copy)]
struct LeftStep {
    height: f64,
    x0: f64,
    width: f64,
    side_width: f64,
}

impl LeftStep {
    /// 6 cm (a wheel radius), rising over about ±5 cm around x = 0.
    const ROCKY7: LeftStep = LeftStep {
        height: 0.06,
        x0: 0.0,
        width: 0.05,
        side_width: 0.04,
    };
}

impl Terrain for LeftStep {
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        let (tx, ty) = (
            ((x - self.x0) / self.width).tanh(),
            (y / self.side_width).tanh(),
        );
        let (sx, sy) = (0.5 * (1.0 + tx), 0.5 * (1.0 + ty));
        Ok(TerrainSample {
            height: self.height * sx * sy,
            dz_dx: self.height * sy * 0.5 * (1.0 - tx * tx) / self.width,
            dz_dy: self.height * sx * 0.5 * (1.0 - ty * ty) / self.side_width,
        })
    }
    fn domain(&self) -> Domain {
        Domain::Unbounded
    }
}

/// Minimum over 720 rim angles (and the exact lowest-point neighbourhood polished by a
/// golden-section search) of the vertical clearance `p_z − h(p_x, p_y)`.
fn rim_clearance(terrain: &impl Terrain, wheel: &WorldWheel) -> f64 {
    let point =
        |a: f64| wheel.centre + wheel.radius * (a.sin() * wheel.forward - a.cos() * wheel.up);
    let clearance = |a: f64| {
        let p = point(a);
        p.z - terrain.height(p.x, p.y).unwrap()
    };
    let n = 720;
    let step = std::f64::consts::TAU / n as f64;
    let (mut best, mut at) = (f64::INFINITY, 0.0);
    for i in 0..n {
        let a = -std::f64::consts::PI + i as f64 * step;
        let g = clearance(a);
        if g < best {
            (best, at) = (g, a);
        }
    }
    let (mut lo, mut hi) = (at - step, at + step);
    let phi = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..60 {
        let (m1, m2) = (hi - phi * (hi - lo), lo + phi * (hi - lo));
        if clearance(m1) < clearance(m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    best.min(clearance(0.5 * (lo + hi)))
}

/// Rocky 7's wheels at a configuration, from the independent model in `common`.
fn rocky7_wheels(c: &Configuration) -> [WorldWheel; 6] {
    let p = c.pose();
    rocky7_world_wheels(
        (p.x, p.y, p.yaw),
        c.z,
        c.roll,
        c.pitch,
        c.joints(),
        [0.0; 6],
    )
}

fn rocky7_with_limits(rocker: f64, bogie: f64) -> RockerBogie {
    let mut g = RockerBogieGeometry::rocky7();
    g.rocker_limit = JointLimit::symmetric(rocker);
    g.bogie_limit = JointLimit::symmetric(bogie);
    RockerBogie::new(g).unwrap()
}

const LR: usize = 2; // wheel index of the left rear wheel
const BOGIE_LEFT: usize = 2; // joint index of the left bogie

#[test]
fn a_bogie_climbing_a_step_stops_at_its_limit_and_its_rear_wheel_lifts() {
    // With the middle wheel up the step and the rear wheel below it, the left bogie would have
    // to turn nose-up by ~0.35 rad; its stop is at −0.2 rad. Locked there, the bogie leaves the
    // rear wheel hanging over the lower ground while the front and middle wheels carry the
    // rocker (the rocker pivot lies between them), every other wheel touching.
    let terrain = LeftStep::ROCKY7;
    let pose = PlanarPose {
        x: 0.0,
        y: 0.0,
        yaw: 0.0,
    };
    for model in [ContactModel::Disc, ContactModel::Vertical] {
        let mut free = Settler::new(
            rocky7_with_limits(0.7, 0.2),
            model,
            SettleOptions {
                check_joint_limits: false,
                ..SettleOptions::default()
            },
        )
        .unwrap();
        let unlimited = free.settle_cold(&terrain, pose).unwrap();
        assert!(
            unlimited.joints()[BOGIE_LEFT] < -0.25,
            "{model:?}: without limits the bogie turns {}",
            unlimited.joints()[BOGIE_LEFT]
        );
        let mut settler = Settler::new(
            rocky7_with_limits(0.7, 0.2),
            model,
            SettleOptions::default(),
        )
        .unwrap();
        let c = settler.settle_cold(&terrain, pose).unwrap();
        assert_eq!(
            c.joints()[BOGIE_LEFT],
            -0.2,
            "{model:?}: exactly at the stop"
        );
        assert!(c.joint_at_limit(BOGIE_LEFT));
        for k in [0, 1, 3] {
            assert!(!c.joint_at_limit(k), "{model:?}: joint {k}");
            assert!(c.joints()[k].abs() < 0.2);
        }
        assert_eq!(
            settler.last_set_changes(),
            1,
            "{model:?}: one lock, one lift"
        );
        assert_eq!(c.wheels_in_contact(), 5);
        assert!(!c.wheel_in_contact(LR), "{model:?}: the rear wheel hangs");
        assert!(c.max_residual <= 1e-9);
        // Independent check of every wheel: brute-force rim clearance on the independent
        // model (the vertical model's clearance is the centre's height minus the radius).
        let wheels = rocky7_wheels(&c);
        for (i, w) in wheels.iter().enumerate() {
            let measured = match model {
                ContactModel::Disc => rim_clearance(&terrain, w),
                ContactModel::Vertical => {
                    w.centre.z - w.radius - terrain.height(w.centre.x, w.centre.y).unwrap()
                }
            };
            if i == LR {
                assert!(measured > 5e-3, "{model:?}: rear wheel gap {measured}");
                assert!(
                    (measured - c.wheel_gap_m(i)).abs() < 1e-7,
                    "{model:?}: reported gap {} vs {measured}",
                    c.wheel_gap_m(i)
                );
            } else {
                assert!(
                    measured.abs() < 1e-7,
                    "{model:?}: wheel {i} clearance {measured:e}"
                );
                assert!(c.wheel_in_contact(i));
                assert_eq!(c.wheel_gap_m(i), 0.0);
            }
        }
    }
}

#[test]
fn a_warm_start_keeps_the_active_set_across_the_step() {
    // Drive Rocky 7 over the step in 1 cm steps, each settle seeded by the previous one: the
    // set changes only where a wheel lifts or touches down, every configuration is within
    // its limits and does not penetrate, and re-settling cold gives the same configuration.
    let terrain = LeftStep::ROCKY7;
    let mut settler = Settler::new(
        rocky7_with_limits(0.7, 0.2),
        ContactModel::Disc,
        SettleOptions::default(),
    )
    .unwrap();
    let mut cold = settler.clone();
    let mut previous: Option<Configuration> = None;
    let (mut changes, mut locked_steps) = (0, 0);
    for step in 0..=80 {
        let pose = PlanarPose {
            x: -0.5 + 0.01 * step as f64,
            y: 0.0,
            yaw: 0.0,
        };
        let c = settler
            .settle(&terrain, pose, previous.as_ref(), &[])
            .unwrap();
        changes += settler.last_set_changes();
        if c.joint_at_limit(BOGIE_LEFT) {
            locked_steps += 1;
            assert!(previous.is_none() || settler.last_set_changes() <= 1);
        }
        for (i, w) in rocky7_wheels(&c).iter().enumerate() {
            let g = rim_clearance(&terrain, w);
            assert!(g > -1e-7, "step {step}: wheel {i} penetrates by {g:e}");
            if c.wheel_in_contact(i) {
                assert!(
                    g < 1e-7,
                    "step {step}: wheel {i} said to touch, clearance {g:e}"
                );
            }
        }
        let limits = settler.suspension().joint_limits();
        for (j, l) in c.joints().iter().zip(limits) {
            assert!(l.contains(*j), "step {step}: joint {j} outside {l:?}");
        }
        let again = cold.settle_cold(&terrain, pose).unwrap();
        assert!((again.z - c.z).abs() < 1e-7 && (again.pitch - c.pitch).abs() < 1e-6);
        for (a, b) in again.joints().iter().zip(c.joints()) {
            assert!((a - b).abs() < 1e-6, "step {step}: cold {a} vs warm {b}");
        }
        previous = Some(c);
    }
    assert!(
        locked_steps >= 5,
        "the bogie reached its stop on {locked_steps} steps"
    );
    // The lock and its release (and the front wheel's own pass over the step, if any).
    assert!(changes <= 6, "{changes} set changes along 81 warm settles");
}

/// A kite-shaped rigid chassis (wheels front and rear at y = d, left at y = b_l, right at
/// y = −b_r, all at the reference point's height) on the saddle `h = (k/2)(x² − y²)`.
const KITE: (f64, f64, f64, f64, f64) = (0.3, -0.05, 0.25, 0.25, 0.1); // a, d, b_l, b_r, radius
const SADDLE_K: f64 = 0.4;

#[derive(Debug, Clone, Copy)]
struct Saddle {
    k: f64,
}

impl Terrain for Saddle {
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        Ok(TerrainSample {
            height: 0.5 * self.k * (x * x - y * y),
            dz_dx: self.k * x,
            dz_dy: -self.k * y,
        })
    }
    fn domain(&self) -> Domain {
        Domain::Unbounded
    }
}

#[test]
fn a_rigid_four_wheeled_chassis_on_a_twisted_surface_rests_on_the_three_wheels_derived_by_hand() {
    // The saddle lifts the front and rear wheels (on the x axis side) and drops the left and
    // right ones: the chassis rocks on the front–rear line. Of its two resting positions it
    // takes the one whose support triangle holds the reference point: front, rear and left
    // (the front–rear line passes 5 cm to the right of the reference point).
    //
    // By hand: front and rear are mirror images under x → −x, so pitch = 0 and R = Rx(φ). With
    // the vertical contact model wheel (x, y, 0) touches at (x, y cosφ, z + y sinφ − r):
    //   front: z + s·d − r = (k/2)(a² − c²d²),   left: z + s·b_l − r = −(k/2)c²b_l²,
    // (s = sinφ, c² = 1 − s²), whence (k/2)(b_l² − d²)s² − (b_l − d)s − (k/2)(a² + b_l² − d²) = 0,
    // and the right wheel hangs by  gap = z − s·b_r − r + (k/2)c²b_r².
    let (a, d, bl, br, r) = KITE;
    let k = SADDLE_K;
    let qa = 0.5 * k * (bl * bl - d * d);
    let qb = -(bl - d);
    let qc = -0.5 * k * (a * a + bl * bl - d * d);
    let s = 2.0 * qc / (-qb + (qb * qb - 4.0 * qa * qc).sqrt()); // the root near 0
    let c2 = 1.0 - s * s;
    let z = r - s * bl - 0.5 * k * c2 * bl * bl;
    let gap = z - s * br - r + 0.5 * k * c2 * br * br;
    assert!(gap > 0.04, "closed-form gap {gap}");

    let chassis = RigidChassis::new(&[
        ("front", Vector3::new(a, d, 0.0), r),
        ("rear", Vector3::new(-a, d, 0.0), r),
        ("left", Vector3::new(0.0, bl, 0.0), r),
        ("right", Vector3::new(0.0, -br, 0.0), r),
    ])
    .unwrap();
    let mut settler =
        Settler::new(chassis, ContactModel::Vertical, SettleOptions::default()).unwrap();
    settler.set_load_point_m(Vector3::zeros()).unwrap();
    let pose = PlanarPose::default();
    let c = settler.settle(&Saddle { k }, pose, None, &[]).unwrap();
    assert_eq!(
        (0..4).map(|i| c.wheel_in_contact(i)).collect::<Vec<_>>(),
        [true, true, true, false]
    );
    assert!(
        (c.roll - s.asin()).abs() < 1e-9,
        "roll {} vs {}",
        c.roll,
        s.asin()
    );
    assert!(c.pitch.abs() < 1e-9);
    assert!((c.z - z).abs() < 1e-9);
    assert!(
        (c.wheel_gap_m(3) - gap).abs() < 1e-9,
        "gap {} vs {gap}",
        c.wheel_gap_m(3)
    );
    assert!(c.max_residual <= 1e-9);
}

#[test]
fn a_rigid_rectangle_on_a_twisted_surface_rests_on_its_high_diagonal_and_the_wheel_by_its_weight() {
    // h = k·x·y with k < 0 lifts the lr and rf corners and drops lf and rr. A chassis resting
    // on three wheels is a plane through three terrain points with the fourth wheel above the
    // surface: one of the two triangles of the high diagonal (lr, rf); the weight (here at the
    // reference point, ahead of the wheelbase's centre: front axle 0.4 m ahead, rear 0.2 m
    // behind) picks the one holding it. The diagonal from lr (−0.2, 0.25) to rf (0.4, −0.25)
    // crosses x = 0 at y = 1/12 m, left of the reference point, so the chassis rests on lr, rf
    // and rr, and lf hangs. The starting triple, chosen from the geometry alone (lf, lr, rr and
    // lr, rf, rr hold the reference point equally well, 1/6 at the least; the first is taken),
    // is the wrong one: the active set must change it.
    let k = -0.5;
    let terrain = Saddle45 { k };
    let chassis = RigidChassis::new(&[
        ("lf", Vector3::new(0.4, 0.25, 0.0), 0.1),
        ("lr", Vector3::new(-0.2, 0.25, 0.0), 0.1),
        ("rf", Vector3::new(0.4, -0.25, 0.0), 0.1),
        ("rr", Vector3::new(-0.2, -0.25, 0.0), 0.1),
    ])
    .unwrap();
    for model in [ContactModel::Vertical, ContactModel::Disc] {
        let mut settler = Settler::new(chassis.clone(), model, SettleOptions::default()).unwrap();
        settler.set_load_point_m(Vector3::zeros()).unwrap();
        let c = settler
            .settle_cold(&terrain, PlanarPose::default())
            .unwrap();
        assert_eq!(
            (0..4).map(|i| c.wheel_in_contact(i)).collect::<Vec<_>>(),
            [false, true, true, true],
            "{model:?}: {c:?}"
        );
        assert_eq!(settler.last_set_changes(), 1, "{model:?}");
        assert!(
            c.wheel_gap_m(0) > 0.01,
            "{model:?}: lf gap {}",
            c.wheel_gap_m(0)
        );
        // Independent: each wheel's clearance from the configuration's own attitude.
        let rot = attitude(0.0, c.pitch, c.roll);
        for (i, (x, y)) in [(0.4, 0.25), (-0.2, 0.25), (0.4, -0.25), (-0.2, -0.25)]
            .into_iter()
            .enumerate()
        {
            let centre = Vector3::new(0.0, 0.0, c.z) + rot * Vector3::new(x, y, 0.0);
            let wheel = WorldWheel {
                centre,
                forward: rot * Vector3::x(),
                up: rot * Vector3::z(),
                radius: 0.1,
            };
            let g = match model {
                ContactModel::Disc => rim_clearance(&terrain, &wheel),
                ContactModel::Vertical => {
                    centre.z - 0.1 - terrain.height(centre.x, centre.y).unwrap()
                }
            };
            if i == 0 {
                assert!((g - c.wheel_gap_m(0)).abs() < 1e-7, "{model:?}: gap {g}");
            } else {
                assert!(g.abs() < 1e-7, "{model:?}: wheel {i} clearance {g:e}");
            }
        }
    }
}

#[test]
fn a_wheel_that_would_pull_on_the_ground_is_released_and_the_chassis_rolls_onto_the_other_triangle()
{
    // The rectangle of the test above on the same twisted plane. Both triangles of the high
    // diagonal (lr, rf) rest with the fourth wheel above the surface, so no gap is ever
    // negative: only the reactions tell them apart. With the weight ahead and left of that
    // diagonal, at (0.3, 0.2) m, the chassis rests on lf, lr, rf (rr hangs). That configuration,
    // given as the seed of a settle whose weight is at the reference point (right of the
    // diagonal, as above: lr, rf, rr carry it), keeps its set unless the settle sees that lf
    // would have to pull the chassis down: λ_lf < 0 releases lf, and rr, whose gap the released
    // motion closes, takes its place.
    let terrain = Saddle45 { k: -0.5 };
    let chassis = RigidChassis::new(&[
        ("lf", Vector3::new(0.4, 0.25, 0.0), 0.1),
        ("lr", Vector3::new(-0.2, 0.25, 0.0), 0.1),
        ("rf", Vector3::new(0.4, -0.25, 0.0), 0.1),
        ("rr", Vector3::new(-0.2, -0.25, 0.0), 0.1),
    ])
    .unwrap();
    for model in [ContactModel::Vertical, ContactModel::Disc] {
        let mut left = Settler::new(chassis.clone(), model, SettleOptions::default()).unwrap();
        left.set_load_point_m(Vector3::new(0.3, 0.2, 0.0)).unwrap();
        let seed = left.settle_cold(&terrain, PlanarPose::default()).unwrap();
        let touching = |c: &roughtraj_suspension::Configuration| {
            (0..4).map(|i| c.wheel_in_contact(i)).collect::<Vec<_>>()
        };
        assert_eq!(touching(&seed), [true, true, true, false], "{model:?}");
        assert!(seed.wheel_gap_m(3) > 0.01, "{model:?}: rr hangs");

        let mut centred = Settler::new(chassis.clone(), model, SettleOptions::default()).unwrap();
        centred.set_load_point_m(Vector3::zeros()).unwrap();
        let c = centred
            .settle_from(&terrain, PlanarPose::default(), &seed)
            .unwrap();
        assert_eq!(touching(&c), [false, true, true, true], "{model:?}: {c:?}");
        assert_eq!(centred.last_set_changes(), 1, "{model:?}");
        assert!(c.wheel_gap_m(0) > 0.01, "{model:?}: lf hangs");
        assert!(c.max_residual <= 1e-9);
        // The same answer as the cold settle with that weight.
        let cold = centred
            .settle_cold(&terrain, PlanarPose::default())
            .unwrap();
        assert_eq!(touching(&cold), touching(&c));
        assert!((cold.z - c.z).abs() < 1e-9 && (cold.roll - c.roll).abs() < 1e-9);
        assert!((cold.pitch - c.pitch).abs() < 1e-9);
    }
}

/// The twisted plane `h = k·x·y` (a saddle turned by 45°).
#[derive(Debug, Clone, Copy)]
struct Saddle45 {
    k: f64,
}

impl Terrain for Saddle45 {
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        Ok(TerrainSample {
            height: self.k * x * y,
            dz_dx: self.k * y,
            dz_dy: self.k * x,
        })
    }
    fn domain(&self) -> Domain {
        Domain::Unbounded
    }
}

#[test]
fn the_sensitivity_with_a_locked_joint_matches_central_differences() {
    // On the step, with the left bogie locked and its rear wheel lifted (the set holds on both
    // sides of the pose: the differences are taken away from any set change).
    let terrain = LeftStep::ROCKY7;
    let options = SettleOptions {
        tolerance_m: 1e-12,
        contact_tolerance_m: 1e-12,
        max_iterations: 60,
        ..SettleOptions::default()
    };
    for model in [ContactModel::Disc, ContactModel::Vertical] {
        let mut settler = Settler::new(rocky7_with_limits(0.7, 0.2), model, options).unwrap();
        let pose = PlanarPose {
            x: 0.01,
            y: 0.02,
            yaw: 0.05,
        };
        let base = settler.settle_cold(&terrain, pose).unwrap();
        assert!(base.joint_at_limit(BOGIE_LEFT) && !base.wheel_in_contact(LR));
        let d = settler.sensitivity(&terrain, &base, &[]).unwrap();
        for (name, derivative, shift) in [
            ("x", &d.x, [1.0, 0.0, 0.0]),
            ("y", &d.y, [0.0, 1.0, 0.0]),
            ("yaw", &d.yaw, [0.0, 0.0, 1.0]),
        ] {
            assert_eq!(
                derivative.joints()[BOGIE_LEFT],
                0.0,
                "{model:?} {name}: locked joint"
            );
            let h = 1e-5;
            let mut at = |t: f64| {
                let p = PlanarPose {
                    x: pose.x + t * shift[0],
                    y: pose.y + t * shift[1],
                    yaw: pose.yaw + t * shift[2],
                };
                let c = settler.settle_from(&terrain, p, &base).unwrap();
                assert_eq!(settler.last_set_changes(), 0, "{model:?} {name}: same set");
                [c.z, c.roll, c.pitch]
                    .into_iter()
                    .chain(c.joints().iter().copied())
                    .collect::<Vec<_>>()
            };
            let (plus, minus) = (at(h), at(-h));
            let analytic: Vec<f64> = [derivative.z, derivative.roll, derivative.pitch]
                .into_iter()
                .chain(derivative.joints().iter().copied())
                .collect();
            for (k, a) in analytic.iter().enumerate() {
                let fd = (plus[k] - minus[k]) / (2.0 * h);
                assert!(
                    (a - fd).abs() <= 1e-6 * (1.0 + fd.abs()),
                    "{model:?} d/d{name} unknown {k}: analytic {a:e} vs central {fd:e}"
                );
            }
        }
        // The lifted wheel's steering does not move the configuration.
        for v in d.steering()[LR].unknowns() {
            assert_eq!(v, 0.0);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Rocky 7 with tight limits (so that they are often reached) on random smooth terrains:
    /// every settled configuration keeps its joints within their limits and no wheel below the
    /// terrain, measured by brute-force rim sampling on the independent model; touching wheels
    /// touch and lifted ones clear by their reported gap.
    #[test]
    fn a_settled_rover_never_penetrates_the_terrain(
        seed in any::<u64>(),
        x in -2.0..2.0_f64,
        y in -2.0..2.0_f64,
        yaw in -3.1..3.1_f64,
        rocker in 0.002..0.05_f64,
        bogie in 0.002..0.05_f64,
    ) {
        let terrain = Waves::random(seed);
        let mut settler = Settler::new(
            rocky7_with_limits(rocker, bogie),
            ContactModel::Disc,
            SettleOptions::default(),
        ).unwrap();
        let c = settler.settle_cold(&terrain, PlanarPose { x, y, yaw });
        let c = match c {
            Ok(c) => c,
            Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
        };
        for (j, l) in c.joints().iter().zip(settler.suspension().joint_limits()) {
            prop_assert!(l.contains(*j), "joint {} outside {:?}", j, l);
        }
        for (i, w) in rocky7_wheels(&c).iter().enumerate() {
            let g = rim_clearance(&terrain, w);
            prop_assert!(g > -1e-7, "wheel {} penetrates by {:e}", i, g);
            if c.wheel_in_contact(i) {
                prop_assert!(g < 1e-7, "wheel {} said to touch, clearance {:e}", i, g);
            } else {
                prop_assert!((g - c.wheel_gap_m(i)).abs() < 1e-7, "wheel {} gap {} vs {}", i, c.wheel_gap_m(i), g);
            }
        }
    }

    /// A rigid four-wheeled chassis on random terrains rests on three wheels and hangs the
    /// fourth, never below the terrain (brute-force rim sampling), and a warm start 1 cm on
    /// finds the same wheels as a cold settle there.
    #[test]
    fn a_rigid_chassis_rests_on_three_wheels_without_penetrating(
        seed in any::<u64>(),
        x in -2.0..2.0_f64,
        y in -2.0..2.0_f64,
        yaw in -3.1..3.1_f64,
    ) {
        let terrain = Waves::random(seed);
        let centres = [(0.3, 0.25), (-0.3, 0.25), (0.3, -0.25), (-0.3, -0.25)];
        let chassis = RigidChassis::four_wheeled(0.6, 0.5, 0.0, 0.1).unwrap();
        let mut settler = Settler::new(chassis, ContactModel::Disc, SettleOptions::default()).unwrap();
        // Off both diagonals: with the weight at the centre a rectangle rocks freely about its
        // high diagonal (both resting positions are right), and warm and cold may differ.
        settler.set_load_point_m(Vector3::new(0.05, 0.02, 0.0)).unwrap();
        let c = match settler.settle_cold(&terrain, PlanarPose { x, y, yaw }) {
            Ok(c) => c,
            Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
        };
        prop_assert!(c.wheels_in_contact() >= 3);
        let rot = attitude(yaw, c.pitch, c.roll);
        for (i, (bx, by)) in centres.into_iter().enumerate() {
            let centre = Vector3::new(x, y, c.z) + rot * Vector3::new(bx, by, 0.0);
            let wheel = WorldWheel { centre, forward: rot * Vector3::x(), up: rot * Vector3::z(), radius: 0.1 };
            let g = rim_clearance(&terrain, &wheel);
            prop_assert!(g > -1e-7, "wheel {} penetrates by {:e}", i, g);
            if c.wheel_in_contact(i) {
                prop_assert!(g < 1e-7, "wheel {} said to touch, clearance {:e}", i, g);
            }
        }
        // A warm start 1 cm further on keeps to the same answer as a cold settle there.
        let ahead = PlanarPose { x: x + 0.01 * yaw.cos(), y: y + 0.01 * yaw.sin(), yaw };
        let mut cold = settler.clone();
        let warm = settler.settle_from(&terrain, ahead, &c);
        let fresh = cold.settle_cold(&terrain, ahead);
        if let (Ok(warm), Ok(fresh)) = (warm, fresh) {
            let touching = |c: &Configuration| (0..4).map(|i| c.wheel_in_contact(i)).collect::<Vec<_>>();
            prop_assert_eq!(touching(&warm), touching(&fresh));
            prop_assert!((warm.z - fresh.z).abs() < 1e-7 && (warm.roll - fresh.roll).abs() < 1e-6);
        } else {
            prop_assert!(false, "a settle 1 cm ahead failed");
        }
    }
}

#[test]
fn a_non_finite_load_point_is_refused_and_leaves_the_default() {
    let mut settler = Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Disc,
        SettleOptions::default(),
    )
    .unwrap();
    let default = settler.load_point_m();
    // The centroid of Rocky 7's wheel centres: x ≈ (0.40875 + 0.069 − 0.069)/3 (the bogie
    // pivots are 4 µm behind the reference point), y = 0.
    assert!((default.x - 0.40875 / 3.0).abs() < 1e-5 && default.y.abs() < 1e-12);
    assert!(matches!(
        settler.set_load_point_m(Vector3::new(0.1, f64::NAN, 0.0)),
        Err(roughtraj_suspension::SettleError::NonFinite { .. })
    ));
    assert_eq!(settler.load_point_m(), default);
}
