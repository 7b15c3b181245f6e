//! The contact problem a Newton engine iterates on, the engines by system size, and one solve
//! of an active set's system.

use roughtraj_newton::{
    FixedSolver, JacobianMut, Problem, Report, SolveError, Solver, SolverOptions, Termination,
};
use roughtraj_terrain::Terrain;

use super::results::SuspensionState;
use super::workspace::{EvalFailure, Scene, Workspace, state_from_params};
use super::{MAX_UNKNOWNS, SettleOptions, Settler};
use crate::active_set::{ActiveSet, Reduction};
use crate::error::{SettleError, StopReason};
use crate::square;
use crate::suspension::Suspension;
use crate::{MAX_WHEELS, PlanarPose};

/// What one Newton solve of an active set's system did.
#[derive(Debug, Clone, Copy)]
pub(super) struct SetOutcome {
    /// The state reached (the workspace holds its contacts).
    pub(super) state: SuspensionState,
    pub(super) iterations: usize,
    pub(super) evaluations: usize,
    /// Why it stopped short of the tolerance (`None`: converged).
    pub(super) reason: Option<StopReason>,
}

/// The system a Newton engine iterates on: the scene's contact residuals at its parameters,
/// evaluated into the settler's workspace.
pub(super) struct ContactProblem<'a> {
    scene: Scene<'a>,
    work: &'a mut Workspace,
    /// The reduced system of an active set with lifted wheels or locked joints; `None` for
    /// every wheel touching and no lock (the plain system, unknowns and residuals as they are).
    reduction: Option<&'a Reduction>,
}

impl ContactProblem<'_> {
    fn state(&self, p: &[f64]) -> SuspensionState {
        state_from_params(p)
    }

    fn evaluate_state(&mut self, state: &SuspensionState) -> Result<(), EvalFailure> {
        self.work.evaluate(&self.scene, state)
    }
}

impl square::SquareSystem for ContactProblem<'_> {
    type Error = EvalFailure;

    fn residuals(
        &mut self,
        p: &[f64; MAX_UNKNOWNS],
        r: &mut [f64; MAX_UNKNOWNS],
    ) -> Result<(), EvalFailure> {
        // Entries beyond the unknowns are zero (the solver never moves them).
        let state = state_from_params(p);
        self.evaluate_state(&state)?;
        for (r, w) in r
            .iter_mut()
            .zip(self.work.wheels.iter())
            .take(self.work.rows)
        {
            *r = w.contact.residual;
        }
        Ok(())
    }

    fn jacobian_row(&self, i: usize) -> [f64; MAX_UNKNOWNS] {
        self.work.jacobian_row(i)
    }
}

impl Problem for ContactProblem<'_> {
    type Error = EvalFailure;

    fn num_params(&self) -> usize {
        match self.reduction {
            Some(r) => r.free_count(),
            None => 3 + self.scene.suspension.coordinate_count(),
        }
    }

    fn num_residuals(&self) -> usize {
        match self.reduction {
            Some(r) => r.rows().len(),
            None => self.scene.suspension.wheel_count(),
        }
    }

    fn residuals(&mut self, p: &[f64], r: &mut [f64]) -> Result<(), EvalFailure> {
        let Some(reduction) = self.reduction else {
            let state = self.state(p);
            self.evaluate_state(&state)?;
            for (r, w) in r.iter_mut().zip(self.work.wheels.iter()) {
                *r = w.contact.residual;
            }
            return Ok(());
        };
        // Every wheel is evaluated (the lifted ones' gaps are reported), the touching ones
        // are the residuals.
        let state = self.state(&reduction.full(p));
        self.evaluate_state(&state)?;
        for (r, i) in r.iter_mut().zip(reduction.rows()) {
            *r = self.work.wheels[*i].contact.residual;
        }
        Ok(())
    }

    fn jacobian(&mut self, _p: &[f64], mut jacobian: JacobianMut<'_>) -> Result<bool, EvalFailure> {
        // The engine calls this right after a successful `residuals` at the same point, whose
        // contacts and frames are still in the workspace.
        let cols = jacobian.ncols().min(MAX_UNKNOWNS);
        let Some(reduction) = self.reduction else {
            for i in 0..jacobian.nrows().min(self.work.rows) {
                let row = self.work.jacobian_row(i);
                for (j, v) in row.iter().enumerate().take(cols) {
                    jacobian.set(i, j, *v);
                }
            }
            return Ok(true);
        };
        for (k, i) in reduction.rows().iter().enumerate().take(jacobian.nrows()) {
            let row = reduction.reduce_row(&self.work.jacobian_row(*i));
            for (j, v) in row.iter().enumerate().take(cols) {
                jacobian.set(k, j, *v);
            }
        }
        Ok(true)
    }
}

/// The Newton engine for the suspension's system size: fixed-size (inline, const-generic LU or
/// Cholesky) for the common shapes, the dense solver (allocated once here) otherwise.
// Inline on purpose: the fixed-size variants are a few KiB, kept next to the settler's other
// state rather than behind a pointer.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub(super) enum Engine {
    F3x3(FixedSolver<3, 3>),
    F4x4(FixedSolver<4, 4>),
    F5x5(FixedSolver<5, 5>),
    F6x6(FixedSolver<6, 6>),
    Dense(Solver),
}

impl Engine {
    /// The engine for `n` unknowns and `m` residuals (`n ≥ 3`: z, roll and pitch are always
    /// free) with the settler's validated options.
    pub(super) fn build(n: usize, m: usize, o: &SettleOptions) -> Engine {
        let mut so = SolverOptions::uniform(m, o.tolerance_m);
        so.max_iterations = o.max_iterations;
        so.line_search.max_backtracks = o.max_step_halvings;
        so.record_history = false;
        // Trust limit: 0.25 m of altitude, 0.5 rad of any angle per step.
        so.max_step = Some((0..n).map(|j| if j == 0 { 0.25 } else { 0.5 }).collect());
        // Least squares (more wheels than unknowns): stop at the minimum of the residual norm.
        // Square: 0 selects the engine's lean Newton path (no column norms; a local minimum
        // only where the gradient is exactly zero — any non-root ends in an error anyway).
        so.gradient_tolerance = match m.cmp(&n) {
            std::cmp::Ordering::Greater => 1e-9,
            std::cmp::Ordering::Equal => 0.0,
            std::cmp::Ordering::Less => 1e-13,
        };
        so.step_tolerance = 1e-14;
        // The solver's own checks hold: the tolerance was validated with the settler (positive
        // and finite) and every other setting is fixed here.
        let valid = "invariant: validated settle options make valid Newton solver options";
        match (n, m) {
            (3, 3) => Engine::F3x3(FixedSolver::new(&so).expect(valid)),
            (4, 4) => Engine::F4x4(FixedSolver::new(&so).expect(valid)),
            (5, 5) => Engine::F5x5(FixedSolver::new(&so).expect(valid)),
            (6, 6) => Engine::F6x6(FixedSolver::new(&so).expect(valid)),
            _ => Engine::Dense(Solver::new(n, m, so).expect(valid)),
        }
    }

    pub(super) fn solve(
        &mut self,
        problem: &mut ContactProblem<'_>,
        params: &mut [f64; MAX_UNKNOWNS],
    ) -> Result<Report, SolveError<EvalFailure>> {
        macro_rules! fixed {
            ($solver:expr, $n:literal) => {{
                let mut p = [0.0; $n];
                p.copy_from_slice(&params[..$n]);
                let result = $solver.solve(problem, &mut p);
                params[..$n].copy_from_slice(&p);
                result
            }};
        }
        match self {
            Engine::F3x3(s) => fixed!(s, 3),
            Engine::F4x4(s) => fixed!(s, 4),
            Engine::F5x5(s) => fixed!(s, 5),
            Engine::F6x6(s) => fixed!(s, 6),
            Engine::Dense(s) => {
                let n = s.num_params();
                s.solve(problem, &mut params[..n])
            }
        }
    }
}

impl<S: Suspension> Settler<S> {
    /// One Newton solve of `set`'s system from `params` (all unknowns; left at the solution,
    /// the workspace holding every wheel's contact there).
    pub(super) fn solve_set(
        &mut self,
        terrain: &dyn Terrain,
        pose: PlanarPose,
        steering: &[f64; MAX_WHEELS],
        set: &ActiveSet,
        params: &mut [f64; MAX_UNKNOWNS],
    ) -> Result<SetOutcome, SettleError> {
        let (rows, cols) = (
            self.suspension.wheel_count(),
            3 + self.suspension.coordinate_count(),
        );
        let plain = rows == cols && *set == ActiveSet::all_contacts(rows);
        let reduction = if plain {
            None
        } else {
            Some(
                Reduction::new(set, &self.suspension, cols)
                    .filter(|r| r.rows().len() == r.free_count())
                    .ok_or(SettleError::InvalidSuspension {
                        reason: "the locked joints' equations are dependent or do not move any coordinate; give joints that each depend on the coordinates through their own combination",
                    })?,
            )
        };
        let mut problem = ContactProblem {
            scene: Scene {
                suspension: &self.suspension,
                terrain,
                model: self.contact,
                options: &self.options,
                pose,
                steering,
            },
            work: &mut self.work,
            reduction: reduction.as_ref(),
        };
        let (termination, iterations, evaluations) = match &reduction {
            None => {
                // The plain square system: the settle's own Newton iteration, which keeps the
                // last step's LU factors for the contact reactions.
                let mut max_step = [0.5; MAX_UNKNOWNS];
                max_step[0] = 0.25;
                let settings = square::Settings {
                    n: cols,
                    tolerance: self.options.tolerance_m,
                    max_iterations: self.options.max_iterations,
                    max_backtracks: self.options.max_step_halvings,
                    max_step,
                };
                self.lu.invalidate();
                match square::solve(&mut problem, &settings, params, &mut self.lu) {
                    Ok(o) => (o.termination, o.iterations, o.evaluations),
                    Err(square::Start::Failed(f)) => return Err(self.failure(f)),
                    Err(square::Start::NonFinite(value)) => {
                        return Err(SettleError::NonFinite {
                            what: "initial guess",
                            value,
                        });
                    }
                }
            }
            Some(r) => {
                self.lu.invalidate();
                let size = r.free_count();
                let index = match self.square_engines.iter().position(|(n, _)| *n == size) {
                    Some(i) => i,
                    None => {
                        let engine = Engine::build(size, size, &self.options);
                        self.square_engines.push((size, engine));
                        self.square_engines.len() - 1
                    }
                };
                let engine = &mut self.square_engines[index].1;
                let mut p = r.reduce(params);
                let outcome = engine.solve(&mut problem, &mut p);
                *params = r.full(&p);
                match outcome {
                    Ok(report) => (
                        report.termination,
                        report.iterations,
                        report.residual_evaluations,
                    ),
                    Err(SolveError::InitialEvaluation(f)) => return Err(self.failure(f)),
                    Err(SolveError::Jacobian { source, .. }) => {
                        return Err(self.failure(source));
                    }
                    Err(SolveError::NonFiniteInitialPoint { value, .. }) => {
                        return Err(SettleError::NonFinite {
                            what: "initial guess",
                            value,
                        });
                    }
                    // The engine was built for this system's size with validated options: only a
                    // suspension whose sizes change between calls gets here.
                    Err(_) => {
                        return Err(SettleError::InvalidSuspension {
                            reason: "the suspension's sizes changed after the settler was built; build a new Settler",
                        });
                    }
                }
            }
        };
        let final_state = state_from_params(&params[..cols]);
        // On convergence the best iterate is the last evaluated point; otherwise evaluate it
        // again to report its contacts.
        let reevaluated =
            (termination != Termination::Converged).then(|| problem.evaluate_state(&final_state));
        if let Some(Err(f)) = reevaluated {
            return Err(self.failure(f));
        }
        let equations = reduction.as_ref().map_or(rows, |r| r.rows().len());
        let unknowns = reduction.as_ref().map_or(cols, |r| r.free_count());
        let least_squares_minimum = equations > unknowns
            && matches!(
                termination,
                Termination::LocalMinimum | Termination::Stalled
            );
        let reason = match termination {
            Termination::Converged => None,
            _ if least_squares_minimum => None,
            Termination::IterationLimit => Some(StopReason::MaxIterations),
            Termination::SingularJacobian => Some(StopReason::SingularJacobian),
            Termination::LocalMinimum => Some(StopReason::LocalMinimum),
            Termination::Stalled | Termination::Diverging => Some(StopReason::LineSearchFailed),
            Termination::NonFiniteResidual | Termination::NonFiniteJacobian => {
                Some(StopReason::NonFinite)
            }
        };
        Ok(SetOutcome {
            state: final_state,
            iterations,
            evaluations: evaluations + usize::from(reevaluated.is_some()),
            reason,
        })
    }
}
