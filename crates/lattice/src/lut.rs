//! Lookup tables of solved goals, for initial guesses (`roughtraj lattice SPEC --format lut`).
//!
//! A [`Lut`] is a grid over goal postures relative to the start — x, y (m), yaw (rad) — and the
//! start's speed v0 (m/s) and yaw rate ω0 (rad/s), holding per node the solved *flat* controls:
//! the parameter vector `[ω₁ … ω_n, t_f]` of ω(t) = ω0 + ω₁ t + … + ω_n tⁿ over t_f (the speed
//! tied to v0 → v_f), the one [`Generator::solve_flat_from`] starts from, and the solve's status.
//!
//! # How a table is built ([`Lut::build`])
//! 1. The mirror y → −y maps a goal (x, y, ψ) with start yaw rate ω0 to (x, −y, −ψ) with −ω0, and
//!    its controls to the same ones with every ω coefficient negated (t_f kept). The y, yaw and
//!    ω0 axes are symmetric about 0, so nodes map to nodes; only the *canonical* half (the y ≥ 0
//!    side, ties on the mirror plane broken by yaw, then ω0) is solved.
//! 2. Warm-started continuation: a root node near "straight ahead" is solved from the
//!    closed-form guess; then, pass after pass, every unsolved canonical node with a converged
//!    neighbour (±1 node along any axis, through the mirror when the neighbour is in the other
//!    half) is solved from that neighbour's controls (up to [`SEED_ATTEMPTS`] neighbours, in
//!    axis order), falling back to the closed-form guess. The nodes of one pass are solved in
//!    parallel from the state before the pass, so the table does not depend on the thread
//!    count. When no unsolved node touches a converged one, the unsolved node nearest the root
//!    becomes a new root.
//! 3. Repair: a node that failed is retried from neighbours that converged after it.
//! 4. The other half is filled in by the mirror, and a sample of its nodes
//!    ([`LutSpec::symmetry_checks`]) is *solved too*: (a) the mirrored parameters must reach
//!    the node's goal without a Newton step, else the build fails
//!    ([`LatticeError::LutSymmetry`]: the model is not mirror-symmetric); (b) the node solved on
//!    its own, from the mirror image of the seed its canonical node was solved from, must land
//!    on the mirrored parameters to [`LUT_SYMMETRY_TOLERANCE`]; the checks that take another
//!    Newton path (the solver is symmetric only to round-off, e.g. in the yaw error's wrap,
//!    which can matter on hard goals) are counted in [`LutStats::symmetry_mismatches`].
//!
//! # How a table seeds a solve ([`Lut::seed`])
//! The query (goal x, y, wrapped yaw, start v0, ω0) is clamped to the axes; the parameters are
//! interpolated multilinearly over the corners of the grid cell holding it, using only the
//! converged corners (their weights renormalised); when no corner converged, the nearest
//! converged node (in node units) is the seed. [`Lut::solve_flat`] and [`Lut::generate`] pass
//! the seed to [`Generator::solve_flat_from`] / [`Generator::generate_from`].
//!
//! # Example
//! ```
//! use roughtraj_lattice::{LatticeProblem, LatticeSpec, NoProgress, lut::Lut};
//! use roughtraj::actuator::BodyVelocity;
//! use roughtraj::forward::StartState;
//! use roughtraj::inverse::Goal;
//! use roughtraj::suspension::PlanarPose;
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
//!     start_speed_m_s = 1.0
//!     [lut]
//!     x_m = { min = 2.0, max = 6.0, count = 5 }
//!     y_m = { min = -2.0, max = 2.0, count = 5 }
//!     yaw_rad = { min = -1.0, max = 1.0, count = 5 }
//!     "#,
//!     "doc.toml".as_ref(),
//! )?;
//! let problem = LatticeProblem::new(spec, ".".as_ref())?;
//! let table = Lut::build(&problem, &NoProgress)?;
//! assert_eq!(table.cells.len(), 125);
//! assert!(table.stats.symmetry_checked > 0);
//! // Round trip through the file format.
//! assert_eq!(Lut::from_json_str(&table.to_json()?, "t.json".as_ref())?, table);
//! // Seed a solve between the nodes.
//! let goal = Goal { x: 4.3, y: 0.7, yaw: 0.4, v: 1.0, omega: 0.0 };
//! let start = StartState::new(PlanarPose { x: 0.0, y: 0.0, yaw: 0.0 }, BodyVelocity::new(1.0, 0.0));
//! assert!(table.seed(&goal, start.velocity).is_some());
//! let mut generator = problem.flat_generator().clone();
//! let stage = table.solve_flat(&mut generator, &start, &goal).unwrap();
//! assert!(stage.converged());
//! # Ok::<(), roughtraj_lattice::LatticeError>(())
//! ```

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use roughtraj::VehicleSpec;
use roughtraj::actuator::{ActuationModel, BodyVelocity};
use roughtraj::forward::{Controls, StartState, wrap_angle};
use roughtraj::inverse::{Generator, GeneratorOptions, Goal, InverseError, Plan, StageSummary};
use roughtraj::suspension::{PlanarPose, Suspension};
use roughtraj::terrain::Terrain;

use crate::lattice::failure_reason;
use crate::spec::MotionSpec;
use crate::{LatticeError, LatticeProblem, Progress};

/// The `format` field of a table file.
pub const LUT_FORMAT: &str = "roughtraj-lut";

/// Largest |difference| of any parameter between a mirrored node's independent solve and the
/// mirror image of its canonical node's solution (rad/sᵏ⁺¹ or s) for the two to count as
/// equal. The flat models are symmetric to round-off, so the two solves take mirrored Newton
/// steps (measured: ≤ 1e-12 with the closed-form model, ≤ 2e-7 with the simulated one).
pub const LUT_SYMMETRY_TOLERANCE: f64 = 1e-6;

/// How many converged neighbours a node's solve tries as seeds before the closed-form guess.
pub const SEED_ATTEMPTS: usize = 3;

/// Largest number of nodes of a table.
pub const MAX_LUT_CELLS: usize = 2_000_000;

/// A uniform axis: `count` nodes from `min` to `max` (one node at `min` = `max` when count is 1).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LutAxis {
    /// First node.
    pub min: f64,
    /// Last node.
    pub max: f64,
    /// Number of nodes (≥ 1).
    pub count: usize,
}

impl LutAxis {
    /// One node at `v`.
    pub fn single(v: f64) -> Self {
        Self {
            min: v,
            max: v,
            count: 1,
        }
    }

    /// Whether min = −max (to 1e-9 relative), so the mirror maps node i to node count − 1 − i.
    pub fn is_symmetric(&self) -> bool {
        (self.min + self.max).abs() <= 1e-9 * self.max.abs().max(1.0)
    }

    fn lo(&self) -> f64 {
        if self.is_symmetric() {
            -self.max
        } else {
            self.min
        }
    }

    /// Node `i`'s value (on a symmetric axis node count − 1 − i is exactly its negative).
    pub fn value(&self, i: usize) -> f64 {
        if self.count <= 1 {
            return self.min;
        }
        if self.is_symmetric() && 2 * i < self.count - 1 {
            return -self.value(self.count - 1 - i);
        }
        let lo = self.lo();
        lo + (self.max - lo) * (i as f64 / (self.count - 1) as f64)
    }

    /// The position of `v` in node units, clamped to [0, count − 1] (snapped to a node within
    /// 1e-9).
    fn position(&self, v: f64) -> f64 {
        if self.count <= 1 {
            return 0.0;
        }
        let n1 = (self.count - 1) as f64;
        let lo = self.lo();
        let s = ((v - lo) / (self.max - lo) * n1).clamp(0.0, n1);
        if (s - s.round()).abs() < 1e-9 {
            s.round()
        } else {
            s
        }
    }

    fn validate(&self, field: &'static str, symmetric: bool) -> Result<(), LatticeError> {
        let bad = |reason: String| Err(LatticeError::invalid(field, reason));
        if !(self.min.is_finite() && self.max.is_finite()) {
            return bad(format!(
                "min {} / max {}: must be finite",
                self.min, self.max
            ));
        }
        if self.count == 0 || self.count > 1001 {
            return bad(format!("count {}: must be in 1..=1001", self.count));
        }
        if self.count == 1 && self.min != self.max {
            return bad(format!(
                "count 1 needs min = max (got {} and {})",
                self.min, self.max
            ));
        }
        if self.count > 1 && self.max <= self.min {
            return bad(format!(
                "max {} must exceed min {} when count > 1",
                self.max, self.min
            ));
        }
        if symmetric && !self.is_symmetric() {
            return bad(format!(
                "min {} / max {}: must be symmetric about 0 (min = −max) so that the mirror y → −y, yaw → −yaw, ω0 → −ω0 maps nodes to nodes",
                self.min, self.max
            ));
        }
        Ok(())
    }
}

/// The `[lut]` section of a lattice spec: the axes of a lookup table of solved goals.
///
/// ```toml
/// [lut]
/// x_m = { min = -6.0, max = 8.0, count = 15 }          # goal x, m (behind the start too)
/// y_m = { min = -6.0, max = 6.0, count = 13 }          # goal y, m; symmetric about 0
/// yaw_rad = { min = -3.14159, max = 3.14159, count = 17 }  # goal yaw, rad; symmetric, in [−π, π]
/// start_speed_m_s = { min = 0.5, max = 1.5, count = 3 }   # default: motion.start_speed_m_s
/// start_yaw_rate_rad_s = { min = -0.5, max = 0.5, count = 3 }  # default: one node at 0
/// symmetry_checks = 16                                  # mirrored nodes solved too
/// ```
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LutSpec {
    /// Goal x relative to the start, m.
    pub x_m: LutAxis,
    /// Goal y relative to the start, m (symmetric about 0).
    pub y_m: LutAxis,
    /// Goal yaw relative to the start, rad (symmetric about 0, within [−π, π]).
    pub yaw_rad: LutAxis,
    /// Start speed v0, m/s (> 0); default one node at `motion.start_speed_m_s`.
    #[serde(default)]
    pub start_speed_m_s: Option<LutAxis>,
    /// Start yaw rate ω0, rad/s (symmetric about 0); default one node at
    /// `motion.start_yaw_rate_rad_s` (which must then be 0).
    #[serde(default)]
    pub start_yaw_rate_rad_s: Option<LutAxis>,
    /// How many mirrored nodes are solved too, to check the symmetry (default 16).
    #[serde(default = "default_symmetry_checks")]
    pub symmetry_checks: usize,
}

fn default_symmetry_checks() -> usize {
    16
}

impl LutSpec {
    /// The table's axes, the defaults resolved against `motion`.
    pub fn axes(&self, motion: &MotionSpec) -> LutAxes {
        LutAxes {
            x_m: self.x_m,
            y_m: self.y_m,
            yaw_rad: self.yaw_rad,
            start_speed_m_s: self
                .start_speed_m_s
                .unwrap_or(LutAxis::single(motion.start_speed_m_s)),
            start_yaw_rate_rad_s: self
                .start_yaw_rate_rad_s
                .unwrap_or(LutAxis::single(motion.start_yaw_rate_rad_s)),
        }
    }

    /// Checks the axes (with the defaults from `motion`) and the motion's end yaw rate.
    pub fn validate(&self, motion: &MotionSpec) -> Result<(), LatticeError> {
        if motion.reverse {
            return Err(LatticeError::invalid(
                "motion.reverse",
                "a lookup table holds forward goals only (its v0 axis is positive): drop \
                 `reverse` from a spec with a [lut] table"
                    .to_string(),
            ));
        }
        if motion.end_yaw_rate_rad_s != 0.0 {
            return Err(LatticeError::invalid(
                "motion.end_yaw_rate_rad_s",
                format!(
                    "{}: a lookup table needs 0 (the mirror symmetry negates ω_f)",
                    motion.end_yaw_rate_rad_s
                ),
            ));
        }
        let axes = self.axes(motion);
        axes.validate()?;
        if self.start_yaw_rate_rad_s.is_none() && motion.start_yaw_rate_rad_s != 0.0 {
            return Err(LatticeError::invalid(
                "lut.start_yaw_rate_rad_s",
                format!(
                    "absent, so the table's ω0 is motion.start_yaw_rate_rad_s = {}, which is not symmetric: give an axis symmetric about 0",
                    motion.start_yaw_rate_rad_s
                ),
            ));
        }
        Ok(())
    }
}

/// The five axes of a table; node k is `[ix, iy, iyaw, iv, iw]` with
/// k = ix + nx·(iy + ny·(iyaw + nyaw·(iv + nv·iw))) (x fastest).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LutAxes {
    /// Goal x, m.
    pub x_m: LutAxis,
    /// Goal y, m.
    pub y_m: LutAxis,
    /// Goal yaw, rad.
    pub yaw_rad: LutAxis,
    /// Start speed v0, m/s.
    pub start_speed_m_s: LutAxis,
    /// Start yaw rate ω0, rad/s.
    pub start_yaw_rate_rad_s: LutAxis,
}

/// A node's indices `[ix, iy, iyaw, iv, iw]`.
pub type Node = [usize; 5];

impl LutAxes {
    fn all(&self) -> [&LutAxis; 5] {
        [
            &self.x_m,
            &self.y_m,
            &self.yaw_rad,
            &self.start_speed_m_s,
            &self.start_yaw_rate_rad_s,
        ]
    }

    fn counts(&self) -> [usize; 5] {
        self.all().map(|a| a.count)
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.counts().iter().product()
    }

    /// Whether the table has no nodes (never, once validated).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Checks every axis.
    pub fn validate(&self) -> Result<(), LatticeError> {
        self.x_m.validate("lut.x_m", false)?;
        self.y_m.validate("lut.y_m", true)?;
        self.yaw_rad.validate("lut.yaw_rad", true)?;
        if self.yaw_rad.max > std::f64::consts::PI + 1e-9 {
            return Err(LatticeError::invalid(
                "lut.yaw_rad",
                format!(
                    "max {}: must be within [−π, π] (goal yaws are wrapped)",
                    self.yaw_rad.max
                ),
            ));
        }
        self.start_speed_m_s
            .validate("lut.start_speed_m_s", false)?;
        if self.start_speed_m_s.min <= 0.0 {
            return Err(LatticeError::invalid(
                "lut.start_speed_m_s",
                format!(
                    "min {}: must be a positive speed (reverse motion is not supported yet)",
                    self.start_speed_m_s.min
                ),
            ));
        }
        self.start_yaw_rate_rad_s
            .validate("lut.start_yaw_rate_rad_s", true)?;
        // Checked in u128 so that absurd counts cannot overflow.
        let cells: u128 = self.counts().iter().map(|c| *c as u128).product();
        if cells > MAX_LUT_CELLS as u128 {
            return Err(LatticeError::invalid(
                "lut",
                format!("{cells} nodes: at most {MAX_LUT_CELLS}; use fewer nodes per axis"),
            ));
        }
        Ok(())
    }

    /// The index of `node`.
    pub fn index(&self, node: Node) -> usize {
        let n = self.counts();
        node[0] + n[0] * (node[1] + n[1] * (node[2] + n[2] * (node[3] + n[3] * node[4])))
    }

    /// The node of index `k`.
    pub fn node(&self, k: usize) -> Node {
        let n = self.counts();
        let mut r = k;
        let mut out = [0; 5];
        for (o, c) in out.iter_mut().zip(n) {
            *o = r % c;
            r /= c;
        }
        out
    }

    /// The node's values `[x, y, yaw, v0, ω0]`.
    pub fn values(&self, node: Node) -> [f64; 5] {
        let a = self.all();
        std::array::from_fn(|i| a[i].value(node[i]))
    }

    /// The mirror image of `node` (y, yaw and ω0 reversed).
    pub fn mirror(&self, node: Node) -> Node {
        let n = self.counts();
        [
            node[0],
            n[1] - 1 - node[1],
            n[2] - 1 - node[2],
            node[3],
            n[4] - 1 - node[4],
        ]
    }

    /// Whether `node` is in the solved half: (iy, iyaw, iw) ≥ its mirror's, lexicographically.
    pub fn is_canonical(&self, node: Node) -> bool {
        let m = self.mirror(node);
        (node[1], node[2], node[4]) >= (m[1], m[2], m[4])
    }

    /// The neighbours (±1 along each axis) of `node`, in axis order, minus before plus.
    fn neighbours(&self, node: Node) -> impl Iterator<Item = Node> + '_ {
        let n = self.counts();
        (0..5).flat_map(move |axis| {
            let down = (node[axis] > 0).then(|| {
                let mut m = node;
                m[axis] -= 1;
                m
            });
            let up = (node[axis] + 1 < n[axis]).then(|| {
                let mut m = node;
                m[axis] += 1;
                m
            });
            down.into_iter().chain(up)
        })
    }
}

/// Whether a node's solve converged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CellStatus {
    /// Converged: the parameters reach the goal within the flat tolerances.
    Converged,
    /// Every seed failed (or the goal is invalid, e.g. at the start); no parameters.
    Failed,
}

/// Where a node's parameters come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CellSource {
    /// Solved from the closed-form guess (a root of the continuation, or the fallback).
    ClosedForm,
    /// Solved from the neighbour node `from`'s parameters.
    Neighbour,
    /// The mirror image of the canonical node `from`.
    Mirror,
}

/// One node of a table.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LutCell {
    /// Converged or not.
    pub status: CellStatus,
    /// Where the parameters come from.
    pub source: CellSource,
    /// The seed node (neighbour) or the canonical node (mirror); None for the closed form.
    pub from: Option<usize>,
    /// Newton iterations of the successful solve (0 for mirrored nodes).
    pub iterations: usize,
    /// The flat parameters `[ω₁ … ω_n, t_f]`; empty when failed.
    pub params: Vec<f64>,
    /// Why the solve failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

impl LutCell {
    /// Whether the node converged.
    pub fn converged(&self) -> bool {
        self.status == CellStatus::Converged
    }

    fn mirrored(&self, canonical: usize, omega_terms: usize) -> Self {
        let mut params = self.params.clone();
        for p in params.iter_mut().take(omega_terms) {
            *p = -*p;
        }
        Self {
            status: self.status,
            source: CellSource::Mirror,
            from: Some(canonical),
            iterations: 0,
            params,
            reason: self.reason.clone(),
        }
    }
}

/// Counts of a table build.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LutStats {
    /// Nodes of the table.
    pub cells: usize,
    /// Canonical nodes solved.
    pub solved: usize,
    /// Converged nodes (both halves).
    pub converged: usize,
    /// Canonical nodes that converged from a neighbour's parameters.
    pub from_neighbour: usize,
    /// Canonical nodes that converged from the closed-form guess.
    pub from_closed_form: usize,
    /// Nodes filled in by the mirror.
    pub mirrored: usize,
    /// Continuation roots (nodes started without a converged neighbour).
    pub roots: usize,
    /// Passes of the continuation (including repairs).
    pub passes: usize,
    /// Flat solves run (every attempt of every node, symmetry checks included).
    pub solves: usize,
    /// Mirrored nodes solved independently to check the symmetry.
    pub symmetry_checked: usize,
    /// Largest parameter difference between a checked node's own solve and the mirror image,
    /// over the checks that converged to it.
    pub max_symmetry_deviation: f64,
    /// Checked nodes whose own solve did not converge, or converged elsewhere (beyond
    /// [`LUT_SYMMETRY_TOLERANCE`]): the solver's round-off asymmetries (the wrap of yaw errors
    /// near ±π) can send a hard goal's Newton iterates on a different path.
    pub symmetry_mismatches: usize,
}

/// A lookup table of solved flat goals (the `--format lut` file, JSON).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lut {
    /// `roughtraj-lut`.
    pub format: String,
    /// Format version (1).
    pub version: u32,
    /// The vehicle's name.
    pub vehicle: String,
    /// The vehicle spec the table was built for.
    pub vehicle_spec: VehicleSpec,
    /// The generator settings it was built with (its flat model, tolerances, iterations).
    pub solver: GeneratorOptions,
    /// End speed v_f, m/s; None = each node's v0.
    pub end_speed_m_s: Option<f64>,
    /// End yaw rate ω_f, rad/s (0).
    pub end_yaw_rate_rad_s: f64,
    /// The axes.
    pub axes: LutAxes,
    /// Names of the parameters (`omega_1_rad_s2`, …, `t_f_s`).
    pub parameters: Vec<String>,
    /// The nodes, in index order (see [`LutAxes`]).
    pub cells: Vec<LutCell>,
    /// Counts of the build.
    pub stats: LutStats,
}

fn parameter_names(omega_degree: usize) -> Vec<String> {
    let mut names: Vec<String> = (1..=omega_degree)
        .map(|k| format!("omega_{k}_rad_s{}", k + 1))
        .collect();
    names.push("t_f_s".to_string());
    names
}

/// The root's target: straight ahead at half the largest x, the middle speed, ω0 = 0.
fn root_target(axes: &LutAxes) -> [f64; 5] {
    let x = axes.x_m.position(0.5 * axes.x_m.max.max(0.0));
    let a = axes.all();
    [
        x,
        a[1].position(0.0),
        a[2].position(0.0),
        0.5 * (a[3].count - 1) as f64,
        a[4].position(0.0),
    ]
}

fn node_distance2(node: Node, target: &[f64; 5]) -> f64 {
    node.iter()
        .zip(target)
        .map(|(i, t)| (*i as f64 - t).powi(2))
        .sum()
}

/// The build's context: axes, the motion's end speed, the generator.
struct Builder<'a, S: Suspension + Clone, A: ActuationModel> {
    axes: LutAxes,
    end_speed: Option<f64>,
    omega_terms: usize,
    generator: &'a Generator<S, A>,
}

impl<S: Suspension + Clone, A: ActuationModel> Builder<'_, S, A> {
    fn start_goal(&self, node: Node) -> (StartState, Goal) {
        let [x, y, yaw, v0, w0] = self.axes.values(node);
        let start = StartState::new(
            PlanarPose {
                x: 0.0,
                y: 0.0,
                yaw: 0.0,
            },
            BodyVelocity::new(v0, w0),
        );
        let goal = Goal {
            x,
            y,
            yaw,
            v: self.end_speed.unwrap_or(v0),
            omega: 0.0,
        };
        (start, goal)
    }

    /// The parameters of node `k` (either half), if converged.
    fn params_of(&self, cells: &[Option<LutCell>], k: usize) -> Option<Vec<f64>> {
        let node = self.axes.node(k);
        if self.axes.is_canonical(node) {
            let c = cells[k].as_ref()?;
            return c.converged().then(|| c.params.clone());
        }
        let m = self.axes.index(self.axes.mirror(node));
        let c = cells[m].as_ref()?;
        c.converged()
            .then(|| c.mirrored(m, self.omega_terms).params)
    }

    /// The converged neighbours' (index, parameters) of node `k`, in axis order.
    fn seeds(&self, cells: &[Option<LutCell>], k: usize) -> Vec<(usize, Vec<f64>)> {
        self.axes
            .neighbours(self.axes.node(k))
            .filter_map(|n| {
                let j = self.axes.index(n);
                self.params_of(cells, j).map(|p| (j, p))
            })
            .collect()
    }

    /// Solves node `k` from up to [`SEED_ATTEMPTS`] of `seeds`, then (if `closed_form`) from
    /// the closed-form guess. Returns the cell and the number of solves run.
    fn solve(&self, k: usize, seeds: &[(usize, Vec<f64>)], closed_form: bool) -> (LutCell, usize) {
        let mut g = self.generator.clone();
        let (start, goal) = self.start_goal(self.axes.node(k));
        let mut reason = String::from("no seed");
        let mut solves = 0;
        let attempts = seeds
            .iter()
            .take(SEED_ATTEMPTS)
            .map(|(j, p)| (Some(*j), Some(p.as_slice())))
            .chain(closed_form.then_some((None, None)));
        for (from, p) in attempts {
            solves += 1;
            match g.solve_flat_from(&start, &goal, p) {
                Ok(stage) if stage.converged() => {
                    let cell = LutCell {
                        status: CellStatus::Converged,
                        source: if from.is_some() {
                            CellSource::Neighbour
                        } else {
                            CellSource::ClosedForm
                        },
                        from,
                        iterations: stage.iterations,
                        params: stage.controls.params().to_vec(),
                        reason: None,
                    };
                    return (cell, solves);
                }
                Ok(stage) => {
                    reason = format!(
                        "the flat solve did not converge ({:?} after {} iterations)",
                        stage.termination, stage.iterations
                    );
                }
                Err(e) => reason = failure_reason(&e),
            }
        }
        let cell = LutCell {
            status: CellStatus::Failed,
            source: CellSource::ClosedForm,
            from: None,
            iterations: 0,
            params: Vec::new(),
            reason: Some(reason),
        };
        (cell, solves)
    }
}

impl Lut {
    /// Builds the table of `problem`'s `[lut]` section with its flat generator (the spec's
    /// vehicle and `[solver]` settings); see the module docs for the algorithm.
    ///
    /// # Errors
    /// [`LatticeError::Invalid`] when the spec has no `[lut]` section;
    /// [`LatticeError::LutSymmetry`] when a mirrored node's parameters do not reach its goal
    /// (the model is not mirror-symmetric).
    pub fn build(problem: &LatticeProblem, progress: &dyn Progress) -> Result<Self, LatticeError> {
        let spec = problem.spec();
        let lut = spec.lut.as_ref().ok_or_else(|| {
            LatticeError::invalid(
                "lut",
                "the spec has no [lut] section: add one with x_m, y_m and yaw_rad axes (see docs/lattice.md)".to_string(),
            )
        })?;
        lut.validate(&spec.motion)?;
        let axes = lut.axes(&spec.motion);
        let options = problem.flat_generator().options().clone();
        let b = Builder {
            axes,
            end_speed: spec.motion.end_speed_m_s,
            omega_terms: options.omega_degree,
            generator: problem.flat_generator(),
        };
        let n = axes.len();
        let canonical: Vec<bool> = (0..n).map(|k| axes.is_canonical(axes.node(k))).collect();
        progress.stage("table solves", canonical.iter().filter(|c| **c).count());
        let mut cells: Vec<Option<LutCell>> = vec![None; n];
        let mut stats = LutStats {
            cells: n,
            ..LutStats::default()
        };
        let target = root_target(&axes);
        // Continuation passes.
        loop {
            let frontier: Vec<Job> = (0..n)
                .filter(|k| canonical[*k] && cells[*k].is_none())
                .filter_map(|k| {
                    let s = b.seeds(&cells, k);
                    (!s.is_empty()).then_some((k, s))
                })
                .collect();
            let batch = if frontier.is_empty() {
                let root = (0..n)
                    .filter(|k| canonical[*k] && cells[*k].is_none())
                    .min_by(|a, c| {
                        node_distance2(axes.node(*a), &target)
                            .total_cmp(&node_distance2(axes.node(*c), &target))
                    });
                match root {
                    Some(k) => {
                        stats.roots += 1;
                        vec![(k, Vec::new())]
                    }
                    None => break,
                }
            } else {
                frontier
            };
            stats.passes += 1;
            let solved: Vec<(usize, LutCell, usize)> = batch
                .par_iter()
                .map(|(k, seeds)| {
                    let (cell, solves) = b.solve(*k, seeds, true);
                    progress.tick();
                    (*k, cell, solves)
                })
                .collect();
            for (k, cell, solves) in solved {
                stats.solves += solves;
                cells[k] = Some(cell);
            }
        }
        // Repairs: failed nodes from neighbours that converged later (each seed tried once).
        let mut tried: Vec<Vec<usize>> = vec![Vec::new(); n];
        loop {
            let retry: Vec<Job> = (0..n)
                .filter(|k| cells[*k].as_ref().is_some_and(|c| !c.converged()))
                .filter_map(|k| {
                    let s: Vec<(usize, Vec<f64>)> = b
                        .seeds(&cells, k)
                        .into_iter()
                        .filter(|(j, _)| !tried[k].contains(j))
                        .collect();
                    (!s.is_empty()).then_some((k, s))
                })
                .collect();
            if retry.is_empty() {
                break;
            }
            stats.passes += 1;
            let solved: Vec<(usize, Vec<usize>, LutCell, usize)> = retry
                .par_iter()
                .map(|(k, seeds)| {
                    let used = seeds.iter().take(SEED_ATTEMPTS).map(|s| s.0).collect();
                    let (cell, solves) = b.solve(*k, seeds, false);
                    (*k, used, cell, solves)
                })
                .collect();
            for (k, used, cell, solves) in solved {
                stats.solves += solves;
                tried[k].extend(used);
                if cell.converged() {
                    cells[k] = Some(cell);
                }
            }
        }
        // The other half by the mirror.
        let mut full: Vec<LutCell> = Vec::with_capacity(n);
        for k in 0..n {
            let node = axes.node(k);
            // Every canonical node was solved by the loop above (it ends when none is left).
            let cell = if canonical[k] {
                cells[k].clone().unwrap_or_else(unsolved)
            } else {
                let m = axes.index(axes.mirror(node));
                stats.mirrored += 1;
                cells[m]
                    .as_ref()
                    .map_or_else(unsolved, |c| c.mirrored(m, b.omega_terms))
            };
            full.push(cell);
        }
        for (k, c) in full.iter().enumerate() {
            if c.converged() {
                stats.converged += 1;
                if canonical[k] {
                    match c.source {
                        CellSource::Neighbour => stats.from_neighbour += 1,
                        CellSource::ClosedForm => stats.from_closed_form += 1,
                        CellSource::Mirror => {}
                    }
                }
            }
            if canonical[k] {
                stats.solved += 1;
            }
        }
        // The symmetry check on a sample of mirrored converged nodes.
        let mirrored: Vec<usize> = (0..n)
            .filter(|k| !canonical[*k] && full[*k].converged())
            .collect();
        let checks = lut.symmetry_checks.min(mirrored.len());
        let sample: Vec<usize> = (0..checks)
            .map(|i| mirrored[i * mirrored.len() / checks])
            .collect();
        let outcomes: Vec<(usize, Result<Option<f64>, String>)> = sample
            .par_iter()
            .map(|&k| {
                let cell = &full[k];
                let Some(canon) = cell.from.map(|m| &full[m]) else {
                    return (k, Err("a mirrored node without its source".to_string()));
                };
                let mut g = b.generator.clone();
                let (start, goal) = b.start_goal(axes.node(k));
                // (a) The mirrored parameters reach the mirrored goal: no iteration needed.
                match g.solve_flat_from(&start, &goal, Some(&cell.params)) {
                    Ok(stage) if stage.converged() && stage.iterations == 0 => {}
                    Ok(stage) => {
                        return (
                            k,
                            Err(format!(
                                "the mirror image of node {}'s controls misses this node's goal by {:.3e} m, {:.3e} rad",
                                cell.from.unwrap_or(k),
                                stage.error.distance(),
                                stage.error.yaw.abs()
                            )),
                        );
                    }
                    Err(e) => return (k, Err(failure_reason(&e))),
                }
                // (b) The node solved on its own, from the mirror image of its canonical node's
                // seed, lands on the mirror image of its solution.
                let seed = match (canon.source, canon.from) {
                    (CellSource::Neighbour, Some(j)) => {
                        let mj = axes.index(axes.mirror(axes.node(j)));
                        Some(full[mj].params.clone())
                    }
                    _ => None,
                };
                let r = match g.solve_flat_from(&start, &goal, seed.as_deref()) {
                    Ok(stage) if stage.converged() => Some(
                        stage
                            .controls
                            .params()
                            .iter()
                            .zip(&cell.params)
                            .map(|(a, b)| (a - b).abs())
                            .fold(0.0, f64::max),
                    ),
                    _ => None,
                };
                (k, Ok(r))
            })
            .collect();
        for (k, r) in outcomes {
            stats.solves += 2;
            stats.symmetry_checked += 1;
            let d = r.map_err(|message| LatticeError::LutSymmetry {
                cell: k,
                values: axes.values(axes.node(k)),
                message,
            })?;
            match d {
                Some(d) if d <= LUT_SYMMETRY_TOLERANCE => {
                    stats.max_symmetry_deviation = stats.max_symmetry_deviation.max(d);
                }
                _ => stats.symmetry_mismatches += 1,
            }
        }
        Ok(Self {
            format: LUT_FORMAT.to_string(),
            version: 1,
            vehicle: problem.vehicle().name.clone(),
            vehicle_spec: spec.vehicle.clone(),
            solver: options.clone(),
            end_speed_m_s: spec.motion.end_speed_m_s,
            end_yaw_rate_rad_s: 0.0,
            axes,
            parameters: parameter_names(options.omega_degree),
            cells: full,
            stats,
        })
    }

    /// The table as JSON (the `--format lut` file; floats round-trip exactly).
    pub fn to_json(&self) -> Result<String, LatticeError> {
        serde_json::to_string(self).map_err(|e| LatticeError::Output {
            message: e.to_string(),
        })
    }

    /// The table as CSV, one row per node: `cell, x_m, y_m, yaw_rad, start_speed_m_s,
    /// start_yaw_rate_rad_s, status, source, from, iterations`, then the parameters (empty when
    /// failed). For inspection and plotting; [`Lut::from_json_str`] loads the JSON file.
    pub fn to_csv(&self) -> Result<String, LatticeError> {
        let err = |e: csv::Error| LatticeError::Output {
            message: e.to_string(),
        };
        let mut w = csv::Writer::from_writer(Vec::new());
        let mut header: Vec<String> = [
            "cell",
            "x_m",
            "y_m",
            "yaw_rad",
            "start_speed_m_s",
            "start_yaw_rate_rad_s",
            "status",
            "source",
            "from",
            "iterations",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        header.extend(self.parameters.iter().cloned());
        w.write_record(&header).map_err(err)?;
        for (k, c) in self.cells.iter().enumerate() {
            let v = self.axes.values(self.axes.node(k));
            let mut row: Vec<String> = vec![k.to_string()];
            row.extend(v.iter().map(|x| x.to_string()));
            row.push(
                match c.status {
                    CellStatus::Converged => "converged",
                    CellStatus::Failed => "failed",
                }
                .to_string(),
            );
            row.push(
                match c.source {
                    CellSource::ClosedForm => "closed_form",
                    CellSource::Neighbour => "neighbour",
                    CellSource::Mirror => "mirror",
                }
                .to_string(),
            );
            row.push(c.from.map_or(String::new(), |f| f.to_string()));
            row.push(c.iterations.to_string());
            for i in 0..self.parameters.len() {
                row.push(c.params.get(i).map_or(String::new(), |p| p.to_string()));
            }
            w.write_record(&row).map_err(err)?;
        }
        let bytes = w.into_inner().map_err(|e| LatticeError::Output {
            message: e.to_string(),
        })?;
        String::from_utf8(bytes).map_err(|e| LatticeError::Output {
            message: e.to_string(),
        })
    }

    /// Parses and checks a table file (`origin` names it in errors).
    ///
    /// # Errors
    /// [`LatticeError::Parse`] when it is not JSON of this format, [`LatticeError::Invalid`]
    /// when it is inconsistent (axes, node count, parameter lengths, non-finite values).
    pub fn from_json_str(text: &str, origin: &Path) -> Result<Self, LatticeError> {
        let parse = |message: String| LatticeError::Parse {
            path: origin.to_path_buf(),
            message,
        };
        let lut: Self = serde_json::from_str(text).map_err(|e| {
            parse(format!(
                "not a {LUT_FORMAT} table (make one with `roughtraj lattice SPEC --format lut --out table.json`): {e}"
            ))
        })?;
        if lut.format != LUT_FORMAT || lut.version != 1 {
            return Err(parse(format!(
                "format `{}` version {}: expected {LUT_FORMAT} version 1",
                lut.format, lut.version
            )));
        }
        lut.axes.validate()?;
        if lut.cells.len() != lut.axes.len() {
            return Err(LatticeError::invalid(
                "cells",
                format!(
                    "{} cells for axes of {} nodes",
                    lut.cells.len(),
                    lut.axes.len()
                ),
            ));
        }
        let m = lut.parameters.len();
        if m < 2 {
            return Err(LatticeError::invalid(
                "parameters",
                format!("{m} names: need the ω coefficients and t_f"),
            ));
        }
        for (k, c) in lut.cells.iter().enumerate() {
            let ok = match c.status {
                CellStatus::Converged => {
                    c.params.len() == m
                        && c.params.iter().all(|p| p.is_finite())
                        && c.params[m - 1] > 0.0
                }
                CellStatus::Failed => c.params.is_empty(),
            };
            if !ok {
                return Err(LatticeError::invalid(
                    "cells",
                    format!(
                        "cell {k}: a converged cell needs {m} finite parameters with t_f > 0, a failed one none"
                    ),
                ));
            }
        }
        Ok(lut)
    }

    /// Reads a table file (JSON).
    pub fn from_path(path: &Path) -> Result<Self, LatticeError> {
        let text = std::fs::read_to_string(path).map_err(|e| LatticeError::Io {
            path: PathBuf::from(path),
            message: e.to_string(),
        })?;
        Self::from_json_str(&text, path)
    }

    /// Checks that a generator with `options` takes this table's parameter vectors (same ω
    /// degree).
    pub fn check_options(&self, options: &GeneratorOptions) -> Result<(), LatticeError> {
        if options.omega_degree + 1 != self.parameters.len() {
            return Err(LatticeError::invalid(
                "solver.omega_degree",
                format!(
                    "{}: the table holds degree-{} parameters; build the table with the same [solver] settings",
                    options.omega_degree,
                    self.parameters.len() - 1
                ),
            ));
        }
        Ok(())
    }

    /// The seed for `goal` (relative to the start) from a start moving at `start`: the
    /// multilinear interpolation of the converged corners of the grid cell holding it (the
    /// query clamped to the axes, a yaw outside [−π, π] wrapped to (−π, π]), or the nearest converged node;
    /// None when no node converged.
    pub fn seed(&self, goal: &Goal, start: BodyVelocity) -> Option<Vec<f64>> {
        let mut out = vec![0.0; self.parameters.len()];
        self.seed_into(goal, start, &mut out).then_some(out)
    }

    /// [`Lut::seed`] into `out` (its length is the number of parameters; no allocation).
    /// Returns false, leaving `out` unspecified, when no node converged or `out` has the wrong
    /// length.
    pub fn seed_into(&self, goal: &Goal, start: BodyVelocity, out: &mut [f64]) -> bool {
        if out.len() != self.parameters.len() {
            return false;
        }
        use std::f64::consts::PI;
        let yaw = if (-PI..=PI).contains(&goal.yaw) {
            goal.yaw
        } else {
            wrap_angle(goal.yaw)
        };
        let query = [goal.x, goal.y, yaw, start.v, start.omega];
        let axes = self.axes.all();
        let pos: [f64; 5] = std::array::from_fn(|i| axes[i].position(query[i]));
        let counts = self.axes.counts();
        let mut lower = [0usize; 5];
        let mut frac = [0.0; 5];
        for i in 0..5 {
            if counts[i] > 1 {
                lower[i] = (pos[i].floor() as usize).min(counts[i] - 2);
                frac[i] = pos[i] - lower[i] as f64;
            }
        }
        out.fill(0.0);
        let mut total = 0.0;
        for mask in 0..32u32 {
            let mut w = 1.0;
            let mut node = lower;
            for i in 0..5 {
                if mask & (1 << i) != 0 {
                    if counts[i] == 1 {
                        w = 0.0;
                        break;
                    }
                    node[i] += 1;
                    w *= frac[i];
                } else {
                    w *= 1.0 - frac[i];
                }
            }
            if w == 0.0 {
                continue;
            }
            let c = &self.cells[self.axes.index(node)];
            if c.converged() {
                total += w;
                for (o, p) in out.iter_mut().zip(&c.params) {
                    *o += w * p;
                }
            }
        }
        if total > 0.0 {
            for o in out.iter_mut() {
                *o /= total;
            }
            return true;
        }
        let nearest = self
            .cells
            .iter()
            .enumerate()
            .filter(|(_, c)| c.converged())
            .min_by(|(a, _), (b, _)| {
                node_distance2(self.axes.node(*a), &pos)
                    .total_cmp(&node_distance2(self.axes.node(*b), &pos))
            });
        match nearest {
            Some((_, c)) => {
                out.copy_from_slice(&c.params);
                true
            }
            None => false,
        }
    }

    /// [`Generator::solve_flat_from`] seeded by this table (the closed-form guess when the
    /// table has no converged node).
    pub fn solve_flat<S: Suspension + Clone, A: ActuationModel>(
        &self,
        generator: &mut Generator<S, A>,
        start: &StartState,
        goal: &Goal,
    ) -> Result<StageSummary, InverseError> {
        let seed = self.seed(goal, start.velocity);
        generator.solve_flat_from(start, goal, seed.as_deref())
    }

    /// [`Generator::generate_from`] seeded by this table.
    pub fn generate<T: Terrain + ?Sized, S: Suspension + Clone, A: ActuationModel>(
        &self,
        generator: &mut Generator<S, A>,
        terrain: &T,
        start: &StartState,
        goal: &Goal,
    ) -> Result<Plan, InverseError> {
        let seed = self.seed(goal, start.velocity);
        generator.generate_from(terrain, start, goal, seed.as_deref())
    }
}

/// A failed cell for a node the build did not reach (cannot happen: the continuation runs
/// until every canonical node is solved).
fn unsolved() -> LutCell {
    LutCell {
        status: CellStatus::Failed,
        source: CellSource::ClosedForm,
        from: None,
        iterations: 0,
        params: Vec::new(),
        reason: Some("not solved".to_string()),
    }
}

/// One node to solve and its seeds (neighbour index, parameters).
type Job = (usize, Vec<(usize, Vec<f64>)>);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symmetric_axis_nodes_are_exact_negatives_and_positions_invert_values() {
        let a = LutAxis {
            min: -std::f64::consts::PI,
            max: std::f64::consts::PI,
            count: 17,
        };
        for i in 0..17 {
            assert_eq!(a.value(i), -a.value(16 - i));
            assert_eq!(a.position(a.value(i)), i as f64);
        }
        assert_eq!(a.value(8), 0.0);
        assert_eq!(a.position(10.0), 16.0);
    }
}
