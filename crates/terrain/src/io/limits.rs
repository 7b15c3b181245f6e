//! [`ReadLimits`]: bounds on what a reader accepts, so a hostile or mistaken input (a symlink to
//! `/dev/zero`, a decompression bomb, a header promising 10¹⁰ cells) fails fast with a message
//! instead of exhausting memory.

use std::fs::File;
use std::io::{self, Read};
use std::path::Path;

/// Default largest input file, bytes (256 MiB).
pub const DEFAULT_MAX_BYTES: u64 = 256 << 20;
/// Default largest grid, nodes (50 million: 400 MB of f64 heights).
pub const DEFAULT_MAX_CELLS: usize = 50_000_000;

/// Bounds applied while reading files. The defaults suit a workstation; raise them for larger
/// maps (the `roughtraj` command's `--max-input-mb` and `--max-grid-cells`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadLimits {
    /// Largest number of bytes read from one file (text documents, ESRI grids, raw GeoTIFF).
    pub max_bytes: u64,
    /// Largest grid, in nodes (ncols·nrows), checked from the header before any height is read
    /// or decoded.
    pub max_cells: usize,
}

impl Default for ReadLimits {
    fn default() -> Self {
        Self {
            max_bytes: DEFAULT_MAX_BYTES,
            max_cells: DEFAULT_MAX_CELLS,
        }
    }
}

/// The error payload of a read that hit [`ReadLimits::max_bytes`] (inside an
/// [`io::Error`] of kind [`io::ErrorKind::FileTooLarge`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error(
    "the input is larger than the limit of {} (raise ReadLimits::max_bytes, the command's --max-input-mb, if the file is right)",
    format_bytes(*limit)
)]
pub struct InputTooLarge {
    /// The limit, bytes.
    pub limit: u64,
}

/// `12 MiB`, `3.5 GiB`, `512 bytes`.
pub fn format_bytes(bytes: u64) -> String {
    const MIB: f64 = 1024.0 * 1024.0;
    let b = bytes as f64;
    if bytes < 1 << 20 {
        format!("{bytes} bytes")
    } else if bytes < 1 << 30 {
        format!("{:.0} MiB", b / MIB)
    } else {
        format!("{:.1} GiB", b / (MIB * 1024.0))
    }
}

/// A reader that fails with [`InputTooLarge`] once more than `limit` bytes have been read.
#[derive(Debug)]
pub struct BoundedReader<R> {
    inner: R,
    remaining: u64,
    limit: u64,
}

impl<R: Read> BoundedReader<R> {
    /// Wraps `inner`, allowing at most `limit` bytes.
    pub fn new(inner: R, limit: u64) -> Self {
        Self {
            inner,
            remaining: limit,
            limit,
        }
    }
}

impl<R: Read> Read for BoundedReader<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        if buf.is_empty() {
            return Ok(0);
        }
        // Allow one byte past the limit to tell "exactly the limit" from "more".
        let allowed = usize::try_from(self.remaining.saturating_add(1)).unwrap_or(usize::MAX);
        let len = buf.len().min(allowed);
        let n = self.inner.read(&mut buf[..len])?;
        let n64 = n as u64;
        if n64 > self.remaining {
            return Err(too_large(self.limit));
        }
        self.remaining -= n64;
        Ok(n)
    }
}

/// The [`io::Error`] for a file past `limit`.
pub fn too_large(limit: u64) -> io::Error {
    io::Error::new(io::ErrorKind::FileTooLarge, InputTooLarge { limit })
}

/// Opens `path` for a bounded read: refuses a regular file larger than `limit` at once (from
/// its size), and bounds the read of anything else (a pipe, a device) as it goes.
pub fn open_bounded(path: &Path, limit: u64) -> io::Result<BoundedReader<File>> {
    let file = File::open(path)?;
    let meta = file.metadata()?;
    if meta.is_dir() {
        return Err(io::Error::new(
            io::ErrorKind::IsADirectory,
            "is a directory, not a file",
        ));
    }
    if meta.is_file() && meta.len() > limit {
        return Err(too_large(limit));
    }
    Ok(BoundedReader::new(file, limit))
}

/// Reads all of `path` as UTF-8 text, at most `limit` bytes (see [`open_bounded`]).
pub fn read_to_string_bounded(path: &Path, limit: u64) -> io::Result<String> {
    let mut reader = open_bounded(path, limit)?;
    let mut text = String::new();
    reader.read_to_string(&mut text)?;
    Ok(text)
}

/// Reads all of `path` as bytes, at most `limit` bytes (see [`open_bounded`]).
pub fn read_bounded(path: &Path, limit: u64) -> io::Result<Vec<u8>> {
    let mut reader = open_bounded(path, limit)?;
    let mut bytes = Vec::new();
    reader.read_to_end(&mut bytes)?;
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reader_at_the_limit_passes_and_one_byte_more_fails() {
        let data = vec![7u8; 1000];
        let mut ok = Vec::new();
        BoundedReader::new(&data[..], 1000)
            .read_to_end(&mut ok)
            .unwrap();
        assert_eq!(ok.len(), 1000);
        let mut out = Vec::new();
        let err = BoundedReader::new(&data[..], 999)
            .read_to_end(&mut out)
            .err()
            .map(|e| e.kind());
        assert_eq!(err, Some(io::ErrorKind::FileTooLarge));
    }

    #[test]
    fn an_endless_device_fails_fast() {
        // /dev/zero never ends: the read must stop at the limit.
        let path = Path::new("/dev/zero");
        if path.exists() {
            let err = read_bounded(path, 1 << 20).err().map(|e| e.kind());
            assert_eq!(err, Some(io::ErrorKind::FileTooLarge));
        }
    }

    #[test]
    fn byte_counts_read_as_people_write_them() {
        assert_eq!(format_bytes(512), "512 bytes");
        assert_eq!(format_bytes(256 << 20), "256 MiB");
        assert_eq!(format_bytes(3 << 30), "3.0 GiB");
    }
}
