//! The crate's error type.

use std::path::PathBuf;

/// One problem found in a vehicle description: the field (dotted path, e.g.
/// `suspension.rocker_limit_rad`) and what is wrong with it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{field}`: {message}")]
pub struct Issue {
    /// The field, as a dotted path into the file.
    pub field: String,
    /// What is wrong and how to fix it.
    pub message: String,
}

impl Issue {
    pub(crate) fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
        }
    }
}

/// Why a vehicle could not be read or built.
#[derive(Debug, Clone, thiserror::Error)]
pub enum VehicleError {
    /// The file could not be read.
    #[error("cannot read vehicle file {}: {message}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        message: String,
    },
    /// The extension is neither `.toml` nor `.json`.
    #[error("{}: unknown vehicle file format; use a .toml or .json file", path.display())]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
    /// The text is malformed, or a field is missing, unknown or of the wrong type.
    #[error("{}:{line}:{column}: {message}", origin.display())]
    Parse {
        /// The file (or `<preset NAME>`).
        origin: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The parser's message (it names the field).
        message: String,
    },
    /// A value is invalid (the first of the problems `roughtraj vehicle check` lists).
    #[error("{}:{}{issue}{}", origin.display(), line.map(|l| format!("{l}: ")).unwrap_or_else(|| " ".to_string()), more_hint(*more))]
    Invalid {
        /// The file (or `<preset NAME>`).
        origin: PathBuf,
        /// 1-based line of the field, when it could be located.
        line: Option<usize>,
        /// The field and the problem.
        issue: Issue,
        /// How many further problems were found.
        more: usize,
    },
    /// No preset has this name.
    #[error("unknown vehicle preset `{name}`; the presets are: {}", crate::presets::names().join(", "))]
    UnknownPreset {
        /// The name asked for.
        name: String,
    },
}

fn more_hint(more: usize) -> String {
    match more {
        0 => String::new(),
        n => format!(" (and {n} more problem(s): run `roughtraj vehicle check FILE` to list them)"),
    }
}
