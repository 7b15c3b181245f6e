//! The command's errors and their exit codes.

use std::path::PathBuf;

use roughtraj::actuator::ActuatorError;
use roughtraj::forward::ForwardError;
use roughtraj::inverse::InverseError;
use roughtraj::suspension::hazard::HazardError;
use roughtraj::terrain::{Domain, TerrainBuildError, TerrainError};
use roughtraj::vehicles::VehicleError;
use roughtraj::{HazardRejection, InvalidField, PlanError};

/// Exit code: bad input (file, field, value, off the map, cannot write an output).
pub const EXIT_INPUT: u8 = 1;
/// Exit code: the plan did not converge.
pub const EXIT_NOT_CONVERGED: u8 = 3;
/// Exit code: some poses of a settle batch failed.
pub const EXIT_SETTLE_FAILURES: u8 = 4;

/// Why a command failed. Every message names the file (and the line or field when known).
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The scenario file could not be read or parsed (the message has the line and field).
    #[error(transparent)]
    Scenario(#[from] roughtraj::ScenarioError),
    /// A setting the command was given is invalid (the message names it and what to give).
    #[error("{path}: {message}")]
    InvalidScenario {
        /// The scenario (or spec) file, or the option.
        path: PathBuf,
        /// What is wrong, with the field.
        message: String,
    },
    /// The scenario parsed but describes an invalid problem (a parameter out of range, a
    /// non-finite value, a grid file that cannot be read).
    #[error("{path}")]
    ScenarioSetup {
        /// The scenario file.
        path: PathBuf,
        /// The field and what is wrong.
        #[source]
        source: Box<ScenarioProblem>,
    },
    /// A terrain file could not be read, parsed or built.
    #[error("{path}: {message}")]
    Terrain {
        /// The terrain file.
        path: PathBuf,
        /// What is wrong (line, field).
        message: String,
    },
    /// An input file could not be read (missing, a directory, over `--max-input-mb`).
    #[error("{path}: cannot read it")]
    Read {
        /// The file.
        path: PathBuf,
        /// The OS error (or the size limit's).
        #[source]
        source: std::io::Error,
    },
    /// A grid file (`.asc`, `.tif`) could not be read or parsed.
    #[error("{path}: not a readable grid")]
    Grid {
        /// The grid file.
        path: PathBuf,
        /// What is wrong (line, field, limit).
        #[source]
        source: Box<roughtraj::terrain::GridIoError>,
    },
    /// A terrain spec parsed but could not be built (a parameter out of range, a grid it names).
    #[error("{path}: invalid terrain")]
    TerrainBuild {
        /// The terrain spec file.
        path: PathBuf,
        /// Where in the spec, and what is wrong.
        #[source]
        source: Box<roughtraj::terrain::TerrainBuildError>,
    },
    /// A lattice spec is invalid, or its run failed.
    #[error("{path}: invalid lattice spec")]
    Lattice {
        /// The lattice spec file.
        path: PathBuf,
        /// What is wrong.
        #[source]
        source: Box<roughtraj_lattice::LatticeError>,
    },
    /// A lattice shard file (`--merge`) is not a shard written by `--shard`.
    #[error(
        "{path}: not a lattice shard file; give a file written by `roughtraj lattice SPEC --shard I/N --out FILE.json`"
    )]
    Shard {
        /// The shard file.
        path: PathBuf,
        /// The JSON error.
        #[source]
        source: serde_json::Error,
    },
    /// The start or goal lies off the map.
    #[error("{path}: `{field}` is off the map")]
    OffMap {
        /// The scenario file.
        path: PathBuf,
        /// `start` or `goal`.
        field: &'static str,
        /// Where, and the terrain's domain.
        #[source]
        source: Box<OffMapError>,
    },
    /// The solve failed for a reason other than non-convergence (e.g. the motion left the map).
    #[error("{path}")]
    PlanFailed {
        /// The scenario file.
        path: PathBuf,
        /// The generator's error.
        #[source]
        source: Box<InverseError>,
    },
    /// The plan did not converge (or `reject_hazards` refused it); outputs were written for the
    /// best iterate.
    #[error("{path}")]
    NotConverged {
        /// The scenario file.
        path: PathBuf,
        /// Why the plan failed, with the best iterate's terminal error.
        #[source]
        source: Box<PlanFailure>,
    },
    /// A poses file is malformed.
    #[error("{path}:{line}: {message}")]
    Poses {
        /// The poses file.
        path: PathBuf,
        /// 1-based line.
        line: u64,
        /// What is wrong.
        message: String,
    },
    /// Some poses could not be settled (the output is complete).
    #[error(
        "{path}: {failed} of {total} poses could not be settled (first: line {first_line}: {first_message}); see the `error` column of the output"
    )]
    SettleFailures {
        /// The poses file.
        path: PathBuf,
        /// Failed poses.
        failed: usize,
        /// All poses.
        total: usize,
        /// Line of the first failure.
        first_line: u64,
        /// Its message.
        first_message: String,
    },
    /// An output file could not be written.
    #[error("cannot write {path}")]
    Output {
        /// The output file.
        path: PathBuf,
        /// The OS, CSV, JSON or plotting error (boxed: the encoders' error types differ).
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// An output would overwrite one of the command's input files.
    #[error("refusing to write {output}: it is the input file {input}; choose another output name")]
    OutputIsInput {
        /// The output asked for.
        output: PathBuf,
        /// The input it would overwrite.
        input: PathBuf,
    },
    /// Two outputs name the same file.
    #[error("{path} is given as two outputs; give each output its own file")]
    DuplicateOutput {
        /// The file.
        path: PathBuf,
    },
    /// A file name has an extension the command cannot handle.
    #[error("{path}: unsupported file type; use {expected}")]
    UnknownFormat {
        /// The file.
        path: PathBuf,
        /// The accepted extensions.
        expected: &'static str,
    },
}

/// What makes a parsed scenario unusable ([`CliError::ScenarioSetup`]'s cause).
#[derive(Debug, thiserror::Error)]
pub enum ScenarioProblem {
    /// A value out of its range.
    #[error(transparent)]
    Field(#[from] InvalidField),
    /// The `[vehicle.simulation]` settings are invalid.
    #[error("vehicle.simulation")]
    Simulation(#[source] ForwardError),
    /// A terrain parameter is invalid, at this line of the TOML file.
    #[error("line {line}")]
    TerrainAt {
        /// 1-based line of the offending value.
        line: usize,
        /// The terrain's error.
        #[source]
        source: TerrainBuildError,
    },
    /// The terrain could not be built.
    #[error(transparent)]
    Terrain(TerrainBuildError),
    /// The `[vehicle.actuation]` settings are invalid.
    #[error("vehicle.actuation")]
    Actuation(#[source] ActuatorError),
    /// The vehicle (preset or file) could not be read or is invalid.
    #[error("vehicle")]
    Vehicle(#[source] VehicleError),
    /// A vehicle file named by the scenario could not be read or is invalid.
    #[error(transparent)]
    VehicleFile(VehicleError),
    /// A `[solver]` setting is invalid.
    #[error("solver.{field}: {reason}")]
    SolverOption {
        /// The option.
        field: &'static str,
        /// What a valid value is.
        reason: &'static str,
    },
    /// The planner could not be set up for another reason.
    #[error(transparent)]
    Plan(PlanError),
}

impl From<PlanError> for ScenarioProblem {
    fn from(e: PlanError) -> Self {
        match e {
            PlanError::Terrain(e) => Self::Terrain(e),
            PlanError::Actuation(e) => Self::Actuation(e),
            PlanError::Vehicle(e) => Self::Vehicle(e),
            PlanError::Inverse(InverseError::InvalidOption { field, reason }) => {
                Self::SolverOption { field, reason }
            }
            e => Self::Plan(e),
        }
    }
}

/// Why the rover cannot stand at the start or the goal ([`CliError::OffMap`]'s cause).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum OffMapError {
    /// The pose is outside the terrain's domain.
    #[error(
        "({x:.3}, {y:.3}) m (world frame) is outside the terrain, which covers {domain}; move it or extend the map"
    )]
    Outside {
        /// World x, m.
        x: f64,
        /// World y, m.
        y: f64,
        /// The terrain's domain.
        domain: Domain,
    },
    /// A wheel of the rover standing there is off the terrain. The terrain's error is part of
    /// the sentence (printed inside it), not a separate cause.
    #[error(
        "with the rover at ({x:.3}, {y:.3}) m, yaw {yaw:.3} rad (world frame), wheel {wheel} is off the terrain ({terrain}); move it inward or extend the map"
    )]
    Wheel {
        /// World x, m.
        x: f64,
        /// World y, m.
        y: f64,
        /// Heading, rad.
        yaw: f64,
        /// The wheel.
        wheel: &'static str,
        /// The terrain's error at that wheel.
        terrain: TerrainError,
    },
}

/// Why a plan that ran is reported as failed ([`CliError::NotConverged`]'s cause; the outputs
/// are written for the best iterate).
#[derive(Debug, thiserror::Error)]
pub enum PlanFailure {
    /// The solve did not converge, or met the tolerances with an integration error above them
    /// (`reject_integration_error`). The generator's error is the message (it has no cause of
    /// its own); `written` says which trajectory was written when the best iterate is a
    /// flat-ground motion.
    #[error("{error}{}", written.as_ref().map_or(String::new(), BestTrajectory::note))]
    Solve {
        /// The generator's error (`NotConverged` or `IntegrationError`).
        error: InverseError,
        /// For a failed flat solve: whether its best controls could be driven on the terrain.
        written: Option<BestTrajectory>,
    },
    /// `reject_hazards` is set and the hazards of the plan cannot be evaluated. The hazard
    /// error is part of the sentence, not a separate cause.
    #[error(
        "the hazards of the plan cannot be evaluated ({}), and `reject_hazards` refuses a plan it cannot check",
        roughtraj::error_report(.0)
    )]
    HazardsUnknown(HazardError),
    /// `reject_hazards` refused a plan that violates the vehicle's hazard limits.
    #[error(transparent)]
    Hazards(Box<HazardRejection>),
}

/// The trajectory written for a failed flat solve's best iterate.
#[derive(Debug, Clone, PartialEq)]
pub enum BestTrajectory {
    /// Its best controls driven on the terrain.
    Driven,
    /// The flat-ground motion: the controls could not be driven on the terrain.
    FlatGround(ForwardError),
}

impl BestTrajectory {
    /// The sentence appended to the failure's message.
    fn note(&self) -> String {
        match self {
            Self::Driven => {
                "; the trajectory written is its best controls driven on the terrain".to_string()
            }
            Self::FlatGround(e) => format!(
                "; its best controls cannot be driven on the terrain ({}), so the trajectory written is the flat-ground motion: z, roll, pitch 0 and the joint and contact columns empty",
                roughtraj::error_report(e)
            ),
        }
    }
}

impl CliError {
    /// The process exit code for this error (see `roughtraj --help`).
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::NotConverged { .. } => EXIT_NOT_CONVERGED,
            CliError::SettleFailures { .. } => EXIT_SETTLE_FAILURES,
            _ => EXIT_INPUT,
        }
    }

    /// The message followed by its chain of sources, `: `-separated, each once: a source whose
    /// text the message already contains (an error that prints its own source) is not repeated.
    /// This is what the command prints after `error: `.
    pub fn report(&self) -> String {
        roughtraj::error_report(self)
    }

    /// An [`CliError::Output`] for `path`, caused by `source` (an error, or a message).
    pub(crate) fn output(
        path: &std::path::Path,
        source: impl Into<Box<dyn std::error::Error + Send + Sync>>,
    ) -> Self {
        CliError::Output {
            path: path.to_path_buf(),
            source: source.into(),
        }
    }
}
