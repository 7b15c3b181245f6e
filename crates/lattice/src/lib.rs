//! roughtraj-lattice: motion primitives and state lattices that planners load directly —
//! Nav2 Smac State Lattice JSON and SBPL `.mprim` on flat ground, and terrain-aware primitive
//! sets (3D cost terms, feasibility, terminal posture per start cell) on a real map.
//!
//! # What a lattice is here
//! A grid of cell size `res` and a set of N headings θ_k (uniform, or Nav2's atan2 of the
//! cells on a square's perimeter; symmetric under a half turn). A primitive joins the start
//! state (0, 0, θ_s) to an end state (dx·res, dy·res, θ_e) on the grid, driven by roughtraj's
//! controls ω(t) = ω0 + a t + b t² + c t³, v(t) = v0 + d t over t_f, found by inverting the
//! vehicle's forward model (roughtraj-inverse): on flat ground through its actuation (lags,
//! slip) with RK4 steps of at most a quarter cell; on terrain through the full 3D model.
//!
//! # How a flat lattice is built
//! 1. Every heading is assigned a representative under the grid's symmetries (the dihedral
//!    group of the square: quarter turns, and reflections when the yaw rates at both ends are
//!    zero, since a reflection negates ω); only representatives are solved (16 uniform
//!    headings: 3 of them).
//! 2. Each representative's candidate end states (every cell of a radius band with a bearing
//!    and heading-change limit, or an explicit list) are solved in parallel (rayon; a fresh
//!    generator per solve, so results do not depend on the thread count; a run can be split
//!    into shards, [`Shard`], whose results merge into the same file).
//! 3. Every converged solve is re-simulated and kept if it meets the tolerances, the vehicle's
//!    limits (steering angle of each steered wheel for the achieved (v, ω), yaw rate) and the
//!    minimum length, and if it does not pass through the end state of a shorter kept
//!    primitive (a planner chains those).
//! 4. Every other heading's primitives are the images of its representative's under the
//!    symmetry g: controls the same (rotations) or with ω negated (reflections), *re-simulated*
//!    from the heading's own start and checked: the motion must equal g applied to the
//!    representative's within [`MIRROR_TOLERANCE`], and end at the mapped end state within the
//!    tolerances.
//! 5. Poses are resampled every ≈ one cell of arc, the start left out, the last replaced by
//!    the exact end state (the simulated end is within the solver's tolerance of it).
//! 6. With `[motion] reverse = true`, every forward primitive gets its reverse counterpart:
//!    the same ω polynomial at the negated speeds drives the point reflection
//!    (x, y, ψ) ↦ (−x, −y, ψ) of its motion (ψ' = ω is unchanged, (x', y') = v (cos ψ, sin ψ)
//!    changes sign), so it ends on the cell (−dx, −dy) with the same heading. Each is
//!    re-simulated and checked against the reflection like the images of step 4
//!    ([`Direction`]; SBPL gets them as ordinary primitives with a cost multiplier, Nav2
//!    refuses them: its planner reverses forward primitives itself).
//!
//! # Resuming
//! [`resume::run_resumable`] splits a run into shards written to a directory as each is
//! solved; a restart reuses the shard files already there (`roughtraj lattice --resume DIR`).
//!
//! # Lookup tables
//! [`lut`] builds tables of solved flat goals over (x, y, yaw, v0, ω0) by warm-started
//! continuation and the mirror symmetry (`--format lut`), and seeds solves by interpolating
//! them ([`Lut::seed`]).
//!
//! Nav2's fields for a cubic-ω primitive (see docs/lattice.md): `trajectory_length` = ∫|v| dt;
//! `arc_length` = the part of it where |κ| = |ω/v| ≥ 1e-3 1/m; `straight_length` = the rest;
//! `trajectory_radius` = the tightest radius 1/max|κ| (0 when straight); `turning_radius` in
//! the metadata = the vehicle's smallest radius at its steering limit.
//!
//! # Example
//! ```
//! use roughtraj_lattice::{LatticeProblem, LatticeSpec, NoProgress, Shard, output};
//!
//! let spec = LatticeSpec::from_toml_str(
//!     r#"
//!     [grid]
//!     resolution_m = 0.25
//!     [headings]
//!     kind = "uniform"
//!     count = 8
//!     [ends]
//!     kind = "band"
//!     min_radius_m = 0.9
//!     max_radius_m = 1.3
//!     max_heading_change_rad = 0.8
//!     [motion]
//!     start_speed_m_s = 0.5
//!     "#,
//!     "doc.toml".as_ref(),
//! )?;
//! let problem = LatticeProblem::new(spec, ".".as_ref())?;
//! let results = problem.solve_flat(Shard::ALL, &NoProgress);
//! let lattice = problem.assemble(&results)?;
//! assert!(lattice.counts_per_heading().iter().all(|c| *c >= 1));
//! for p in &lattice.primitives {
//!     let last = p.poses.last().unwrap();
//!     assert_eq!(last[0], p.end_cell[0] as f64 * 0.25); // exactly on the grid
//! }
//! let nav2 = output::nav2_json(&lattice, "2026-01-01")?;
//! assert!(nav2.contains("\"number_of_trajectories\""));
//! # Ok::<(), roughtraj_lattice::LatticeError>(())
//! ```

mod headings;
mod lattice;
pub mod lut;
pub mod output;
mod primitive;
pub mod resume;
mod spec;
mod terrain;

use std::path::PathBuf;

pub use headings::{Assignment, GridSymmetry, HeadingSet, angle_diff, normalize_0_2pi};
pub use lattice::{
    FlatJob, FlatResult, Lattice, LatticeProblem, LatticeStats, Limits, MIRROR_TOLERANCE,
    SolveOutcome,
};
pub use lut::{Lut, LutAxis, LutSpec};
pub use primitive::{
    ControlRecord, Direction, Metrics, Primitive, STRAIGHT_CURVATURE, min_turning_radius, resample,
    steer_angle,
};
pub use spec::{
    CellRect, DEFAULT_REVERSE_COST_MULTIPLIER, EndsSpec, FilterSpec, GridSpec, HeadingSpec,
    LatticeSpec, LimitSpec, ListedStart, MotionSpec, RegionSpec,
};
pub use terrain::{TerrainJob, TerrainRow, TerrainSet, TerrainStatus};

/// Why a lattice could not be made.
#[derive(Debug, thiserror::Error)]
pub enum LatticeError {
    /// The spec file could not be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        message: String,
    },
    /// The spec is malformed or has a missing / unknown field.
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message (line, column, field).
        message: String,
    },
    /// A spec value is invalid.
    #[error("invalid `{field}`: {reason}")]
    Invalid {
        /// The field.
        field: &'static str,
        /// What is wrong and what would be valid.
        reason: String,
    },
    /// The terrain could not be built.
    #[error("terrain")]
    Terrain(#[source] roughtraj::terrain::TerrainBuildError),
    /// A heading ended up without primitives (planners need at least one per heading).
    #[error(
        "heading {heading} ({:.2}°) has no feasible primitive ({} solves, {} converged, {} feasible); widen the band, raise max_heading_change_rad or lower the speed",
        angle_rad.to_degrees(), stats.solved, stats.converged, stats.feasible
    )]
    EmptyHeading {
        /// The heading index.
        heading: usize,
        /// Its angle, rad.
        angle_rad: f64,
        /// Counts of the build.
        stats: LatticeStats,
    },
    /// A primitive obtained by a grid symmetry failed its re-simulation check.
    #[error("symmetry check failed for heading {heading}, end {end:?}: {message}")]
    SymmetryCheck {
        /// Start heading.
        heading: usize,
        /// End state (dx, dy, heading).
        end: [i64; 3],
        /// What failed.
        message: String,
    },
    /// SBPL needs the same number of primitives per heading.
    #[error(
        "SBPL needs the same number of primitives for every heading, got {counts:?}; set filters.max_per_heading to at most the smallest count"
    )]
    SbplCounts {
        /// Primitives per heading.
        counts: Vec<usize>,
    },
    /// A shard specification or a shard file is wrong.
    #[error("shards: {message}")]
    Shard {
        /// What is wrong.
        message: String,
    },
    /// A lookup table's mirrored node, solved too, differs from the mirror image of its
    /// canonical node (a symmetry failure of the flat model or solver).
    #[error(
        "lookup table symmetry check failed at node {cell} (x {:.3} m, y {:.3} m, yaw {:.3} rad, v0 {:.3} m/s, ω0 {:.3} rad/s): {message}",
        values[0], values[1], values[2], values[3], values[4]
    )]
    LutSymmetry {
        /// The node's index.
        cell: usize,
        /// Its values `[x, y, yaw, v0, ω0]`.
        values: [f64; 5],
        /// What differs.
        message: String,
    },
    /// An output could not be encoded.
    #[error("cannot encode the output: {message}")]
    Output {
        /// The encoder's message.
        message: String,
    },
}

impl LatticeError {
    pub(crate) fn invalid(field: &'static str, reason: String) -> Self {
        LatticeError::Invalid { field, reason }
    }
}

/// Part `index` of `count` of a run: job k belongs to shard k mod count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    /// This shard, 0-based.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// The whole run.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parses `i/n` (0 ≤ i < n).
    pub fn parse(text: &str) -> Result<Self, LatticeError> {
        let bad = || LatticeError::Shard {
            message: format!("`{text}`: write the shard as i/n with 0 ≤ i < n, e.g. 0/4"),
        };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }

    /// The job indices below `jobs` of this shard.
    pub fn select(self, jobs: usize) -> Vec<usize> {
        (0..jobs).filter(|k| k % self.count == self.index).collect()
    }
}

/// Progress reports of a long run (a progress bar); every method defaults to nothing.
pub trait Progress: Sync {
    /// A stage begins with `total` jobs.
    fn stage(&self, _name: &str, _total: usize) {}
    /// One job finished.
    fn tick(&self) {}
}

/// No progress reports.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProgress;

impl Progress for NoProgress {}

/// The partial results of one shard, written as JSON and merged by [`merge`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardFile {
    /// `roughtraj-lattice-shard`.
    pub format: String,
    /// Format version (1).
    pub version: u32,
    /// The spec of the run.
    pub spec: LatticeSpec,
    /// Which shard.
    pub shard: Shard,
    /// Jobs of the whole run in the sharded stage.
    pub jobs: usize,
    /// Flat-stage results (flat lattices).
    #[serde(default)]
    pub flat: Vec<FlatResult>,
    /// Terrain-stage rows (terrain sets).
    #[serde(default)]
    pub terrain: Vec<TerrainRow>,
}

pub(crate) const SHARD_FORMAT: &str = "roughtraj-lattice-shard";

/// The result of a run: a flat lattice, a terrain set, or one shard's part.
#[derive(Debug, Clone, PartialEq)]
pub enum RunOutput {
    /// A flat lattice (no terrain in the spec).
    Flat(Lattice),
    /// A terrain set.
    Terrain(TerrainSet),
    /// One shard's partial results.
    Shard(Box<ShardFile>),
}

fn flat_lattice(
    problem: &LatticeProblem,
    progress: &dyn Progress,
) -> Result<Lattice, LatticeError> {
    progress.stage("flat solves", problem.flat_jobs().len());
    let results = problem.solve_flat(Shard::ALL, progress);
    problem.assemble(&results)
}

/// Runs `problem`, or its part `shard`. For a terrain set, every shard builds the whole flat
/// lattice (cheap) and solves its part of the 3D jobs.
pub fn run(
    problem: &LatticeProblem,
    shard: Shard,
    progress: &dyn Progress,
) -> Result<RunOutput, LatticeError> {
    let whole = shard == Shard::ALL;
    if problem.spec().terrain.is_none() {
        if whole {
            return flat_lattice(problem, progress).map(RunOutput::Flat);
        }
        let jobs = problem.flat_jobs().len();
        progress.stage("flat solves (shard)", shard.select(jobs).len());
        let flat = problem.solve_flat(shard, progress);
        return Ok(RunOutput::Shard(Box::new(ShardFile {
            format: SHARD_FORMAT.to_string(),
            version: 1,
            spec: problem.spec().clone(),
            shard,
            jobs,
            flat,
            terrain: Vec::new(),
        })));
    }
    let lattice = flat_lattice(problem, progress)?;
    let jobs = problem.terrain_jobs(&lattice).len();
    progress.stage("3D solves", shard.select(jobs).len());
    let rows = problem.solve_terrain(&lattice, shard, progress)?;
    if whole {
        return problem
            .assemble_terrain(lattice, rows)
            .map(RunOutput::Terrain);
    }
    Ok(RunOutput::Shard(Box::new(ShardFile {
        format: SHARD_FORMAT.to_string(),
        version: 1,
        spec: problem.spec().clone(),
        shard,
        jobs,
        flat: Vec::new(),
        terrain: rows,
    })))
}

/// Merges the shard files of one run of `problem` into the same result an unsharded run
/// gives (bit for bit: the flat stage is assembled from the merged solves, the terrain rows
/// are put back in job order).
pub fn merge(
    problem: &LatticeProblem,
    shards: &[ShardFile],
    progress: &dyn Progress,
) -> Result<RunOutput, LatticeError> {
    let Some(first) = shards.first() else {
        return Err(LatticeError::Shard {
            message: "no shard files to merge".to_string(),
        });
    };
    let spec_value = |s: &LatticeSpec| {
        serde_json::to_value(s).map_err(|e| LatticeError::Shard {
            message: e.to_string(),
        })
    };
    let ours = spec_value(problem.spec())?;
    let n = first.shard.count;
    let mut seen = vec![false; n];
    for s in shards {
        if s.format != SHARD_FORMAT || s.version != 1 {
            return Err(LatticeError::Shard {
                message: format!(
                    "not a version-1 {SHARD_FORMAT} file (format `{}`)",
                    s.format
                ),
            });
        }
        if spec_value(&s.spec)? != ours {
            return Err(LatticeError::Shard {
                message: format!(
                    "shard {}/{} was made from a different spec",
                    s.shard.index, s.shard.count
                ),
            });
        }
        if s.shard.count != n || s.shard.index >= n {
            return Err(LatticeError::Shard {
                message: format!(
                    "shard {}/{} does not belong to a run of {n} shards",
                    s.shard.index, s.shard.count
                ),
            });
        }
        if std::mem::replace(&mut seen[s.shard.index], true) {
            return Err(LatticeError::Shard {
                message: format!("shard {}/{n} is given twice", s.shard.index),
            });
        }
    }
    if let Some(missing) = seen.iter().position(|s| !s) {
        return Err(LatticeError::Shard {
            message: format!("shard {missing}/{n} is missing"),
        });
    }
    if problem.spec().terrain.is_none() {
        let results: Vec<FlatResult> = shards.iter().flat_map(|s| s.flat.iter().cloned()).collect();
        return problem.assemble(&results).map(RunOutput::Flat);
    }
    let lattice = flat_lattice(problem, progress)?;
    let rows: Vec<TerrainRow> = shards
        .iter()
        .flat_map(|s| s.terrain.iter().cloned())
        .collect();
    problem
        .assemble_terrain(lattice, rows)
        .map(RunOutput::Terrain)
}
