//! §6.1: the crater. The 2D solution driven over the real terrain, and the 3D solve, for each
//! actuator variant.

use std::time::Instant;

use roughtraj_forward::{
    Controls, IdentityActuation, SimOptions, Simulator, TerrainMode, Trajectory,
};
use roughtraj_inverse::JacobianStrategy;
use roughtraj_inverse::{InverseError, Plan};
use roughtraj_terrain::Plane;

use crate::setup::{
    ActuatorVariant, ExperimentError, crater, crater_goal, origin, rocky7_generator_with,
    rocky7_settler,
};
use crate::stats::Quantiles;

/// One crater solve.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CraterRun {
    /// The actuator model.
    pub variant: ActuatorVariant,
    /// Whether the 3D solve converged.
    pub converged: bool,
    /// Why it stopped (`Converged`, `IterationLimit`, …) or the error.
    pub termination: String,
    /// Flat (2D) solve iterations.
    pub flat_iterations: usize,
    /// Position error of the flat solve on flat ground, m.
    pub flat_error_m: f64,
    /// The 2D controls simulated on the crater with the full model: position miss, m.
    pub miss_2d_m: f64,
    /// The same miss as a percentage of that motion's arc length.
    pub miss_2d_percent: f64,
    /// Arc length of the 2D controls' motion on the crater, m.
    pub miss_2d_arc_m: f64,
    /// 3D solve iterations (accepted Newton steps).
    pub iterations: usize,
    /// Forward simulations of the 3D solve.
    pub simulations: usize,
    /// Final terminal error: x, y (m, start frame), yaw (rad), ω (rad/s).
    pub final_error: [f64; 4],
    /// Final position error, m.
    pub final_error_m: f64,
    /// Number of free parameters in the 3D solve (4 = a, b, c, t_f; 5 adds d).
    pub parameters: usize,
    /// Final parameters (a, b, c, t_f; or a, b, c, d, t_f when d is free).
    pub params: Vec<f64>,
    /// Position error (m) at each 3D iteration, the 2D seed first.
    pub error_per_iteration_m: Vec<f64>,
    /// Largest |r_i|/tol_i at each 3D iteration.
    pub scaled_error_per_iteration: Vec<f64>,
    /// Wall time of `generate` (guess + 2D + 3D + final trajectory), per repeat, s.
    pub time_s: Quantiles,
    /// Top-view paths (x, y) for the plot: not serialised.
    #[serde(skip)]
    pub paths: Option<CraterPaths>,
}

/// Top-view paths of one crater solve, world (x, y) m.
#[derive(Debug, Clone)]
pub struct CraterPaths {
    /// The 2D controls on flat ground (the 2D plan).
    pub flat_plan: Vec<(f64, f64)>,
    /// The 2D controls on the crater with the full model.
    pub flat_on_terrain: Vec<(f64, f64)>,
    /// The 3D solution on the crater.
    pub solution: Vec<(f64, f64)>,
}

fn xy(t: &Trajectory) -> Vec<(f64, f64)> {
    t.samples.iter().map(|s| (s.x, s.y)).collect()
}

/// Solves the crater for `variant` with the 3D Jacobians by `jacobian`, timing `repeats` (≥ 1)
/// identical solves.
pub fn run(
    variant: ActuatorVariant,
    jacobian: JacobianStrategy,
    repeats: usize,
) -> Result<CraterRun, ExperimentError> {
    let terrain = crater()?;
    let goal = crater_goal()?;
    let start = origin(1.0);
    let mut generator = rocky7_generator_with(variant.actuation()?, jacobian)?;
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..repeats.max(1) {
        let t0 = Instant::now();
        let r = generator.generate(&terrain, &start, &goal);
        times.push(t0.elapsed().as_secs_f64());
        last = Some(r);
    }
    let (solution, termination): (Plan, String) = match last {
        Some(Ok(s)) => {
            let t = format!("{:?}", s.stage.termination);
            (s, t)
        }
        Some(Err(InverseError::NotConverged {
            best,
            stage,
            termination,
            ..
        })) => (*best, format!("{stage}: {termination:?}")),
        Some(Err(e)) => return Err(e.into()),
        None => return Err(ExperimentError::Usage("no crater repeat ran".into())),
    };
    let mut flat_sim = Simulator::new(
        rocky7_settler(),
        IdentityActuation,
        SimOptions {
            terrain_mode: TerrainMode::Flat,
            ..SimOptions::default()
        },
    )?;
    let flat_plan =
        flat_sim.simulate_trajectory(&Plane::FLAT, &start, &solution.flat.controls, None)?;
    let miss = solution.flat_miss.as_ref();
    let e = solution.stage.error;
    Ok(CraterRun {
        variant,
        converged: solution.converged(),
        termination,
        flat_iterations: solution.flat.iterations,
        flat_error_m: solution.flat.error.distance(),
        miss_2d_m: miss.map_or(f64::NAN, |m| m.distance_m),
        miss_2d_percent: miss.map_or(f64::NAN, |m| m.percent_of_arc),
        miss_2d_arc_m: miss.map_or(f64::NAN, |m| m.trajectory.arc_length()),
        iterations: solution.stage.iterations,
        simulations: solution.stage.simulations,
        final_error: [e.x, e.y, e.yaw, e.omega],
        final_error_m: e.distance(),
        parameters: solution.controls().params().len(),
        params: solution.controls().params().to_vec(),
        error_per_iteration_m: solution
            .stage
            .history
            .iter()
            .map(|h| h.position_error_m)
            .collect(),
        scaled_error_per_iteration: solution
            .stage
            .history
            .iter()
            .map(|h| h.max_scaled_error)
            .collect(),
        time_s: Quantiles::of(times).unwrap_or(Quantiles {
            count: 0,
            median: f64::NAN,
            p90: f64::NAN,
            max: f64::NAN,
        }),
        paths: Some(CraterPaths {
            flat_plan: xy(&flat_plan),
            flat_on_terrain: miss.map(|m| xy(&m.trajectory)).unwrap_or_default(),
            solution: xy(&solution.trajectory),
        }),
    })
}
