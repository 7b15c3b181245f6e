//! The shared set-ups: the paper's crater scenario, the Rocky 7 vehicle variants, errors.

use roughtraj_actuator::{Actuation, ActuatorError, BodyVelocity, Rocky7Actuation, SlipSpec};
use roughtraj_forward::{ForwardError, SimOptions, StartState};
use roughtraj_inverse::{Generator, GeneratorOptions, Goal, InverseError, JacobianStrategy};
use roughtraj_suspension::{ContactModel, PlanarPose, RockerBogie, SettleOptions, Settler};
use roughtraj_terrain::{Crater, ParameterError};
use roughtraj_testkit::{CraterExampleError, crater_example};

/// Why an experiment could not run (a set-up or output failure, never a failed trial: those are
/// recorded in the results).
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// An actuator preset was rejected.
    #[error("actuator settings rejected: {0}; fix the preset in benches/src/setup.rs")]
    Actuator(#[from] ActuatorError),
    /// A terrain parameter was rejected.
    #[error("terrain parameter rejected: {0}; fix the terrain family in benches/src")]
    Terrain(#[from] ParameterError),
    /// `examples/crater.toml` no longer describes the crater scenario.
    #[error("the crater example: {0}")]
    Example(#[from] CraterExampleError),
    /// The generator rejected its set-up (not a non-convergence: those are results).
    #[error("generator set-up failed: {0}")]
    Inverse(#[from] InverseError),
    /// The forward model rejected its set-up.
    #[error("forward model set-up failed: {0}")]
    Forward(#[from] ForwardError),
    /// A settle of `experiment profile-settle` failed.
    #[error("a settle of the profile failed: {0}")]
    Settle(#[from] roughtraj_suspension::SettleError),

    /// A lattice or lookup-table spec was rejected.
    #[error("lattice: {0}")]
    Lattice(#[from] roughtraj_lattice::LatticeError),
    /// A result figure could not be drawn (plotters or the embedded font failed).
    #[error("cannot draw a result figure: {message}")]
    Figure {
        /// What plotters reported.
        message: String,
    },
    /// An output file could not be written.
    #[error("cannot write {path}: {source}; check that the directory exists and is writable")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A CSV record could not be written.
    #[error("cannot write CSV {path}: {source}")]
    Csv {
        /// The file.
        path: std::path::PathBuf,
        /// The CSV error.
        source: csv::Error,
    },
    /// A JSON document could not be serialised.
    #[error("cannot serialise {what} to JSON: {source}")]
    Json {
        /// What was being written.
        what: &'static str,
        /// The serde_json error.
        source: serde_json::Error,
    },
    /// A command-line argument is malformed.
    #[error(
        "{0}\n\nusage: experiment [--quick] [--seed N] [--trials N] [--levels A,B,..] [--jacobian finite-difference|broyden|surrogate|sensitivity] [--out DIR (data and report; default docs/results/ and docs/results.md)] [--report FILE]\n       experiment integrators [TRIALS] | strategies [REPEATS] | lut ...\n       experiment [--jacobian S] profile-crater [REPEATS] [ideal|lag|slip|lag-and-slip]\n       experiment profile-settle [CALLS] [cold|warm|chain|sensitivity] | profile-planar [closed-form|simulated] [REPEATS]"
    )]
    Usage(String),
}

/// The paper's §6.1 crater, read from `examples/crater.toml` (roughtraj-testkit's
/// [`crater_example`]): rim radius 4.5 m centred 1.0 m ahead and 0.5 m left of the start, floor
/// 1.5 m deep, rim 0.4 m high, rim width 1.0 m.
pub fn crater() -> Result<Crater, CraterExampleError> {
    Ok(crater_example()?.terrain)
}

/// The §6.1 goal relative to the start, from `examples/crater.toml`: (3.0, 5.0) m, yaw 1.0 rad,
/// v_f = 1 m/s, ω_f = 0.
pub fn crater_goal() -> Result<Goal, CraterExampleError> {
    let g = crater_example()?.goal;
    Ok(Goal {
        x: g.x,
        y: g.y,
        yaw: g.yaw,
        v: g.v,
        omega: g.omega,
    })
}

/// A start at the world origin heading +x, moving at `v` m/s with no yaw rate.
pub fn origin(v: f64) -> StartState {
    StartState::new(PlanarPose::default(), BodyVelocity::new(v, 0.0))
}

/// Rocky 7's settle solver: rocker-bogie, disc contact, default options.
pub fn rocky7_settler() -> Settler<RockerBogie> {
    Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Disc,
        SettleOptions::default(),
    )
    .expect("invariant: Rocky 7 with the default options is a valid settler")
}

/// Actuator models compared in the crater experiment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ActuatorVariant {
    /// Ideal actuators, no slip (the paper's §6.1 set-up; the 4×4 problem).
    Ideal,
    /// First-order lag: drive τ = 0.1 s, steering τ = 0.2 s; no slip.
    Lag,
    /// Ideal actuators with a constant 5% slip.
    Slip,
    /// Lag (0.1 s / 0.2 s) and 5% slip (the 4×5 minimum-norm problem).
    LagAndSlip,
}

impl ActuatorVariant {
    /// All variants, in report order.
    pub const ALL: [ActuatorVariant; 4] = [
        ActuatorVariant::Ideal,
        ActuatorVariant::Lag,
        ActuatorVariant::Slip,
        ActuatorVariant::LagAndSlip,
    ];

    /// Short label for tables and plots.
    pub fn label(self) -> &'static str {
        match self {
            ActuatorVariant::Ideal => "ideal",
            ActuatorVariant::Lag => "lag 0.1/0.2 s",
            ActuatorVariant::Slip => "slip 5%",
            ActuatorVariant::LagAndSlip => "lag + slip",
        }
    }

    /// The Rocky 7 actuation of this variant.
    pub fn actuation(self) -> Result<Actuation, ActuatorError> {
        let lag = |slip| Rocky7Actuation {
            drive_tau_s: 0.1,
            steer_tau_s: 0.2,
            slip,
            ..Rocky7Actuation::default()
        };
        let no_lag = |slip| Rocky7Actuation {
            drive_tau_s: 0.0,
            steer_tau_s: 0.0,
            slip,
            ..Rocky7Actuation::default()
        };
        match self {
            ActuatorVariant::Ideal => Ok(Actuation::rocky7_ideal()),
            ActuatorVariant::Lag => Actuation::rocky7(&lag(SlipSpec::None)),
            ActuatorVariant::Slip => {
                Actuation::rocky7(&no_lag(SlipSpec::Constant { fraction: 0.05 }))
            }
            ActuatorVariant::LagAndSlip => {
                Actuation::rocky7(&lag(SlipSpec::Constant { fraction: 0.05 }))
            }
        }
    }
}

/// A Rocky 7 generator for planar-only solves: [`GeneratorOptions::fast_flat`] (the flat
/// solve on the closed-form flat model; flat trajectories recorded by RK4 with 20 cm steps),
/// otherwise as [`rocky7_generator`].
pub fn rocky7_planar_generator() -> Result<Generator<RockerBogie, Actuation>, InverseError> {
    Generator::new(
        rocky7_settler(),
        Actuation::rocky7_ideal(),
        SimOptions::default(),
        GeneratorOptions::fast_flat(),
    )
}

/// A Rocky 7 trajectory generator (disc contact, default simulation and generator options:
/// RK4 steps of at most 20 cm / 0.4 s (lags with the default cubic hold add no bound),
/// tolerances 1 mm / 0.01 rad / 0.01 rad/s).
pub fn rocky7_generator(
    actuation: Actuation,
) -> Result<Generator<RockerBogie, Actuation>, InverseError> {
    rocky7_generator_with(actuation, JacobianStrategy::default())
}

/// [`rocky7_generator`] with the 3D solve's Jacobians obtained by `jacobian`.
pub fn rocky7_generator_with(
    actuation: Actuation,
    jacobian: JacobianStrategy,
) -> Result<Generator<RockerBogie, Actuation>, InverseError> {
    Generator::new(
        rocky7_settler(),
        actuation,
        SimOptions::default(),
        GeneratorOptions {
            jacobian,
            ..GeneratorOptions::default()
        },
    )
}
