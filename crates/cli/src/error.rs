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
        let mut message = self.to_string();
        let mut next = std::error::Error::source(self);
        while let Some(source) = next {
            let text = source.to_string();
            if !message.contains(&text) {
                message.push_str(": ");
                message.push_str(&text);
            }
            next = source.source();
        }
        message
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
