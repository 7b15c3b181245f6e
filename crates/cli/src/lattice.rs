//! `roughtraj lattice`: motion primitives for planners (Nav2 JSON, SBPL .mprim, CSV, JSON) on
//! flat ground, and terrain-aware primitive sets on a map; sharded runs and their merge.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use plotters::prelude::*;
use roughtraj::terrain::Terrain;
use roughtraj_lattice::{
    Lattice, LatticeError, LatticeProblem, LatticeSpec, Lut, Progress, RunOutput, Shard, ShardFile,
    TerrainSet, output,
};

use crate::CliError;
use crate::plan::extension;
use crate::plot::{FONT, draw_to, ramp};

/// Help shown after `roughtraj lattice --help`.
pub const HELP: &str = "\
Examples:
  roughtraj lattice examples/lattice-rocky7-flat.toml --out rocky7.json            # Nav2
  roughtraj lattice examples/lattice-rocky7-flat.toml --out rocky7.mprim           # SBPL
  roughtraj lattice examples/lattice-rocky7-flat.toml --out prims.csv --plot prims.svg
  roughtraj lattice examples/lattice-rocky7-hills.toml --out hills.csv --plot hills.svg
  roughtraj lattice SPEC --shard 0/2 --out part0.json   (and 1/2 -> part1.json), then
  roughtraj lattice SPEC --merge part0.json --merge part1.json --out lattice.json
  roughtraj lattice SPEC --resume run.d --out lattice.json   (again after an interruption)
  roughtraj lattice examples/lattice-rocky7-lut.toml --format lut --out table.json  # lookup table

Formats (--format, default from the --out extension): nav2 (.json on flat ground: Nav2 Smac
State Lattice `lattice_filepath`), sbpl (.mprim), csv (our table: one row per primitive, or per
start cell and primitive on terrain), json (ours: spec, primitives with poses and controls,
terrain rows with paths; the default for .json with a terrain). nav2 and sbpl are flat-ground
formats. `[motion] reverse = true` adds reverse primitives (sbpl, csv, json; Nav2 reverses
forward primitives itself). lut (JSON, or CSV with a .csv --out): a lookup table of solved flat goals over the
spec's [lut] axes, for seeding solves (roughtraj_lattice::lut::Lut::seed). The spec is
documented in docs/lattice.md.

Exit codes:
  0 ok, 1 bad spec / no primitive for a heading / symmetry check failed / cannot write, 2 usage.";

/// Output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LatticeFormat {
    /// Nav2 Smac State Lattice JSON (flat ground).
    Nav2,
    /// SBPL .mprim (flat ground).
    Sbpl,
    /// Our CSV.
    Csv,
    /// Our JSON.
    Json,
    /// A lookup table of solved goals over the spec's `[lut]` axes (JSON, or CSV for a .csv
    /// --out).
    Lut,
}

/// Arguments of `roughtraj lattice`.
#[derive(Debug, Args)]
pub struct LatticeArgs {
    /// The lattice spec (.toml or .json).
    #[arg(value_name = "SPEC")]
    pub spec: PathBuf,
    /// The output file (a shard file with --shard).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Output format (default from the extension of --out).
    #[arg(long, value_enum)]
    pub format: Option<LatticeFormat>,
    /// Draw the primitives (.svg or .png): all of them on flat ground, the feasible ones over
    /// the shaded terrain otherwise.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Solve only part i of n of the jobs and write a shard file (JSON) to --out.
    #[arg(long, value_name = "i/n", conflicts_with = "merge")]
    pub shard: Option<String>,
    /// Merge shard files (repeat for each) into the final output instead of solving.
    #[arg(long, value_name = "SHARD.json")]
    pub merge: Vec<PathBuf>,
    /// Keep the run's shards in DIR as they are solved; run the same command again after an
    /// interruption and the shards already there are reused.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["merge", "shard"])]
    pub resume: Option<PathBuf>,
    /// Number of shards of a --resume run (default 16).
    #[arg(long, value_name = "N", requires = "resume")]
    pub chunks: Option<usize>,
}

fn spec_error(path: &Path, source: LatticeError) -> CliError {
    CliError::Lattice {
        path: path.to_path_buf(),
        source: Box::new(source),
    }
}

/// A progress bar on a terminal's stderr; silent otherwise.
struct Bar {
    bar: Mutex<Option<ProgressBar>>,
    visible: bool,
}

impl Progress for Bar {
    fn stage(&self, name: &str, total: usize) {
        if !self.visible {
            return;
        }
        let bar = ProgressBar::new(total as u64);
        if let Ok(style) =
            ProgressStyle::with_template("{msg:>18} [{bar:40}] {pos}/{len} ({per_sec}, eta {eta})")
        {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_message(name.to_string());
        if let Ok(mut b) = self.bar.lock()
            && let Some(old) = b.replace(bar)
        {
            old.finish_and_clear();
        }
    }

    fn tick(&self) {
        if let Ok(b) = self.bar.lock()
            && let Some(bar) = b.as_ref()
        {
            bar.inc(1);
        }
    }
}

impl Bar {
    fn finish(&self) {
        if let Ok(mut b) = self.bar.lock()
            && let Some(bar) = b.take()
        {
            bar.finish_and_clear();
        }
    }
}

/// Today's date as YYYY-MM-DD (UTC; `SOURCE_DATE_EPOCH`, seconds since 1970, overrides the
/// clock, for reproducible files; a value that is not a representable date is ignored like an
/// unparsable one).
pub fn today() -> String {
    let epoch = std::env::var("SOURCE_DATE_EPOCH")
        .ok()
        .and_then(|s| s.parse::<i64>().ok())
        .and_then(date_of);
    epoch
        .unwrap_or_else(|| time::OffsetDateTime::now_utc().date())
        .to_string()
}

/// The UTC date `secs` seconds after 1970-01-01 (None beyond the `time` crate's range, years
/// ±9999).
fn date_of(secs: i64) -> Option<time::Date> {
    time::OffsetDateTime::from_unix_timestamp(secs)
        .ok()
        .map(|t| t.date())
}

/// Runs `roughtraj lattice`.
pub fn run(args: &LatticeArgs) -> Result<(), CliError> {
    let spec = LatticeSpec::from_path(&args.spec).map_err(|e| spec_error(&args.spec, e))?;
    let terrain_mode = spec.terrain.is_some();
    let format = resolve_format(args, terrain_mode, spec.motion.reverse)?;
    if let Some(p) = &args.plot {
        crate::plot::check_extension(p)?;
    }
    let base = args.spec.parent().unwrap_or(Path::new("."));
    let problem = LatticeProblem::new(spec, base).map_err(|e| spec_error(&args.spec, e))?;
    if format == LatticeFormat::Lut {
        return run_lut(args, &problem);
    }
    let shard = match &args.shard {
        Some(s) => Shard::parse(s).map_err(|e| spec_error(&args.spec, e))?,
        None => Shard::ALL,
    };
    let threads = args.threads.unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| {
            spec_error(
                &args.spec,
                LatticeError::Shard {
                    message: e.to_string(),
                },
            )
        })?;
    let bar = Bar {
        bar: Mutex::new(None),
        visible: std::io::stderr().is_terminal(),
    };
    let started = Instant::now();
    let result = if let Some(dir) = &args.resume {
        let chunks = args.chunks.unwrap_or(16);
        pool.install(|| roughtraj_lattice::resume::run_resumable(&problem, dir, chunks, &bar))
            .map(|(output, report)| {
                println!(
                    "resume {}: {} of {} shards reused, {} solved",
                    dir.display(),
                    report.reused,
                    report.chunks,
                    report.solved
                );
                output
            })
    } else if args.merge.is_empty() {
        pool.install(|| roughtraj_lattice::run(&problem, shard, &bar))
    } else {
        let shards = args
            .merge
            .iter()
            .map(|p| read_shard(p))
            .collect::<Result<Vec<_>, _>>()?;
        pool.install(|| roughtraj_lattice::merge(&problem, &shards, &bar))
    };
    bar.finish();
    let elapsed = started.elapsed().as_secs_f64();
    let output = result.map_err(|e| spec_error(&args.spec, e))?;
    let workers = pool.current_num_threads();
    match &output {
        RunOutput::Shard(file) => {
            let out = args.out.as_ref().ok_or_else(|| CliError::InvalidScenario {
                path: args.spec.clone(),
                message: "--shard needs --out SHARD.json".to_string(),
            })?;
            let text = serde_json::to_string(file).map_err(|e| CliError::output(out, e))?;
            write(out, &text)?;
            let n = file.flat.len() + file.terrain.len();
            println!(
                "shard {}/{}: {n} of {} jobs in {elapsed:.2} s ({:.0} solves/s per thread, {workers} threads) -> {}",
                file.shard.index,
                file.shard.count,
                file.jobs,
                n as f64 / elapsed / workers as f64,
                out.display()
            );
            Ok(())
        }
        RunOutput::Flat(lattice) => {
            summarize(lattice, None, elapsed, workers);
            if let Some(out) = &args.out {
                let text = match format {
                    LatticeFormat::Nav2 => output::nav2_json(lattice, &today()),
                    LatticeFormat::Sbpl => output::sbpl_mprim(lattice),
                    LatticeFormat::Csv => output::flat_csv(lattice),
                    LatticeFormat::Json | LatticeFormat::Lut => {
                        output::json(problem.spec(), lattice, None)
                    }
                }
                .map_err(|e| CliError::output(out, e))?;
                write(out, &text)?;
            }
            if let Some(p) = &args.plot {
                plot_flat(lattice, p)?;
            }
            Ok(())
        }
        RunOutput::Terrain(set) => {
            summarize(&set.lattice, Some(set), elapsed, workers);
            if let Some(out) = &args.out {
                let text = match format {
                    LatticeFormat::Csv => output::terrain_csv(set),
                    _ => output::json(problem.spec(), &set.lattice, Some(set)),
                }
                .map_err(|e| CliError::output(out, e))?;
                write(out, &text)?;
            }
            if let (Some(p), Some(terrain)) = (&args.plot, problem_terrain(&problem, base)) {
                plot_terrain(set, terrain.as_ref(), p)?;
            }
            Ok(())
        }
    }
}

/// `--format lut`: builds the lookup table and writes it (JSON, or CSV for a .csv --out).
fn run_lut(args: &LatticeArgs, problem: &LatticeProblem) -> Result<(), CliError> {
    let usage = |message: &str| CliError::InvalidScenario {
        path: args.spec.clone(),
        message: message.to_string(),
    };
    if args.shard.is_some() || !args.merge.is_empty() {
        return Err(usage(
            "--format lut does not take --shard or --merge (a table is built in one run)",
        ));
    }
    if problem.spec().terrain.is_some() {
        return Err(usage(
            "a lookup table holds flat-ground solutions; remove [terrain] and [region] from the spec",
        ));
    }
    if args.plot.is_some() {
        return Err(usage("--plot draws primitives; a lookup table has none"));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()
        .map_err(|e| usage(&e.to_string()))?;
    let bar = Bar {
        bar: Mutex::new(None),
        visible: std::io::stderr().is_terminal(),
    };
    let started = Instant::now();
    let table = pool.install(|| Lut::build(problem, &bar));
    bar.finish();
    let table = table.map_err(|e| spec_error(&args.spec, e))?;
    let elapsed = started.elapsed().as_secs_f64();
    let s = &table.stats;
    println!(
        "lut          {} nodes for {} ({} x, {} y, {} yaw, {} v0, {} ω0): {} converged; {} solved by continuation ({} from a neighbour, {} from the closed form, {} roots), {} by the mirror",
        s.cells,
        table.vehicle,
        table.axes.x_m.count,
        table.axes.y_m.count,
        table.axes.yaw_rad.count,
        table.axes.start_speed_m_s.count,
        table.axes.start_yaw_rate_rad_s.count,
        s.converged,
        s.solved,
        s.from_neighbour,
        s.from_closed_form,
        s.roots,
        s.mirrored
    );
    println!(
        "symmetry     {} mirrored nodes solved too: {} mismatches, max deviation {:.1e}",
        s.symmetry_checked, s.symmetry_mismatches, s.max_symmetry_deviation
    );
    println!(
        "time         {elapsed:.2} s on {} threads ({} flat solves)",
        pool.current_num_threads(),
        s.solves
    );
    if let Some(out) = &args.out {
        let text = if extension(out).as_deref() == Some("csv") {
            table.to_csv()
        } else {
            table.to_json()
        }
        .map_err(|e| CliError::output(out, e))?;
        write(out, &text)?;
    }
    Ok(())
}

fn problem_terrain(problem: &LatticeProblem, base: &Path) -> Option<std::sync::Arc<dyn Terrain>> {
    problem.spec().terrain.as_ref()?.build(base).ok()
}

fn resolve_format(
    args: &LatticeArgs,
    terrain: bool,
    reverse: bool,
) -> Result<LatticeFormat, CliError> {
    let from_ext = args
        .out
        .as_ref()
        .and_then(|o| match extension(o).as_deref() {
            Some("mprim") => Some(LatticeFormat::Sbpl),
            Some("csv") => Some(LatticeFormat::Csv),
            Some("json") if terrain => Some(LatticeFormat::Json),
            Some("json") => Some(LatticeFormat::Nav2),
            _ => None,
        });
    let format = match (args.format, from_ext) {
        (Some(f), _) | (None, Some(f)) => f,
        (None, None) if args.out.is_none() || args.shard.is_some() => LatticeFormat::Json,
        (None, None) => {
            return Err(CliError::UnknownFormat {
                path: args.out.clone().unwrap_or_default(),
                expected: ".json (nav2 or ours), .mprim (sbpl) or .csv, or give --format",
            });
        }
    };
    if format == LatticeFormat::Lut {
        return Ok(format);
    }
    if terrain && matches!(format, LatticeFormat::Nav2 | LatticeFormat::Sbpl) {
        return Err(CliError::InvalidScenario {
            path: args.spec.clone(),
            message: "nav2 and sbpl are flat-ground formats; a terrain set is written as csv or json (remove [terrain] for a planner file)".to_string(),
        });
    }
    if reverse && format == LatticeFormat::Nav2 {
        return Err(CliError::InvalidScenario {
            path: args.spec.clone(),
            message: roughtraj_lattice::output::NAV2_REVERSE_MESSAGE.to_string(),
        });
    }
    Ok(format)
}

fn read_shard(path: &Path) -> Result<ShardFile, CliError> {
    let text = std::fs::read_to_string(path).map_err(|source| CliError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|source| CliError::Shard {
        path: path.to_path_buf(),
        source,
    })
}

fn write(path: &Path, text: &str) -> Result<(), CliError> {
    std::fs::write(path, text).map_err(|e| CliError::output(path, e))
}

fn summarize(lattice: &Lattice, set: Option<&TerrainSet>, elapsed: f64, workers: usize) {
    let s = &lattice.stats;
    println!(
        "lattice      {} primitives over {} headings ({} m grid) for {} at {:.2} -> {:.2} m/s",
        lattice.primitives.len(),
        lattice.heading_angles.len(),
        lattice.resolution_m,
        lattice.vehicle,
        lattice.speed_m_s[0],
        lattice.speed_m_s[1]
    );
    println!(
        "flat solves  {} (representative headings), {} converged, {} feasible, {} kept; {} images by symmetry, re-simulated (max deviation {:.1e})",
        s.solved, s.converged, s.feasible, s.kept, s.mirrored, s.max_mirror_deviation
    );
    if s.reversed > 0 {
        println!(
            "reverse      {} reverse primitives (SBPL cost ×{}), re-simulated against the point reflection of their forward ones (max deviation {:.1e})",
            s.reversed, lattice.reverse_cost_multiplier, s.max_reverse_deviation
        );
    }
    println!(
        "limits       steering {:.1}° (turning radius {:.3} m)",
        lattice.limits.max_steer_rad.to_degrees(),
        lattice.turning_radius_m
    );
    if let Some(set) = set {
        let feasible = set.rows.iter().filter(|r| r.feasible).count();
        println!(
            "terrain      {} 3D solves, {feasible} feasible",
            set.rows.len()
        );
    }
    let solves = s.solved + set.map_or(0, |t| t.rows.len());
    println!(
        "time         {elapsed:.2} s on {workers} threads ({:.0} solves/s per thread)",
        solves as f64 / elapsed / workers as f64
    );
}

type Area<DB> = DrawingArea<DB, plotters::coord::Shift>;

/// Size of the lattice figures, px.
const SIZE: (u32, u32) = (1100, 1000);

fn heading_colour(k: usize, n: usize) -> RGBColor {
    let hsl = HSLColor(k as f64 / n.max(1) as f64, 0.75, 0.42);
    let (r, g, b) = hsl.rgb();
    RGBColor(r, g, b)
}

fn flat_chart<DB: DrawingBackend>(area: &Area<DB>, lattice: &Lattice) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut extent: f64 = lattice.resolution_m;
    for p in &lattice.primitives {
        for q in &p.poses {
            extent = extent.max(q[0].abs()).max(q[1].abs());
        }
    }
    let e = extent * 1.08;
    let title = format!(
        "{} primitives, {} headings, {} m grid ({} at {:.2} m/s; colour = start heading)",
        lattice.primitives.len(),
        lattice.heading_angles.len(),
        lattice.resolution_m,
        lattice.vehicle,
        lattice.speed_m_s[0]
    );
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d(-e..e, -e..e)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("x [m]")
        .y_desc("y [m]")
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .light_line_style(RGBColor(235, 235, 235).stroke_width(1))
        .draw()
        .map_err(|e| e.to_string())?;
    let n = lattice.heading_angles.len();
    for p in &lattice.primitives {
        let mut pts = vec![(0.0, 0.0)];
        pts.extend(p.poses.iter().map(|q| (q[0], q[1])));
        chart
            .draw_series(LineSeries::new(
                pts,
                heading_colour(p.start_angle_index, n).stroke_width(2),
            ))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn plot_flat(lattice: &Lattice, path: &Path) -> Result<(), CliError> {
    draw_to(path, SIZE, |a| flat_chart(a, lattice))
}

fn terrain_chart<DB: DrawingBackend>(
    area: &Area<DB>,
    set: &TerrainSet,
    terrain: &dyn Terrain,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE).map_err(|e| e.to_string())?;
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for r in &set.rows {
        for q in r
            .path
            .iter()
            .chain(std::iter::once(&[r.start_x, r.start_y, 0.0]))
        {
            x0 = x0.min(q[0]);
            x1 = x1.max(q[0]);
            y0 = y0.min(q[1]);
            y1 = y1.max(q[1]);
        }
    }
    if !(x0.is_finite() && y0.is_finite()) {
        return Err("no rows to plot".to_string());
    }
    let pad = 0.5;
    let span = (x1 - x0).max(y1 - y0) + 2.0 * pad;
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (x0, x1, y0, y1) = (
        cx - span / 2.0,
        cx + span / 2.0,
        cy - span / 2.0,
        cy + span / 2.0,
    );
    let feasible = set.rows.iter().filter(|r| r.feasible).count();
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!(
                "Terrain-aware primitives: {feasible} of {} feasible (blue), the others red",
                set.rows.len()
            ),
            (FONT, 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    let n = 100usize;
    let d = span / n as f64;
    let heights: Vec<Option<f64>> = (0..n * n)
        .map(|k| {
            let (i, j) = (k % n, k / n);
            terrain
                .height(x0 + (i as f64 + 0.5) * d, y0 + (j as f64 + 0.5) * d)
                .ok()
        })
        .collect();
    let (lo, hi) = heights
        .iter()
        .flatten()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), h| {
            (a.min(*h), b.max(*h))
        });
    let scale = if hi > lo { hi - lo } else { 1.0 };
    chart
        .draw_series(heights.iter().enumerate().filter_map(|(k, h)| {
            let h = (*h)?;
            let (i, j) = (k % n, k / n);
            let p0 = (x0 + i as f64 * d, y0 + j as f64 * d);
            Some(Rectangle::new(
                [p0, (p0.0 + d, p0.1 + d)],
                ramp((h - lo) / scale).filled(),
            ))
        }))
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("world x [m]")
        .y_desc("world y [m]")
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .draw()
        .map_err(|e| e.to_string())?;
    for r in set.rows.iter().filter(|r| !r.feasible) {
        chart
            .draw_series(LineSeries::new(
                r.path.iter().map(|q| (q[0], q[1])),
                RGBColor(214, 39, 40).mix(0.6).stroke_width(1),
            ))
            .map_err(|e| e.to_string())?;
    }
    for r in set.rows.iter().filter(|r| r.feasible) {
        chart
            .draw_series(LineSeries::new(
                r.path.iter().map(|q| (q[0], q[1])),
                RGBColor(0, 82, 204).stroke_width(2),
            ))
            .map_err(|e| e.to_string())?;
    }
    let mut starts: Vec<(f64, f64)> = set.rows.iter().map(|r| (r.start_x, r.start_y)).collect();
    starts.dedup();
    chart
        .draw_series(
            starts
                .into_iter()
                .map(|p| Circle::new(p, 4, BLACK.filled())),
        )
        .map_err(|e| e.to_string())?;
    Ok(())
}

fn plot_terrain(set: &TerrainSet, terrain: &dyn Terrain, path: &Path) -> Result<(), CliError> {
    draw_to(path, SIZE, |a| terrain_chart(a, set, terrain))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_of_known_days() {
        let day = |d: i64| date_of(d * 86_400).unwrap().to_string();
        assert_eq!(day(0), "1970-01-01");
        assert_eq!(day(19_723), "2024-01-01");
        assert_eq!(day(11_016), "2000-02-29");
        assert_eq!(date_of(-1).unwrap().to_string(), "1969-12-31");
        assert_eq!(date_of(i64::MAX), None);
    }
}
