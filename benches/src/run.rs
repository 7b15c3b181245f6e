//! The experiment driver: runs every experiment in parallel (rayon) with a progress bar, and
//! writes CSV / JSON / SVG under `docs/results/` and the report `docs/results.md`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use roughtraj_actuator::Actuation;

use crate::crater::{self, CraterRun};
use crate::planar::{self, PlanarTrial};
use crate::report;
use crate::setup::{
    ActuatorVariant, ExperimentError, rocky7_generator_with, rocky7_planar_generator,
};
use crate::suspension::{self, SettleSummary};
use crate::sweep::{self, LevelSummary, SweepTrial};
use roughtraj_inverse::JacobianStrategy;

/// Roughness levels ρ of the sweep, m.
pub const ROUGHNESS_LEVELS_M: [f64; 7] = [0.05, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0];

/// What to run.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Config {
    /// `quick` or `full` (or `custom` when the trial count was given).
    pub mode: String,
    /// Master seed.
    pub seed: u64,
    /// Roughness levels ρ of the sweep and of the suspension experiment, m.
    pub levels_m: Vec<f64>,
    /// Sweep trials per roughness level.
    pub sweep_trials_per_level: usize,
    /// Suspension: terrains per roughness level.
    pub settle_terrains_per_level: usize,
    /// Suspension: poses per terrain.
    pub settle_poses_per_terrain: usize,
    /// Crater solves timed per variant.
    pub crater_repeats: usize,
    /// How the 3D solves obtain their Jacobians.
    pub jacobian: JacobianStrategy,
    /// Output directory for CSV / JSON / SVG.
    #[serde(skip)]
    pub out_dir: PathBuf,
    /// The Markdown report.
    #[serde(skip)]
    pub report: PathBuf,
}

impl Config {
    /// The full run (several thousand sweep trials) or the quick one (a few hundred).
    pub fn new(quick: bool, seed: u64) -> Self {
        let docs = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("..")
            .join("docs");
        Self {
            mode: if quick { "quick" } else { "full" }.to_string(),
            seed,
            levels_m: ROUGHNESS_LEVELS_M.to_vec(),
            sweep_trials_per_level: if quick { 40 } else { 1000 },
            settle_terrains_per_level: if quick { 4 } else { 20 },
            settle_poses_per_terrain: if quick { 100 } else { 200 },
            crater_repeats: if quick { 3 } else { 10 },
            jacobian: JacobianStrategy::default(),
            out_dir: docs.join("results"),
            report: docs.join("results.md"),
        }
    }
}

/// Everything one run produced.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Results {
    /// The configuration.
    pub config: Config,
    /// Date of the run (UTC, YYYY-MM-DD).
    pub date: String,
    /// Rayon worker threads.
    pub threads: usize,
    /// Logical CPUs.
    pub cpus: usize,
    /// Wall time of the whole run, s.
    pub wall_time_s: f64,
    /// §6.1.
    pub crater: Vec<CraterRun>,
    /// §6.2 per level.
    pub sweep: Vec<LevelSummary>,
    /// §6.2 trials (written to CSV, not to the summary JSON).
    #[serde(skip)]
    pub sweep_trials: Vec<SweepTrial>,
    /// The planar grid.
    pub planar: Vec<PlanarTrial>,
    /// Suspension per level.
    pub suspension: Vec<SettleSummary>,
}

fn bar(len: usize, what: &str) -> ProgressBar {
    let pb = ProgressBar::new(len as u64);
    if let Ok(style) = ProgressStyle::with_template(
        "{prefix:>10} [{bar:40}] {pos}/{len} {elapsed_precise} eta {eta}",
    ) {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_prefix(what.to_string());
    pb
}

/// Runs every experiment.
pub fn run(config: Config) -> Result<Results, ExperimentError> {
    let started = Instant::now();
    let pb = bar(ActuatorVariant::ALL.len(), "crater");
    let crater: Vec<CraterRun> = ActuatorVariant::ALL
        .par_iter()
        .map(|v| {
            let r = crater::run(*v, config.jacobian, config.crater_repeats);
            pb.inc(1);
            r
        })
        .collect::<Result<_, _>>()?;
    pb.finish();

    let jobs: Vec<(usize, f64, usize)> = config
        .levels_m
        .iter()
        .enumerate()
        .flat_map(|(l, &rho)| (0..config.sweep_trials_per_level).map(move |t| (l, rho, t)))
        .collect();
    let pb = bar(jobs.len(), "sweep");
    let seed = config.seed;
    let jacobian = config.jacobian;
    let sweep_trials: Vec<SweepTrial> = jobs
        .par_iter()
        .map_init(
            || rocky7_generator_with(Actuation::rocky7_ideal(), jacobian),
            |generator, &(level, rho, trial)| {
                let r = match generator {
                    Ok(g) => sweep::trial(g, seed, level, rho, trial),
                    Err(e) => {
                        let mut t = sweep::trial_setup_error(level, rho, trial);
                        t.reason = e.to_string();
                        t
                    }
                };
                pb.inc(1);
                r
            },
        )
        .collect();
    pb.finish();
    let sweep: Vec<LevelSummary> = config
        .levels_m
        .iter()
        .enumerate()
        .map(|(l, &rho)| {
            let trials: Vec<&SweepTrial> = sweep_trials.iter().filter(|t| t.level == l).collect();
            sweep::summarise(rho, &trials)
        })
        .collect();

    let goals = planar::grid();
    let pb = bar(goals.len(), "planar");
    let planar: Vec<PlanarTrial> = goals
        .par_iter()
        .map_init(rocky7_planar_generator, |generator, goal| {
            let r = match generator {
                Ok(g) => planar::solve(g, goal),
                Err(e) => PlanarTrial {
                    reason: e.to_string(),
                    ..planar::failed(goal)
                },
            };
            pb.inc(1);
            r
        })
        .collect();
    pb.finish();

    let jobs: Vec<(usize, f64, u64)> = config
        .levels_m
        .iter()
        .enumerate()
        .flat_map(|(l, &rho)| {
            (0..config.settle_terrains_per_level)
                .map(move |t| (l, rho, ((l as u64) << 32) | t as u64))
        })
        .collect();
    let pb = bar(jobs.len(), "suspension");
    let poses = config.settle_poses_per_terrain;
    let batches: Vec<(usize, suspension::SettleBatch)> = jobs
        .par_iter()
        .map(|&(l, rho, index)| {
            let b = suspension::batch(seed, rho, index, poses);
            pb.inc(1);
            (l, b)
        })
        .collect();
    pb.finish();
    let suspension: Vec<SettleSummary> = config
        .levels_m
        .iter()
        .enumerate()
        .map(|(l, &rho)| {
            let bs: Vec<&suspension::SettleBatch> = batches
                .iter()
                .filter(|(m, _)| *m == l)
                .map(|(_, b)| b)
                .collect();
            suspension::summarise(rho, &bs)
        })
        .collect();

    Ok(Results {
        date: report::today_utc(),
        threads: rayon::current_num_threads(),
        cpus: std::thread::available_parallelism().map_or(1, |n| n.get()),
        wall_time_s: started.elapsed().as_secs_f64(),
        config,
        crater,
        sweep,
        sweep_trials,
        planar,
        suspension,
    })
}

fn write(path: &Path, text: &str) -> Result<(), ExperimentError> {
    std::fs::write(path, text).map_err(|source| ExperimentError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn write_csv<T: serde::Serialize>(path: &Path, rows: &[T]) -> Result<(), ExperimentError> {
    let err = |source| ExperimentError::Csv {
        path: path.to_path_buf(),
        source,
    };
    let mut w = csv::Writer::from_path(path).map_err(err)?;
    for r in rows {
        w.serialize(r).map_err(err)?;
    }
    w.flush().map_err(|source| ExperimentError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn json<T: serde::Serialize>(what: &'static str, value: &T) -> Result<String, ExperimentError> {
    serde_json::to_string_pretty(value).map_err(|source| ExperimentError::Json { what, source })
}

/// Writes the result files and the report; returns the paths written.
pub fn write_outputs(results: &Results) -> Result<Vec<PathBuf>, ExperimentError> {
    let dir = &results.config.out_dir;
    std::fs::create_dir_all(dir).map_err(|source| ExperimentError::Io {
        path: dir.clone(),
        source,
    })?;
    let mut written = Vec::new();
    let mut put = |name: &str, text: String| -> Result<(), ExperimentError> {
        let p = dir.join(name);
        write(&p, &text)?;
        written.push(p);
        Ok(())
    };
    put("summary.json", json("the summary", results)?)?;
    put(
        "crater_paths.svg",
        report::crater_paths_svg(&crate::setup::crater()?, &results.crater)?,
    )?;
    put(
        "crater_convergence.svg",
        report::crater_convergence_svg(&results.crater)?,
    )?;
    put("sweep.svg", report::sweep_svg(&results.sweep)?)?;
    let p = dir.join("sweep_trials.csv");
    write_csv(&p, &results.sweep_trials)?;
    written.push(p);
    let p = dir.join("planar_grid.csv");
    write_csv(&p, &results.planar)?;
    written.push(p);
    let mut markdown = report::markdown(results);
    // Keep the section `experiment lut` writes (it is not regenerated here).
    if let Ok(old) = std::fs::read_to_string(&results.config.report)
        && let Some(section) = crate::lut::section_of(&old)
    {
        markdown = crate::lut::replace_section(&markdown, section);
    }
    write(&results.config.report, &markdown)?;
    written.push(results.config.report.clone());
    Ok(written)
}
