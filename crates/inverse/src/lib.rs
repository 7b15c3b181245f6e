//! roughtraj-inverse: trajectory generation on rough terrain by inverting the forward model.
//!
//! # The method (Howard & Kelly, §3, §5)
//! Find control parameters p (the ω polynomial's a, b, c, the speed slope d, the duration t_f)
//! whose *predicted* motion — through the terrain-following suspension, the actuator dynamics and
//! the wheel slip of roughtraj-forward — ends at the goal posture. With x(p) the terminal state
//! and x_g the goal, Newton's method on r(p) = x(p) − x_g:
//!
//! p ← p + Δp,  Δp = −J⁺ r,  J = ∂x/∂p (by forward finite differences in the paper, eq. 4),
//!
//! where J⁺ is J⁻¹ for square systems (ideal actuators: free a, b, c, t_f for x, y, ψ, ω), the
//! right pseudo-inverse Jᵀ(JJᵀ)⁻¹ — the minimum-norm step — when there are more parameters than
//! constraints (actuator dynamics or slip: free a, b, c, d, t_f), and least squares when there
//! are more constraints than parameters. The steps are shortened by a backtracking line search
//! when they do not reduce the error, t_f is kept positive, and the step count of the simulation
//! is held fixed while differentiating so the Jacobian is smooth.
//!
//! # Jacobians ([`JacobianStrategy`])
//! A forward-difference Jacobian costs n full-model simulations per iteration, most of a solve's
//! time. The default 3D solve differentiates a cheap surrogate instead: the
//! *linearised-attitude* model, the full model with the suspension replaced by the roll and
//! pitch that the last full simulation (at the current point) recorded, replayed step by step
//! and corrected to first order for the displaced path with the settles' attitude rates
//! (`∂(roll, pitch)/∂(x, y, yaw)`, kept by every settle). It needs no settles (~20–40× cheaper
//! per simulation) and its differences approach the exact derivatives (within 5e-4 on the §6.1
//! crater, where the plain *frozen-attitude* replay was 8e-2 off), so Newton's steps on its
//! Jacobian converge as fast as on the exact one (crater: 3/2/2/2 iterations for the
//! ideal/lag/slip/lag + slip variants, as with exact derivatives). Every full-model simulation is then a Newton
//! step; the full model is differentiated only when the scaled residual fails to shrink by 20% or
//! a step fails (the Newton engine's `refresh_jacobian` hook then retries from the same point
//! with the exact Jacobian). The residuals are always the full model's, so the answer meets the
//! same tolerances; what changes is how many simulations it takes.
//! `FiniteDifference` (the paper's method) and `Broyden` (one finite-difference Jacobian, then
//! rank-one updates B ← B + (Δr − B s)(D²s)ᵀ/(sᵀD²s), D = diag(1 / probe size)) are selectable;
//! `cargo xtask experiment --jacobian …` compares them.
//!
//! `Sensitivity` gives the *exact* Jacobian of the full model: every residual evaluation
//! propagates the derivatives of the state with respect to each parameter through the same
//! simulation (commands, actuator dynamics and slip, the kinetic model, the suspension by the
//! implicit function theorem on the settled contacts, the integrator's stages; see
//! roughtraj_forward's `simulate_terminal_jacobian`), so one simulation per Newton step yields
//! residual and Jacobian, and Newton converges quadratically (the final error is typically
//! micrometres where the surrogate stops just inside the tolerance). Each such simulation costs
//! ~1.5× a plain one (a settle sensitivity per settle); on the §6.1 crater it takes the same
//! or one fewer iteration than the surrogate and 10–30% more instructions
//! (docs/performance.md), so the surrogate stays the default.
//!
//! The 3D solve's first evaluation is the drive of the flat solution that [`FlatMiss`] reports
//! (not simulated twice), and the returned trajectory is the last evaluation's recording.
//!
//! Initialisation chain: a closed-form guess from the goal geometry ([`flat_guess`]) → the flat,
//! ideal-actuator (2D) solve → the full 3D solve seeded from the 2D answer. The result also
//! reports where the 2D answer would have taken the vehicle on the real terrain ([`FlatMiss`]),
//! the paper's headline number. The flat solve runs on the flat simulator by default, or with
//! [`FlatModel::ClosedForm`] (`GeneratorOptions::flat.model`; the default of `GeneratorOptions::fast_flat`) on the closed-form
//! flat model of [`planar`]: continuous time, Gauss–Legendre quadrature, analytic Jacobian.
//!
//! Converged means every constrained terminal component within its tolerance (defaults 1 mm,
//! 1 mm, 0.01 rad, 0.01 rad/s).
//!
//! # Example
//! ```
//! use roughtraj_actuator::{Actuation, BodyVelocity};
//! use roughtraj_forward::{SimOptions, StartState};
//! use roughtraj_inverse::{Generator, GeneratorOptions, Goal};
//! use roughtraj_suspension::{ContactModel, PlanarPose, RockerBogie, SettleOptions, Settler};
//! use roughtraj_terrain::Plane;
//!
//! let settler = Settler::new(RockerBogie::rocky7(), ContactModel::Disc, SettleOptions::default()).unwrap();
//! let mut generator = Generator::new(
//!     settler,
//!     Actuation::rocky7_ideal(),
//!     SimOptions::default(),
//!     GeneratorOptions::default(),
//! )
//! .unwrap();
//! let hill = Plane { height: 0.0, slope_x: 0.05, slope_y: 0.1 };
//! let start = StartState::new(PlanarPose::default(), BodyVelocity::new(1.0, 0.0));
//! let goal = Goal { x: 4.0, y: 2.0, yaw: 0.6, v: 1.0, omega: 0.0 };
//! let solution = generator.generate(&hill, &start, &goal).unwrap();
//! assert!(solution.converged());
//! assert!(solution.error().distance() < 1.5e-3);
//! println!("{} iterations", solution.stage.iterations);
//! ```

mod error;
mod generate;
mod goal;
mod guess;
mod options;
pub mod planar;
mod problem;
mod solution;
mod stage;

pub use error::{InverseError, StageKind};
pub use generate::Generator;
pub use goal::{Component, Constraints, Goal, TerminalError, Tolerances};
pub use guess::{FlatGuess, arc_length_heuristic, flat_guess};
pub use options::{FlatStageOptions, GeneratorOptions, JacobianStrategy, SpeedFreedom};
pub use planar::FlatModel;
pub use roughtraj_newton::Termination;
pub use solution::{
    FlatMiss, FlatMissError, IntegrationEstimate, IterationSummary, Plan, StageSummary,
    observed_order,
};
