//! Warm starts and the rim search's cost: terrain samples counted by a wrapper, exactness on
//! planes, and accuracy against brute force with a loose rim tolerance.

use std::sync::atomic::{AtomicUsize, Ordering};

use roughtraj_suspension::{
    Configuration, ContactModel, PlanarPose, RockerBogie, SettleOptions, Settler,
};
use roughtraj_terrain::{Domain, Plane, Terrain, TerrainError, TerrainSample};

use crate::common::{Waves, brute_force_contact, rocky7_world_wheels};

/// Counts every terrain sample taken through it.
#[derive(Debug)]
struct Counting<T> {
    inner: T,
    samples: AtomicUsize,
}

impl<T> Counting<T> {
    fn new(inner: T) -> Self {
        Self {
            inner,
            samples: AtomicUsize::new(0),
        }
    }
    fn take(&self) -> usize {
        self.samples.swap(0, Ordering::Relaxed)
    }
}

impl<T: Terrain> Terrain for Counting<T> {
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        self.samples.fetch_add(1, Ordering::Relaxed);
        self.inner.sample(x, y)
    }
    fn domain(&self) -> Domain {
        self.inner.domain()
    }
}

fn rocky7_disc() -> Settler<RockerBogie> {
    Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Disc,
        SettleOptions::default(),
    )
    .unwrap()
}

/// Poses every 2.5 cm along a gentle curve over the oracle terrain (the forward simulator's
/// step).
fn path() -> Vec<PlanarPose> {
    let mut pose = PlanarPose {
        x: -0.8,
        y: -0.4,
        yaw: 0.3,
    };
    (0..60)
        .map(|_| {
            pose.x += 0.025 * pose.yaw.cos();
            pose.y += 0.025 * pose.yaw.sin();
            pose.yaw += 0.01;
            pose
        })
        .collect()
}

fn max_state_difference(a: &Configuration, b: &Configuration) -> f64 {
    [a.z - b.z, a.roll - b.roll, a.pitch - b.pitch]
        .into_iter()
        .chain(a.joints().iter().zip(b.joints()).map(|(x, y)| x - y))
        .fold(0.0_f64, |m, d| m.max(d.abs()))
}

#[test]
fn warm_settles_along_a_path_take_one_newton_step_and_few_terrain_samples() {
    let terrain = Counting::new(Waves::oracle());
    let mut settler = rocky7_disc();
    let mut cold = rocky7_disc();
    let poses = path();
    let mut previous = settler.settle_cold(&terrain, poses[0]).unwrap();
    terrain.take();
    let mut samples = 0;
    for pose in &poses[1..] {
        let c = settler.settle_from(&terrain, *pose, &previous).unwrap();
        let taken = terrain.take();
        samples += taken;
        assert!(
            c.iterations <= 2,
            "{} Newton steps at {pose:?}",
            c.iterations
        );
        // A warm settle is at most three evaluations: at the seed's first-order prediction
        // (about two samples per wheel), after the first Newton step (about one), and — when
        // the prediction was poor — after a second, whose contacts moved by micrometres and
        // are measured on the last sampled tangent planes (none).
        assert!(settler.last_evaluations() <= 3);
        assert!(taken >= 6 * (settler.last_evaluations() - 1));
        assert!(c.max_residual <= 1e-9);
        // The warm start does not change the answer: a cold settle finds the same configuration
        // (to what 1e-9 m residuals determine: the inverse Jacobian amplifies them ~10×).
        let reference = cold.settle_cold(&terrain, *pose).unwrap();
        terrain.take();
        let d = max_state_difference(&c, &reference);
        assert!(
            d < 1e-8,
            "warm and cold settles differ by {d:e} at {pose:?}"
        );
        previous = c;
    }
    let mean = samples as f64 / (poses.len() - 1) as f64;
    eprintln!("warm settle: {mean:.2} terrain samples on average");
    // Three evaluations of six wheels, the last one free, most rim searches done after one or
    // two samples (the rim search before the warm-start and tangent-plane changes took 36).
    assert!(mean <= 24.0, "{mean} terrain samples per warm settle");
}

#[test]
fn rim_starts_corrected_for_the_contacts_move_save_samples_after_the_newton_step() {
    // The first evaluation of a warm settle needs about two samples per wheel (the contact
    // moved 2.5 cm over curved terrain); the second, after the Newton step, starts from the
    // first's contacts corrected for the rim points' small horizontal moves with the secant
    // curvature and should mostly need one. 12 + 6 = 18 at best; without the correction the
    // second evaluation averages about 1.4 per wheel (20.6 in all on this path). The third,
    // after the step from a ~1e-7 m residual to the 1e-9 m tolerance, needs none.
    let terrain = Counting::new(Waves::oracle());
    let mut settler = rocky7_disc();
    let poses = path();
    let mut previous = settler.settle_cold(&terrain, poses[0]).unwrap();
    terrain.take();
    let (mut samples, mut evaluations) = (0, 0);
    for pose in &poses[1..] {
        previous = settler.settle_from(&terrain, *pose, &previous).unwrap();
        samples += terrain.take();
        evaluations += settler.last_evaluations();
    }
    let settles = (poses.len() - 1) as f64;
    let mean = samples as f64 / settles;
    assert!(
        evaluations as f64 / settles <= 3.1,
        "{evaluations} evaluations"
    );
    assert!(mean <= 19.0, "{mean} terrain samples per warm settle");
}

#[test]
fn on_a_plane_each_rim_search_takes_one_terrain_sample() {
    // The rim search starts at the rim point lowest with respect to the last known tangent
    // plane, which on a plane is the contact itself: at most one sample per wheel and
    // evaluation, and none once the contact moved less than the contact tolerance from the
    // last sample (the settle's last evaluation).
    let terrain = Counting::new(Plane {
        height: 0.05,
        slope_x: 0.12,
        slope_y: -0.07,
    });
    let mut settler = rocky7_disc();
    let mut previous = settler
        .settle(
            &terrain,
            PlanarPose {
                x: 0.0,
                y: 0.0,
                yaw: 0.7,
            },
            None,
            &[],
        )
        .unwrap();
    terrain.take();
    for k in 1..10 {
        let pose = PlanarPose {
            x: 0.02 * k as f64,
            y: -0.01 * k as f64,
            yaw: 0.7 + 0.05 * k as f64,
        };
        let c = settler.settle_from(&terrain, pose, &previous).unwrap();
        let taken = terrain.take();
        assert!(
            taken <= 6 * settler.last_evaluations() && taken >= 6,
            "{taken} samples"
        );
        // The rim's lowest point with respect to the plane, in closed form: the clearance of
        // the centre above the plane along the normal, minus the radius, scaled to vertical.
        let n = nalgebra::Vector3::new(-0.12, 0.07, 1.0);
        for w in c.contacts() {
            let h = 0.05 + 0.12 * w.point.x - 0.07 * w.point.y;
            assert!((w.point.z - h - w.residual).abs() < 1e-12);
            assert!((w.normal - n.normalize()).norm() < 1e-12);
        }
        previous = c;
    }
}

#[test]
fn a_loose_rim_tolerance_stays_within_its_curvature_bound() {
    // With the last rim move made on the sampled tangent plane, the clearance is off by about
    // κ·tol²/2. The oracle terrain's curvature is below 1 m⁻¹ (second derivatives are bounded
    // by 0.08·(1.3² + 0.9²) + 0.04·2.7² < 0.5 m⁻¹ in every direction).
    let terrain = Waves::oracle();
    for tolerance in [1e-6, 1e-5, 1e-4] {
        let mut settler = Settler::new(
            RockerBogie::rocky7(),
            ContactModel::Disc,
            SettleOptions {
                contact_tolerance_m: tolerance,
                ..SettleOptions::default()
            },
        )
        .unwrap();
        for k in 0..8 {
            let pose = PlanarPose {
                x: -1.0 + 0.3 * k as f64,
                y: 0.7 - 0.2 * k as f64,
                yaw: -2.0 + 0.6 * k as f64,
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
                let (g, p) = brute_force_contact(&terrain, w);
                let bound = 0.5 * 1.0 * tolerance * tolerance + 1e-11;
                assert!(
                    (contact.residual - g).abs() <= bound,
                    "tol {tolerance:e}: clearance {} vs brute force {g} (bound {bound:e})",
                    contact.residual
                );
                assert!(
                    (contact.point - p).norm() <= tolerance + 1e-7,
                    "tol {tolerance:e}: contact point off by {:e} m",
                    (contact.point - p).norm()
                );
            }
        }
    }
}

#[test]
fn a_seed_predicted_to_first_order_settles_in_two_evaluations() {
    // Each settle keeps du/dpose (the implicit function theorem on its last factors), and a
    // settle seeded with it starts from u + (du/dpose)·Δpose: the start's residual is second
    // order in the 2.5 cm move, so one Newton step reaches 1e-9 m. Without the prediction
    // (the seed's own state) this path takes three evaluations per settle.
    let terrain = Counting::new(Waves::oracle());
    let mut settler = rocky7_disc();
    let mut cold = rocky7_disc();
    let poses = path();
    let mut previous = settler.settle_cold(&terrain, poses[0]).unwrap();
    terrain.take();
    let (mut samples, mut evaluations, mut one_step) = (0, 0, 0);
    for pose in &poses[1..] {
        let c = settler.settle_from(&terrain, *pose, &previous).unwrap();
        samples += terrain.take();
        evaluations += settler.last_evaluations();
        one_step += usize::from(c.iterations == 1);
        assert!(c.max_residual <= 1e-9);
        let reference = cold.settle_cold(&terrain, *pose).unwrap();
        terrain.take();
        let d = max_state_difference(&c, &reference);
        assert!(d < 1e-8, "predicted and cold settles differ by {d:e}");
        previous = c;
    }
    let settles = (poses.len() - 1) as f64;
    eprintln!(
        "predicted warm settle: {:.2} evaluations, {:.2} samples, {one_step} of {settles} in one step",
        evaluations as f64 / settles,
        samples as f64 / settles
    );
    assert!(
        evaluations as f64 / settles <= 2.1,
        "{evaluations} evaluations"
    );
    assert!(
        one_step as f64 >= 0.9 * settles,
        "{one_step} one-step settles"
    );
}

/// `settle_into` writes exactly what `settle` returns, whatever the slot held before: a slot
/// reused along a path (the forward simulator's pattern) carries nothing of its old contents.
#[test]
fn settle_into_a_reused_slot_equals_settle() {
    let terrain = Waves::oracle();
    let (mut by_value, mut in_place) = (rocky7_disc(), rocky7_disc());
    let poses = path();
    let mut previous = by_value.settle_cold(&terrain, poses[0]).unwrap();
    // The slot starts as a configuration from elsewhere on the path, then holds the last one.
    let mut slot = by_value.settle_cold(&terrain, poses[30]).unwrap();
    let mut seed = previous;
    for pose in &poses[1..] {
        let expected = by_value
            .settle(&terrain, *pose, Some(&previous), &[])
            .unwrap();
        in_place
            .settle_into(&terrain, *pose, Some(&seed), &[], &mut slot)
            .unwrap();
        assert_eq!(slot, expected, "at {pose:?}");
        assert_eq!(in_place.last_evaluations(), by_value.last_evaluations());
        previous = expected;
        seed = slot;
    }
    // A placeholder slot too.
    let mut fresh = Configuration::default();
    in_place
        .settle_into(&terrain, poses[5], None, &[], &mut fresh)
        .unwrap();
    assert_eq!(fresh, by_value.settle_cold(&terrain, poses[5]).unwrap());
    // And a slot that held an eight-wheeled vehicle's configuration: the two entries past
    // Rocky 7's six wheels are reset, not kept.
    let v = |x: f64, y: f64| nalgebra::Vector3::new(x, y, -0.3);
    let wheels: Vec<(&'static str, nalgebra::Vector3<f64>, f64)> = [
        ("w0", v(0.6, 0.4)),
        ("w1", v(0.2, 0.4)),
        ("w2", v(-0.2, 0.4)),
        ("w3", v(-0.6, 0.4)),
        ("w4", v(0.6, -0.4)),
        ("w5", v(0.2, -0.4)),
        ("w6", v(-0.2, -0.4)),
        ("w7", v(-0.6, -0.4)),
    ]
    .into_iter()
    .map(|(n, c)| (n, c, 0.1))
    .collect();
    let mut eight = Settler::new(
        roughtraj_suspension::RigidChassis::new(&wheels).unwrap(),
        ContactModel::Disc,
        SettleOptions::default(),
    )
    .unwrap();
    let mut slot = eight.settle_cold(&terrain, poses[5]).unwrap();
    assert_eq!(slot.contacts().len(), 8);
    in_place
        .settle_into(&terrain, poses[5], None, &[], &mut slot)
        .unwrap();
    assert_eq!(slot, fresh);
}
