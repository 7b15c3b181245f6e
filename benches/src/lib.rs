//! roughtraj-benches: the paper-reproduction experiments (`cargo xtask experiment`) and the
//! shared set-ups of the criterion benchmarks (`cargo xtask bench`).
//!
//! # What is measured
//! Howard & Kelly's trajectory generator inverts a forward model — controls ω(t) = ω0 + a t +
//! b t² + c t³, v(t) = v0 + d t over t_f, integrated through the kinetic model
//! x' = cos ψ cos θ v, y' = sin ψ cos θ v, ψ' = (cos φ / cos θ) ω with the attitude (φ, θ) from
//! the suspension settled on the terrain at every step — by Newton's method,
//! p ← p − J⁺ r(p), r = terminal state − goal, J by finite differences. The experiments:
//!
//! 1. [`crater`]: §6.1, the "2D miss" (the flat, ideal-actuator solution driven over the real
//!    terrain; position miss in m and as a percentage of the arc length ∫|v| dt) and the 3D
//!    solve's iterations and final error, for ideal actuators, lag, slip, lag + slip.
//! 2. [`sweep`]: §6.2, random terrains of growing roughness ρ with random reachable goals:
//!    convergence rate, iterations, 2D miss, solve time per level.
//! 3. [`planar`]: the flat solver on the standard 150-goal grid.
//! 4. [`suspension`]: settles per second (cold, warm) and contact residuals.
//! 5. [`lut`]: lookup tables of solved goals as initial guesses (`experiment lut`).
//!
//! [`run::run`] runs them in parallel (rayon; each worker owns its generator, and the solver has
//! no inner parallelism) with per-trial random streams ([`roughtraj_testkit::SeededRng::stream`]), so results
//! do not depend on scheduling; [`run::write_outputs`] writes `docs/results/` and
//! `docs/results.md` ([`report`]).
//!
//! # Example
//! ```
//! use roughtraj_benches::{planar, setup};
//! use roughtraj_actuator::Actuation;
//!
//! let mut generator = setup::rocky7_generator(Actuation::rocky7_ideal()).unwrap();
//! let goal = planar::grid()[0]; // x 5 m, y −10 m, yaw −60°
//! let trial = planar::solve(&mut generator, &goal);
//! assert!(trial.converged, "{}", trial.reason);
//! assert!(trial.error_m < 1e-3);
//! ```

pub mod crater;
pub mod integrators;
pub mod lut;
pub mod planar;
pub mod report;
pub mod run;
pub mod setup;
pub mod stats;
pub mod suspension;
pub mod svg;
pub mod sweep;
