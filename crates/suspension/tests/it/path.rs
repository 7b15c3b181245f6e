//! The short entry points: `settle_cold`, `settle_from`, and `settle_path` / `settle_next`
//! (warm starts along a path, checked against cold settles of every pose).

use roughtraj_suspension::{
    Configuration, ContactModel, PATH_WARM_START_DISTANCE_M, PlanarPose, RockerBogie, SettleError,
    SettleOptions, Settler,
};
use roughtraj_terrain::Domain;

use crate::common::Waves;

fn rocky7_disc() -> Settler<RockerBogie> {
    Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Disc,
        SettleOptions::default(),
    )
    .unwrap()
}

/// Poses every 2.5 cm along a gentle curve over the oracle terrain, with one jump of 0.5 m
/// (beyond the warm-start distance) before pose 20.
fn path() -> Vec<PlanarPose> {
    let mut pose = PlanarPose {
        x: -0.8,
        y: -0.4,
        yaw: 0.3,
    };
    (0..40)
        .map(|k| {
            let step = if k == 20 { 0.5 } else { 0.025 };
            pose.x += step * pose.yaw.cos();
            pose.y += step * pose.yaw.sin();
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
fn the_short_forms_are_the_full_settle() {
    let terrain = Waves::oracle();
    let pose = PlanarPose {
        x: 0.3,
        y: -0.2,
        yaw: 0.7,
    };
    let (mut a, mut b) = (rocky7_disc(), rocky7_disc());
    let cold = a.settle_cold(&terrain, pose).unwrap();
    assert_eq!(cold, b.settle(&terrain, pose, None, &[]).unwrap());
    let next = PlanarPose { x: 0.32, ..pose };
    let warm = a.settle_from(&terrain, next, &cold).unwrap();
    assert_eq!(warm, b.settle(&terrain, next, Some(&cold), &[]).unwrap());
    assert_eq!(a.last_evaluations(), b.last_evaluations());
}

#[test]
fn a_settled_path_equals_cold_settles_and_is_warm_started_where_close() {
    let terrain = Waves::oracle();
    let poses = path();
    let mut settler = rocky7_disc();
    let settled: Vec<_> = settler
        .settle_path(&terrain, poses.iter().copied(), &[])
        .collect();
    assert_eq!(settled.len(), poses.len());
    let mut cold = rocky7_disc();
    let mut stepper = rocky7_disc();
    let mut previous = None;
    for (k, (pose, result)) in poses.iter().zip(&settled).enumerate() {
        let c = result.as_ref().unwrap();
        assert_eq!(c.pose(), *pose);
        let reference = cold.settle_cold(&terrain, *pose).unwrap();
        let d = max_state_difference(c, &reference);
        assert!(d < 1e-8, "pose {k}: path and cold settles differ by {d:e}");
        // The path is `settle_next` pose after pose, bit for bit.
        let seeded_from = previous.map(|p: Configuration| p.pose());
        let next = stepper
            .settle_next(&terrain, *pose, &mut previous, &[])
            .unwrap();
        assert_eq!(&next, c, "pose {k}");
        let close = seeded_from
            .is_some_and(|q| (q.x - pose.x).hypot(q.y - pose.y) <= PATH_WARM_START_DISTANCE_M);
        if close {
            // Warm: at most three evaluations (see warm_start.rs), far fewer than cold.
            assert!(
                stepper.last_evaluations() <= 3
                    && stepper.last_evaluations() < cold.last_evaluations(),
                "pose {k}: {} evaluations warm, {} cold",
                stepper.last_evaluations(),
                cold.last_evaluations()
            );
        } else {
            // The first pose and the one after the jump start cold: the same settle exactly.
            assert!(k == 0 || k == 20, "pose {k} was not warm-started");
            assert_eq!(next, reference, "pose {k}");
            assert_eq!(stepper.last_evaluations(), cold.last_evaluations());
        }
    }
}

#[test]
fn a_failing_pose_in_the_middle_does_not_poison_the_rest() {
    let mut terrain = Waves::oracle();
    terrain.domain = Domain::Rect {
        x_min: -2.0,
        x_max: 2.0,
        y_min: -2.0,
        y_max: 2.0,
    };
    let mut poses: Vec<_> = path().into_iter().take(20).collect();
    // A non-finite pose, and one off the map, in the middle.
    poses.insert(
        8,
        PlanarPose {
            x: f64::NAN,
            ..poses[7]
        },
    );
    poses.insert(
        12,
        PlanarPose {
            x: 5.0,
            ..poses[11]
        },
    );
    let mut settler = rocky7_disc();
    let settled: Vec<_> = settler.settle_path(&terrain, poses.clone(), &[]).collect();
    let mut cold = rocky7_disc();
    for (k, (pose, result)) in poses.iter().zip(&settled).enumerate() {
        match k {
            8 => assert!(
                matches!(result, Err(SettleError::NonFinite { what: "pose.x", value }) if value.is_nan()),
                "{result:?}"
            ),
            12 => assert!(
                matches!(result, Err(SettleError::OffTerrain { .. })),
                "{result:?}"
            ),
            _ => {
                let c = result.as_ref().unwrap();
                let reference = cold.settle_cold(&terrain, *pose).unwrap();
                let d = max_state_difference(c, &reference);
                assert!(d < 1e-8, "pose {k}: differs from cold by {d:e}");
                // Still warm after a failure: seeded from the last success, one step further.
                if k > 0 {
                    assert!(c.iterations <= 2, "pose {k}: {} iterations", c.iterations);
                }
            }
        }
    }
}
