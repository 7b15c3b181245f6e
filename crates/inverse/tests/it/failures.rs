//! Goals that cannot be reached, and bad input: typed errors, never a panic.

use roughtraj_inverse::{Goal, InverseError};
use roughtraj_terrain::{Domain, Terrain, TerrainError, TerrainSample};

use crate::common::{ideal, origin};

#[test]
fn goal_at_the_start_or_without_speed_has_no_initial_guess() {
    let mut g = ideal();
    let at_start = Goal {
        x: 0.0,
        y: 0.0,
        yaw: 0.0,
        v: 1.0,
        omega: 0.0,
    };
    assert!(matches!(
        g.solve_flat(&origin(1.0), &at_start),
        Err(InverseError::NoInitialGuess { .. })
    ));
    let stopped = Goal {
        x: 5.0,
        y: 0.0,
        yaw: 0.0,
        v: 0.0,
        omega: 0.0,
    };
    assert!(matches!(
        g.solve_flat(&origin(0.0), &stopped),
        Err(InverseError::NoInitialGuess { .. })
    ));
}

#[test]
fn non_finite_goal_is_rejected() {
    let goal = Goal {
        x: f64::NAN,
        y: 0.0,
        yaw: 0.0,
        v: 1.0,
        omega: 0.0,
    };
    assert!(matches!(
        ideal().solve_flat(&origin(1.0), &goal),
        Err(InverseError::NonFinite { field: "goal.x" })
    ));
}

#[test]
fn unreachable_goals_fail_with_a_typed_error_and_the_best_iterate() {
    let mut g = ideal();
    // behind the vehicle and facing away, and a tight hook too close for the curvature
    for goal in [
        Goal {
            x: -3.0,
            y: 0.0,
            yaw: 0.0,
            v: 1.0,
            omega: 0.0,
        },
        Goal {
            x: 0.3,
            y: 0.05,
            yaw: 3.0,
            v: 1.0,
            omega: 0.0,
        },
        Goal {
            x: 1e-3,
            y: 2.0,
            yaw: -3.1,
            v: 1.0,
            omega: 2.0,
        },
    ] {
        match g.generate(&roughtraj_terrain::Plane::FLAT, &origin(1.0), &goal) {
            Ok(solution) => {
                // if it claims success, it must really be there
                let e = solution.error();
                assert!(
                    e.distance() < 1.5e-3 && e.yaw.abs() < 0.01,
                    "{goal:?}: {e:?}"
                );
            }
            Err(InverseError::NotConverged { best, .. }) => {
                assert!(!best.converged());
                assert!(!best.trajectory.samples.is_empty());
            }
            Err(InverseError::Start { .. } | InverseError::NoInitialGuess { .. }) => {}
            Err(other) => panic!("{goal:?}: unexpected {other}"),
        }
    }
}

/// Flat ground defined only for x ≤ 3 m.
#[derive(Debug)]
struct Cliff;

impl Terrain for Cliff {
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        if self.domain().contains(x, y) {
            Ok(TerrainSample::default())
        } else {
            Err(TerrainError::OutOfBounds {
                x,
                y,
                domain: self.domain(),
            })
        }
    }
    fn domain(&self) -> Domain {
        Domain::Rect {
            x_min: -10.0,
            x_max: 3.0,
            y_min: -10.0,
            y_max: 10.0,
        }
    }
}

#[test]
fn goal_off_the_map_is_a_start_error_naming_the_terrain() {
    let goal = Goal {
        x: 6.0,
        y: 0.5,
        yaw: 0.0,
        v: 1.0,
        omega: 0.0,
    };
    match ideal().generate(&Cliff, &origin(1.0), &goal) {
        Err(InverseError::Start { source, .. }) => assert!(source.is_off_terrain(), "{source}"),
        other => panic!("expected a start error, got {other:?}"),
    }
}
