//! One Newton solve of the trajectory problem (the flat stage or the 3D stage).

use roughtraj_actuator::ActuationModel;
use roughtraj_forward::{Controls, PolynomialControls, Simulator, StartState, Trajectory};
use roughtraj_newton::IterationRecord;
use roughtraj_suspension::Suspension;
use roughtraj_terrain::Terrain;

use crate::goal::{Component, Goal, TerminalError, Tolerances};
use crate::problem::{KnownEvaluation, TrajectoryProblem};
use crate::{InverseError, IterationSummary, JacobianStrategy, StageKind, StageSummary};

/// How one Newton solve is set up.
#[derive(Debug, Clone, Copy)]
pub(crate) struct StageConfig<'a> {
    /// Which solve (for reports and errors).
    pub kind: StageKind,
    /// The constrained terminal components and their tolerances.
    pub components: &'a [Component],
    pub tolerances: &'a Tolerances,
    /// The finite-difference probes' terminal effect (see `GeneratorOptions::fd_effect`).
    pub fd_effect: f64,
    pub max_iterations: usize,
    /// Record the samples of the returned point's simulation (the solution's trajectory).
    pub record: bool,
    pub jacobian: JacobianStrategy,
}

/// What a solve starts from besides the controls: a residual evaluation already done at them
/// (the flat solution's drive) and its recorded trajectory.
#[derive(Debug, Default)]
pub(crate) struct KnownStart<'a> {
    pub evaluation: Option<KnownEvaluation>,
    pub trajectory: Option<&'a Trajectory>,
}

/// Per Newton step, the duration may change by at most this fraction of the initial one.
const DURATION_TRUST_FRACTION: f64 = 0.5;
/// The duration is kept above this fraction of the initial one (projected, never negative).
const MIN_DURATION_FRACTION: f64 = 1e-3;

/// Solves the trajectory problem with Newton's method from `controls`; returns the stage
/// report and (with `config.record`) the returned point's trajectory. The returned point is
/// simulated once more for its full terminal error when the last evaluation was elsewhere — as
/// a recorded trajectory when `record` (the caller needs it anyway), terminal-only otherwise.
pub(crate) fn newton_stage<S: Suspension, A: ActuationModel, T: Terrain + ?Sized>(
    sim: &mut Simulator<S, A>,
    terrain: &T,
    start: &StartState,
    goal: &Goal,
    config: StageConfig<'_>,
    controls: PolynomialControls,
    known: KnownStart<'_>,
) -> Result<(StageSummary, Option<Trajectory>), InverseError> {
    let StageConfig {
        kind: stage,
        components,
        tolerances,
        fd_effect,
        max_iterations,
        record,
        jacobian,
    } = config;
    let KnownStart {
        evaluation: known,
        trajectory: known_trajectory,
    } = known;
    let initial_params = known.as_ref().map(|k| k.p);
    let n = controls.params().len();
    let m = components.len();
    let tol: Vec<f64> = components.iter().map(|c| tolerances.of(*c)).collect();
    let mut options = roughtraj_newton::SolverOptions::new(tol.clone());
    options.max_iterations = max_iterations;
    // Trust limit per step on the duration.
    let t0 = controls.duration();
    let mut max_step = vec![f64::INFINITY; n];
    max_step[n - 1] = DURATION_TRUST_FRACTION * t0.max(0.1);
    options.max_step = Some(max_step);
    let mut p = controls.params().to_vec();
    let min_duration = MIN_DURATION_FRACTION * t0.max(1e-3);
    let mut problem = TrajectoryProblem::new(
        sim,
        terrain,
        start,
        goal,
        components,
        &tol,
        controls,
        fd_effect,
        min_duration,
    )
    .with_known(known);
    problem = problem.with_jacobian(jacobian);
    if record {
        problem = problem.recording();
    }
    let mut history: Vec<IterationSummary> = Vec::new();
    let xy = IterationSummary::position_indices(components);
    let mut observer = |r: &IterationRecord<'_>| history.push(IterationSummary::of(r, xy));
    let mut solver =
        roughtraj_newton::Solver::new(n, m, options).map_err(|e| InverseError::Solver {
            stage,
            source: Box::new(e.into()),
        })?;
    let report = solver.solve_observed(&mut problem, &mut p, &mut observer);
    let report = match report {
        Ok(r) => r,
        Err(roughtraj_newton::SolveError::InitialEvaluation(source)) => {
            return Err(InverseError::Start {
                stage,
                source: Box::new(source),
            });
        }
        Err(e) => {
            return Err(InverseError::Solver {
                stage,
                source: Box::new(e),
            });
        }
    };
    // The terminal state at the returned point: the last residual evaluation's when it was
    // there (and its recorded samples), else one more simulation.
    let mut controls = problem.controls;
    controls
        .set_params(&p)
        .map_err(|source| InverseError::FinalSimulation {
            stage,
            source: Box::new(source),
        })?;
    let to_error = |source| InverseError::FinalSimulation {
        stage,
        source: Box::new(source),
    };
    let at_last = problem.last_params() == Some(&p[..]);
    let reused = match (record, at_last) {
        (true, true) => problem.take_recorded(&p).and_then(|samples| {
            let end = samples.last().copied()?;
            let suspension = problem.sim.settler().suspension();
            Some((
                end,
                Some(Trajectory {
                    samples,
                    joint_names: suspension.joint_names().to_vec(),
                    wheel_names: suspension.wheel_names().to_vec(),
                }),
            ))
        }),
        (false, true) => problem.last_state().map(|s| (*s, None)),
        _ => None,
    };
    // Converged where it started (the known evaluation): its recorded trajectory is the answer.
    let reused = reused.or_else(|| {
        let start_p = initial_params?;
        let t = known_trajectory.filter(|_| start_p.get(..p.len()) == Some(&p[..]))?;
        Some((*t.terminal()?, Some(t.clone())))
    });
    let (end, trajectory) = match reused {
        Some(x) => x,
        None if record => {
            problem.evaluations += 1;
            let t = problem
                .sim
                .simulate_trajectory(terrain, start, &controls, None)
                .map_err(to_error)?;
            let end = *t
                .terminal()
                .expect("invariant: a simulated trajectory records at least its start sample");
            (end, Some(t))
        }
        None => {
            problem.evaluations += 1;
            let end = problem
                .sim
                .simulate_terminal(terrain, start, &controls, None)
                .map_err(to_error)?;
            (end, None)
        }
    };
    let error = TerminalError::between(&end, start.pose, goal);
    let stage = StageSummary {
        termination: report.termination,
        iterations: report.iterations,
        simulations: problem.evaluations,
        exact_jacobians: problem.exact_jacobians,
        approximate_jacobians: problem.approximate_jacobians,
        surrogate_simulations: problem.surrogate_evaluations,
        error,
        controls,
        history,
    };
    Ok((stage, trajectory))
}
