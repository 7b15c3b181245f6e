//! The lattice spec file (TOML or JSON) and its validation.

use std::path::{Path, PathBuf};

use roughtraj::VehicleSpec;
use roughtraj::inverse::GeneratorOptions;
use roughtraj::terrain::TerrainSpec;

use crate::LatticeError;
use crate::lut::LutSpec;

/// A complete lattice description. Unknown fields are errors.
///
/// ```toml
/// [grid]
/// resolution_m = 0.1
///
/// [headings]
/// kind = "square_perimeter"   # or "uniform"
/// count = 16
///
/// [ends]
/// kind = "band"
/// min_radius_m = 0.5
/// max_radius_m = 1.2
/// max_heading_change_rad = 0.8
///
/// [motion]
/// start_speed_m_s = 0.5
/// ```
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatticeSpec {
    /// The grid.
    pub grid: GridSpec,
    /// The discrete headings.
    pub headings: HeadingSpec,
    /// Which end states each start heading gets a primitive to.
    pub ends: EndsSpec,
    /// Which solved primitives are kept.
    #[serde(default)]
    pub filters: FilterSpec,
    /// Speeds and yaw rates at the ends of every primitive.
    pub motion: MotionSpec,
    /// The vehicle (preset, contact, actuation, simulation settings).
    #[serde(default)]
    pub vehicle: VehicleSpec,
    /// Feasibility limits beyond the vehicle's own.
    #[serde(default)]
    pub limits: LimitSpec,
    /// The terrain; absent = flat ground (the planner-file mode).
    #[serde(default)]
    pub terrain: Option<TerrainSpec>,
    /// The start cells on the terrain (required with a terrain).
    #[serde(default)]
    pub region: Option<RegionSpec>,
    /// Generator settings (tolerances, iterations); default: the fast flat seed (RK4, 20 cm).
    #[serde(default = "GeneratorOptions::fast_flat")]
    pub solver: GeneratorOptions,
    /// A lookup table of solved goals (`--format lut`); see [`crate::lut`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lut: Option<LutSpec>,
}

/// The grid.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// Cell size, m (must equal the planner's costmap resolution).
    pub resolution_m: f64,
}

/// The heading set (symmetric under a half turn, as Nav2's reverse expansion assumes).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum HeadingSpec {
    /// `count` uniform headings k·2π/count (even, ≥ 4).
    Uniform {
        /// Number of headings.
        count: usize,
    },
    /// Nav2's set: atan2 of the cells on a square's perimeter (count a multiple of 8; 16 is
    /// Nav2's default: 0, 26.57°, 45°, 63.43°, 90°, …).
    SquarePerimeter {
        /// Number of headings.
        count: usize,
    },
}

/// Which end states the primitives of each start heading go to.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum EndsSpec {
    /// Every lattice cell whose distance from the start is within [min, max] radius and whose
    /// bearing from the start heading is at most `max_bearing_rad`, with every end heading
    /// within `max_heading_change_rad` of the start heading.
    Band {
        /// Smallest start–end distance, m.
        min_radius_m: f64,
        /// Largest start–end distance, m.
        max_radius_m: f64,
        /// Largest |end heading − start heading|, rad.
        max_heading_change_rad: f64,
        /// Largest |bearing of the end cell − start heading|, rad (default π/3: forward motion
        /// cannot reach cells beside the start with short primitives).
        #[serde(default = "default_bearing")]
        max_bearing_rad: f64,
    },
    /// Explicit end states per start heading (like SBPL's hand-listed primitives). Headings not
    /// listed get the images of the listed ones under the grid's symmetries.
    List {
        /// The listed start headings.
        starts: Vec<ListedStart>,
    },
}

fn default_bearing() -> f64 {
    std::f64::consts::FRAC_PI_3
}

/// The end states of one listed start heading.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ListedStart {
    /// Start heading index.
    pub heading: usize,
    /// End states `[dx_cells, dy_cells, end_heading_index]` (world-aligned offsets).
    pub ends: Vec<[i64; 3]>,
}

/// Which solved primitives are kept.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FilterSpec {
    /// Drop primitives shorter than this (arc length), m.
    pub min_length_m: f64,
    /// Drop a primitive that passes through the end state of a shorter kept primitive of the
    /// same start heading (a planner reaches that state by chaining): within `pass_through_m`
    /// in position and half the smallest heading gap in heading.
    pub distinct: bool,
    /// Pass-through distance, m (default: half a cell).
    pub pass_through_m: Option<f64>,
    /// Keep at most this many primitives per start heading (the shortest first); SBPL needs
    /// the same count for every heading.
    pub max_per_heading: Option<usize>,
}

impl Default for FilterSpec {
    fn default() -> Self {
        Self {
            min_length_m: 0.0,
            distinct: true,
            pass_through_m: None,
            max_per_heading: None,
        }
    }
}

/// SBPL `additionalactioncostmult` of a reverse primitive when the spec gives none: SBPL's own
/// 16-heading unicycle generator (`genmprim_unicycle.m`) uses `backwardcostmult = 5`, so a
/// planner backs up only when driving forward costs five times more.
pub const DEFAULT_REVERSE_COST_MULTIPLIER: u32 = 5;

/// Speeds and yaw rates at the ends of every primitive. The speeds are those of the forward
/// primitives (> 0); with `reverse = true` every forward primitive also gets its backward
/// counterpart, driven at −v0 → −v_f (see docs/lattice.md).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionSpec {
    /// Speed at the start, m/s (> 0).
    pub start_speed_m_s: f64,
    /// Speed at the end, m/s (default: the start speed).
    #[serde(default)]
    pub end_speed_m_s: Option<f64>,
    /// Yaw rate at the start, rad/s (default 0).
    #[serde(default)]
    pub start_yaw_rate_rad_s: f64,
    /// Yaw rate at the end, rad/s (default 0).
    #[serde(default)]
    pub end_yaw_rate_rad_s: f64,
    /// Add, for every forward primitive, its reverse counterpart: the same start heading, the
    /// end cell point-reflected (−dx, −dy), the same end heading, driven at −v0 → −v_f with the
    /// same yaw-rate polynomial (default false). Not for Nav2, which reverses forward
    /// primitives itself (`allow_reverse_expansion`).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub reverse: bool,
    /// SBPL `additionalactioncostmult` of the reverse primitives (an integer ≥ 1; default
    /// [`DEFAULT_REVERSE_COST_MULTIPLIER`]); forward primitives have 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reverse_cost_multiplier: Option<u32>,
}

impl MotionSpec {
    /// The end speed, m/s.
    pub fn end_speed(&self) -> f64 {
        self.end_speed_m_s.unwrap_or(self.start_speed_m_s)
    }

    /// The SBPL cost multiplier of the reverse primitives.
    pub fn reverse_cost_multiplier(&self) -> u32 {
        self.reverse_cost_multiplier
            .unwrap_or(DEFAULT_REVERSE_COST_MULTIPLIER)
    }
}

/// Feasibility limits.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LimitSpec {
    /// Largest steering angle of a steered wheel, rad (default: the vehicle's actuation limit,
    /// or Rocky 7's ±60° when its actuators are ideal).
    pub max_steer_rad: Option<f64>,
    /// Largest |yaw rate|, rad/s (default unlimited).
    pub max_yaw_rate_rad_s: Option<f64>,
    /// Largest |roll| on terrain, rad (default unlimited).
    pub max_roll_rad: Option<f64>,
    /// Largest |pitch| on terrain, rad (default unlimited).
    pub max_pitch_rad: Option<f64>,
}

/// The start cells on the terrain: cell (i, j) is the point origin + (i, j)·resolution.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RegionSpec {
    /// World position of cell (0, 0), m.
    pub origin_m: [f64; 2],
    /// Listed start cells `[i, j]`.
    pub cells: Vec<[i64; 2]>,
    /// Every cell of an inclusive index rectangle.
    pub rect: Option<CellRect>,
    /// Start headings to use (indices; default all).
    pub headings: Option<Vec<usize>>,
}

/// An inclusive rectangle of cell indices.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellRect {
    /// Smallest i.
    pub i_min: i64,
    /// Largest i.
    pub i_max: i64,
    /// Smallest j.
    pub j_min: i64,
    /// Largest j.
    pub j_max: i64,
}

impl RegionSpec {
    /// The start cells: the listed ones, then the rectangle's row by row, without repeats.
    pub fn start_cells(&self) -> Vec<[i64; 2]> {
        let mut out: Vec<[i64; 2]> = Vec::new();
        let mut push = |c: [i64; 2]| {
            if !out.contains(&c) {
                out.push(c);
            }
        };
        for c in &self.cells {
            push(*c);
        }
        if let Some(r) = self.rect {
            for j in r.j_min..=r.j_max {
                for i in r.i_min..=r.i_max {
                    push([i, j]);
                }
            }
        }
        out
    }
}

impl LatticeSpec {
    /// Parses TOML text (`origin` names the source in error messages).
    pub fn from_toml_str(text: &str, origin: &Path) -> Result<Self, LatticeError> {
        let spec: Self = toml::from_str(text).map_err(|e| LatticeError::Parse {
            path: origin.to_path_buf(),
            message: e.to_string(),
        })?;
        spec.validate()?;
        Ok(spec)
    }

    /// Parses JSON text.
    pub fn from_json_str(text: &str, origin: &Path) -> Result<Self, LatticeError> {
        let spec: Self = serde_json::from_str(text).map_err(|e| LatticeError::Parse {
            path: origin.to_path_buf(),
            message: e.to_string(),
        })?;
        spec.validate()?;
        Ok(spec)
    }

    /// Reads a `.toml` or `.json` spec file.
    pub fn from_path(path: &Path) -> Result<Self, LatticeError> {
        let text = std::fs::read_to_string(path).map_err(|e| LatticeError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("json") => Self::from_json_str(&text, path),
            Some(e) if e.eq_ignore_ascii_case("toml") => Self::from_toml_str(&text, path),
            _ => Err(LatticeError::Parse {
                path: PathBuf::from(path),
                message: "unknown spec format; use a .toml or .json file".to_string(),
            }),
        }
    }

    /// Checks every value, naming the field of the first invalid one.
    pub fn validate(&self) -> Result<(), LatticeError> {
        let positive = |field: &'static str, v: f64| -> Result<(), LatticeError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(LatticeError::invalid(
                    field,
                    format!("{v}: must be a positive number"),
                ))
            }
        };
        positive("grid.resolution_m", self.grid.resolution_m)?;
        match self.headings {
            HeadingSpec::Uniform { count } => {
                crate::HeadingSet::uniform(count)?;
            }
            HeadingSpec::SquarePerimeter { count } => {
                crate::HeadingSet::square_perimeter(count)?;
            }
        }
        let n = self.heading_count();
        match &self.ends {
            EndsSpec::Band {
                min_radius_m,
                max_radius_m,
                max_heading_change_rad,
                max_bearing_rad,
            } => {
                if !(min_radius_m.is_finite() && *min_radius_m >= 0.0) {
                    return Err(LatticeError::invalid(
                        "ends.min_radius_m",
                        format!("{min_radius_m}: must be ≥ 0 m"),
                    ));
                }
                positive("ends.max_radius_m", *max_radius_m)?;
                if max_radius_m < min_radius_m {
                    return Err(LatticeError::invalid(
                        "ends.max_radius_m",
                        format!("{max_radius_m} m is below ends.min_radius_m = {min_radius_m} m"),
                    ));
                }
                if *max_radius_m > 200.0 * self.grid.resolution_m {
                    return Err(LatticeError::invalid(
                        "ends.max_radius_m",
                        format!(
                            "{max_radius_m} m is more than 200 cells of {} m; use a coarser grid or a smaller band",
                            self.grid.resolution_m
                        ),
                    ));
                }
                if !(max_heading_change_rad.is_finite()
                    && (0.0..=std::f64::consts::PI).contains(max_heading_change_rad))
                {
                    return Err(LatticeError::invalid(
                        "ends.max_heading_change_rad",
                        format!("{max_heading_change_rad}: must be in [0, π] rad"),
                    ));
                }
                if !(max_bearing_rad.is_finite()
                    && *max_bearing_rad > 0.0
                    && *max_bearing_rad < std::f64::consts::FRAC_PI_2)
                {
                    return Err(LatticeError::invalid(
                        "ends.max_bearing_rad",
                        format!(
                            "{max_bearing_rad}: must be in (0, π/2) rad (the band selects the forward ends; `motion.reverse = true` adds the cells behind)"
                        ),
                    ));
                }
            }
            EndsSpec::List { starts } => {
                if starts.is_empty() {
                    return Err(LatticeError::invalid(
                        "ends.starts",
                        "empty: list at least one start heading".to_string(),
                    ));
                }
                for (k, s) in starts.iter().enumerate() {
                    if s.heading >= n {
                        return Err(LatticeError::invalid(
                            "ends.starts.heading",
                            format!(
                                "starts[{k}]: heading {} is not below the {n} headings",
                                s.heading
                            ),
                        ));
                    }
                    if starts[..k].iter().any(|o| o.heading == s.heading) {
                        return Err(LatticeError::invalid(
                            "ends.starts.heading",
                            format!("starts[{k}]: heading {} is listed twice", s.heading),
                        ));
                    }
                    if s.ends.is_empty() {
                        return Err(LatticeError::invalid(
                            "ends.starts.ends",
                            format!("starts[{k}] (heading {}): no end states", s.heading),
                        ));
                    }
                    for e in &s.ends {
                        if e[2] < 0 || e[2] as usize >= n {
                            return Err(LatticeError::invalid(
                                "ends.starts.ends",
                                format!("starts[{k}]: end heading {} is not in 0..{n}", e[2]),
                            ));
                        }
                        if e[0] == 0 && e[1] == 0 {
                            return Err(LatticeError::invalid(
                                "ends.starts.ends",
                                format!(
                                    "starts[{k}]: end cell [0, 0] is the start cell (turning in place is not supported)"
                                ),
                            ));
                        }
                        if e[0].abs() > 200 || e[1].abs() > 200 {
                            return Err(LatticeError::invalid(
                                "ends.starts.ends",
                                format!("starts[{k}]: end cell {e:?} is more than 200 cells away"),
                            ));
                        }
                    }
                }
            }
        }
        let f = &self.filters;
        if !(f.min_length_m.is_finite() && f.min_length_m >= 0.0) {
            return Err(LatticeError::invalid(
                "filters.min_length_m",
                format!("{}: must be ≥ 0 m", f.min_length_m),
            ));
        }
        if let Some(p) = f.pass_through_m {
            positive("filters.pass_through_m", p)?;
        }
        if f.max_per_heading == Some(0) {
            return Err(LatticeError::invalid(
                "filters.max_per_heading",
                "0: keep at least one primitive per heading".to_string(),
            ));
        }
        let m = &self.motion;
        let speed_msg = "must be a positive speed (the forward primitives' speed; for reverse primitives set `motion.reverse = true`, which drives each forward primitive backwards at the negated speeds)";
        if !(m.start_speed_m_s.is_finite() && m.start_speed_m_s > 0.0) {
            return Err(LatticeError::invalid(
                "motion.start_speed_m_s",
                format!("{}: {speed_msg}", m.start_speed_m_s),
            ));
        }
        if let Some(v) = m.end_speed_m_s
            && !(v.is_finite() && v > 0.0)
        {
            return Err(LatticeError::invalid(
                "motion.end_speed_m_s",
                format!("{v}: {speed_msg}"),
            ));
        }
        match m.reverse_cost_multiplier {
            Some(0) => {
                return Err(LatticeError::invalid(
                    "motion.reverse_cost_multiplier",
                    "0: SBPL multiplies the cost by it; give an integer ≥ 1".to_string(),
                ));
            }
            Some(_) if !m.reverse => {
                return Err(LatticeError::invalid(
                    "motion.reverse_cost_multiplier",
                    "given without `motion.reverse = true`: there are no reverse primitives to cost"
                        .to_string(),
                ));
            }
            _ => {}
        }
        for (field, v) in [
            ("motion.start_yaw_rate_rad_s", m.start_yaw_rate_rad_s),
            ("motion.end_yaw_rate_rad_s", m.end_yaw_rate_rad_s),
        ] {
            if !v.is_finite() {
                return Err(LatticeError::invalid(field, format!("{v}: must be finite")));
            }
        }
        let l = &self.limits;
        for (field, v) in [
            ("limits.max_steer_rad", l.max_steer_rad),
            ("limits.max_yaw_rate_rad_s", l.max_yaw_rate_rad_s),
            ("limits.max_roll_rad", l.max_roll_rad),
            ("limits.max_pitch_rad", l.max_pitch_rad),
        ] {
            if let Some(v) = v {
                positive(field, v)?;
            }
        }
        match (&self.terrain, &self.region) {
            (Some(_), None) => {
                return Err(LatticeError::invalid(
                    "region",
                    "a terrain needs a [region] with start cells (cells = [[i, j], ...] or rect)"
                        .to_string(),
                ));
            }
            (None, Some(_)) => {
                return Err(LatticeError::invalid(
                    "region",
                    "a [region] needs a [terrain] (flat lattices start at the origin)".to_string(),
                ));
            }
            (Some(_), Some(r)) => {
                if !(r.origin_m[0].is_finite() && r.origin_m[1].is_finite()) {
                    return Err(LatticeError::invalid(
                        "region.origin_m",
                        "must be finite".to_string(),
                    ));
                }
                if let Some(rect) = r.rect
                    && (rect.i_max < rect.i_min || rect.j_max < rect.j_min)
                {
                    return Err(LatticeError::invalid(
                        "region.rect",
                        "i_max < i_min or j_max < j_min: the rectangle is empty".to_string(),
                    ));
                }
                if r.start_cells().is_empty() {
                    return Err(LatticeError::invalid(
                        "region",
                        "no start cells: give cells = [[i, j], ...] or rect".to_string(),
                    ));
                }
                if let Some(h) = &r.headings {
                    if h.is_empty() {
                        return Err(LatticeError::invalid(
                            "region.headings",
                            "empty: omit it to use every heading".to_string(),
                        ));
                    }
                    if let Some(bad) = h.iter().find(|h| **h >= n) {
                        return Err(LatticeError::invalid(
                            "region.headings",
                            format!("heading {bad} is not below the {n} headings"),
                        ));
                    }
                }
            }
            (None, None) => {}
        }
        if let Some(lut) = &self.lut {
            lut.validate(&self.motion)?;
        }
        Ok(())
    }

    /// Number of headings.
    pub fn heading_count(&self) -> usize {
        match self.headings {
            HeadingSpec::Uniform { count } | HeadingSpec::SquarePerimeter { count } => count,
        }
    }
}
