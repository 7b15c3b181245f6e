//! Command-line arguments (clap derive).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// Exit codes, shown at the end of every `--help`.
pub const EXIT_CODES: &str = "\
Exit codes:
  0  success
  1  bad input: unreadable, malformed or too large file, missing/unknown field, invalid value,
     start/goal/pose off the map, trajectory leaving the map, cannot write an output
     (standard output included), an output that would overwrite an input
  2  usage error (unknown option, missing argument), from the argument parser
  3  the plan did not converge (the best iterate's error is printed; outputs hold it)
  4  settle: some poses could not be settled (the output is complete; see its `error` column)";

/// roughtraj: trajectory generation for wheeled robots on rough terrain (Howard & Kelly).
///
/// Finds the controls (a cubic yaw-rate polynomial and a linear speed profile) whose predicted
/// motion over the terrain — through the rover's terrain-following suspension — ends at the goal.
/// Units: metres, seconds, radians. World frame: x, y horizontal, z up; body frame: x forward,
/// y left; +pitch = nose down, +roll = left side up.
///
/// Vehicles: the presets rocky7 (the paper's Rocky 7), osr, curiosity and husky, or your own
/// rover described in a vehicle file — suspension (rocker_bogie or rigid), steering (explicit,
/// ackermann, skid), actuators, body and limits; see `roughtraj vehicle --help` and
/// docs/vehicles.md.
#[derive(Debug, Parser)]
#[command(name = "roughtraj", version, after_help = EXIT_CODES)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
    /// Largest input file read, MiB (scenario, terrain, grid, poses files): a bigger file, or a
    /// pipe or device that goes on longer, is refused.
    #[arg(long, global = true, value_name = "MiB", default_value_t = 256)]
    pub max_input_mb: u64,
    /// Largest grid accepted, nodes (ncols·nrows), checked from the header before decoding.
    #[arg(
        long,
        global = true,
        value_name = "NODES",
        default_value_t = 50_000_000
    )]
    pub max_grid_cells: usize,
}

impl Cli {
    /// The read limits these options set.
    pub fn read_limits(&self) -> roughtraj::terrain::ReadLimits {
        roughtraj::terrain::ReadLimits {
            max_bytes: self.max_input_mb.saturating_mul(1 << 20),
            max_cells: self.max_grid_cells,
        }
    }
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Solve a scenario file: 2D (flat-ground) seed, then the 3D solve on the real terrain.
    #[command(after_help = PLAN_HELP)]
    Plan(PlanArgs),
    /// Batch suspension solve: altitude, attitude, joint angles and wheel contacts per pose.
    #[command(after_help = SETTLE_HELP)]
    Settle(SettleArgs),
    /// Run the paper's crater example with built-in defaults and write its files and plot.
    #[command(after_help = DEMO_HELP)]
    Demo(DemoArgs),
    /// Write the 3D view of a plan or lattice file: one self-contained HTML page (opens offline).
    #[command(after_help = VIEW_HELP)]
    View(ViewArgs),
    /// Inspect a terrain file: its size, cell, bounds and heights, or its heights at points.
    #[command(subcommand)]
    Terrain(TerrainCommand),
    /// Motion primitives for state-lattice planners: Nav2 JSON, SBPL .mprim, CSV, JSON; on
    /// flat ground or solved with the 3D model from start cells on a terrain.
    #[command(after_help = crate::lattice::HELP)]
    Lattice(crate::lattice::LatticeArgs),
    /// Vehicles: list the presets, show one's derived geometry (and draw it), check a vehicle
    /// file (your own rover: docs/vehicles.md).
    #[command(subcommand, after_help = crate::vehicle_cmd::HELP)]
    Vehicle(crate::vehicle_cmd::VehicleCommand),
}

const VIEW_HELP: &str = "\
Example:
  roughtraj plan examples/crater.toml --out plan.json
  roughtraj view plan.json --out view.html
  roughtraj lattice examples/lattice-rocky7-hills.toml --format json --out hills.json
  roughtraj view hills.json --out hills.html

PLAN.json is a plan written by `roughtraj plan SCENARIO --out FILE.json`; its terrain and vehicle
come from the scenario named in its report (or beside it, or --scenario FILE). The page inlines
three.js, its script and the data: it makes no network request. It shows the terrain
(height-shaded, with contours), the rover (its vehicle file's geometry: a rocker-bogie's rockers,
bogies and wheels at each sample's joint angles, or a rigid chassis; lifted wheels highlighted)
driving the 3D path, coloured by the stability margin and red where a hazard limit is violated,
the start and goal; drag to orbit, right-drag to pan, wheel to zoom. `plan --view` and `demo`
also draw the 2D (flat-ground) solution's path.

LATTICE.json is a lattice written by `roughtraj lattice SPEC --out FILE.json` (Nav2's or ours) or
a terrain-aware set (`--format json`; its terrain file is found beside the lattice file, or
relative to --scenario SPEC): its primitives, a control choosing the start heading, feasible
ones blue and infeasible ones red.

Exit codes:
  0 ok, 1 bad input (unreadable plan or scenario) or cannot write the page, 2 usage.";

/// Arguments of `roughtraj view`.
#[derive(Debug, Args)]
pub struct ViewArgs {
    /// The plan file (.json from `roughtraj plan --out`) or a lattice (.json from
    /// `roughtraj lattice --out`).
    #[arg(value_name = "PLAN.json|LATTICE.json")]
    pub input: PathBuf,
    /// The page to write (.html).
    #[arg(long, value_name = "FILE.html")]
    pub out: PathBuf,
    /// The plan's scenario, if not found where its report says; for a terrain-aware lattice,
    /// its spec (the terrain file is relative to it).
    #[arg(long, value_name = "SCENARIO")]
    pub scenario: Option<PathBuf>,
}

/// `roughtraj terrain …`: check that a terrain file loads the way it was meant.
#[derive(Debug, Subcommand)]
pub enum TerrainCommand {
    /// Size, cell, bounds, no-data count and height range of a grid (or a spec's bounds).
    Info(TerrainInfoArgs),
    /// Heights and gradients at points: CSV columns x,y,z,dz_dx,dz_dy,error.
    Sample(TerrainSampleArgs),
}

/// Arguments of `roughtraj terrain info`.
#[derive(Debug, Args)]
pub struct TerrainInfoArgs {
    /// The terrain: a grid (.asc, .tif, .tiff) or a TerrainSpec file (.toml, .json).
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// Interpolation of a grid (for spec files holding grids).
    #[arg(long, value_enum, default_value_t = InterpolationArg::Bicubic)]
    pub interpolation: InterpolationArg,
}

/// Arguments of `roughtraj terrain sample`.
#[derive(Debug, Args)]
pub struct TerrainSampleArgs {
    /// The terrain: a grid (.asc, .tif, .tiff) or a TerrainSpec file (.toml, .json).
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// The points: CSV with columns x,y (m; other columns ignored).
    #[arg(long, value_name = "P.csv")]
    pub points: PathBuf,
    /// Interpolation of a grid.
    #[arg(long, value_enum, default_value_t = InterpolationArg::Bicubic)]
    pub interpolation: InterpolationArg,
    /// Output CSV (default: standard output).
    #[arg(long, value_name = "OUT.csv")]
    pub out: Option<PathBuf>,
}

const PLAN_HELP: &str = "\
Example:
  roughtraj plan examples/crater.toml --out traj.csv --plot traj.svg
  roughtraj plan examples/crater.toml --json > report.json

The scenario (TOML or JSON) has [terrain], [vehicle], [start], [goal] and [solver] sections; the
goal is relative to the start (x ahead, y to the left, yaw change). See examples/*.toml.

Trajectory CSV columns (one row per simulation step, header included):
  t,x,y,z,roll,pitch,yaw,v_cmd,omega_cmd,v,omega, then the suspension joints by name
  (Rocky 7: rocker_left,rocker_right,bogie_left,bogie_right), then each wheel's contact point
  (lf_x,lf_y,lf_z,...,rr_z). A .json --out holds the same samples, the report and the solved
  parameters.

Exit codes:
  0 converged, 1 bad input, 2 usage, 3 did not converge (outputs are written for the best
  iterate and its terminal error is printed).";

const SETTLE_HELP: &str = "\
Example:
  roughtraj settle --terrain examples/hills.asc --poses poses.csv --out settled.csv
  roughtraj settle --terrain terrain.toml --poses poses.csv --contact vertical

TERRAIN is a .toml/.json file holding one terrain spec at its top level (e.g. kind = \"sum\" and
[[terms]] tables: what a scenario holds under [terrain]), or a grid file (.asc ESRI ASCII,
.tif/.tiff GeoTIFF) interpolated with --interpolation.

POSES.csv has a header with columns x,y,yaw (m, m, rad; other columns are ignored). The output
has x,y,yaw,z,roll,pitch, the joints by name, each wheel's contact point (lf_x,...,rr_z),
iterations, max_residual (largest |contact residual|, m) and error, one row per pose.

Warm start: a pose within 0.25 m and 0.35 rad of the previous successfully settled pose starts
from that pose's configuration (a path of poses settles faster); any other pose, and any pose
whose warm start fails, is settled cold from the terrain under the wheels. A pose that cannot be
settled gets its message in the `error` column (numbers left empty) and the batch goes on.

Exit codes:
  0 every pose settled, 1 bad input (terrain or poses file), 2 usage,
  4 some poses could not be settled (the output is still complete).";

const DEMO_HELP: &str = "\
Example:
  roughtraj demo
  roughtraj demo crater --out-dir /tmp/demo

Writes into the output directory: crater.toml (the scenario used; `roughtraj plan crater.toml`
reproduces it), trajectory-2d.csv (the flat-ground (2D) solution driven on the crater),
trajectory-3d.csv (the 3D solution), report.json, crater.svg and crater.png (the figure),
crater.html (the 3D view, self-contained), and prints the summary.

Exit codes:
  0 ok, 1 cannot write the output directory, 2 usage, 3 did not converge.";

/// Arguments of `roughtraj plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// The scenario file (.toml or .json).
    #[arg(value_name = "SCENARIO")]
    pub scenario: PathBuf,
    /// Write the trajectory: .csv (one row per step) or .json (samples + report + parameters).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Draw the figure: .svg or .png.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Print a JSON report on stdout instead of the human summary.
    #[arg(long)]
    pub json: bool,
    /// Write the 3D view: one self-contained .html page (see `roughtraj view --help`).
    #[arg(long, value_name = "FILE.html")]
    pub view: Option<PathBuf>,
    /// Seed the flat (2D) solve from a lookup table of solved goals (`roughtraj lattice SPEC
    /// --format lut`), interpolated at the goal, instead of the closed-form guess.
    #[arg(long, value_name = "TABLE.json")]
    pub lut: Option<PathBuf>,
}

/// Contact models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ContactArg {
    /// Each wheel a disc touching the terrain's tangent plane in its wheel plane.
    Disc,
    /// The contact a wheel radius straight below the wheel centre (the paper's simplest).
    Vertical,
}

/// Grid interpolation for `--terrain *.asc|*.tif`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum InterpolationArg {
    /// C¹ Keys cubic convolution (smooth gradients; the default).
    Bicubic,
    /// C⁰ bilinear.
    Bilinear,
}

/// Arguments of `roughtraj settle`.
#[derive(Debug, Args)]
pub struct SettleArgs {
    /// The terrain: a TerrainSpec file (.toml, .json) or a grid (.asc, .tif, .tiff).
    #[arg(long, value_name = "TERRAIN")]
    pub terrain: PathBuf,
    /// The poses: CSV with columns x,y,yaw (m, m, rad).
    #[arg(long, value_name = "POSES.csv")]
    pub poses: PathBuf,
    /// The vehicle: a preset (rocky7, osr, curiosity, husky) or a vehicle file (.toml, .json).
    #[arg(long, value_name = "NAME|FILE", default_value = "rocky7")]
    pub vehicle: String,
    /// The wheel-terrain contact model.
    #[arg(long, value_enum, default_value_t = ContactArg::Disc)]
    pub contact: ContactArg,
    /// Interpolation of a grid terrain file (ignored for .toml/.json terrains).
    #[arg(long, value_enum, default_value_t = InterpolationArg::Bicubic)]
    pub interpolation: InterpolationArg,
    /// Output CSV (default: standard output).
    #[arg(long, value_name = "OUT.csv")]
    pub out: Option<PathBuf>,
    /// Settle until every contact residual is at most M metres (default 1e-9).
    #[arg(long, value_name = "M", value_parser = positive_length)]
    pub tolerance: Option<f64>,
}

/// Parses a positive finite length in metres (`--tolerance`).
fn positive_length(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
        _ => Err(format!(
            "`{text}` is not a positive finite length in metres (e.g. 1e-9)"
        )),
    }
}

/// The built-in demos.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ValueEnum)]
pub enum DemoName {
    /// The paper's §6.1 crater: start inside, goal (3.0, 5.0) m just over the lip.
    #[default]
    Crater,
}

/// Arguments of `roughtraj demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Which demo.
    #[arg(value_enum, default_value_t = DemoName::Crater)]
    pub name: DemoName,
    /// Directory for the demo's files (created if missing).
    #[arg(long, value_name = "DIR", default_value = "roughtraj-demo")]
    pub out_dir: PathBuf,
}
