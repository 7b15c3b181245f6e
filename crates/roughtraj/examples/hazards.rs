//! Hazards along the paper's crater plan: the worst roll, pitch, tip-over stability margin,
//! belly clearance, joint margin and lifted wheels, and where; then the same plan refused by a
//! pitch limit with `reject_hazards`. `cargo run --release -p roughtraj --example hazards`.
#![allow(clippy::print_stdout)]

use std::path::Path;

use roughtraj::hazards::HazardMeasure;
use roughtraj::suspension::hazard::HazardLimits;
use roughtraj::{PlanError, Planner, Scenario};

fn main() -> Result<(), PlanError> {
    let mut scenario = Scenario::crater_demo();
    scenario.solver.reject_hazards = true;
    let mut planner = scenario.planner(Path::new("."))?;
    let plan = planner.plan_checked(&scenario.request())?;
    println!(
        "Rocky 7 on the crater, {} samples:",
        plan.solution.trajectory.samples.len()
    );
    for summary in &plan.hazards.worst {
        if let Some(w) = summary.worst {
            println!(
                "  worst {:<16} {:>8.4} {:<6} at sample {:>2} (t {:.2} s, x {:.2} m, y {:.2} m)",
                summary.measure.name(),
                w.value,
                summary.unit,
                w.sample,
                w.t_s,
                w.x_m,
                w.y_m
            );
        }
    }
    let mut vehicle = scenario.vehicle.build()?;
    vehicle.limits = HazardLimits {
        max_pitch_rad: Some(0.3),
        ..HazardLimits::default()
    };
    let terrain = scenario
        .terrain
        .build(Path::new("."))
        .map_err(PlanError::Terrain)?;
    let mut strict = Planner::new(terrain, vehicle, scenario.solver.clone())?;
    match strict.plan_checked(&scenario.request()) {
        Err(PlanError::HazardLimit(r)) => {
            assert_eq!(r.measure, HazardMeasure::Pitch);
            println!("with |pitch| <= 0.3 rad: {r}");
        }
        Ok(_) => println!("with |pitch| <= 0.3 rad: accepted"),
        Err(e) => return Err(e),
    }
    Ok(())
}
