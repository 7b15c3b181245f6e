//! Scenario files (TOML or JSON): terrain, vehicle, start, goal and solver settings.

use std::path::{Path, PathBuf};

use roughtraj_actuator::{BodyVelocity, Rocky7Actuation, SlipSpec};
use roughtraj_forward::{SimOptions, StartState};
use roughtraj_inverse::{GeneratorOptions, Goal};
use roughtraj_suspension::{ContactModel, PlanarPose, SettleOptions};
use roughtraj_terrain::analytic::MAX_COORDINATE_M;
use roughtraj_terrain::io::limits::read_to_string_bounded;
use roughtraj_terrain::{Num, ReadLimits, TerrainSpec};

use roughtraj_vehicle::VehicleError;

use crate::{PlanError, PlanRequest, Planner, Vehicle};

/// The start of a plan: pose in the world and current velocity.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Start {
    /// World x of the reference point, m.
    #[serde(default)]
    pub x: f64,
    /// World y of the reference point, m.
    #[serde(default)]
    pub y: f64,
    /// Heading, rad.
    #[serde(default)]
    pub yaw: f64,
    /// Current speed v0, m/s.
    pub v: f64,
    /// Current yaw rate ω0, rad/s.
    #[serde(default)]
    pub omega: f64,
}

impl Start {
    /// The forward model's start state (actuators in steady state at (v, ω)).
    pub fn state(&self) -> StartState {
        StartState::new(
            PlanarPose {
                x: self.x,
                y: self.y,
                yaw: self.yaw,
            },
            BodyVelocity::new(self.v, self.omega),
        )
    }
}

/// The vehicle presets a scenario can name (the files in `vehicles/`, see docs/vehicles.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// JPL's Rocky 7.
    #[default]
    Rocky7,
    /// JPL's Open Source Rover.
    Osr,
    /// A Curiosity-class Mars rover.
    Curiosity,
    /// Clearpath's Husky, a four-wheel skid-steer UGV.
    Husky,
}

impl Preset {
    /// Every preset.
    pub const ALL: [Preset; 4] = [Self::Rocky7, Self::Osr, Self::Curiosity, Self::Husky];

    /// The preset's name, as written in files (`rocky7`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Rocky7 => "rocky7",
            Self::Osr => "osr",
            Self::Curiosity => "curiosity",
            Self::Husky => "husky",
        }
    }

    /// The preset called `name`, if any.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }
}

/// The vehicle section of a scenario: a preset or a vehicle file, and the settings a scenario
/// may change (contact model, actuator dynamics, simulation, settle).
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VehicleSpec {
    /// Which preset (default `rocky7` when no `file` is given).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub preset: Option<Preset>,
    /// A vehicle file (`.toml` or `.json`), relative to the scenario file; not with `preset`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file: Option<PathBuf>,
    /// Contact model (`disc` or `vertical`).
    pub contact: ContactModel,
    /// Actuator dynamics and slip on the vehicle's wheels (they replace the vehicle file's
    /// `[actuators]`); absent = the vehicle's own (the presets: ideal actuators, no slip).
    pub actuation: Option<Rocky7Actuation>,
    /// Forward simulation settings.
    pub simulation: SimOptions,
    /// Suspension solver settings.
    pub settle: Option<SettleOptions>,
}

impl VehicleSpec {
    /// Builds the vehicle (a `file` relative to the working directory).
    pub fn build(&self) -> Result<Vehicle, PlanError> {
        self.build_in(Path::new("."))
    }

    /// Builds the vehicle, resolving a relative `file` against `base_dir` (the scenario's
    /// directory).
    pub fn build_in(&self, base_dir: &Path) -> Result<Vehicle, PlanError> {
        let base = match (self.preset, &self.file) {
            (Some(_), Some(_)) => {
                return Err(PlanError::Vehicle(VehicleError::Invalid {
                    origin: PathBuf::from("[vehicle]"),
                    line: None,
                    issue: roughtraj_vehicle::Issue {
                        field: "vehicle.file".to_string(),
                        message: "give either vehicle.preset or vehicle.file, not both".to_string(),
                    },
                    more: 0,
                }));
            }
            (None, Some(file)) => {
                Vehicle::from_file(&base_dir.join(file)).map_err(PlanError::Vehicle)?
            }
            (preset, None) => {
                Vehicle::preset(preset.unwrap_or_default().name()).map_err(PlanError::Vehicle)?
            }
        };
        let mut v = match &self.actuation {
            None => base,
            Some(a) => base.with_actuation(a).map_err(PlanError::Actuation)?,
        };
        v.contact = self.contact;
        v.simulation = self.simulation;
        if let Some(s) = self.settle {
            v.set_settle_options(s).map_err(|e| {
                PlanError::Vehicle(VehicleError::Invalid {
                    origin: PathBuf::from("[vehicle.settle]"),
                    line: None,
                    issue: roughtraj_vehicle::Issue {
                        field: match &e {
                            roughtraj_suspension::SettleError::InvalidOptions { field, .. } => {
                                format!("vehicle.settle.{field}")
                            }
                            _ => "vehicle.settle".to_string(),
                        },
                        message: e.to_string(),
                    },
                    more: 0,
                })
            })?;
        }
        Ok(v)
    }
}

/// The paper's §6.1 crater scenario file: `examples/crater.toml`, bundled with the crate (a
/// test pins the copy equal to the example) so that [`Scenario::crater_demo`] is that file.
pub const CRATER_TOML: &str = include_str!("../scenarios/crater.toml");

/// A complete planning problem, as read from a TOML or JSON file.
///
/// ```toml
/// [terrain]
/// kind = "crater"
/// cx = 1.0
/// cy = 0.5
/// radius = 4.5
/// depth = 1.5
/// rim_height = 0.4
/// rim_width = 1.0
///
/// [vehicle]
/// preset = "rocky7"
/// contact = "disc"
///
/// [start]
/// x = 0.0
/// y = 0.0
/// yaw = 0.0
/// v = 1.0
/// omega = 0.0
///
/// [goal]            # relative to the start: x ahead, y to the left, yaw change
/// x = 3.0
/// y = 5.0
/// yaw = 1.0
/// v = 1.0
/// omega = 0.0
/// ```
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The terrain.
    pub terrain: TerrainSpec,
    /// The vehicle.
    #[serde(default)]
    pub vehicle: VehicleSpec,
    /// The start.
    pub start: Start,
    /// The goal, relative to the start.
    pub goal: Goal,
    /// Generator settings (constraints, tolerances, iterations).
    #[serde(default)]
    pub solver: GeneratorOptions,
}

/// Why a scenario file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario file {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The TOML is malformed or has a missing / unknown field.
    #[error("{path}:{message}")]
    Toml {
        /// The file.
        path: PathBuf,
        /// `line:column: ` and the parser's message (naming the field), cut to 500 characters.
        message: String,
    },
    /// The JSON is malformed or has a missing / unknown field.
    #[error("{path}:{line}:{column}: {message}")]
    Json {
        /// The file.
        path: PathBuf,
        /// Line of the error.
        line: usize,
        /// Column of the error.
        column: usize,
        /// The parser's message.
        message: String,
    },
    /// A value is out of its range (see [`Scenario::validate`]).
    #[error("{path}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The field and why.
        source: InvalidField,
    },
    /// The file extension is neither .toml nor .json.
    #[error("{path}: unknown scenario format; use a .toml or .json file")]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
}

/// Largest `solver.max_iterations` / `solver.flat.max_iterations` accepted: a solve needing more
/// Newton iterations than this is not converging (and each iteration's record is kept).
pub const MAX_SOLVER_ITERATIONS: usize = 10_000;
/// Largest |speed| accepted for `start.v`, `goal.v`, m/s.
pub const MAX_SPEED_M_S: f64 = 100.0;
/// Largest |yaw rate| accepted for `start.omega`, `goal.omega`, rad/s.
pub const MAX_YAW_RATE_RAD_S: f64 = 100.0;
/// Largest |yaw| accepted for `start.yaw`, `goal.yaw`, rad (a yaw is an angle, taken modulo
/// 2π; beyond this its wrapped value has lost precision).
pub const MAX_YAW_RAD: f64 = 1e6;
/// Slope up to which a slip model must keep the slip fraction below 1, rad (30°): a model that
/// stops the rover on gentler slopes is a typo (it would be clipped silently otherwise).
pub const SLIP_CHECK_SLOPE_RAD: f64 = std::f64::consts::FRAC_PI_6;

/// Largest delay line accepted (delay_s / min_dt_s samples), as the actuator crate's cap.
pub const MAX_DELAY_SAMPLES: f64 = (1u32 << 24) as f64;

/// A scenario value out of its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{field}` = {value} is invalid: it must be {requirement}")]
pub struct InvalidField {
    /// The field, e.g. `solver.flat.max_iterations`.
    pub field: String,
    /// The value as written (numbers with a sane precision).
    pub value: String,
    /// What it must satisfy.
    pub requirement: String,
}

fn invalid(field: &str, value: impl std::fmt::Display, requirement: &str) -> InvalidField {
    InvalidField {
        field: field.to_string(),
        value: value.to_string(),
        requirement: requirement.to_string(),
    }
}

fn check_range(field: &str, value: f64, max_abs: f64, unit: &str) -> Result<(), InvalidField> {
    if value.is_finite() && value.abs() <= max_abs {
        Ok(())
    } else {
        Err(invalid(
            field,
            Num(value),
            &format!("finite with |value| <= {} {unit}", Num(max_abs)),
        ))
    }
}

/// Slip models: fractions in [0, 1) like a constant slip, and below 1 up to
/// [`SLIP_CHECK_SLOPE_RAD`].
fn check_slip(field: &str, slip: &SlipSpec) -> Result<(), InvalidField> {
    let fraction = |f: &str, v: f64| {
        if v.is_finite() && (0.0..1.0).contains(&v) {
            Ok(())
        } else {
            Err(invalid(
                f,
                Num(v),
                "a slip fraction in [0, 1) (1 would stop the wheel), like a constant slip",
            ))
        }
    };
    match slip {
        SlipSpec::None | SlipSpec::Constant { .. } => Ok(()),
        SlipSpec::Table { slip, .. } => {
            for (i, v) in slip.iter().enumerate() {
                fraction(&format!("{field}.slip[{i}]"), *v)?;
            }
            Ok(())
        }
        SlipSpec::Slope { k, n, c } => {
            fraction(&format!("{field}.c"), *c)?;
            if !(k.is_finite() && *k >= 0.0) {
                return Err(invalid(&format!("{field}.k"), Num(*k), "finite and >= 0"));
            }
            if !(n.is_finite() && *n >= 0.0) {
                return Err(invalid(&format!("{field}.n"), Num(*n), "finite and >= 0"));
            }
            let at = k * 1e-3 * SLIP_CHECK_SLOPE_RAD.to_degrees().powf(*n) + c;
            if at.is_finite() && at < 1.0 {
                Ok(())
            } else {
                Err(invalid(
                    &format!("{field}.k"),
                    Num(*k),
                    &format!(
                        "small enough that the slip k·1e-3·|slope_deg|^n + c stays below 1 up to a 30° slope (it is {} there: the rover would not move)",
                        Num(at)
                    ),
                ))
            }
        }
    }
}

impl Scenario {
    /// Checks the values serde cannot: ranges of the start, goal, solver iteration counts and
    /// slip models (the terrain and the other settings are checked when the planner is built).
    ///
    /// - `start.x`, `start.y`, `goal.x`, `goal.y`: finite, |·| ≤ 10⁷ m (f64 precision);
    /// - `start.yaw`, `goal.yaw`: finite, |·| ≤ 10⁶ rad — a yaw is an angle: the planner aims at
    ///   the heading start.yaw + goal.yaw modulo 2π, turning by the wrapped change in (−π, π];
    /// - `start.v`, `goal.v`: |·| ≤ 100 m/s; `start.omega`, `goal.omega`: |·| ≤ 100 rad/s;
    /// - `solver.max_iterations`, `solver.flat.max_iterations`: 1 ..= 10 000;
    /// - `vehicle.actuation.slip`: fractions in [0, 1), below 1 up to a 30° slope;
    /// - `vehicle.settle`: positive finite tolerances, at least one iteration
    ///   (`SettleOptions::validate`), the error naming e.g. `vehicle.settle.tolerance_m`;
    /// - `vehicle.preset` and `vehicle.file` not both given.
    pub fn validate(&self) -> Result<(), InvalidField> {
        let (s, g) = (&self.start, &self.goal);
        for (field, value, max, unit) in [
            ("start.x", s.x, MAX_COORDINATE_M, "m"),
            ("start.y", s.y, MAX_COORDINATE_M, "m"),
            ("start.yaw", s.yaw, MAX_YAW_RAD, "rad"),
            ("start.v", s.v, MAX_SPEED_M_S, "m/s"),
            ("start.omega", s.omega, MAX_YAW_RATE_RAD_S, "rad/s"),
            ("goal.x", g.x, MAX_COORDINATE_M, "m"),
            ("goal.y", g.y, MAX_COORDINATE_M, "m"),
            ("goal.yaw", g.yaw, MAX_YAW_RAD, "rad"),
            ("goal.v", g.v, MAX_SPEED_M_S, "m/s"),
            ("goal.omega", g.omega, MAX_YAW_RATE_RAD_S, "rad/s"),
        ] {
            check_range(field, value, max, unit)?;
        }
        for (field, value) in [
            ("solver.max_iterations", self.solver.max_iterations),
            (
                "solver.max_flat_iterations",
                self.solver.flat.max_iterations,
            ),
        ] {
            if !(1..=MAX_SOLVER_ITERATIONS).contains(&value) {
                return Err(invalid(
                    field,
                    value,
                    "between 1 and 10000 (a solve that needs more is not converging)",
                ));
            }
        }
        if self.vehicle.preset.is_some() && self.vehicle.file.is_some() {
            return Err(invalid(
                "vehicle.file",
                self.vehicle
                    .file
                    .as_deref()
                    .unwrap_or(Path::new(""))
                    .display(),
                "given alone: a scenario names either vehicle.preset or vehicle.file, not both",
            ));
        }
        if let Some(settle) = &self.vehicle.settle
            && let Err(roughtraj_suspension::SettleError::InvalidOptions { field, value, hint }) =
                settle.validate()
        {
            return Err(invalid(
                &format!("vehicle.settle.{field}"),
                Num(value),
                hint,
            ));
        }
        if let Some(a) = &self.vehicle.actuation {
            check_slip("vehicle.actuation.slip", &a.slip)?;
            if a.delay_s.is_finite()
                && a.delay_s >= 0.0
                && a.min_dt_s.is_finite()
                && a.min_dt_s > 0.0
            {
                let samples = a.delay_s / a.min_dt_s;
                if samples > MAX_DELAY_SAMPLES {
                    return Err(invalid(
                        "vehicle.actuation.delay_s",
                        Num(a.delay_s),
                        &format!(
                            "at most {} × vehicle.actuation.min_dt_s = {} s (a delay line holds delay_s / min_dt_s samples, here {}); shorten the delay or raise min_dt_s",
                            Num(MAX_DELAY_SAMPLES),
                            Num(MAX_DELAY_SAMPLES * a.min_dt_s),
                            Num(samples.ceil())
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The goal with its yaw wrapped to (−π, π]: the heading change the planner aims at (see
    /// [`Scenario::validate`]).
    pub fn wrapped_goal(&self) -> Goal {
        Goal {
            yaw: roughtraj_forward::wrap_angle(self.goal.yaw),
            ..self.goal
        }
    }

    /// The paper's §6.1 crater example, read from [`CRATER_TOML`] (the bundled copy of
    /// `examples/crater.toml`): a crater of radius 4.5 m centred 1.0 m ahead and 0.5 m left of
    /// the start, depth 1.5 m, rim height 0.4 m, rim width 1.0 m; Rocky 7 with ideal actuators;
    /// start at the origin at 1 m/s; goal (3.0, 5.0) m, yaw 1.0 rad, v_f = 1 m/s, ω_f = 0.
    pub fn crater_demo() -> Self {
        Self::from_toml_str(CRATER_TOML, Path::new("crater.toml")).expect(
            "invariant: the bundled crater scenario (a copy of examples/crater.toml) parses",
        )
    }

    /// The crater demo for another vehicle: every length of the crater and the goal of
    /// [`Scenario::crater_demo`] times `scale` (angles and speeds unchanged), with `vehicle`.
    /// The presets' demos use `scale` = the vehicle's wheelbase over Rocky 7's
    /// (docs/vehicles.md).
    pub fn crater_demo_scaled(scale: f64, vehicle: VehicleSpec) -> Self {
        let mut s = Self::crater_demo();
        if let TerrainSpec::Crater {
            cx,
            cy,
            radius,
            depth,
            rim_height,
            rim_width,
        } = &mut s.terrain
        {
            for v in [cx, cy, radius, depth, rim_height, rim_width] {
                *v *= scale;
            }
        }
        s.goal.x *= scale;
        s.goal.y *= scale;
        s.vehicle = vehicle;
        s
    }

    /// Parses TOML text (`origin` names the source in error messages).
    pub fn from_toml_str(text: &str, origin: &Path) -> Result<Self, ScenarioError> {
        toml::from_str(text).map_err(|e| {
            let (line, column) = line_column(text, e.span().map_or(0, |s| s.start));
            ScenarioError::Toml {
                path: origin.to_path_buf(),
                message: format!("{line}:{column}: {}", clip(e.message())),
            }
        })
    }

    /// Parses JSON text (`origin` names the source in error messages).
    pub fn from_json_str(text: &str, origin: &Path) -> Result<Self, ScenarioError> {
        serde_json::from_str(text).map_err(|e| ScenarioError::Json {
            path: origin.to_path_buf(),
            line: e.line(),
            column: e.column(),
            message: clip(&e.to_string()),
        })
    }

    /// Reads a `.toml` or `.json` scenario file (within the default [`ReadLimits`]) and
    /// [validates](Scenario::validate) it.
    pub fn from_path(path: &Path) -> Result<Self, ScenarioError> {
        Self::from_path_with(path, &ReadLimits::default())
    }

    /// [`Scenario::from_path`] reading at most `limits.max_bytes`.
    pub fn from_path_with(path: &Path, limits: &ReadLimits) -> Result<Self, ScenarioError> {
        let text =
            read_to_string_bounded(path, limits.max_bytes).map_err(|source| ScenarioError::Io {
                path: path.to_path_buf(),
                source,
            })?;
        let scenario = match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("toml") => Self::from_toml_str(&text, path),
            Some("json") => Self::from_json_str(&text, path),
            _ => Err(ScenarioError::UnknownFormat {
                path: path.to_path_buf(),
            }),
        }?;
        scenario
            .validate()
            .map_err(|source| ScenarioError::Invalid {
                path: path.to_path_buf(),
                source,
            })?;
        Ok(scenario)
    }

    /// The scenario as TOML text.
    pub fn to_toml_string(&self) -> Result<String, toml::ser::Error> {
        toml::to_string_pretty(self)
    }

    /// The plan request of this scenario: its start state and goal.
    pub fn request(&self) -> PlanRequest {
        PlanRequest::new(self.start.state(), self.goal)
    }

    /// Builds the planner (terrain files are resolved relative to `base_dir`).
    pub fn planner(&self, base_dir: &Path) -> Result<Planner, PlanError> {
        self.planner_with(base_dir, &ReadLimits::default())
    }

    /// [`Scenario::planner`] reading grid files within `limits`.
    pub fn planner_with(&self, base_dir: &Path, limits: &ReadLimits) -> Result<Planner, PlanError> {
        let terrain = self
            .terrain
            .build_with(base_dir, limits)
            .map_err(PlanError::Terrain)?;
        let vehicle = self.vehicle.build_in(base_dir)?;
        Planner::new(terrain, vehicle, self.solver.clone())
    }
}

/// 1-based (line, column) of byte `offset` in `text` (columns count characters).
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before.get(line_start..).map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// A parser message cut to 500 characters (a huge one-line input must not be echoed whole).
fn clip(message: &str) -> String {
    const MAX: usize = 500;
    if message.chars().count() <= MAX {
        message.to_string()
    } else {
        let cut: String = message.chars().take(MAX).collect();
        format!("{cut}… (message cut)")
    }
}

/// The 1-based line of `field` inside the table at `at` (e.g. `terrain.terms[1].terrain`) of a
/// TOML document, when it is written there: how a value found invalid after parsing is located.
pub fn toml_field_line(text: &str, at: &str, field: &str) -> Option<usize> {
    use toml::de::{DeTable, DeValue};
    let root = DeTable::parse(text).ok()?;
    let mut table: &DeTable<'_> = root.get_ref();
    for segment in at.split('.') {
        let (name, indices) = match segment.find('[') {
            Some(i) => (&segment[..i], &segment[i..]),
            None => (segment, ""),
        };
        let mut value: &DeValue<'_> = table.get(name)?.get_ref();
        for index in indices.split(']').filter(|s| !s.is_empty()) {
            let k: usize = index.trim_start_matches('[').parse().ok()?;
            match value {
                DeValue::Array(items) => value = items.get(k)?.get_ref(),
                _ => return None,
            }
        }
        match value {
            DeValue::Table(t) => table = t,
            _ => return None,
        }
    }
    let (key, _) = table.get_key_value(field)?;
    Some(line_column(text, key.span().start).0)
}
