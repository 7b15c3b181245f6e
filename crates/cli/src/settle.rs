//! `roughtraj settle`: batch suspension solve over a list of poses.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use roughtraj::forward::wrap_angle;
use roughtraj::suspension::{Configuration, ContactModel, PlanarPose, SettleError, Settler};
use roughtraj::terrain::io::limits::{open_bounded, read_to_string_bounded};
use roughtraj::terrain::{
    Domain, GridTerrain, Interpolation, Num, ReadLimits, Terrain, TerrainSpec, read_grid_file_with,
};
use roughtraj::{SharedSuspension, Vehicle};

use crate::CliError;
use crate::cli::{ContactArg, InterpolationArg, SettleArgs};
use crate::output::{self, Inputs, PendingFile};
use crate::plan::extension;
use crate::table::contact_columns;

/// Poses closer than this to the previous settled pose are warm-started from it, m (the
/// library's rule, `Settler::settle_next`).
pub use roughtraj::suspension::PATH_WARM_START_DISTANCE_M as WARM_START_DISTANCE_M;
/// Poses whose heading differs less than this from the previous settled pose are warm-started,
/// rad (the library's rule, `Settler::settle_next`).
pub use roughtraj::suspension::PATH_WARM_START_YAW_RAD as WARM_START_YAW_RAD;

/// Reads a terrain file: a [`TerrainSpec`] in TOML or JSON (grid paths relative to the file's
/// directory), or a grid file (`.asc`, `.tif`, `.tiff`) interpolated with `interpolation`;
/// within `limits`.
pub fn load_terrain(
    path: &Path,
    interpolation: Interpolation,
    limits: &ReadLimits,
) -> Result<Arc<dyn Terrain>, CliError> {
    let err = |message: String| CliError::Terrain {
        path: path.to_path_buf(),
        message,
    };
    let read = || {
        read_to_string_bounded(path, limits.max_bytes).map_err(|source| CliError::Read {
            path: path.to_path_buf(),
            source,
        })
    };
    let ext = extension(path);
    let spec: TerrainSpec = match ext.as_deref() {
        Some("asc" | "tif" | "tiff" | "png") => {
            let grid = read_grid_file_with(path, limits).map_err(|source| CliError::Grid {
                path: path.to_path_buf(),
                source: Box::new(source),
            })?;
            return Ok(Arc::new(GridTerrain::new(grid, interpolation)));
        }
        Some("toml") => {
            let text = read()?;
            toml::from_str(&text).map_err(|e| {
                let (line, column) = roughtraj::line_column(&text, e.span().map_or(0, |s| s.start));
                err(format!(
                    "{line}:{column}: {}{}",
                    clip(e.message()),
                    scenario_hint(
                        toml::from_str::<toml::Table>(&text)
                            .ok()
                            .as_ref()
                            .map(|t| t.contains_key("terrain") && !t.contains_key("kind"))
                    )
                ))
            })?
        }
        Some("json") => {
            let text = read()?;
            serde_json::from_str(&text).map_err(|e| {
                let scenario_like = serde_json::from_str::<serde_json::Value>(&text)
                    .ok()
                    .map(|v| v.get("terrain").is_some() && v.get("kind").is_none());
                err(format!(
                    "{}:{}: {}{}",
                    e.line(),
                    e.column(),
                    clip(&e.to_string()),
                    scenario_hint(scenario_like)
                ))
            })?
        }
        _ => {
            return Err(CliError::UnknownFormat {
                path: path.to_path_buf(),
                expected: ".toml or .json (a terrain spec), .asc or .tif/.tiff (a grid)",
            });
        }
    };
    let base = path.parent().unwrap_or(Path::new("."));
    spec.build_with(base, limits)
        .map_err(|source| CliError::TerrainBuild {
            path: path.to_path_buf(),
            source: Box::new(source),
        })
}

/// A parser message, cut to 500 characters (a huge one-line input must not be echoed whole).
pub fn clip(message: &str) -> String {
    const MAX: usize = 500;
    if message.chars().count() <= MAX {
        message.to_string()
    } else {
        let cut: String = message.chars().take(MAX).collect();
        format!("{cut}… (message cut)")
    }
}

fn scenario_hint(scenario_like: Option<bool>) -> &'static str {
    if scenario_like == Some(true) {
        "\nhint: this looks like a scenario file (it has a `terrain` section); --terrain takes a terrain spec (what a scenario holds under [terrain], with `kind` at the top level) or a grid file (.asc, .tif)"
    } else {
        ""
    }
}

/// One pose of the batch, with its 1-based line in the poses file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseRow {
    /// Line in the file.
    pub line: u64,
    /// The pose (world frame), as read (the yaw unwrapped).
    pub pose: PlanarPose,
}

/// A streaming reader of a poses CSV (header with `x`, `y`, `yaw`, each once; other columns
/// ignored): one record in memory at a time, the file read within the byte limit.
pub struct PoseReader {
    path: PathBuf,
    reader: csv::Reader<Box<dyn std::io::Read>>,
    record: csv::StringRecord,
    columns: [usize; 3],
}

impl PoseReader {
    /// Opens `path` and checks its header.
    pub fn open(path: &Path, limits: &ReadLimits) -> Result<Self, CliError> {
        let file = open_bounded(path, limits.max_bytes).map_err(|source| CliError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_reader(Box::new(file), path)
    }

    /// Reads poses from `input` (`path` names it in messages) and checks the header.
    pub fn from_reader(input: Box<dyn std::io::Read>, path: &Path) -> Result<Self, CliError> {
        let at = |line: u64, message: String| CliError::Poses {
            path: path.to_path_buf(),
            line,
            message,
        };
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .flexible(false)
            .from_reader(input);
        let headers = reader.headers().map_err(|e| at(1, e.to_string()))?.clone();
        let found = || clip(&headers.iter().collect::<Vec<_>>().join(","));
        let mut columns = [0; 3];
        for (slot, name) in columns.iter_mut().zip(["x", "y", "yaw"]) {
            let mut hits = headers.iter().enumerate().filter(|(_, h)| *h == name);
            *slot = match (hits.next(), hits.next()) {
                (Some((i, _)), None) => i,
                (None, _) => {
                    return Err(at(
                        1,
                        format!(
                            "the header has no `{name}` column (found: {}); the poses need columns x,y,yaw (m, m, rad)",
                            found()
                        ),
                    ));
                }
                (Some((i, _)), Some((j, _))) => {
                    return Err(at(
                        1,
                        format!(
                            "the header has two `{name}` columns (columns {} and {}); keep one",
                            i + 1,
                            j + 1
                        ),
                    ));
                }
            };
        }
        Ok(Self {
            path: path.to_path_buf(),
            reader,
            record: csv::StringRecord::new(),
            columns,
        })
    }

    /// The next pose, None at the end of the file.
    pub fn next_pose(&mut self) -> Result<Option<PoseRow>, CliError> {
        let at = |line: u64, message: String| CliError::Poses {
            path: self.path.clone(),
            line,
            message,
        };
        match self.reader.read_record(&mut self.record) {
            Ok(false) => return Ok(None),
            Ok(true) => {}
            Err(e) => {
                let line = e.position().map_or(0, |p| p.line());
                return Err(at(line, clip(&e.to_string())));
            }
        }
        let line = self.record.position().map_or(0, |p| p.line());
        let mut values = [0.0; 3];
        for (v, (&i, name)) in values
            .iter_mut()
            .zip(self.columns.iter().zip(["x", "y", "yaw"]))
        {
            let text = self.record.get(i).unwrap_or("");
            let value: f64 = text
                .parse()
                .map_err(|_| at(line, format!("`{name}` = `{}` is not a number", clip(text))))?;
            if !value.is_finite() {
                return Err(at(
                    line,
                    format!("`{name}` = {value} is not finite; give a finite number"),
                ));
            }
            *v = value;
        }
        Ok(Some(PoseRow {
            line,
            pose: PlanarPose {
                x: values[0],
                y: values[1],
                yaw: values[2],
            },
        }))
    }
}

/// Reads a whole poses CSV into memory (see [`PoseReader`]; `roughtraj settle` streams instead).
pub fn read_poses(path: &Path, limits: &ReadLimits) -> Result<Vec<PoseRow>, CliError> {
    let mut reader = PoseReader::open(path, limits)?;
    let mut poses = Vec::new();
    while let Some(p) = reader.next_pose()? {
        poses.push(p);
    }
    if poses.is_empty() {
        return Err(no_poses(path));
    }
    Ok(poses)
}

fn no_poses(path: &Path) -> CliError {
    CliError::Poses {
        path: path.to_path_buf(),
        line: 1,
        message: "no poses: add one row of x,y,yaw per pose after the header".to_string(),
    }
}

/// The outcome of settling one pose.
pub type SettleOutcome = Result<Configuration, PoseFailure>;

/// Why one pose of a batch could not be settled (the table's `error` column is its
/// [`roughtraj::error_report`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PoseFailure {
    /// The pose is outside the terrain's domain.
    #[error("pose ({}, {}) m is off the map, which covers {domain}", Num(*x), Num(*y))]
    OffMap {
        /// World x, m.
        x: f64,
        /// World y, m.
        y: f64,
        /// The terrain's domain.
        domain: Domain,
    },
    /// The suspension solver failed.
    #[error(transparent)]
    Settle(#[from] SettleError),
    /// The solver panicked (a bug; the batch goes on with the other poses).
    #[error("internal error (please report it): the solver panicked: {0}")]
    Panicked(String),
}

/// Settles poses one after another, warm-starting a pose close to the previous settled one (see
/// [`WARM_START_DISTANCE_M`]); holds only that previous configuration.
pub struct Batch<'a> {
    settler: &'a mut Settler<SharedSuspension>,
    terrain: &'a dyn Terrain,
    domain: Domain,
    previous: Option<Configuration>,
}

impl<'a> Batch<'a> {
    /// A batch on `terrain`.
    pub fn new(settler: &'a mut Settler<SharedSuspension>, terrain: &'a dyn Terrain) -> Self {
        Self {
            settler,
            terrain,
            domain: terrain.domain(),
            previous: None,
        }
    }

    /// Settles `pose` (its yaw wrapped to (−π, π] first).
    pub fn settle(&mut self, pose: PlanarPose) -> SettleOutcome {
        let p = PlanarPose {
            yaw: wrap_angle(pose.yaw),
            ..pose
        };
        if !self.domain.contains(p.x, p.y) {
            return Err(PoseFailure::OffMap {
                x: p.x,
                y: p.y,
                domain: self.domain,
            });
        }
        self.settler
            .settle_next(self.terrain, p, &mut self.previous, &[])
            .map_err(PoseFailure::Settle)
    }
}

/// Settles every pose (warm-starting close consecutive poses, see [`WARM_START_DISTANCE_M`]).
pub fn settle_all(
    settler: &mut Settler<SharedSuspension>,
    terrain: &dyn Terrain,
    poses: &[PoseRow],
) -> Vec<SettleOutcome> {
    let mut batch = Batch::new(settler, terrain);
    poses.iter().map(|row| batch.settle(row.pose)).collect()
}

/// The settle table's header: `x,y,yaw,z,roll,pitch`, joints, contacts, `iterations`,
/// `max_residual`, `error`.
pub fn table_header(joint_names: &[&str], wheel_names: &[&str]) -> Vec<String> {
    let mut header: Vec<String> = ["x", "y", "yaw", "z", "roll", "pitch"]
        .iter()
        .map(|s| (*s).to_string())
        .collect();
    header.extend(joint_names.iter().map(|s| (*s).to_string()));
    header.extend(contact_columns(wheel_names));
    header.extend(
        ["iterations", "max_residual", "error"]
            .iter()
            .map(|s| (*s).to_string()),
    );
    header
}

/// Writes one row of the settle table (the yaw wrapped to (−π, π]) into `record` (reused).
pub fn table_row(
    joints: usize,
    wheels: usize,
    row: &PoseRow,
    outcome: &SettleOutcome,
    record: &mut Vec<String>,
) {
    let p = row.pose;
    record.clear();
    record.extend([p.x, p.y, wrap_angle(p.yaw)].iter().map(f64::to_string));
    match outcome {
        Ok(c) => {
            record.extend([c.z, c.roll, c.pitch].iter().map(f64::to_string));
            record.extend(c.joints().iter().map(f64::to_string));
            for contact in c.contacts() {
                let q = contact.point;
                record.extend([q.x, q.y, q.z].iter().map(f64::to_string));
            }
            record.push(c.iterations.to_string());
            record.push(c.max_residual.to_string());
            record.push(String::new());
        }
        Err(e) => {
            let numbers = 3 + joints + 3 * wheels + 2;
            record.extend(std::iter::repeat_n(String::new(), numbers));
            record.push(roughtraj::error_report(e));
        }
    }
}

/// Writes the settle table of `poses` and their `outcomes` to `writer`.
pub fn write_table<W: Write>(
    joint_names: &[&str],
    wheel_names: &[&str],
    poses: &[PoseRow],
    outcomes: &[SettleOutcome],
    writer: W,
) -> Result<(), csv::Error> {
    let mut w = csv::Writer::from_writer(writer);
    w.write_record(table_header(joint_names, wheel_names))?;
    let mut record = Vec::new();
    for (row, outcome) in poses.iter().zip(outcomes) {
        table_row(
            joint_names.len(),
            wheel_names.len(),
            row,
            outcome,
            &mut record,
        );
        w.write_record(&record)?;
    }
    w.flush()?;
    Ok(())
}

/// Failures met while streaming a batch.
#[derive(Debug, Default)]
struct Failures {
    total: usize,
    failed: usize,
    first: Option<(u64, String)>,
    shown: Vec<(u64, String)>,
}

/// Failures printed as warnings (the rest are counted).
const SHOWN: usize = 10;

/// Streams the poses of `reader` through `batch` into `writer`: constant memory.
fn stream<W: Write>(
    reader: &mut PoseReader,
    batch: &mut Batch<'_>,
    vehicle: &Vehicle,
    writer: W,
    out_name: &Path,
) -> Result<Failures, CliError> {
    let joints = vehicle.suspension.joint_names();
    let wheels = vehicle.suspension.wheel_names();
    let fail = |e: csv::Error| CliError::output(out_name, e);
    let mut w = csv::Writer::from_writer(writer);
    w.write_record(table_header(joints, wheels)).map_err(fail)?;
    let mut record = Vec::new();
    let mut failures = Failures::default();
    while let Some(row) = reader.next_pose()? {
        let outcome = batch.settle(row.pose);
        failures.total += 1;
        if let Err(e) = &outcome {
            let message = roughtraj::error_report(e);
            failures.failed += 1;
            if failures.first.is_none() {
                failures.first = Some((row.line, message.clone()));
            }
            if failures.shown.len() < SHOWN {
                failures.shown.push((row.line, message));
            }
        }
        table_row(joints.len(), wheels.len(), &row, &outcome, &mut record);
        w.write_record(&record).map_err(fail)?;
    }
    w.flush().map_err(|e| CliError::output(out_name, e))?;
    Ok(failures)
}

/// Runs `roughtraj settle`.
///
/// The poses file is read twice, streaming: once to check every row (a malformed file writes
/// nothing), then to settle and write each pose as it comes, so memory stays constant however
/// many poses there are. A file output is written to a temporary file renamed into place when
/// complete; it may not be one of the inputs.
pub fn run(args: &SettleArgs, limits: &ReadLimits) -> Result<(), CliError> {
    let interpolation = match args.interpolation {
        InterpolationArg::Bicubic => Interpolation::Bicubic,
        InterpolationArg::Bilinear => Interpolation::Bilinear,
    };
    if let Some(out) = &args.out {
        let mut inputs = Inputs::default();
        inputs.add(&args.terrain);
        if extension(&args.terrain).as_deref() == Some("png") {
            inputs.add(&roughtraj::terrain::io::png::sidecar_path(&args.terrain));
        }
        inputs.add(&args.poses);
        inputs.check_output(out)?;
    }
    let terrain = load_terrain(&args.terrain, interpolation, limits)?;
    // First pass: every row is valid.
    let mut check = PoseReader::open(&args.poses, limits)?;
    let mut count = 0usize;
    while check.next_pose()?.is_some() {
        count += 1;
    }
    if count == 0 {
        return Err(no_poses(&args.poses));
    }
    drop(check);
    let contact = match args.contact {
        ContactArg::Disc => ContactModel::Disc,
        ContactArg::Vertical => ContactModel::Vertical,
    };
    let (model, _) = crate::vehicle_cmd::resolve(&args.vehicle)?;
    let mut vehicle = Vehicle::from_model(model).with_contact(contact);
    if let Some(tolerance_m) = args.tolerance {
        // `--tolerance` is parsed as a positive finite length, so these options are valid.
        let options = roughtraj::suspension::SettleOptions {
            tolerance_m,
            ..*vehicle.settle_options()
        };
        vehicle
            .set_settle_options(options)
            .expect("invariant: --tolerance is parsed as a positive finite length");
    }
    let mut settler = vehicle.settler();
    let mut batch = Batch::new(&mut settler, terrain.as_ref());
    let mut reader = PoseReader::open(&args.poses, limits)?;
    let failures = match &args.out {
        Some(path) => {
            let mut pending = PendingFile::create(path)?;
            let failures = stream(
                &mut reader,
                &mut batch,
                &vehicle,
                BufWriter::new(pending.file()),
                path,
            )?;
            pending.commit()?;
            failures
        }
        None => stream(
            &mut reader,
            &mut batch,
            &vehicle,
            BufWriter::new(std::io::stdout().lock()),
            Path::new(output::STDOUT),
        )?,
    };
    for (line, message) in &failures.shown {
        output::warn(&format!(
            "warning: {}:{line}: {message}",
            args.poses.display()
        ));
    }
    if failures.failed > failures.shown.len() {
        output::warn(&format!(
            "warning: … and {} more poses failed",
            failures.failed - failures.shown.len()
        ));
    }
    match failures.first {
        None => Ok(()),
        Some((line, message)) => Err(CliError::SettleFailures {
            path: args.poses.clone(),
            failed: failures.failed,
            total: failures.total,
            first_line: line,
            first_message: message,
        }),
    }
}
