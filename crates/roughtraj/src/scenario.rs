//! Scenario files (TOML or JSON): terrain, vehicle, start, goal and solver settings.

use std::path::{Path, PathBuf};

use roughtraj_actuator::{BodyVelocity, Rocky7Actuation};
use roughtraj_forward::{SimOptions, StartState};
use roughtraj_inverse::{GeneratorOptions, Goal};
use roughtraj_suspension::{ContactModel, PlanarPose, SettleOptions};
use roughtraj_terrain::TerrainSpec;

use crate::{PlanError, Planner, Vehicle};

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

/// The vehicle presets a scenario can name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// JPL's Rocky 7.
    #[default]
    Rocky7,
}

/// The vehicle section of a scenario.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VehicleSpec {
    /// Which vehicle.
    pub preset: Preset,
    /// Contact model (`disc` or `vertical`).
    pub contact: ContactModel,
    /// Actuator dynamics and slip; absent = ideal actuators, no slip.
    pub actuation: Option<Rocky7Actuation>,
    /// Forward simulation settings.
    pub simulation: SimOptions,
    /// Suspension solver settings.
    pub settle: Option<SettleOptions>,
}

impl VehicleSpec {
    /// Builds the vehicle.
    pub fn build(&self) -> Result<Vehicle, PlanError> {
        let mut v = match self.preset {
            Preset::Rocky7 => match &self.actuation {
                None => Vehicle::rocky7(),
                Some(a) => Vehicle::rocky7_with(a).map_err(PlanError::Actuation)?,
            },
        };
        v.contact = self.contact;
        v.simulation = self.simulation;
        if let Some(s) = self.settle {
            v.settle = s;
        }
        Ok(v)
    }
}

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
    #[error("cannot read scenario file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The TOML is malformed or has a missing / unknown field.
    #[error("{path}: {message}")]
    Toml {
        /// The file.
        path: PathBuf,
        /// The parser's message (with line and column, and the field).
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
    /// The file extension is neither .toml nor .json.
    #[error("{path}: unknown scenario format; use a .toml or .json file")]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
}

impl Scenario {
    /// The paper's §6.1 crater example (see the crate docs): a crater of radius 4.5 m centred
    /// 1.0 m ahead and 0.5 m left of the start, depth 1.5 m, rim height 0.4 m, rim width 1.0 m;
    /// Rocky 7 with ideal actuators; start at the origin at 1 m/s; goal (3.0, 5.0) m, yaw 1.0 rad,
    /// v_f = 1 m/s, ω_f = 0.
    pub fn crater_demo() -> Self {
        Self {
            terrain: TerrainSpec::Crater {
                cx: 1.0,
                cy: 0.5,
                radius: 4.5,
                depth: 1.5,
                rim_height: 0.4,
                rim_width: 1.0,
            },
            vehicle: VehicleSpec::default(),
            start: Start {
                x: 0.0,
                y: 0.0,
                yaw: 0.0,
                v: 1.0,
                omega: 0.0,
            },
            goal: Goal {
                x: 3.0,
                y: 5.0,
                yaw: 1.0,
                v: 1.0,
                omega: 0.0,
            },
            solver: GeneratorOptions::default(),
        }
    }

    /// Parses TOML text (`origin` names the source in error messages).
    pub fn from_toml_str(text: &str, origin: &Path) -> Result<Self, ScenarioError> {
        toml::from_str(text).map_err(|e| ScenarioError::Toml {
            path: origin.to_path_buf(),
            message: e.to_string(),
        })
    }

    /// Parses JSON text (`origin` names the source in error messages).
    pub fn from_json_str(text: &str, origin: &Path) -> Result<Self, ScenarioError> {
        serde_json::from_str(text).map_err(|e| ScenarioError::Json {
            path: origin.to_path_buf(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })
    }

    /// Reads a `.toml` or `.json` scenario file.
    pub fn from_path(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        match path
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
        }
    }

    /// The scenario as TOML text.
    pub fn to_toml_string(&self) -> Result<String, toml::ser::Error> {
        toml::to_string_pretty(self)
    }

    /// Builds the planner (terrain files are resolved relative to `base_dir`).
    pub fn planner(&self, base_dir: &Path) -> Result<Planner, PlanError> {
        let terrain = self.terrain.build(base_dir).map_err(PlanError::Terrain)?;
        let vehicle = self.vehicle.build()?;
        Planner::new(terrain, vehicle, self.solver.clone())
    }
}
