//! The paper's §6.1 crater example: plan with the 2D and 3D generators and compare.

use roughtraj::inverse::InverseError;
use roughtraj::{PlanError, Scenario};

fn main() -> Result<(), PlanError> {
    let scenario = Scenario::crater_demo();
    let mut planner = scenario.planner(std::path::Path::new("."))?;
    let started = std::time::Instant::now();
    let result = planner.plan_scenario(&scenario);
    let elapsed = started.elapsed();
    let solution = match result {
        Ok(s) => s,
        Err(PlanError::Inverse(InverseError::NotConverged { best, .. })) => {
            println!("did not converge");
            *best
        }
        Err(e) => return Err(e),
    };
    println!(
        "flat: {:?} in {} iterations, {} simulations, error {:?}",
        solution.flat.termination,
        solution.flat.iterations,
        solution.flat.simulations,
        solution.flat.error
    );
    if let Some(m) = &solution.flat_miss {
        println!(
            "2D solution on the crater misses by {:.4} m = {:.2}% of {:.3} m (error {:?})",
            m.distance_m,
            m.percent_of_arc,
            m.trajectory.arc_length(),
            m.error
        );
    }
    println!(
        "3D: {:?} in {} iterations, {} simulations, error {:?}",
        solution.stage.termination,
        solution.stage.iterations,
        solution.stage.simulations,
        solution.stage.error
    );
    for h in &solution.stage.history {
        println!(
            "  iter {} max scaled {:.3e} pos {:.4e} m step {:.3}",
            h.iteration, h.max_scaled_error, h.position_error_m, h.step_fraction
        );
    }
    println!(
        "params {:?}",
        roughtraj::forward::Controls::params(solution.controls())
    );
    println!(
        "arc {:.3} m, {} samples, {:.1} ms",
        solution.trajectory.arc_length(),
        solution.trajectory.samples.len(),
        elapsed.as_secs_f64() * 1e3
    );
    Ok(())
}
