//! `roughtraj settle`: batch suspension solve over a list of poses.

use std::io::Write;
use std::path::Path;
use std::sync::Arc;

use roughtraj::suspension::{Configuration, ContactModel, PlanarPose, Settler};
use roughtraj::terrain::{GridTerrain, Interpolation, Terrain, TerrainSpec, read_grid_file};
use roughtraj::{SharedSuspension, Vehicle};

use crate::CliError;
use crate::cli::{ContactArg, InterpolationArg, SettleArgs, VehicleArg};
use crate::plan::{describe_domain, extension};
use crate::table::contact_columns;

/// Poses closer than this to the previous settled pose are warm-started from it, m.
pub const WARM_START_DISTANCE_M: f64 = 0.25;
/// Poses whose heading differs less than this from the previous settled pose are warm-started, rad.
pub const WARM_START_YAW_RAD: f64 = 0.35;

/// Reads a terrain file: a [`TerrainSpec`] in TOML or JSON (grid paths relative to the file's
/// directory), or a grid file (`.asc`, `.tif`, `.tiff`) interpolated with `interpolation`.
pub fn load_terrain(
    path: &Path,
    interpolation: Interpolation,
) -> Result<Arc<dyn Terrain>, CliError> {
    let err = |message: String| CliError::Terrain {
        path: path.to_path_buf(),
        message,
    };
    let ext = extension(path);
    let spec: TerrainSpec = match ext.as_deref() {
        Some("asc" | "tif" | "tiff") => {
            let grid = read_grid_file(path).map_err(|e| err(e.to_string()))?;
            return Ok(Arc::new(GridTerrain::new(grid, interpolation)));
        }
        Some("toml") => {
            let text = std::fs::read_to_string(path).map_err(|e| err(e.to_string()))?;
            toml::from_str(&text).map_err(|e| err(e.to_string()))?
        }
        Some("json") => {
            let text = std::fs::read_to_string(path).map_err(|e| err(e.to_string()))?;
            serde_json::from_str(&text).map_err(|e| err(e.to_string()))?
        }
        _ => {
            return Err(CliError::UnknownFormat {
                path: path.to_path_buf(),
                expected: ".toml or .json (a terrain spec), .asc or .tif/.tiff (a grid)",
            });
        }
    };
    let base = path.parent().unwrap_or(Path::new("."));
    spec.build(base).map_err(|e| err(e.to_string()))
}

/// One pose of the batch, with its 1-based line in the poses file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseRow {
    /// Line in the file.
    pub line: u64,
    /// The pose (world frame).
    pub pose: PlanarPose,
}

/// Reads a poses CSV (header with `x`, `y`, `yaw`; other columns ignored).
pub fn read_poses(path: &Path) -> Result<Vec<PoseRow>, CliError> {
    let at = |line: u64, message: String| CliError::Poses {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .flexible(false)
        .from_path(path)
        .map_err(|e| at(0, e.to_string()))?;
    let headers = reader.headers().map_err(|e| at(1, e.to_string()))?.clone();
    let column = |name: &str| {
        headers.iter().position(|h| h == name).ok_or_else(|| {
            at(
                1,
                format!(
                    "the header has no `{name}` column (found: {}); the poses need columns x,y,yaw (m, m, rad)",
                    headers.iter().collect::<Vec<_>>().join(",")
                ),
            )
        })
    };
    let (ix, iy, iyaw) = (column("x")?, column("y")?, column("yaw")?);
    let mut poses = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            at(line, e.to_string())
        })?;
        let line = record.position().map_or(0, |p| p.line());
        let field = |i: usize, name: &str| -> Result<f64, CliError> {
            let text = record.get(i).unwrap_or("");
            let value: f64 = text
                .parse()
                .map_err(|_| at(line, format!("`{name}` = `{text}` is not a number")))?;
            if !value.is_finite() {
                return Err(at(
                    line,
                    format!("`{name}` = {value} is not finite; give a finite number"),
                ));
            }
            Ok(value)
        };
        poses.push(PoseRow {
            line,
            pose: PlanarPose {
                x: field(ix, "x")?,
                y: field(iy, "y")?,
                yaw: field(iyaw, "yaw")?,
            },
        });
    }
    if poses.is_empty() {
        return Err(at(
            1,
            "no poses: add one row of x,y,yaw per pose after the header".to_string(),
        ));
    }
    Ok(poses)
}

/// The outcome of settling one pose.
pub type SettleOutcome = Result<Configuration, String>;

/// Settles every pose (warm-starting close consecutive poses, see [`WARM_START_DISTANCE_M`]).
pub fn settle_all(
    settler: &mut Settler<SharedSuspension>,
    terrain: &dyn Terrain,
    poses: &[PoseRow],
) -> Vec<SettleOutcome> {
    let domain = terrain.domain();
    let mut previous: Option<Configuration> = None;
    let mut out = Vec::with_capacity(poses.len());
    for row in poses {
        let p = row.pose;
        if !domain.contains(p.x, p.y) {
            out.push(Err(format!(
                "pose ({}, {}) m is off the map, which covers {}",
                p.x,
                p.y,
                describe_domain(&domain)
            )));
            continue;
        }
        let seed = previous.filter(|c| {
            let q = c.pose();
            (q.x - p.x).hypot(q.y - p.y) <= WARM_START_DISTANCE_M
                && roughtraj::forward::wrap_angle(q.yaw - p.yaw).abs() <= WARM_START_YAW_RAD
        });
        let mut result = settler.settle(terrain, p, seed.as_ref(), &[]);
        if result.is_err() && seed.is_some() {
            result = settler.settle(terrain, p, None, &[]);
        }
        match result {
            Ok(c) => {
                previous = Some(c);
                out.push(Ok(c));
            }
            Err(e) => out.push(Err(e.to_string())),
        }
    }
    out
}

/// Writes the settle table: `x,y,yaw,z,roll,pitch`, joints, contacts, `iterations`,
/// `max_residual`, `error`.
pub fn write_table<W: Write>(
    joint_names: &[&str],
    wheel_names: &[&str],
    poses: &[PoseRow],
    outcomes: &[SettleOutcome],
    writer: W,
) -> Result<(), csv::Error> {
    let mut w = csv::Writer::from_writer(writer);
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
    w.write_record(&header)?;
    let numbers = 3 + joint_names.len() + 3 * wheel_names.len() + 2;
    for (row, outcome) in poses.iter().zip(outcomes) {
        let p = row.pose;
        let mut record = vec![p.x.to_string(), p.y.to_string(), p.yaw.to_string()];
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
            Err(message) => {
                record.extend(std::iter::repeat_n(String::new(), numbers));
                record.push(message.clone());
            }
        }
        w.write_record(&record)?;
    }
    w.flush()?;
    Ok(())
}

/// Runs `roughtraj settle`.
pub fn run(args: &SettleArgs) -> Result<(), CliError> {
    let interpolation = match args.interpolation {
        InterpolationArg::Bicubic => Interpolation::Bicubic,
        InterpolationArg::Bilinear => Interpolation::Bilinear,
    };
    let terrain = load_terrain(&args.terrain, interpolation)?;
    let poses = read_poses(&args.poses)?;
    let contact = match args.contact {
        ContactArg::Disc => ContactModel::Disc,
        ContactArg::Vertical => ContactModel::Vertical,
    };
    let vehicle = match args.vehicle {
        VehicleArg::Rocky7 => Vehicle::rocky7(),
    }
    .with_contact(contact);
    let mut settler = vehicle.settler();
    let outcomes = settle_all(&mut settler, terrain.as_ref(), &poses);
    let joints = vehicle.suspension.joint_names();
    let wheels = vehicle.suspension.wheel_names();
    match &args.out {
        Some(path) => {
            let file = std::fs::File::create(path).map_err(|e| CliError::output(path, e))?;
            write_table(
                joints,
                wheels,
                &poses,
                &outcomes,
                std::io::BufWriter::new(file),
            )
            .map_err(|e| CliError::output(path, e))?;
        }
        None => write_table(joints, wheels, &poses, &outcomes, std::io::stdout().lock())
            .map_err(|e| CliError::output(Path::new("<stdout>"), e))?,
    }
    let failed: Vec<(u64, &String)> = poses
        .iter()
        .zip(&outcomes)
        .filter_map(|(p, o)| o.as_ref().err().map(|m| (p.line, m)))
        .collect();
    const SHOWN: usize = 10;
    for (line, message) in failed.iter().take(SHOWN) {
        eprintln!("warning: {}:{line}: {message}", args.poses.display());
    }
    if failed.len() > SHOWN {
        eprintln!("warning: … and {} more poses failed", failed.len() - SHOWN);
    }
    match failed.first() {
        None => Ok(()),
        Some((line, message)) => Err(CliError::SettleFailures {
            path: args.poses.clone(),
            failed: failed.len(),
            total: poses.len(),
            first_line: *line,
            first_message: (*message).clone(),
        }),
    }
}
