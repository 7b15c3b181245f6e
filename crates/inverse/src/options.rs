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

/// Settings of the flat (2D, ideal-actuator) solve that seeds the 3D one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatStageOptions {
    /// Newton iterations allowed (file key `max_flat_iterations`).
    pub max_iterations: usize,
    /// Finite-difference probe size; the flat model is noise-free (file key `flat_fd_effect`).
    pub fd_effect: f64,
    /// Its tolerances are the 3D ones times this (file key `flat_tolerance_factor`).
    pub tolerance_factor: f64,
    /// Integrator of the flat model; None (the default) uses the 3D model's, so the flat and 3D
    /// models differ only by the terrain and the actuation and the "2D miss" measures the
    /// terrain's effect alone. For planar-only use (state lattices on flat ground) choose
    /// `Some(Integrator::Rk4)` with `max_step_m = Some(0.2)`: ~10× fewer steps, and more exact —
    /// the flat motion has no terrain to resolve (file key `flat_integrator`).
    pub integrator: Option<Integrator>,
    /// Longest step of the flat model, m (its time step is capped at this over 0.2 m/s); None
    /// uses the 3D model's step limits (file key `flat_max_step_m`).
    pub max_step_m: Option<f64>,
    /// The model: the flat simulator, or the closed-form flat model (continuous time, analytic
    /// Jacobian; see [`crate::planar`]) (file key `flat_model`).
    pub model: FlatModel,
}

impl Default for FlatStageOptions {
    fn default() -> Self {
        Self {
            max_iterations: 40,
            fd_effect: 1e-6,
            tolerance_factor: 0.1,
            integrator: None,
            max_step_m: None,
            model: FlatModel::default(),
        }
    }
}

/// Settings of the generator.
///
/// In scenario files (`[solver]`) and JSON the keys are flat, as they have always been: the
/// flat stage's settings are `max_flat_iterations`, `flat_fd_effect`, `flat_tolerance_factor`,
/// `flat_integrator`, `flat_max_step_m` and `flat_model`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(from = "OptionsFile", into = "OptionsFile")]
pub struct GeneratorOptions {
    /// Constrained terminal components.
    pub constraints: Constraints,
    /// Tolerances per component.
    pub tolerances: Tolerances,
    /// Newton iterations allowed in the 3D solve.
    pub max_iterations: usize,
    /// Finite-difference probe size of the 3D solve (terminal effect, rad or m).
    pub fd_effect: f64,
    /// Speed profile freedom in the 3D solve.
    pub speed: SpeedFreedom,
    /// Degree of the ω polynomial (3 = the paper's cubic).
    pub omega_degree: usize,
    /// The flat (2D) solve that seeds the 3D one.
    pub flat: FlatStageOptions,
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
}

impl GeneratorOptions {
    /// The defaults with the fast, exact flat model for planar-only use: the flat solve on the
    /// closed-form model, and flat trajectories recorded by RK4 with 20 cm steps.
    pub fn fast_flat() -> Self {
        Self {
            flat: FlatStageOptions {
                integrator: Some(Integrator::Rk4),
                max_step_m: Some(0.2),
                model: FlatModel::ClosedForm,
                ..FlatStageOptions::default()
            },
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
            fd_effect: 1e-4,
            speed: SpeedFreedom::Auto,
            omega_degree: 3,
            flat: FlatStageOptions::default(),
            flat_only: false,
            jacobian: JacobianStrategy::default(),
            check_integration: true,
            reject_integration_error: false,
            reject_hazards: false,
        }
    }
}

/// [`GeneratorOptions`] as written in files: one flat table (the keys scenario files have
/// always used; unknown keys rejected, missing ones default).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
struct OptionsFile {
    constraints: Constraints,
    tolerances: Tolerances,
    max_iterations: usize,
    max_flat_iterations: usize,
    fd_effect: f64,
    flat_fd_effect: f64,
    flat_tolerance_factor: f64,
    speed: SpeedFreedom,
    omega_degree: usize,
    flat_integrator: Option<Integrator>,
    flat_max_step_m: Option<f64>,
    flat_only: bool,
    jacobian: JacobianStrategy,
    check_integration: bool,
    reject_integration_error: bool,
    reject_hazards: bool,
    flat_model: FlatModel,
}

impl Default for OptionsFile {
    fn default() -> Self {
        GeneratorOptions::default().into()
    }
}

impl From<GeneratorOptions> for OptionsFile {
    fn from(o: GeneratorOptions) -> Self {
        Self {
            constraints: o.constraints,
            tolerances: o.tolerances,
            max_iterations: o.max_iterations,
            max_flat_iterations: o.flat.max_iterations,
            fd_effect: o.fd_effect,
            flat_fd_effect: o.flat.fd_effect,
            flat_tolerance_factor: o.flat.tolerance_factor,
            speed: o.speed,
            omega_degree: o.omega_degree,
            flat_integrator: o.flat.integrator,
            flat_max_step_m: o.flat.max_step_m,
            flat_only: o.flat_only,
            jacobian: o.jacobian,
            check_integration: o.check_integration,
            reject_integration_error: o.reject_integration_error,
            reject_hazards: o.reject_hazards,
            flat_model: o.flat.model,
        }
    }
}

impl From<OptionsFile> for GeneratorOptions {
    fn from(f: OptionsFile) -> Self {
        Self {
            constraints: f.constraints,
            tolerances: f.tolerances,
            max_iterations: f.max_iterations,
            fd_effect: f.fd_effect,
            speed: f.speed,
            omega_degree: f.omega_degree,
            flat: FlatStageOptions {
                max_iterations: f.max_flat_iterations,
                fd_effect: f.flat_fd_effect,
                tolerance_factor: f.flat_tolerance_factor,
                integrator: f.flat_integrator,
                max_step_m: f.flat_max_step_m,
                model: f.flat_model,
            },
            flat_only: f.flat_only,
            jacobian: f.jacobian,
            check_integration: f.check_integration,
            reject_integration_error: f.reject_integration_error,
            reject_hazards: f.reject_hazards,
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
    if let Some(integrator) = o.flat.integrator {
        flat.integrator = integrator;
    }
    if let Some(step) = o.flat.max_step_m {
        flat.max_ds_m = step;
        flat.max_dt_s = step / 0.2;
    }
    flat
}

pub(crate) fn validate(o: &GeneratorOptions) -> Result<(), InverseError> {
    if let Some(step) = o.flat.max_step_m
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
    if !(o.flat.fd_effect.is_finite() && o.flat.fd_effect > 0.0) {
        return Err(InverseError::InvalidOption {
            field: "flat_fd_effect",
            reason: "must be positive",
        });
    }
    if !(o.flat.tolerance_factor.is_finite() && o.flat.tolerance_factor > 0.0) {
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
    if o.max_iterations == 0 || o.flat.max_iterations == 0 {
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
