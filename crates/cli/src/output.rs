//! Safe outputs: every file is written to a temporary file in its own directory and renamed over
//! the destination only once complete ([`PendingFile`]), no output may overwrite an input
//! ([`Inputs::check_output`]), and writes to stdout / stderr never panic ([`print()`], [`warn`]).

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::CliError;

/// The name used for standard output in messages.
pub const STDOUT: &str = "<stdout>";

/// Writes `text` to standard output; a closed or full stdout is an [`CliError::Output`], never
/// a panic.
pub fn print(text: &str) -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(|e| CliError::output(Path::new(STDOUT), e))
}

/// Writes one line to standard error, ignoring failures (there is nowhere left to report them).
pub fn warn(line: &str) {
    let mut err = std::io::stderr().lock();
    let _ = writeln!(err, "{line}");
}

/// Identity of an existing file: its canonical path and, on Unix, its device and inode (so a
/// hard link or a second name of the same file is recognised).
#[derive(Debug, Clone, PartialEq, Eq)]
struct FileId {
    canonical: PathBuf,
    #[cfg(unix)]
    dev_ino: (u64, u64),
}

impl FileId {
    fn of(path: &Path) -> Option<Self> {
        let canonical = path.canonicalize().ok()?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::MetadataExt;
            let meta = std::fs::metadata(&canonical).ok()?;
            Some(FileId {
                canonical,
                dev_ino: (meta.dev(), meta.ino()),
            })
        }
        #[cfg(not(unix))]
        Some(FileId { canonical })
    }

    fn same(&self, other: &FileId) -> bool {
        #[cfg(unix)]
        {
            self.dev_ino == other.dev_ino
        }
        #[cfg(not(unix))]
        {
            self.canonical == other.canonical
        }
    }
}

/// The input files of a command, to refuse outputs that would overwrite one of them.
#[derive(Debug, Default)]
pub struct Inputs {
    files: Vec<(PathBuf, FileId)>,
}

impl Inputs {
    /// Records `path` as an input (a path that does not exist is ignored: reading it fails
    /// with its own message).
    pub fn add(&mut self, path: &Path) {
        if let Some(id) = FileId::of(path) {
            self.files.push((path.to_path_buf(), id));
        }
    }

    /// Err([`CliError::OutputIsInput`]) if writing `output` would replace an input file.
    pub fn check_output(&self, output: &Path) -> Result<(), CliError> {
        let Some(id) = FileId::of(output) else {
            return Ok(());
        };
        match self.files.iter().find(|(_, input)| input.same(&id)) {
            Some((input, _)) => Err(CliError::OutputIsInput {
                output: output.to_path_buf(),
                input: input.clone(),
            }),
            None => Ok(()),
        }
    }
}

/// Err([`CliError::DuplicateOutput`]) when two outputs name the same file.
pub fn check_distinct(a: &Path, b: &Path) -> Result<(), CliError> {
    let same = match (FileId::of(a), FileId::of(b)) {
        (Some(x), Some(y)) => x.same(&y),
        _ => absolute(a) == absolute(b),
    };
    if same {
        return Err(CliError::DuplicateOutput {
            path: a.to_path_buf(),
        });
    }
    Ok(())
}

fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}

/// An output being written: a temporary file next to the destination (same directory, same
/// extension, so encoders that look at the name still work), renamed over the destination by
/// [`PendingFile::commit`]. Dropped without a commit, the temporary file is deleted and the
/// destination is untouched.
#[derive(Debug)]
pub struct PendingFile {
    destination: PathBuf,
    temp: tempfile::NamedTempFile,
}

impl PendingFile {
    /// Creates the temporary file for `destination`.
    pub fn create(destination: &Path) -> Result<Self, CliError> {
        let dir = match destination.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let suffix = destination
            .extension()
            .map(|e| format!(".{}", e.to_string_lossy()))
            .unwrap_or_default();
        let mut builder = tempfile::Builder::new();
        builder.prefix(".roughtraj-partial-").suffix(&suffix);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            // As File::create would: 0666 less the umask.
            builder.permissions(std::fs::Permissions::from_mode(0o666));
        }
        let temp = builder
            .tempfile_in(dir)
            .map_err(|e| CliError::output(destination, e))?;
        Ok(Self {
            destination: destination.to_path_buf(),
            temp,
        })
    }

    /// The temporary file's path (for encoders that open the file themselves).
    pub fn temp_path(&self) -> &Path {
        self.temp.path()
    }

    /// The open temporary file.
    pub fn file(&mut self) -> &mut File {
        self.temp.as_file_mut()
    }

    /// The final path.
    pub fn destination(&self) -> &Path {
        &self.destination
    }

    /// Flushes the file to disk and renames it over the destination.
    pub fn commit(self) -> Result<(), CliError> {
        let destination = self.destination;
        self.temp
            .as_file()
            .sync_all()
            .map_err(|e| CliError::output(&destination, e))?;
        self.temp
            .persist(&destination)
            .map_err(|e| CliError::output(&destination, e.error))?;
        Ok(())
    }
}

/// Commits every pending file, in order (each is complete; only the renames remain).
pub fn commit_all(files: Vec<PendingFile>) -> Result<(), CliError> {
    for f in files {
        f.commit()?;
    }
    Ok(())
}
