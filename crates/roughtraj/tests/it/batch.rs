//! `Planner::plan_batch`: many requests over one terrain, in parallel, with the results of
//! planning each alone.

use std::path::Path;

use roughtraj::inverse::Goal;
use roughtraj::{PlanError, PlanRequest, Scenario};

/// The crater's start with goals around the paper's (one behind the start, which fails).
fn requests(scenario: &Scenario) -> Vec<PlanRequest> {
    let start = scenario.start.state();
    let goal = scenario.goal;
    let mut out: Vec<PlanRequest> = [
        (3.0, 5.0, 1.0),
        (3.5, 4.0, 0.8),
        (2.5, 5.5, 1.2),
        (4.0, 2.0, 0.3),
    ]
    .into_iter()
    .map(|(x, y, yaw)| PlanRequest::new(start, Goal { x, y, yaw, ..goal }))
    .collect();
    out.push(PlanRequest::new(
        start,
        Goal {
            x: -4.0,
            y: 0.0,
            yaw: 0.0,
            ..goal
        },
    ));
    out
}

fn assert_same(
    a: &Result<roughtraj::inverse::Plan, PlanError>,
    b: &Result<roughtraj::inverse::Plan, PlanError>,
) {
    match (a, b) {
        (Ok(a), Ok(b)) => assert_eq!(a, b),
        (Err(a), Err(b)) => {
            assert_eq!(roughtraj::error_report(a), roughtraj::error_report(b));
            assert_eq!(a.solution(), b.solution());
        }
        _ => panic!("one converged and the other did not: {a:?} vs {b:?}"),
    }
}

#[test]
fn a_batch_plans_each_request_as_a_plan_alone_in_order() {
    let scenario = Scenario::crater_demo();
    let requests = requests(&scenario);
    let planner = scenario.planner(Path::new(".")).unwrap();
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let batch = two.install(|| planner.plan_batch(&requests));
    assert_eq!(batch.len(), requests.len());
    // Sequentially, on one planner reused (its generator keeps no state between plans that
    // changes a result) and each on a fresh planner.
    let mut reused = planner.clone();
    for (request, from_batch) in requests.iter().zip(&batch) {
        assert_same(&reused.plan(request), from_batch);
        let mut fresh = scenario.planner(Path::new(".")).unwrap();
        assert_same(&fresh.plan(request), from_batch);
    }
    assert!(
        batch[..4].iter().all(Result::is_ok),
        "the goals around the paper's converge"
    );
    assert!(batch[4].is_err(), "the goal behind the start does not");
    // One thread gives the same.
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    for (a, b) in one
        .install(|| planner.plan_batch(&requests))
        .iter()
        .zip(&batch)
    {
        assert_same(a, b);
    }
}
