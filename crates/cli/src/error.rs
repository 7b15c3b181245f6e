//! The command's errors and their exit codes.

use std::path::PathBuf;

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
    /// The scenario parsed but describes an invalid problem (a parameter out of range, a
    /// non-finite value, a grid file that cannot be read).
    #[error("{path}: {message}")]
    InvalidScenario {
        /// The scenario file.
        path: PathBuf,
        /// What is wrong, with the field.
        message: String,
    },
    /// A terrain file could not be read, parsed or built.
    #[error("{path}: {message}")]
    Terrain {
        /// The terrain file.
        path: PathBuf,
        /// What is wrong (line, field).
        message: String,
    },
    /// The start or goal lies off the map.
    #[error("{path}: `{field}` is off the map: {message}")]
    OffMap {
        /// The scenario file.
        path: PathBuf,
        /// `start` or `goal`.
        field: &'static str,
        /// Where, and the terrain's domain.
        message: String,
    },
    /// The solve failed for a reason other than non-convergence (e.g. the motion left the map).
    #[error("{path}: {message}")]
    PlanFailed {
        /// The scenario file.
        path: PathBuf,
        /// The generator's message.
        message: String,
    },
    /// The plan did not converge; outputs were written for the best iterate.
    #[error("{path}: {message}")]
    NotConverged {
        /// The scenario file.
        path: PathBuf,
        /// The generator's message, with the best iterate's terminal error.
        message: String,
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
    #[error("cannot write {path}: {message}")]
    Output {
        /// The output file.
        path: PathBuf,
        /// The OS or encoder's message.
        message: String,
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

impl CliError {
    /// The process exit code for this error (see `roughtraj --help`).
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::NotConverged { .. } => EXIT_NOT_CONVERGED,
            CliError::SettleFailures { .. } => EXIT_SETTLE_FAILURES,
            _ => EXIT_INPUT,
        }
    }

    /// An [`CliError::Output`] for `path`.
    pub(crate) fn output(path: &std::path::Path, message: impl std::fmt::Display) -> Self {
        CliError::Output {
            path: path.to_path_buf(),
            message: message.to_string(),
        }
    }
}
