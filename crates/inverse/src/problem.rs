//! The trajectory-generation problem as a nonlinear system for roughtraj-newton:
//! residuals r(p) = terminal state(p) − goal over the constrained components, Jacobian by
//! finite differences of the forward model (paper eq. 4) with the step count held fixed.

use roughtraj_actuator::ActuationModel;
use roughtraj_forward::{
    Controls, ForwardError, PolynomialControls, Simulator, StartState, VehicleState,
};
use roughtraj_newton::{JacobianMut, Problem};
use roughtraj_suspension::Suspension;
use roughtraj_terrain::Terrain;

use crate::goal::{Component, Goal, TerminalError};

/// Largest number of constrained components.
pub(crate) const MAX_CONSTRAINTS: usize = 5;

pub(crate) struct TrajectoryProblem<'a, S: Suspension, A: ActuationModel, T: Terrain + ?Sized> {
    pub sim: &'a mut Simulator<S, A>,
    pub terrain: &'a T,
    pub start: &'a StartState,
    pub goal: &'a Goal,
    pub components: [Component; MAX_CONSTRAINTS],
    pub n_components: usize,
    pub controls: PolynomialControls,
    /// Finite-difference effect size: each probe changes the terminal heading (rad) or position
    /// (m) by about this much.
    pub fd_effect: f64,
    /// Smallest duration a trial point may have, s.
    pub min_duration: f64,
    /// Step count of the last successful residual evaluation (held fixed while differentiating).
    steps: usize,
    last_r: [f64; MAX_CONSTRAINTS],
    last_state: Option<VehicleState>,
    pub evaluations: usize,
}

impl<'a, S: Suspension, A: ActuationModel, T: Terrain + ?Sized> TrajectoryProblem<'a, S, A, T> {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        sim: &'a mut Simulator<S, A>,
        terrain: &'a T,
        start: &'a StartState,
        goal: &'a Goal,
        components: &[Component],
        controls: PolynomialControls,
        fd_effect: f64,
        min_duration: f64,
    ) -> Self {
        let mut c = [Component::X; MAX_CONSTRAINTS];
        let n_components = components.len().min(MAX_CONSTRAINTS);
        c[..n_components].copy_from_slice(&components[..n_components]);
        Self {
            sim,
            terrain,
            start,
            goal,
            components: c,
            n_components,
            controls,
            fd_effect,
            min_duration,
            steps: 0,
            last_r: [0.0; MAX_CONSTRAINTS],
            last_state: None,
            evaluations: 0,
        }
    }

    fn evaluate(
        &mut self,
        p: &[f64],
        steps: Option<usize>,
        r: &mut [f64],
    ) -> Result<(usize, VehicleState), ForwardError> {
        self.evaluations += 1;
        self.controls.set_params(p)?;
        let n = match steps {
            Some(n) => n,
            None => self.sim.step_count(&self.controls)?,
        };
        let state =
            self.sim
                .simulate_terminal(self.terrain, self.start, &self.controls, Some(n))?;
        let error = TerminalError::between(&state, self.start.pose, self.goal);
        for (ri, c) in r.iter_mut().zip(&self.components[..self.n_components]) {
            *ri = error.of(*c);
        }
        Ok((n, state))
    }

    /// Finite-difference step of parameter `j` at `p`: the change that moves the terminal
    /// heading (for ω coefficients) or position (for v coefficients and t_f) by `fd_effect`.
    fn fd_step(&self, p: &[f64], j: usize) -> f64 {
        let t = self.controls.duration().max(1e-3);
        let omega_degree = self.controls.omega_degree();
        let n = p.len();
        if j + 1 == n {
            let v = self.controls.command(t).v.abs().max(0.1);
            return self.fd_effect / v;
        }
        let power = if j < omega_degree {
            j + 1
        } else {
            j - omega_degree + 1
        } as i32;
        // ∫₀ᵀ h t^k dt = h T^{k+1}/(k+1)
        self.fd_effect * (power + 1) as f64 / t.powi(power + 1)
    }
}

impl<S: Suspension, A: ActuationModel, T: Terrain + ?Sized> Problem
    for TrajectoryProblem<'_, S, A, T>
{
    type Error = ForwardError;

    fn num_params(&self) -> usize {
        self.controls.params().len()
    }

    fn num_residuals(&self) -> usize {
        self.n_components
    }

    fn residuals(&mut self, p: &[f64], r: &mut [f64]) -> Result<(), ForwardError> {
        let (n, state) = self.evaluate(p, None, r)?;
        self.steps = n;
        self.last_r[..r.len()].copy_from_slice(r);
        self.last_state = Some(state);
        Ok(())
    }

    fn jacobian(&mut self, p: &[f64], mut jacobian: JacobianMut<'_>) -> Result<bool, ForwardError> {
        let m = self.n_components;
        let base = self.last_r;
        let steps = self.steps;
        let mut probe = [0.0; roughtraj_forward::MAX_PARAMS];
        let probe = &mut probe[..p.len()];
        let mut r = [0.0; MAX_CONSTRAINTS];
        for j in 0..p.len() {
            let h = self.fd_step(p, j);
            probe.copy_from_slice(p);
            probe[j] += h;
            // forward difference; if the probe leaves the map, try the other side
            let result = match self.evaluate(probe, Some(steps), &mut r[..m]) {
                Ok(_) => Ok(h),
                Err(first) => {
                    probe[j] = p[j] - h;
                    match self.evaluate(probe, Some(steps), &mut r[..m]) {
                        Ok(_) => Ok(-h),
                        Err(_) => Err(first),
                    }
                }
            };
            let h = result?;
            let column = jacobian.column_mut(j);
            for i in 0..m {
                column[i] = (r[i] - base[i]) / h;
            }
        }
        // restore the controls to the evaluated point
        self.controls.set_params(p)?;
        Ok(true)
    }

    fn project(&self, p: &mut [f64]) {
        if let Some(last) = p.last_mut()
            && (last.is_nan() || *last < self.min_duration)
        {
            *last = self.min_duration;
        }
    }
}
