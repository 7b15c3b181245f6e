//! The generator's settings: the Jacobian strategy, the speed profile's freedom, tolerances,
//! iteration budgets, and their validation.

use roughtraj_forward::{Integrator, SimOptions, TerrainMode};

use crate::InverseError;
use crate::goal::{Constraints, Tolerances};
use crate::planar::FlatModel;

/// How the commanded speed profile is parameterised in the 3D solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpeedFreedom {
    /// Tie d to v_f when the actuation is the identity and v is not constrained (the paper's
    /// 4×4 case); otherwise free d (the 4×5 minimum-norm case, or 5×5 with v constrained).
    #[default]
    Auto,
    /// Always tie d = (v_f − v0)/t_f.
    Tied,
    /// Always free d.
    Free,
}

/// How the 3D solve obtains its Jacobians. Every strategy evaluates the residuals with the full
/// model, so all converge to the same tolerances; they differ in how many simulations the
/// derivatives cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JacobianStrategy {
    /// Forward differences of the full model at every iteration (the paper's method): n extra
    /// simulations per iteration, quadratic convergence.
    FiniteDifference,
    /// Forward differences of the full model at the first iteration, then Broyden's rank-one
    /// updates from each accepted step; exact again whenever the scaled residual fails to halve
    /// or a step fails.
    Broyden,
    /// Forward differences of a cheap surrogate of the full model at every iteration: the
    /// *linearised-attitude* model, which replays the roll and pitch the last full simulation
    /// recorded step by step instead of settling the suspension (~20–40× cheaper per
    /// simulation), each corrected to first order for the displaced path with the settles'
    /// attitude rates (roughtraj_forward's `simulate_terminal_replaying_linear`; on the §6.1
    /// crater its Jacobian is within 5e-4 of the exact one, where holding the attitudes was
    /// 8e-2 off). Every full-model simulation is then a Newton step; the full model is
    /// differentiated only when progress stalls or a step fails. The default.
    #[default]
    Surrogate,
    /// Exact derivatives of the full model by forward sensitivity (tangent) propagation through
    /// the commands, actuators, kinetics, the suspension (implicit-function theorem on the
    /// settled contact) and the integrator: every residual evaluation is one simulation that
    /// also yields the Jacobian (roughtraj_forward's `simulate_terminal_jacobian`). Needs an
    /// actuation model that propagates derivatives (every built-in one does).
    Sensitivity,
}

/// Settings of the generator.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GeneratorOptions {
    /// Constrained terminal components.
    pub constraints: Constraints,
    /// Tolerances per component.
    pub tolerances: Tolerances,
    /// Newton iterations allowed in the 3D solve.
    pub max_iterations: usize,
    /// Newton iterations allowed in the flat solve.
    pub max_flat_iterations: usize,
    /// Finite-difference probe size of the 3D solve (terminal effect, rad or m).
    pub fd_effect: f64,
    /// Finite-difference probe size of the flat solve (its model is noise-free).
    pub flat_fd_effect: f64,
    /// Tolerance factor of the flat solve (its tolerances are the 3D ones times this).
    pub flat_tolerance_factor: f64,
    /// Speed profile freedom in the 3D solve.
    pub speed: SpeedFreedom,
    /// Degree of the ω polynomial (3 = the paper's cubic).
    pub omega_degree: usize,
    /// Integrator of the flat (2D) model; None (the default) uses the 3D model's, so the flat
    /// and 3D models differ only by the terrain and the actuation and the "2D miss" measures
    /// the terrain's effect alone. For planar-only use (state lattices on flat ground) choose
    /// `Some(Integrator::Rk4)` with `flat_max_step_m = Some(0.2)`: ~10× fewer steps, and more
    /// exact — the flat motion has no terrain to resolve.
    pub flat_integrator: Option<Integrator>,
    /// Longest step of the flat model, m (its time step is capped at this over 0.2 m/s); None
    /// uses the 3D model's step limits.
    pub flat_max_step_m: Option<f64>,
    /// Skip the 3D solve (return the flat solution, driven on the terrain).
    pub flat_only: bool,
    /// How the 3D solve obtains its Jacobians.
    pub jacobian: JacobianStrategy,
    /// Estimate the integration error of every solution (the final controls re-simulated at
    /// half the step: one extra terminal-only simulation); see
    /// [`IntegrationEstimate`](crate::IntegrationEstimate).
    pub check_integration: bool,
    /// Make an integration-error estimate above the tolerances an error
    /// ([`InverseError::IntegrationError`]) instead of a flag on the solution.
    pub reject_integration_error: bool,
    /// Make a plan that violates the vehicle's hazard limits an error. Not read by the
    /// generator: the facade (`roughtraj::Planner::plan_checked`) evaluates the hazards of the
    /// solved trajectory and applies it.
    pub reject_hazards: bool,
    /// The model of the flat (2D) solve: the flat simulator, or the closed-form flat model
    /// (continuous time, analytic Jacobian; see [`crate::planar`]).
    pub flat_model: FlatModel,
}

impl GeneratorOptions {
    /// The defaults with the fast, exact flat model for planar-only use: the flat solve on the
    /// closed-form model, and flat trajectories recorded by RK4 with 20 cm steps.
    pub fn fast_flat() -> Self {
        Self {
            flat_integrator: Some(Integrator::Rk4),
            flat_max_step_m: Some(0.2),
            flat_model: FlatModel::ClosedForm,
            ..Self::default()
        }
    }
}

impl Default for GeneratorOptions {
    fn default() -> Self {
        Self {
            constraints: Constraints::default(),
            tolerances: Tolerances::default(),
            max_iterations: 25,
            max_flat_iterations: 40,
            fd_effect: 1e-4,
            flat_fd_effect: 1e-6,
            flat_tolerance_factor: 0.1,
            speed: SpeedFreedom::Auto,
            omega_degree: 3,
            flat_integrator: None,
            flat_max_step_m: None,
            flat_only: false,
            jacobian: JacobianStrategy::default(),
            check_integration: true,
            reject_integration_error: false,
            reject_hazards: false,
            flat_model: FlatModel::default(),
        }
    }
}

/// The flat model's simulation settings: the 3D ones with the terrain skipped and the flat
/// integrator and step.
pub(crate) fn flat_sim_options(sim: &SimOptions, o: &GeneratorOptions) -> SimOptions {
    let mut flat = SimOptions {
        terrain_mode: TerrainMode::Flat,
        ..*sim
    };
    if let Some(integrator) = o.flat_integrator {
        flat.integrator = integrator;
    }
    if let Some(step) = o.flat_max_step_m {
        flat.max_ds_m = step;
        flat.max_dt_s = step / 0.2;
    }
    flat
}

pub(crate) fn validate(o: &GeneratorOptions) -> Result<(), InverseError> {
    if let Some(step) = o.flat_max_step_m
        && !(step.is_finite() && step > 0.0)
    {
        return Err(InverseError::InvalidOption {
            field: "flat_max_step_m",
            reason: "must be a positive number of metres",
        });
    }
    let t = &o.tolerances;
    for (field, v) in [
        ("tolerances.x_m", t.x_m),
        ("tolerances.y_m", t.y_m),
        ("tolerances.yaw_rad", t.yaw_rad),
        ("tolerances.omega_rad_s", t.omega_rad_s),
        ("tolerances.v_m_s", t.v_m_s),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(InverseError::InvalidOption {
                field,
                reason: "must be positive",
            });
        }
    }
    if !(o.fd_effect.is_finite() && o.fd_effect > 0.0) {
        return Err(InverseError::InvalidOption {
            field: "fd_effect",
            reason: "must be positive",
        });
    }
    if !(o.flat_fd_effect.is_finite() && o.flat_fd_effect > 0.0) {
        return Err(InverseError::InvalidOption {
            field: "flat_fd_effect",
            reason: "must be positive",
        });
    }
    if !(o.flat_tolerance_factor.is_finite() && o.flat_tolerance_factor > 0.0) {
        return Err(InverseError::InvalidOption {
            field: "flat_tolerance_factor",
            reason: "must be positive",
        });
    }
    if o.omega_degree == 0 || o.omega_degree > roughtraj_forward::MAX_DEGREE {
        return Err(InverseError::InvalidOption {
            field: "omega_degree",
            reason: "must be between 1 and 7",
        });
    }
    if o.max_iterations == 0 || o.max_flat_iterations == 0 {
        return Err(InverseError::InvalidOption {
            field: "max_iterations",
            reason: "must be at least 1",
        });
    }
    if o.constraints.count() == 0 {
        return Err(InverseError::NothingConstrained);
    }
    Ok(())
}
