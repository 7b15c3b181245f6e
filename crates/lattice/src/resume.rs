//! Resumable runs: the jobs split into `chunks` shards, each shard's results written to a
//! directory as soon as it is solved, the shard files already there reused on a restart, and
//! everything merged at the end into the same result as an uninterrupted run ([`crate::merge`]).
//!
//! A shard file found in the directory is reused only if it is a shard of this spec and of this
//! split; anything else is an error naming the file (never silently replaced). Files are written
//! to a temporary name and renamed, so an interrupted write leaves no half file behind.

use std::path::{Path, PathBuf};

use crate::{LatticeError, LatticeProblem, Progress, RunOutput, SHARD_FORMAT, Shard, ShardFile};

/// What a resumable run did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ResumeReport {
    /// Shards of the run.
    pub chunks: usize,
    /// Shard files found in the directory and reused.
    pub reused: usize,
    /// Shards solved (and written) by this call.
    pub solved: usize,
}

/// The file of shard `index` of `count` in `dir`.
pub fn shard_path(dir: &Path, index: usize, count: usize) -> PathBuf {
    dir.join(format!("shard-{index:04}-of-{count:04}.json"))
}

fn io_error(path: &Path, e: impl std::fmt::Display) -> LatticeError {
    LatticeError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Reads `path` as shard `index` of `count` of `problem`'s run.
fn reuse(
    problem: &LatticeProblem,
    path: &Path,
    index: usize,
    count: usize,
) -> Result<ShardFile, LatticeError> {
    let text = std::fs::read_to_string(path).map_err(|e| io_error(path, e))?;
    let bad = |why: String| LatticeError::Shard {
        message: format!(
            "{}: {why}; delete it to solve that shard again, or resume in another directory",
            path.display()
        ),
    };
    let file: ShardFile =
        serde_json::from_str(&text).map_err(|e| bad(format!("not a shard file ({e})")))?;
    if file.format != SHARD_FORMAT || file.version != 1 {
        return Err(bad(format!("not a version-1 {SHARD_FORMAT} file")));
    }
    if file.shard != (Shard { index, count }) {
        return Err(bad(format!(
            "holds shard {}/{}, not {index}/{count}",
            file.shard.index, file.shard.count
        )));
    }
    let value = |s: &crate::LatticeSpec| serde_json::to_value(s).map_err(|e| bad(e.to_string()));
    if value(&file.spec)? != value(problem.spec())? {
        return Err(bad("was made from a different spec".to_string()));
    }
    Ok(file)
}

/// Solves shard `index` of `count` of `problem` (for a terrain set, on the given flat lattice).
fn solve(
    problem: &LatticeProblem,
    lattice: Option<&crate::Lattice>,
    shard: Shard,
    progress: &dyn Progress,
) -> Result<ShardFile, LatticeError> {
    let jobs = lattice.map_or(problem.flat_jobs().len(), |l| problem.terrain_jobs(l).len());
    let name = format!("shard {}/{}", shard.index, shard.count);
    progress.stage(&name, shard.select(jobs).len());
    let (flat, terrain) = match lattice {
        None => (problem.solve_flat(shard, progress), Vec::new()),
        Some(l) => (Vec::new(), problem.solve_terrain(l, shard, progress)?),
    };
    Ok(ShardFile {
        format: SHARD_FORMAT.to_string(),
        version: 1,
        spec: problem.spec().clone(),
        shard,
        jobs,
        flat,
        terrain,
    })
}

/// Runs `problem` in `chunks` shards kept in `dir` (created if missing): shards whose file is
/// already there are reused, the others solved and written; then all are merged. The result
/// is the same, bit for bit, as [`crate::run`] over the whole problem.
///
/// # Errors
/// [`LatticeError::Shard`] for `chunks` = 0 or a file in `dir` that is not this run's shard,
/// [`LatticeError::Io`] when `dir` cannot be read or written, and every error of the run.
pub fn run_resumable(
    problem: &LatticeProblem,
    dir: &Path,
    chunks: usize,
    progress: &dyn Progress,
) -> Result<(RunOutput, ResumeReport), LatticeError> {
    if chunks == 0 {
        return Err(LatticeError::Shard {
            message: "a resumable run needs at least 1 chunk".to_string(),
        });
    }
    std::fs::create_dir_all(dir).map_err(|e| io_error(dir, e))?;
    let mut report = ResumeReport {
        chunks,
        reused: 0,
        solved: 0,
    };
    let mut files = Vec::with_capacity(chunks);
    let mut missing = Vec::new();
    for index in 0..chunks {
        let path = shard_path(dir, index, chunks);
        if path.exists() {
            files.push(reuse(problem, &path, index, chunks)?);
            report.reused += 1;
        } else {
            missing.push(index);
        }
    }
    if !missing.is_empty() {
        // A terrain set's 3D jobs are those of the flat lattice: build it once.
        let lattice = match problem.spec().terrain {
            Some(_) => {
                progress.stage("flat solves", problem.flat_jobs().len());
                let results = problem.solve_flat(Shard::ALL, progress);
                Some(problem.assemble(&results)?)
            }
            None => None,
        };
        for index in missing {
            let shard = Shard {
                index,
                count: chunks,
            };
            let file = solve(problem, lattice.as_ref(), shard, progress)?;
            let path = shard_path(dir, index, chunks);
            let tmp = path.with_extension("json.partial");
            let text = serde_json::to_string(&file).map_err(|e| LatticeError::Output {
                message: e.to_string(),
            })?;
            std::fs::write(&tmp, text).map_err(|e| io_error(&tmp, e))?;
            std::fs::rename(&tmp, &path).map_err(|e| io_error(&path, e))?;
            files.push(file);
            report.solved += 1;
        }
    }
    let output = crate::merge(problem, &files, progress)?;
    Ok((output, report))
}
