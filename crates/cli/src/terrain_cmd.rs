//! `roughtraj terrain info FILE` and `roughtraj terrain sample FILE --points P.csv`: how a user
//! checks that a DEM loaded the way they meant (size, cell, bounds, no-data, height range; the
//! height and gradient at known points — a north-up/south-up or swapped-axis mistake shows at
//! once).

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use roughtraj::terrain::io::limits::open_bounded;
use roughtraj::terrain::{Domain, Interpolation, Num, ReadLimits, Terrain, read_grid_file_with};

use crate::CliError;
use crate::cli::{InterpolationArg, TerrainInfoArgs, TerrainSampleArgs};
use crate::output::{self, Inputs, PendingFile};
use crate::plan::extension;
use crate::settle::{clip, load_terrain};

fn interpolation(arg: InterpolationArg) -> Interpolation {
    match arg {
        InterpolationArg::Bicubic => Interpolation::Bicubic,
        InterpolationArg::Bilinear => Interpolation::Bilinear,
    }
}

/// Nodes per axis of the lattice on which a bounded non-grid terrain's height range is sampled.
const INFO_LATTICE: usize = 101;

/// The text of `roughtraj terrain info`.
pub fn info_text(
    path: &Path,
    interp: Interpolation,
    limits: &ReadLimits,
) -> Result<String, CliError> {
    use std::fmt::Write as _;
    let mut out = String::new();
    let _ = writeln!(out, "file          {}", path.display());
    if matches!(
        extension(path).as_deref(),
        Some("asc" | "tif" | "tiff" | "png")
    ) {
        let grid = read_grid_file_with(path, limits).map_err(|source| CliError::Grid {
            path: path.to_path_buf(),
            source: Box::new(source),
        })?;
        let g = grid.geometry();
        let (lo, hi) = grid
            .heights()
            .iter()
            .filter(|h| !h.is_nan())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &h| {
                (lo.min(h), hi.max(h))
            });
        let _ = writeln!(out, "kind          grid");
        let _ = writeln!(
            out,
            "size          {} columns × {} rows = {} nodes",
            g.ncols,
            g.nrows,
            g.ncols.saturating_mul(g.nrows)
        );
        let _ = writeln!(
            out,
            "cell          {} m (x) × {} m (y)",
            Num(g.spacing_x),
            Num(g.spacing_y)
        );
        let _ = writeln!(
            out,
            "south-west    node (column 0, southern row) at ({}, {}) m",
            Num(g.origin_x),
            Num(g.origin_y)
        );
        let _ = writeln!(out, "bounds        {} (node centres)", g.domain());
        let _ = writeln!(
            out,
            "no-data       {} of {} nodes",
            grid.no_data_count(),
            grid.heights().len()
        );
        if lo <= hi {
            let _ = writeln!(out, "heights       {} .. {} m", Num(lo), Num(hi));
        } else {
            let _ = writeln!(out, "heights       none (every node is no-data)");
        }
        return Ok(out);
    }
    let terrain = load_terrain(path, interp, limits)?;
    let domain = terrain.domain();
    let _ = writeln!(out, "kind          terrain spec");
    let _ = writeln!(out, "bounds        {domain}");
    if let Domain::Rect {
        x_min,
        x_max,
        y_min,
        y_max,
    } = domain
    {
        let (mut lo, mut hi, mut missing) = (f64::INFINITY, f64::NEG_INFINITY, 0usize);
        let last = (INFO_LATTICE - 1) as f64;
        for i in 0..INFO_LATTICE {
            for j in 0..INFO_LATTICE {
                let x = x_min + (x_max - x_min) * i as f64 / last;
                let y = y_min + (y_max - y_min) * j as f64 / last;
                match terrain.height(x, y) {
                    Ok(h) => {
                        lo = lo.min(h);
                        hi = hi.max(h);
                    }
                    Err(_) => missing += 1,
                }
            }
        }
        if lo <= hi {
            let _ = writeln!(
                out,
                "heights       {} .. {} m (sampled on a {INFO_LATTICE}×{INFO_LATTICE} lattice; {missing} samples without a height)",
                Num(lo),
                Num(hi)
            );
        }
    }
    Ok(out)
}

/// Runs `roughtraj terrain info`.
pub fn info(args: &TerrainInfoArgs, limits: &ReadLimits) -> Result<(), CliError> {
    output::print(&info_text(
        &args.file,
        interpolation(args.interpolation),
        limits,
    )?)
}

/// Runs `roughtraj terrain sample`: `x,y,z,dz_dx,dz_dy,error`, one row per point, streamed.
pub fn sample(args: &TerrainSampleArgs, limits: &ReadLimits) -> Result<(), CliError> {
    if let Some(out) = &args.out {
        let mut inputs = Inputs::default();
        inputs.add(&args.file);
        if extension(&args.file).as_deref() == Some("png") {
            inputs.add(&roughtraj::terrain::io::png::sidecar_path(&args.file));
        }
        inputs.add(&args.points);
        inputs.check_output(out)?;
    }
    let terrain = load_terrain(&args.file, interpolation(args.interpolation), limits)?;
    match &args.out {
        Some(path) => {
            let mut pending = PendingFile::create(path)?;
            sample_into(
                terrain.as_ref(),
                &args.points,
                limits,
                BufWriter::new(pending.file()),
                path,
            )?;
            pending.commit()
        }
        None => sample_into(
            terrain.as_ref(),
            &args.points,
            limits,
            BufWriter::new(std::io::stdout().lock()),
            Path::new(output::STDOUT),
        ),
    }
}

fn sample_into<W: Write>(
    terrain: &dyn Terrain,
    points: &Path,
    limits: &ReadLimits,
    writer: W,
    out_name: &Path,
) -> Result<(), CliError> {
    let at = |line: u64, message: String| CliError::Poses {
        path: PathBuf::from(points),
        line,
        message,
    };
    let file = open_bounded(points, limits.max_bytes).map_err(|e| at(0, e.to_string()))?;
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(file);
    let headers = reader.headers().map_err(|e| at(1, e.to_string()))?.clone();
    let column = |name: &str| -> Result<usize, CliError> {
        let mut hits = headers.iter().enumerate().filter(|(_, h)| *h == name);
        match (hits.next(), hits.next()) {
            (Some((i, _)), None) => Ok(i),
            (Some(_), Some(_)) => Err(at(
                1,
                format!("the header has two `{name}` columns; keep one"),
            )),
            (None, _) => Err(at(
                1,
                format!(
                    "the header has no `{name}` column (found: {}); the points need columns x,y (m)",
                    clip(&headers.iter().collect::<Vec<_>>().join(","))
                ),
            )),
        }
    };
    let (ix, iy) = (column("x")?, column("y")?);
    let fail = |e: csv::Error| CliError::output(out_name, e);
    let mut w = csv::Writer::from_writer(writer);
    w.write_record(["x", "y", "z", "dz_dx", "dz_dy", "error"])
        .map_err(fail)?;
    let mut record = csv::StringRecord::new();
    let mut row: Vec<String> = Vec::with_capacity(6);
    loop {
        match reader.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => {
                let line = e.position().map_or(0, |p| p.line());
                return Err(at(line, clip(&e.to_string())));
            }
        }
        let line = record.position().map_or(0, |p| p.line());
        let value = |i: usize, name: &str| -> Result<f64, CliError> {
            let text = record.get(i).unwrap_or("");
            text.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    at(
                        line,
                        format!("`{name}` = `{}` is not a finite number", clip(text)),
                    )
                })
        };
        let (x, y) = (value(ix, "x")?, value(iy, "y")?);
        row.clear();
        row.push(x.to_string());
        row.push(y.to_string());
        match terrain.sample(x, y) {
            Ok(s) => {
                row.extend([s.height, s.dz_dx, s.dz_dy].iter().map(f64::to_string));
                row.push(String::new());
            }
            Err(e) => {
                row.extend(std::iter::repeat_n(String::new(), 3));
                row.push(e.to_string());
            }
        }
        w.write_record(&row).map_err(fail)?;
    }
    w.flush().map_err(|e| CliError::output(out_name, e))
}
