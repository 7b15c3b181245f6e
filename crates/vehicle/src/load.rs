//! Reading vehicle files: TOML or JSON text, files, presets; errors with file, line and field.

use std::path::{Path, PathBuf};

use crate::build::VehicleModel;
use crate::error::{Issue, VehicleError};
use crate::spec::VehicleFile;

/// The two file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// TOML (`.toml`).
    Toml,
    /// JSON (`.json`).
    Json,
}

impl Format {
    /// The format of `path` from its extension (case-insensitive).
    ///
    /// # Errors
    /// [`VehicleError::UnknownFormat`] for any other extension.
    pub fn of(path: &Path) -> Result<Self, VehicleError> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("toml") => Ok(Self::Toml),
            Some("json") => Ok(Self::Json),
            _ => Err(VehicleError::UnknownFormat {
                path: path.to_path_buf(),
            }),
        }
    }
}

/// Largest vehicle file read, bytes (a vehicle description is a few kilobytes).
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// 1-based (line, column) of byte `offset` in `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before.get(line_start..).map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// The 1-based line where the dotted `field` (e.g. `suspension.wheels[2].centre_m`) is written
/// in a TOML document, or its closest written parent.
pub fn toml_line(text: &str, field: &str) -> Option<usize> {
    use toml::de::{DeTable, DeValue};
    let root = DeTable::parse(text).ok()?;
    let mut table: &DeTable<'_> = root.get_ref();
    let mut line = None;
    for segment in field.split('.') {
        let segment = segment.split(' ').next().unwrap_or(segment);
        let (name, indices) = match segment.find('[') {
            Some(i) => (&segment[..i], &segment[i..]),
            None => (segment, ""),
        };
        let Some((key, value)) = table.get_key_value(name) else {
            return line;
        };
        line = Some(line_column(text, key.span().start).0);
        let mut value: &DeValue<'_> = value.get_ref();
        for index in indices.split(']').filter(|s| !s.is_empty()) {
            let Ok(k) = index.trim_start_matches('[').parse::<usize>() else {
                return line;
            };
            match value {
                DeValue::Array(items) => match items.get(k) {
                    Some(item) => {
                        line = Some(line_column(text, item.span().start).0);
                        value = item.get_ref();
                    }
                    None => return line,
                },
                _ => return line,
            }
        }
        match value {
            DeValue::Table(t) => table = t,
            _ => return line,
        }
    }
    line
}

/// A parser message cut to 500 characters.
fn clip(message: &str) -> String {
    const MAX: usize = 500;
    if message.chars().count() <= MAX {
        message.trim_end().to_string()
    } else {
        let cut: String = message.chars().take(MAX).collect();
        format!("{cut}… (message cut)")
    }
}

impl VehicleFile {
    /// Parses `text` (`origin` names it in error messages).
    ///
    /// # Errors
    /// [`VehicleError::Parse`] with the line, column and the parser's message.
    pub fn parse(text: &str, format: Format, origin: &Path) -> Result<Self, VehicleError> {
        match format {
            Format::Toml => toml::from_str(text).map_err(|e| {
                let (line, column) = line_column(text, e.span().map_or(0, |s| s.start));
                VehicleError::Parse {
                    origin: origin.to_path_buf(),
                    line,
                    column,
                    message: clip(e.message()),
                }
            }),
            Format::Json => serde_json::from_str(text).map_err(|e| VehicleError::Parse {
                origin: origin.to_path_buf(),
                line: e.line(),
                column: e.column(),
                message: clip(&e.to_string()),
            }),
        }
    }

    /// Reads a `.toml` or `.json` file (at most [`MAX_FILE_BYTES`]).
    ///
    /// # Errors
    /// [`VehicleError::Io`], [`VehicleError::UnknownFormat`], [`VehicleError::Parse`].
    pub fn read(path: &Path) -> Result<(Self, String), VehicleError> {
        let format = Format::of(path)?;
        let text = read_bounded(path)?;
        Ok((Self::parse(&text, format, path)?, text))
    }
}

fn read_bounded(path: &Path) -> Result<String, VehicleError> {
    use std::io::Read;
    let io = |e: std::io::Error| VehicleError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let mut text = String::new();
    file.take(MAX_FILE_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(io)?;
    if text.len() as u64 > MAX_FILE_BYTES {
        return Err(VehicleError::Io {
            path: path.to_path_buf(),
            message: format!(
                "larger than {MAX_FILE_BYTES} bytes; a vehicle description is a few kilobytes"
            ),
        });
    }
    Ok(text)
}

/// Each issue with the line of its field (TOML only).
pub fn locate(text: &str, format: Format, issues: &[Issue]) -> Vec<(Option<usize>, Issue)> {
    issues
        .iter()
        .map(|i| {
            let line = match format {
                Format::Toml => toml_line(text, &i.field),
                Format::Json => None,
            };
            (line, i.clone())
        })
        .collect()
}

fn invalid(origin: &Path, text: &str, format: Format, issues: &[Issue]) -> VehicleError {
    let mut located = locate(text, format, issues).into_iter();
    match located.next() {
        Some((line, issue)) => VehicleError::Invalid {
            origin: origin.to_path_buf(),
            line,
            issue,
            more: issues.len().saturating_sub(1),
        },
        None => VehicleError::Invalid {
            origin: origin.to_path_buf(),
            line: None,
            issue: Issue::new("", "invalid"),
            more: 0,
        },
    }
}

/// Parses and builds a vehicle from text.
///
/// # Errors
/// [`VehicleError::Parse`] or [`VehicleError::Invalid`] (the first problem, with its line).
pub fn from_text(text: &str, format: Format, origin: &Path) -> Result<VehicleModel, VehicleError> {
    let file = VehicleFile::parse(text, format, origin)?;
    file.build()
        .map_err(|issues| invalid(origin, text, format, &issues))
}

/// Reads and builds a vehicle file.
///
/// # Errors
/// As [`VehicleFile::read`] and [`from_text`].
pub fn from_path(path: &Path) -> Result<VehicleModel, VehicleError> {
    let format = Format::of(path)?;
    let text = read_bounded(path)?;
    from_text(&text, format, path)
}

/// Builds a shipped preset.
///
/// # Errors
/// [`VehicleError::UnknownPreset`].
pub fn preset(name: &str) -> Result<VehicleModel, VehicleError> {
    let text = crate::presets::text(name).ok_or_else(|| VehicleError::UnknownPreset {
        name: name.to_string(),
    })?;
    from_text(text, Format::Toml, &preset_origin(name))
}

/// How a preset is named in error messages.
pub fn preset_origin(name: &str) -> PathBuf {
    PathBuf::from(format!("vehicles/{name}.toml"))
}
