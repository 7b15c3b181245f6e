//! Reverse motion: a plan at negative speeds is the mirror of the forward plan on flat ground
//! (x, y → −x, −y at the same heading and yaw rate), it solves on terrain, and a cusp (speeds of
//! opposite signs) is refused with a clear error.

use roughtraj_actuator::{Actuation, BodyVelocity, Rocky7Actuation};
use roughtraj_forward::{Controls, StartState};
use roughtraj_inverse::{Goal, InverseError};
use roughtraj_suspension::PlanarPose;
use roughtraj_terrain::{Plane, Wave};

use crate::common::rocky7;

fn start(v: f64) -> StartState {
    StartState::new(PlanarPose::default(), BodyVelocity::new(v, 0.0))
}

#[test]
fn a_reverse_plan_is_the_mirror_of_the_forward_one_on_flat_ground() {
    for actuation in [
        Actuation::rocky7_ideal(),
        Actuation::rocky7(&Rocky7Actuation::default()).unwrap(),
    ] {
        let mut g = rocky7(actuation);
        let forward_goal = Goal {
            x: 3.0,
            y: 1.5,
            yaw: 0.6,
            v: 1.0,
            omega: 0.0,
        };
        let reverse_goal = Goal {
            x: -3.0,
            y: -1.5,
            v: -1.0,
            ..forward_goal
        };
        let forward = g
            .generate(&Plane::FLAT, &start(1.0), &forward_goal)
            .unwrap();
        let reverse = g
            .generate(&Plane::FLAT, &start(-1.0), &reverse_goal)
            .unwrap();
        assert!(reverse.converged());
        let (pf, pr) = (forward.controls().params(), reverse.controls().params());
        assert_eq!(pf.len(), pr.len());
        // The ω coefficients and the duration agree; a free speed slope flips its sign.
        let n_omega = forward.controls().omega_degree();
        for j in 0..pf.len() {
            let expected = if j >= n_omega && j + 1 < pf.len() {
                -pf[j]
            } else {
                pf[j]
            };
            assert!(
                (pr[j] - expected).abs() <= 1e-6 * (1.0 + expected.abs()),
                "parameter {j}: reverse {} vs mirrored forward {expected}",
                pr[j]
            );
        }
        // The motion is mirrored sample by sample.
        let (sf, sr) = (&forward.trajectory.samples, &reverse.trajectory.samples);
        assert_eq!(sf.len(), sr.len());
        for (a, b) in sf.iter().zip(sr) {
            assert!(
                (a.x + b.x).abs() < 1e-6 && (a.y + b.y).abs() < 1e-6,
                "{a:?} vs {b:?}"
            );
            assert!((a.yaw - b.yaw).abs() < 1e-6 && (a.v + b.v).abs() < 1e-6);
            assert!((a.arc_length - b.arc_length).abs() < 1e-6);
        }
    }
}

#[test]
fn a_goal_behind_is_reached_in_reverse_on_rough_ground() {
    let terrain = Wave::new(0.15, 0.8, 0.5, 0.3, 1.1).unwrap();
    let mut g = rocky7(Actuation::rocky7(&Rocky7Actuation::default()).unwrap());
    let goal = Goal {
        x: -3.0,
        y: 0.0,
        yaw: 0.0,
        v: -0.5,
        omega: 0.0,
    };
    let plan = g.generate(&terrain, &start(-0.5), &goal).unwrap();
    assert!(plan.converged());
    assert!(plan.error().distance() < 1.5e-3);
    assert!(
        plan.trajectory.samples.iter().all(|s| s.v < 0.0),
        "backs up all the way"
    );
    assert!(plan.controls().duration() > 3.0 / 0.5 * 0.9);
}

#[test]
fn a_cusp_is_refused_with_an_error_that_says_so() {
    let mut g = rocky7(Actuation::rocky7_ideal());
    let goal = Goal {
        x: 2.0,
        y: 0.5,
        yaw: 0.2,
        v: -0.5,
        omega: 0.0,
    };
    match g.generate(&Plane::FLAT, &start(1.0), &goal) {
        Err(e @ InverseError::NoInitialGuess { .. }) => {
            assert!(e.to_string().contains("opposite signs"), "{e}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_goal_behind_with_forward_speeds_fails_with_a_hint_to_reverse() {
    let mut g = rocky7(Actuation::rocky7_ideal());
    let goal = Goal {
        x: -3.0,
        y: 0.0,
        yaw: 0.0,
        v: 1.0,
        omega: 0.0,
    };
    match g.generate(&Plane::FLAT, &start(1.0), &goal) {
        Err(e @ InverseError::NotConverged { hint: Some(_), .. }) => {
            assert!(e.to_string().contains("back up"), "{e}");
        }
        other => panic!("{other:?}"),
    }
    // The same goal in reverse converges.
    let reverse = Goal { v: -1.0, ..goal };
    assert!(
        g.generate(&Plane::FLAT, &start(-1.0), &reverse)
            .unwrap()
            .converged()
    );
}
