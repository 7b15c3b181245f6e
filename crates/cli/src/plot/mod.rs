//! The figure of `roughtraj plan --plot` and `roughtraj demo`: the top view over the terrain,
//! altitude and attitude along the path, velocities over time, and the solver's convergence.
//!
//! plotters draws it once, to SVG; a `.png` is that SVG rasterised ([`raster`]), so both show
//! the same thing, in the same embedded font. One module per panel: [`top_view`],
//! `altitude`, `attitude`, `velocities`, `convergence`; what they share is in [`chart`].

mod altitude;
mod attitude;
pub mod chart;
mod convergence;
pub mod raster;
pub mod top_view;
mod velocities;

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use roughtraj::forward::Trajectory;
use roughtraj::inverse::IterationSummary;
use roughtraj::suspension::PlanarPose;
use roughtraj::terrain::Terrain;
use roughtraj::{HazardReport, Preset, Vehicle, VehicleSpec};

pub(crate) use chart::ramp;
pub use chart::{HAZARD, HAZARD_MARKER_OPACITY};
pub(crate) use raster::{FONT, draw_to};
pub use raster::{Pixmap, RasterError, png_bytes, rasterise};
pub use top_view::{HAZARD_MARKER_RADIUS_PX, TopViewMapping};

use crate::CliError;
use crate::output::PendingFile;
use crate::plan::extension;

/// Size of the figure, px (the SVG's size; the PNG has as many pixels, 1 per SVG unit).
pub const SIZE: (u32, u32) = (1800, 1060);

/// Everything the figure shows.
#[derive(Debug)]
pub struct Figure<'a> {
    /// The title.
    pub title: String,
    /// The terrain, shaded in the top view.
    pub terrain: &'a dyn Terrain,
    /// Start pose (world frame).
    pub start: PlanarPose,
    /// Goal pose (world frame).
    pub goal: PlanarPose,
    /// The 2D solution on flat ground: what the 2D planner predicts (ends at the goal).
    pub flat_prediction: Option<Trajectory>,
    /// The 2D solution driven on the real terrain.
    pub flat_on_terrain: Option<&'a Trajectory>,
    /// Miss of the 2D solution on the terrain: (m, % of arc length).
    pub flat_miss: Option<(f64, f64)>,
    /// The 3D solution on the real terrain.
    pub solution: &'a Trajectory,
    /// Whether the 3D solve converged.
    pub converged: bool,
    /// The flat solve's iterations.
    pub flat_history: &'a [IterationSummary],
    /// The 3D solve's iterations.
    pub history: &'a [IterationSummary],
    /// Position tolerance, m (drawn on the convergence plot).
    pub position_tolerance_m: f64,
    /// The hazards along the 3D solution: samples violating a limit are shaded (top view and
    /// attitude panel). None draws no shading.
    pub hazards: Option<&'a HazardReport>,
}

impl Figure<'_> {
    /// Indices of the 3D solution's samples that violate a hazard limit.
    pub fn violating_samples(&self) -> Vec<usize> {
        match self.hazards {
            Some(h) => (0..self.solution.samples.len())
                .filter(|&i| h.flags(i) != 0)
                .collect(),
            None => Vec::new(),
        }
    }

    /// Arc-length intervals (m) covered by violating samples: each sample covers from midway
    /// to its predecessor to midway to its successor; adjacent intervals are merged.
    fn violating_spans(&self) -> Vec<(f64, f64)> {
        let s = &self.solution.samples;
        let at = |i: usize| s.get(i).map(|s| s.arc_length);
        let mut spans: Vec<(f64, f64)> = Vec::new();
        for i in self.violating_samples() {
            let Some(here) = at(i) else { continue };
            let lo = i
                .checked_sub(1)
                .and_then(at)
                .map_or(here, |p| 0.5 * (p + here));
            let hi = at(i + 1).map_or(here, |n| 0.5 * (n + here));
            match spans.last_mut() {
                Some(last) if lo <= last.1 => last.1 = hi,
                _ => spans.push((lo, hi)),
            }
        }
        spans
    }
}

/// How a figure's title names the plan's vehicle: a preset by its usual name (`Rocky 7`), a
/// vehicle file by the vehicle's `name` and the file (`my-rover (rovers/my.toml)`).
pub fn vehicle_label(spec: &VehicleSpec, vehicle: &Vehicle) -> String {
    match (&spec.file, spec.preset.unwrap_or_default()) {
        (Some(file), _) => format!("{} ({})", vehicle.name, file.display()),
        (None, Preset::Rocky7) => "Rocky 7".to_string(),
        (None, Preset::Osr) => "the Open Source Rover".to_string(),
        (None, Preset::Curiosity) => "Curiosity".to_string(),
        (None, Preset::Husky) => "Husky".to_string(),
    }
}

/// A drawn figure: its SVG text, and where the top view's world coordinates land in it.
#[derive(Debug, Clone)]
pub struct Drawn {
    /// The SVG document ([`SIZE`] px).
    pub svg: String,
    /// The top view's coordinate mapping.
    pub top_view: TopViewMapping,
}

/// Err unless `path` ends in `.svg` or `.png`.
pub fn check_extension(path: &Path) -> Result<(), CliError> {
    match extension(path).as_deref() {
        Some("svg" | "png") => Ok(()),
        _ => Err(CliError::UnknownFormat {
            path: path.to_path_buf(),
            expected: ".svg or .png",
        }),
    }
}

/// Draws `figure` to SVG.
pub fn render(figure: &Figure<'_>) -> Result<Drawn, String> {
    let (svg, top_view) = raster::draw_svg(SIZE, |root| {
        draw_on(root, figure).map_err(|e| e.to_string())
    })?;
    Ok(Drawn { svg, top_view })
}

/// Draws `figure` into `path` (`.svg` or `.png`), atomically (see [`PendingFile`]).
pub fn draw(figure: &Figure<'_>, path: &Path) -> Result<(), CliError> {
    prepare(figure, path)?.commit()
}

/// Draws `figure` into a temporary file for `path` (`.svg`, or `.png`: the SVG rasterised), to
/// be committed by the caller.
pub fn prepare(figure: &Figure<'_>, path: &Path) -> Result<PendingFile, CliError> {
    check_extension(path)?;
    let drawn = render(figure).map_err(|e| CliError::output(path, e))?;
    raster::prepare(&drawn.svg, path)
}

/// The layout: the title over the top view (with its colour bar) on the left and the four
/// side panels stacked on the right.
fn draw_on<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    f: &Figure<'_>,
) -> Result<TopViewMapping, DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let body = root.titled(&f.title, (FONT, 30))?;
    let (left, right) = body.split_horizontally(1000);
    let (map, bar) = left.split_horizontally(900);
    let mapping = top_view::draw(&map, &bar, f)?;
    let panels = right.split_evenly((4, 1));
    if let [a, b, c, d] = panels.as_slice() {
        altitude::draw(a, f)?;
        attitude::draw(b, f)?;
        velocities::draw(c, f)?;
        convergence::draw(d, f)?;
    }
    Ok(mapping)
}
