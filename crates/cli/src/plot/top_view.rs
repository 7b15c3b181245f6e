//! The top view: the terrain's height (shading quantised to 48 levels, contours by marching
//! squares, a colour bar) under the paths — the 3D solution, the 2D solution driven on the
//! terrain and as predicted on flat ground — the start and goal postures, and the samples that
//! violate a hazard limit.

use std::ops::Range;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use roughtraj::forward::Trajectory;
use roughtraj::suspension::PlanarPose;
use roughtraj::terrain::Domain;

use super::Figure;
use super::chart::{
    DRIVEN_2D, GOAL, HAZARD, HAZARD_MARKER_OPACITY, PREDICTED_2D, SOLUTION_3D, START, nice_step,
    ramp, range, tick,
};
use super::raster::FONT;

/// Radius of a hazard marker (a violating sample) in the top view, px.
pub const HAZARD_MARKER_RADIUS_PX: u32 = 7;

/// Where the top view's world x, y (m) land in the figure: its chart's coordinate mapping, as
/// drawn (px from the figure's top-left corner, y down).
#[derive(Clone)]
pub struct TopViewMapping {
    coord: Cartesian2d<RangedCoordf64, RangedCoordf64>,
}

impl TopViewMapping {
    /// The pixel (column, row) of world point (`x_m`, `y_m`).
    pub fn pixel(&self, x_m: f64, y_m: f64) -> (i32, i32) {
        self.coord.translate(&(x_m, y_m))
    }

    /// The plotting area's pixel columns and rows.
    pub fn plot_area(&self) -> (Range<i32>, Range<i32>) {
        let (x, y) = (
            self.coord.get_x_axis_pixel_range(),
            self.coord.get_y_axis_pixel_range(),
        );
        (
            x.start.min(x.end)..x.start.max(x.end),
            y.start.min(y.end)..y.start.max(y.end),
        )
    }
}

impl std::fmt::Debug for TopViewMapping {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (x, y) = (self.coord.get_x_range(), self.coord.get_y_range());
        let (cols, rows) = self.plot_area();
        f.debug_struct("TopViewMapping")
            .field("x_m", &x)
            .field("y_m", &y)
            .field("columns", &cols)
            .field("rows", &rows)
            .finish()
    }
}

fn xy(t: &Trajectory) -> Vec<(f64, f64)> {
    t.samples.iter().map(|s| (s.x, s.y)).collect()
}

/// The path in the top view, thinned to points at least 8 cm apart (a few px: the line looks
/// the same and the SVG stays small), the last point kept.
fn thinned_xy(t: &Trajectory) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    for s in &t.samples {
        match out.last() {
            Some(&(x, y)) if (s.x - x).hypot(s.y - y) < 0.08 => {}
            _ => out.push((s.x, s.y)),
        }
    }
    if let (Some(s), Some(last)) = (t.samples.last(), out.last_mut())
        && (last.0, last.1) != (s.x, s.y)
    {
        out.push((s.x, s.y));
    }
    out
}

/// The x/y window of the top view: all paths and poses with a margin, stretched to the pixel
/// aspect `aspect` (= width / height) so metres are square, clipped to a bounded terrain.
fn view_window(f: &Figure<'_>, aspect: f64) -> ((f64, f64), (f64, f64)) {
    let mut pts: Vec<(f64, f64)> = xy(f.solution);
    if let Some(t) = f.flat_on_terrain {
        pts.extend(xy(t));
    }
    if let Some(t) = &f.flat_prediction {
        pts.extend(xy(t));
    }
    pts.push((f.start.x, f.start.y));
    pts.push((f.goal.x, f.goal.y));
    let (x0, x1) = range(pts.iter().map(|p| p.0), 0.0);
    let (y0, y1) = range(pts.iter().map(|p| p.1), 0.0);
    let margin = 1.5_f64.max(0.2 * (x1 - x0).max(y1 - y0));
    let (mut x0, mut x1, mut y0, mut y1) = (x0 - margin, x1 + margin, y0 - margin, y1 + margin);
    let (w, h) = (x1 - x0, y1 - y0);
    if w / h < aspect {
        let grow = (h * aspect - w) / 2.0;
        x0 -= grow;
        x1 += grow;
    } else {
        let grow = (w / aspect - h) / 2.0;
        y0 -= grow;
        y1 += grow;
    }
    if let Domain::Rect {
        x_min,
        x_max,
        y_min,
        y_max,
    } = f.terrain.domain()
    {
        // A map smaller than the window: show the map only (metres are then not square).
        x0 = x0.max(x_min);
        x1 = x1.min(x_max);
        y0 = y0.max(y_min);
        y1 = y1.min(y_max);
    }
    ((x0, x1), (y0, y1))
}

/// Draws the top view of `f` into `area` and its height colour bar into `bar`; returns the
/// chart's coordinate mapping.
pub(super) fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    bar: &DrawingArea<DB, Shift>,
    f: &Figure<'_>,
) -> Result<TopViewMapping, DrawingAreaErrorKind<DB::ErrorType>> {
    let (w, h) = area.dim_in_pixel();
    let (label_x, label_y, margin) = (50u32, 60u32, 15u32);
    let plot_w = w.saturating_sub(label_y + 2 * margin).max(10) as f64;
    let plot_h = h.saturating_sub(label_x + 2 * margin + 40).max(10) as f64;
    let ((x0, x1), (y0, y1)) = view_window(f, plot_w / plot_h);
    let mut chart = ChartBuilder::on(area)
        .caption(
            "Top view: terrain height (shading, contours) and the paths",
            (FONT, 22),
        )
        .margin(margin)
        .x_label_area_size(label_x)
        .y_label_area_size(label_y)
        .build_cartesian_2d(x0..x1, y0..y1)?;

    let grid = HeightGrid::sample(f, (x0, x1), (y0, y1));
    chart.draw_series(grid.shading())?;
    let step = nice_step(grid.hmax - grid.hmin, 10.0);
    chart.draw_series(grid.contours(step))?;

    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("world x [m]")
        .y_desc("world y [m]")
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .draw()?;

    if let Some(t) = f.flat_on_terrain {
        let label = match f.flat_miss {
            Some((m, pct)) => {
                format!("2D solution driven on the terrain: misses by {m:.2} m ({pct:.1}%)")
            }
            None => "2D solution driven on the terrain".to_string(),
        };
        chart
            .draw_series(LineSeries::new(thinned_xy(t), DRIVEN_2D.stroke_width(3)))?
            .label(label)
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], DRIVEN_2D.stroke_width(3))
            });
    }
    let label_3d = if f.converged {
        "3D solution (rough-terrain model): reaches the goal"
    } else {
        "3D solution (best iterate, NOT converged)"
    };
    chart
        .draw_series(LineSeries::new(
            thinned_xy(f.solution),
            SOLUTION_3D.stroke_width(3),
        ))?
        .label(label_3d)
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], SOLUTION_3D.stroke_width(3)));
    let violating = f.violating_samples();
    if !violating.is_empty() {
        chart
            .draw_series(violating.iter().filter_map(|&i| {
                f.solution.samples.get(i).map(|s| {
                    Circle::new(
                        (s.x, s.y),
                        HAZARD_MARKER_RADIUS_PX,
                        HAZARD.mix(HAZARD_MARKER_OPACITY).filled(),
                    )
                })
            }))?
            .label("samples violating a hazard limit")
            .legend(|(x, y)| {
                Circle::new((x + 12, y), 6, HAZARD.mix(HAZARD_MARKER_OPACITY).filled())
            });
    }
    if let Some(t) = &f.flat_prediction {
        chart
            .draw_series(DashedLineSeries::new(
                thinned_xy(t),
                10,
                6,
                PREDICTED_2D.stroke_width(2),
            ))?
            .label("2D solution as predicted on flat ground (what a 2D planner expects)")
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], PREDICTED_2D.stroke_width(2))
            });
    }
    if let Some(end) = f.flat_on_terrain.and_then(|t| t.samples.last()) {
        chart.draw_series([Cross::new((end.x, end.y), 9, DRIVEN_2D.stroke_width(3))])?;
        chart.draw_series([Text::new(
            "2D solution ends here".to_string(),
            (end.x + 0.03 * (x1 - x0), end.y),
            (FONT, 17).into_font().color(&DRIVEN_2D),
        )])?;
    }

    let arrow_len = 0.06 * (x1 - x0).min(y1 - y0).max(0.5);
    for (pose, color, name) in [(f.start, START, "start"), (f.goal, GOAL, "goal")] {
        chart.draw_series(arrow(pose, arrow_len, color))?;
        chart.draw_series([Circle::new((pose.x, pose.y), 6, color.filled())])?;
        // Label on the pose's left side (paths arrive from behind), text anchored top-left.
        let (s, c) = (pose.yaw + std::f64::consts::FRAC_PI_2).sin_cos();
        let lx = pose.x + 0.6 * arrow_len * c - 0.4 * arrow_len;
        let ly = pose.y + 0.6 * arrow_len * s + 0.3 * arrow_len;
        chart.draw_series([Text::new(
            name.to_string(),
            (lx, ly),
            (FONT, 20).into_font().color(&color),
        )])?;
    }
    chart
        .draw_series([Circle::new((f.goal.x, f.goal.y), 6, GOAL.filled())])?
        .label("start / goal posture (arrow = heading)")
        .legend(|(x, y)| Circle::new((x + 12, y), 5, GOAL.filled()));

    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .label_font((FONT, 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.5))
        .draw()?;

    colour_bar(bar, grid.hmin, grid.hmax)?;
    Ok(TopViewMapping {
        coord: chart.as_coord_spec().clone(),
    })
}

/// A heading arrow of length `len` (m) from `pose`.
fn arrow(pose: PlanarPose, len: f64, color: RGBColor) -> Vec<PathElement<(f64, f64)>> {
    let (s, c) = pose.yaw.sin_cos();
    let tip = (pose.x + len * c, pose.y + len * s);
    let head = 0.3 * len;
    let mut out = vec![PathElement::new(
        vec![(pose.x, pose.y), tip],
        color.stroke_width(3),
    )];
    for side in [2.6_f64, -2.6] {
        let (hs, hc) = (pose.yaw + side).sin_cos();
        out.push(PathElement::new(
            vec![tip, (tip.0 + head * hc, tip.1 + head * hs)],
            color.stroke_width(3),
        ));
    }
    out
}

/// The height colour bar: the ramp from `hmin` to `hmax` (m) with its axis.
fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    hmin: f64,
    hmax: f64,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let mut chart = ChartBuilder::on(area)
        .margin_top(60)
        .margin_bottom(80)
        .margin_left(5)
        .margin_right(10)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..1.0, hmin..hmax)?;
    let n = 64;
    chart.draw_series((0..n).map(|k| {
        let (a, b) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
        Rectangle::new(
            [
                (0.0, hmin + a * (hmax - hmin)),
                (1.0, hmin + b * (hmax - hmin)),
            ],
            ramp((a + b) / 2.0).filled(),
        )
    }))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc("terrain height z [m]")
        .y_label_formatter(&tick)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .draw()?;
    Ok(())
}

/// Terrain heights on a node grid over the top view's window (None off the map or not finite).
struct HeightGrid {
    x0: f64,
    y0: f64,
    dx: f64,
    dy: f64,
    nx: usize,
    ny: usize,
    heights: Vec<Option<f64>>,
    hmin: f64,
    hmax: f64,
}

impl HeightGrid {
    /// Colour levels of the shading.
    const LEVELS: f64 = 48.0;
    /// Cells across the window.
    const NX: usize = 90;

    /// Samples `f`'s terrain over x in `x`, y in `y` (m): 90 cells across, square-ish cells.
    fn sample(f: &Figure<'_>, (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> Self {
        let nx = Self::NX;
        let ny = ((nx as f64) * (y1 - y0) / (x1 - x0))
            .round()
            .clamp(10.0, 300.0) as usize;
        let (dx, dy) = ((x1 - x0) / nx as f64, (y1 - y0) / ny as f64);
        let heights: Vec<Option<f64>> = (0..=ny)
            .flat_map(|j| (0..=nx).map(move |i| (i, j)))
            .map(|(i, j)| {
                let (x, y) = (x0 + i as f64 * dx, y0 + j as f64 * dy);
                f.terrain.height(x, y).ok().filter(|z| z.is_finite())
            })
            .collect();
        let (hmin, hmax) = range(heights.iter().flatten().copied(), 0.0);
        Self {
            x0,
            y0,
            dx,
            dy,
            nx,
            ny,
            heights,
            hmin,
            hmax,
        }
    }

    /// World x, y of node (i, j).
    fn node(&self, i: usize, j: usize) -> (f64, f64) {
        (self.x0 + i as f64 * self.dx, self.y0 + j as f64 * self.dy)
    }

    /// Height at node (i, j).
    fn at(&self, i: usize, j: usize) -> Option<f64> {
        self.heights.get(j * (self.nx + 1) + i).copied().flatten()
    }

    /// Shading: cells quantised to [`Self::LEVELS`] colours, merged into horizontal runs.
    fn shading(&self) -> Vec<Rectangle<(f64, f64)>> {
        let levels = Self::LEVELS;
        let level_of = |z: f64| {
            (((z - self.hmin) / (self.hmax - self.hmin)) * levels)
                .floor()
                .clamp(0.0, levels - 1.0)
        };
        let mut cells = Vec::new();
        for j in 0..self.ny {
            let mut run: Option<(usize, f64)> = None;
            for i in 0..=self.nx {
                let level = if i < self.nx {
                    match (
                        self.at(i, j),
                        self.at(i + 1, j),
                        self.at(i, j + 1),
                        self.at(i + 1, j + 1),
                    ) {
                        (Some(a), Some(b), Some(c), Some(d)) => {
                            Some(level_of((a + b + c + d) / 4.0))
                        }
                        _ => None,
                    }
                } else {
                    None
                };
                match (run, level) {
                    (Some((_, l0)), Some(l)) if l == l0 => {}
                    _ => {
                        if let Some((i0, l0)) = run {
                            let color = ramp((l0 + 0.5) / levels);
                            cells.push(Rectangle::new(
                                [self.node(i0, j), self.node(i, j + 1)],
                                color.filled(),
                            ));
                        }
                        run = level.map(|l| (i, l));
                    }
                }
            }
        }
        cells
    }

    /// Contours every `step` m, by marching squares (a saddle cell's four crossings are paired
    /// in order).
    fn contours(&self, step: f64) -> Vec<PathElement<(f64, f64)>> {
        let mut segments = Vec::new();
        let mut level = (self.hmin / step).ceil() * step;
        while level < self.hmax {
            for j in 0..self.ny {
                for i in 0..self.nx {
                    let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
                    let v: Vec<f64> = corners.iter().filter_map(|&(a, b)| self.at(a, b)).collect();
                    if v.len() < 4 {
                        continue;
                    }
                    let mut crossings = Vec::with_capacity(4);
                    for k in 0..4 {
                        let (a, b) = (v[k] - level, v[(k + 1) % 4] - level);
                        if (a < 0.0) != (b < 0.0) {
                            let s = a / (a - b);
                            let (ca, cb) = (corners[k], corners[(k + 1) % 4]);
                            let (pa, pb) = (self.node(ca.0, ca.1), self.node(cb.0, cb.1));
                            crossings.push((pa.0 + s * (pb.0 - pa.0), pa.1 + s * (pb.1 - pa.1)));
                        }
                    }
                    for pair in crossings.chunks(2) {
                        if let [p, q] = pair {
                            segments.push(PathElement::new(
                                vec![*p, *q],
                                RGBColor(90, 90, 90).mix(0.45).stroke_width(1),
                            ));
                        }
                    }
                }
            }
            level += step;
        }
        segments
    }
}
