//! roughtraj-cli: the `roughtraj` command — plan trajectories for a wheeled rover on rough
//! terrain, settle its suspension on a map, and run the paper's crater demo.
//!
//! # What it computes
//! `roughtraj plan` reads a scenario (terrain, vehicle, start, goal relative to the start,
//! solver settings) and finds the controls
//!
//! ω(t) = ω0 + a t + b t² + c t³,  v(t) = v0 + d t,  0 ≤ t ≤ t_f,
//!
//! whose predicted motion ends at the goal. The prediction integrates the terrain-following
//! kinetic model x' = cos ψ cos θ v, y' = sin ψ cos θ v, ψ' = (cos φ / cos θ) ω, with roll φ,
//! pitch θ and altitude z from settling the suspension so every wheel touches the terrain
//! (Howard & Kelly, "Trajectory Generation on Rough Terrain Considering Actuator Dynamics").
//! The solve runs in two stages: the *2D solution* (flat ground, ideal actuators), then the
//! *3D solution* on the real terrain seeded by it. The report gives, besides convergence, the
//! terminal error per component and the arc length s = ∫|v| dt, the paper's headline number:
//! the **2D miss** — the distance between the goal and where the 2D controls take the rover on
//! the real terrain — in metres and as 100·miss/s percent of that motion's arc length.
//!
//! `roughtraj settle` solves the suspension alone at a batch of poses (x, y, ψ): altitude,
//! attitude, joint angles and every wheel's contact point, with the largest contact residual
//! e_i = contact_i.z − h(contact_i.x, contact_i.y).
//!
//! `roughtraj demo` runs the paper's crater example and draws the figure (docs/demo.png).
//!
//! `roughtraj vehicle list|show|check` lists the vehicle presets, shows a vehicle's derived
//! geometry (wheel positions, joint and hazard limits; `--plot` draws side and top views) and
//! validates a vehicle file (docs/vehicles.md); scenarios and `settle --vehicle` take a preset
//! name or a vehicle file.
//!
//! `roughtraj terrain info FILE` and `roughtraj terrain sample FILE --points P.csv` show how a
//! terrain file loads: size, cell, bounds, no-data count, height range; heights and gradients
//! at points.
//!
//! Outputs are written to a temporary file and renamed into place when complete, never over an
//! input; inputs are read within `--max-input-mb` and `--max-grid-cells` (docs/reliability.md).
//!
//! Conventions: SI units; world x, y horizontal, z up; body x forward, y left, z up;
//! R = Rz(ψ)·Ry(θ)·Rx(φ); +pitch = nose down; +roll = left side up; angles in (−π, π].
//! Exit codes: 0 ok, 1 bad input, 2 usage, 3 did not converge, 4 some poses not settled.
//!
//! # Example
//! Settle Rocky 7 across a 10% side slope rising along +y while it heads along +x: its left
//! side is up, so the roll is +atan(0.1) (left side up is positive).
//! ```
//! use clap::Parser;
//!
//! let dir = std::env::temp_dir().join(format!("roughtraj-cli-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir)?;
//! std::fs::write(dir.join("slope.toml"), "kind = \"plane\"\nslope_y = 0.1\n")?;
//! std::fs::write(dir.join("poses.csv"), "x,y,yaw\n0,0,0\n0.1,0,0\n")?;
//! let out = dir.join("settled.csv");
//! let cli = roughtraj_cli::Cli::try_parse_from([
//!     "roughtraj", "settle",
//!     "--terrain", dir.join("slope.toml").to_str().unwrap(),
//!     "--poses", dir.join("poses.csv").to_str().unwrap(),
//!     "--out", out.to_str().unwrap(),
//! ])?;
//! roughtraj_cli::run(&cli)?;
//!
//! let mut reader = csv::Reader::from_path(&out)?;
//! let roll = reader.headers()?.iter().position(|h| h == "roll").unwrap();
//! for row in reader.records() {
//!     let roll: f64 = row?[roll].parse()?;
//!     assert!((roll - 0.1_f64.atan()).abs() < 1e-9);
//! }
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod cli;
pub mod demo;
pub mod error;
#[doc(hidden)]
pub mod fuzzing;
pub mod lattice;
pub mod output;
pub mod plan;
pub mod plot;
pub mod settle;
pub mod table;
pub mod terrain_cmd;
pub mod vehicle_cmd;
pub mod view;

pub use cli::{Cli, Command};
pub use error::CliError;

/// Runs a parsed command line.
pub fn run(cli: &Cli) -> Result<(), CliError> {
    let limits = cli.read_limits();
    match &cli.command {
        Command::Plan(args) => plan::run(args, &limits),
        Command::Settle(args) => settle::run(args, &limits),
        Command::Demo(args) => demo::run(args),
        Command::View(args) => view::run(args),
        Command::Terrain(cli::TerrainCommand::Info(args)) => terrain_cmd::info(args, &limits),
        Command::Terrain(cli::TerrainCommand::Sample(args)) => terrain_cmd::sample(args, &limits),
        Command::Lattice(args) => lattice::run(args),
        Command::Vehicle(command) => vehicle_cmd::run(command),
    }
}
