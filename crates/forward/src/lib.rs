//! roughtraj-forward: control primitives and the forward simulation of a wheeled robot over
//! rough terrain — the *forward model* that trajectory generation inverts.
//!
//! # The model
//! Given a start state, controls, a terrain and a vehicle (a suspension and an actuation model),
//! the simulator predicts the motion step by step (Howard & Kelly, §2.3–2.4, §5.1):
//!
//! 1. **Controls** ([`Controls`], [`PolynomialControls`]): the commanded body velocities in
//!    closed form, ω(t) = ω0 + a t + b t² + c t³ (any degree) and v(t) = v0 + d t (any degree,
//!    or tied to a terminal speed, d = (v_f − v0)/t_f), over a duration t_f.
//! 2. **Actuation** ([`roughtraj_actuator::ActuationModel`]): the command goes through the
//!    actuator dynamics and wheel slip, giving the *achieved* (v, ω).
//! 3. **Kinetic model** (simply actuated, terrain following, paper eq. 13):
//!    x' = cos ψ cos θ · v,  y' = sin ψ cos θ · v,  ψ' = (cos φ / cos θ) · ω,
//!    integrated by forward Euler (the paper's eq. 19–20), the midpoint rule or RK4
//!    ([`Integrator`]).
//! 4. **Suspension** ([`roughtraj_suspension::Settler`]): at every new pose (and at the
//!    intermediate poses of the higher-order integrators; RK4's third stage takes the second's
//!    first-order prediction, [`SimOptions::predict_third_stage`]) the suspension is settled on
//!    the terrain, seeded by the nearest settled configuration and oriented by the current
//!    steering angles, which gives z, roll φ, pitch θ and the joint angles.
//!
//! Steps are equal, t_f / n, with n = max(⌈t_f / max_dt⌉, ⌈max|v|·t_f / max_ds⌉), so the last
//! step lands exactly on t_f and no step skips terrain features. [`TerrainMode::Flat`] runs the
//! same code path with the suspension skipped (zero attitude): the 2D model.
//!
//! Two outputs: [`Simulator::simulate_terminal`] (the terminal state only, no allocation per
//! step) and [`Simulator::simulate_trajectory`] (a sample per step); both run the same loop, so
//! their terminal states are bit-identical.
//!
//! # Exact derivatives
//! [`Simulator::simulate_terminal_jacobian`] runs the same simulation and also propagates the
//! derivative of the state with respect to every free parameter (tangent propagation through
//! the commands, the actuators, the kinetic model, the settle's implicit-function sensitivity
//! and the integrator's stages): the exact Jacobian of the terminal state, in one simulation
//! at ~1.5× the cost (docs/models.md §5). Speeds may be negative (reverse motion).
//!
//! # Example
//! ```
//! use roughtraj_actuator::{Actuation, BodyVelocity};
//! use roughtraj_forward::{Controls, PolynomialControls, SimOptions, Simulator, StartState};
//! use roughtraj_suspension::{ContactModel, PlanarPose, RockerBogie, SettleOptions, Settler};
//! use roughtraj_terrain::Plane;
//!
//! let settler = Settler::new(RockerBogie::rocky7(), ContactModel::Disc, SettleOptions::default()).unwrap();
//! let mut sim = Simulator::new(settler, Actuation::rocky7_ideal(), SimOptions::default()).unwrap();
//! // 1 m/s straight ahead for 2 s on a 10% slope rising along +x.
//! let hill = Plane { height: 0.0, slope_x: 0.1, slope_y: 0.0 };
//! let controls = PolynomialControls::cubic_linear(1.0, 0.0, [0.0; 4], 2.0).unwrap();
//! let start = StartState::new(PlanarPose::default(), BodyVelocity::new(1.0, 0.0));
//! let end = sim.simulate_terminal(&hill, &start, &controls, None).unwrap();
//! let slope = 0.1_f64.atan();
//! assert!((end.x - 2.0 * slope.cos()).abs() < 1e-3); // map distance = v t cos(slope)
//! assert!(end.pitch < 0.0); // driving uphill: nose up = negative pitch
//! assert_eq!(end.t, controls.duration());
//! // The same simulation with its exact derivatives: climbing longer (t_f) ends farther up.
//! let jacobian = sim.simulate_terminal_jacobian(&hill, &start, &controls, None).unwrap();
//! assert_eq!(jacobian.state, end);
//! let t_f = controls.duration_index().unwrap();
//! assert!((jacobian.x[t_f] - slope.cos()).abs() < 1e-3); // ∂x/∂t_f = v cos(slope)
//! ```

mod controls;
mod error;
mod simulate;
mod tangent;

pub use controls::{Controls, MAX_DEGREE, MAX_PARAMS, PolynomialControls, SpeedProfile};
pub use error::ForwardError;
pub use simulate::{
    IdentityActuation, Integrator, ReplayPoint, SimOptions, Simulator, StartState, TerrainMode,
    Trajectory, VehicleState, wrap_angle,
};
pub use tangent::TerminalJacobian;
