//! The figure: top view over the terrain, altitude and attitude along the path, velocities over
//! time, and the solver's convergence (plotters; SVG and PNG, text in an embedded font).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use roughtraj::HazardReport;
use roughtraj::forward::Trajectory;
use roughtraj::inverse::IterationSummary;
use roughtraj::suspension::PlanarPose;
use roughtraj::terrain::{Domain, Terrain};

use crate::CliError;
use crate::output::PendingFile;
use crate::plan::extension;

/// Size of the figure, px.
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

/// Draws `figure` into `path` (`.svg` or `.png`), atomically (see [`PendingFile`]).
pub fn draw(figure: &Figure<'_>, path: &Path) -> Result<(), CliError> {
    prepare(figure, path)?.commit()
}

/// Draws `figure` into a temporary file for `path`, to be committed by the caller.
pub fn prepare(figure: &Figure<'_>, path: &Path) -> Result<PendingFile, CliError> {
    check_extension(path)?;
    register_font().map_err(|e| CliError::output(path, e))?;
    let pending = PendingFile::create(path)?;
    let temp = pending.temp_path();
    let fail = |e: String| CliError::output(path, format!("{e} (.svg output is the fallback)"));
    if extension(path).as_deref() == Some("svg") {
        let root = SVGBackend::new(temp, SIZE).into_drawing_area();
        draw_on(&root, figure).map_err(|e| CliError::output(path, e))?;
        root.present().map_err(|e| CliError::output(path, e))?;
    } else {
        let root = BitMapBackend::new(temp, SIZE).into_drawing_area();
        draw_on(&root, figure).map_err(|e| fail(e.to_string()))?;
        root.present().map_err(|e| CliError::output(path, e))?;
    }
    Ok(pending)
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

pub(crate) const FONT: &str = "sans-serif";

/// DejaVu Sans (Bitstream Vera licence, see assets/DejaVuSans-LICENSE.txt), embedded so that
/// drawing text needs no system font library: plotters renders it with ab_glyph.
static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Registers the embedded font under [`FONT`] once per process.
pub(crate) fn register_font() -> Result<(), String> {
    static REGISTERED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, plotters::style::FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err("the embedded font could not be loaded".to_string())
    }
}
const SOLUTION_3D: RGBColor = RGBColor(0, 82, 204);
const DRIVEN_2D: RGBColor = RGBColor(214, 39, 40);
const PREDICTED_2D: RGBColor = RGBColor(70, 70, 70);
const PITCH: RGBColor = RGBColor(230, 120, 0);
const START: RGBColor = RGBColor(0, 140, 60);
const GOAL: RGBColor = RGBColor(0, 0, 0);
const HAZARD: RGBColor = RGBColor(220, 20, 60);

/// Indices of the 3D solution's samples that violate a hazard limit.
fn violating_samples(f: &Figure<'_>) -> Vec<usize> {
    match f.hazards {
        Some(h) => (0..f.solution.samples.len())
            .filter(|&i| h.flags(i) != 0)
            .collect(),
        None => Vec::new(),
    }
}

/// Arc-length intervals (m) covered by violating samples: each sample covers from midway to
/// its predecessor to midway to its successor; adjacent intervals are merged.
fn violating_spans(f: &Figure<'_>) -> Vec<(f64, f64)> {
    let s = &f.solution.samples;
    let at = |i: usize| s.get(i).map(|s| s.arc_length);
    let mut spans: Vec<(f64, f64)> = Vec::new();
    for i in violating_samples(f) {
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

fn draw_on<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, f: &Figure<'_>) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let body = root.titled(&f.title, (FONT, 30))?;
    let (left, right) = body.split_horizontally(1000);
    let (map, bar) = left.split_horizontally(900);
    top_view(&map, &bar, f)?;
    let panels = right.split_evenly((4, 1));
    if let [a, b, c, d] = panels.as_slice() {
        altitude(a, f)?;
        attitude(b, f)?;
        velocities(c, f)?;
        convergence(d, f)?;
    }
    Ok(())
}

fn xy(t: &Trajectory) -> Vec<(f64, f64)> {
    t.samples.iter().map(|s| (s.x, s.y)).collect()
}

/// The path in the top view, thinned to points at least 8 cm apart (thick bitmap lines drawn
/// through many tiny segments look ragged), the last point kept.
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

/// Lowers a range's bottom so a legend fits under the curves.
fn legend_room((lo, hi): (f64, f64)) -> (f64, f64) {
    (lo - 0.7 * (hi - lo), hi)
}

/// Tick label without `-0` and float noise.
fn tick(v: &f64) -> String {
    let r = (v * 1e4).round() / 1e4;
    if r == 0.0 {
        "0".to_string()
    } else {
        format!("{r}")
    }
}

/// `[lo, hi]` of the finite values, widened when degenerate.
fn range(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let span = (hi - lo).max(1e-6);
    let margin = pad * span;
    let (lo, hi) = (lo - margin, hi + margin);
    if hi - lo < 1e-3 {
        (lo - 0.5e-3, hi + 0.5e-3)
    } else {
        (lo, hi)
    }
}

/// Linear colour ramp for heights (0 = lowest, 1 = highest): slate blue → sand → near white.
pub(crate) fn ramp(u: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 4] = [
        (0.0, [122.0, 146.0, 184.0]),
        (0.4, [190.0, 204.0, 200.0]),
        (0.7, [226.0, 214.0, 176.0]),
        (1.0, [250.0, 244.0, 230.0]),
    ];
    let u = if u.is_finite() {
        u.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut out = STOPS[STOPS.len() - 1].1;
    for w in STOPS.windows(2) {
        let ((u0, c0), (u1, c1)) = (w[0], w[1]);
        if u <= u1 {
            let s = (u - u0) / (u1 - u0);
            out = [0, 1, 2].map(|k| c0[k] + s * (c1[k] - c0[k]));
            break;
        }
    }
    RGBColor(out[0] as u8, out[1] as u8, out[2] as u8)
}

/// A "nice" contour spacing giving about `target` levels over `span`.
fn nice_step(span: f64, target: f64) -> f64 {
    let raw = (span / target).max(1e-9);
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    let nice = if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else if m < 7.5 {
        5.0
    } else {
        10.0
    };
    nice * p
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

fn top_view<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    bar: &DrawingArea<DB, Shift>,
    f: &Figure<'_>,
) -> DrawResult<DB> {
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

    // Height field on a node grid.
    let nx = 90usize;
    let ny = ((nx as f64) * (y1 - y0) / (x1 - x0))
        .round()
        .clamp(10.0, 300.0) as usize;
    let (dx, dy) = ((x1 - x0) / nx as f64, (y1 - y0) / ny as f64);
    let node = |i: usize, j: usize| (x0 + i as f64 * dx, y0 + j as f64 * dy);
    let heights: Vec<Option<f64>> = (0..=ny)
        .flat_map(|j| (0..=nx).map(move |i| (i, j)))
        .map(|(i, j)| {
            let (x, y) = node(i, j);
            f.terrain.height(x, y).ok().filter(|z| z.is_finite())
        })
        .collect();
    let at = |i: usize, j: usize| heights.get(j * (nx + 1) + i).copied().flatten();
    let (hmin, hmax) = range(heights.iter().flatten().copied(), 0.0);
    let levels = 48.0;
    let level_of = |z: f64| {
        (((z - hmin) / (hmax - hmin)) * levels)
            .floor()
            .clamp(0.0, levels - 1.0)
    };

    // Shading: cells quantised to `levels` colours, merged into horizontal runs.
    let mut cells = Vec::new();
    for j in 0..ny {
        let mut run: Option<(usize, f64)> = None;
        for i in 0..=nx {
            let level = if i < nx {
                match (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1)) {
                    (Some(a), Some(b), Some(c), Some(d)) => Some(level_of((a + b + c + d) / 4.0)),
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
                            [node(i0, j), node(i, j + 1)],
                            color.filled(),
                        ));
                    }
                    run = level.map(|l| (i, l));
                }
            }
        }
    }
    chart.draw_series(cells)?;

    // Contours by marching squares.
    let step = nice_step(hmax - hmin, 10.0);
    let mut level = (hmin / step).ceil() * step;
    let mut segments = Vec::new();
    while level < hmax {
        for j in 0..ny {
            for i in 0..nx {
                let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
                let v: Vec<f64> = corners.iter().filter_map(|&(a, b)| at(a, b)).collect();
                if v.len() < 4 {
                    continue;
                }
                let mut crossings = Vec::with_capacity(4);
                for k in 0..4 {
                    let (a, b) = (v[k] - level, v[(k + 1) % 4] - level);
                    if (a < 0.0) != (b < 0.0) {
                        let s = a / (a - b);
                        let (ca, cb) = (corners[k], corners[(k + 1) % 4]);
                        let (pa, pb) = (node(ca.0, ca.1), node(cb.0, cb.1));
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
    chart.draw_series(segments)?;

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
    let violating = violating_samples(f);
    if !violating.is_empty() {
        chart
            .draw_series(violating.iter().filter_map(|&i| {
                f.solution
                    .samples
                    .get(i)
                    .map(|s| Circle::new((s.x, s.y), 7, HAZARD.mix(0.55).filled()))
            }))?
            .label("samples violating a hazard limit")
            .legend(|(x, y)| Circle::new((x + 12, y), 6, HAZARD.mix(0.55).filled()));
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

    colour_bar(bar, hmin, hmax, step)
}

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

fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    hmin: f64,
    hmax: f64,
    _step: f64,
) -> DrawResult<DB> {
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

fn legend_line(color: RGBColor, width: u32) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(width))
}

/// A linear x/y chart of one side panel.
type PanelChart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

fn panel_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    x: (f64, f64),
    y: (f64, f64),
) -> Result<PanelChart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    ChartBuilder::on(area)
        .caption(caption, (FONT, 19))
        .margin(8)
        .margin_right(80)
        .x_label_area_size(40)
        .y_label_area_size(65)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
}

fn altitude<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, f: &Figure<'_>) -> DrawResult<DB> {
    let mut all: Vec<&Trajectory> = vec![f.solution];
    all.extend(f.flat_on_terrain);
    let xs = range(
        all.iter()
            .flat_map(|t| t.samples.iter().map(|s| s.arc_length)),
        0.0,
    );
    let ys = range(all.iter().flat_map(|t| t.samples.iter().map(|s| s.z)), 0.08);
    let mut chart = panel_chart(area, "Altitude of the rover along its path", xs, ys)?;
    chart
        .configure_mesh()
        .x_desc("arc length s [m]")
        .y_desc("altitude z [m]")
        .y_label_formatter(&tick)
        .x_label_formatter(&tick)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    if let Some(t) = f.flat_on_terrain {
        chart
            .draw_series(LineSeries::new(
                t.samples.iter().map(|s| (s.arc_length, s.z)),
                DRIVEN_2D.stroke_width(2),
            ))?
            .label("2D solution on the terrain")
            .legend(legend_line(DRIVEN_2D, 2));
    }
    chart
        .draw_series(LineSeries::new(
            f.solution.samples.iter().map(|s| (s.arc_length, s.z)),
            SOLUTION_3D.stroke_width(2),
        ))?
        .label("3D solution")
        .legend(legend_line(SOLUTION_3D, 2));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font((FONT, 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()?;
    Ok(())
}

fn attitude<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, f: &Figure<'_>) -> DrawResult<DB> {
    let deg = 180.0 / std::f64::consts::PI;
    let mut all: Vec<&Trajectory> = vec![f.solution];
    all.extend(f.flat_on_terrain);
    let xs = range(
        all.iter()
            .flat_map(|t| t.samples.iter().map(|s| s.arc_length)),
        0.0,
    );
    let ys = legend_room(range(
        all.iter()
            .flat_map(|t| t.samples.iter().flat_map(|s| [s.roll * deg, s.pitch * deg])),
        0.1,
    ));
    let mut chart = panel_chart(
        area,
        "Attitude along the path (+roll = left side up, +pitch = nose down)",
        xs,
        ys,
    )?;
    chart
        .configure_mesh()
        .x_desc("arc length s [m]")
        .y_desc("angle [deg]")
        .y_label_formatter(&tick)
        .x_label_formatter(&tick)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    let spans = violating_spans(f);
    if !spans.is_empty() {
        chart
            .draw_series(spans.iter().map(|&(lo, hi)| {
                Rectangle::new([(lo, ys.0), (hi, ys.1)], HAZARD.mix(0.18).filled())
            }))?
            .label("hazard limit violated")
            .legend(|(x, y)| {
                Rectangle::new([(x, y - 5), (x + 24, y + 5)], HAZARD.mix(0.3).filled())
            });
    }
    let roll = |t: &Trajectory| {
        t.samples
            .iter()
            .map(|s| (s.arc_length, s.roll * deg))
            .collect::<Vec<_>>()
    };
    let pitch = |t: &Trajectory| {
        t.samples
            .iter()
            .map(|s| (s.arc_length, s.pitch * deg))
            .collect::<Vec<_>>()
    };
    chart
        .draw_series(LineSeries::new(
            roll(f.solution),
            SOLUTION_3D.stroke_width(2),
        ))?
        .label("roll, 3D solution")
        .legend(legend_line(SOLUTION_3D, 2));
    chart
        .draw_series(LineSeries::new(pitch(f.solution), PITCH.stroke_width(2)))?
        .label("pitch, 3D solution")
        .legend(legend_line(PITCH, 2));
    if let Some(t) = f.flat_on_terrain {
        chart
            .draw_series(DashedLineSeries::new(
                roll(t),
                6,
                4,
                SOLUTION_3D.mix(0.6).stroke_width(1),
            ))?
            .label("roll, 2D solution (dashed)")
            .legend(legend_line(SOLUTION_3D, 1));
        chart
            .draw_series(DashedLineSeries::new(
                pitch(t),
                6,
                4,
                PITCH.mix(0.6).stroke_width(1),
            ))?
            .label("pitch, 2D solution (dashed)")
            .legend(legend_line(PITCH, 1));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .label_font((FONT, 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()?;
    Ok(())
}

fn velocities<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, f: &Figure<'_>) -> DrawResult<DB> {
    let s = &f.solution.samples;
    let ts = range(s.iter().map(|s| s.t), 0.0);
    let vs = legend_room(range(s.iter().flat_map(|s| [s.v, s.v_cmd, 0.0]), 0.1));
    let ws = legend_room(range(s.iter().flat_map(|s| [s.omega, s.omega_cmd]), 0.1));
    let mut chart = ChartBuilder::on(area)
        .caption(
            "3D solution: commanded and achieved speed v and yaw rate ω",
            (FONT, 19),
        )
        .margin(8)
        .margin_right(20)
        .x_label_area_size(40)
        .y_label_area_size(65)
        .right_y_label_area_size(60)
        .build_cartesian_2d(ts.0..ts.1, vs.0..vs.1)?
        .set_secondary_coord(ts.0..ts.1, ws.0..ws.1);
    chart
        .configure_mesh()
        .x_desc("time t [s]")
        .y_desc("v [m/s]")
        .y_label_formatter(&tick)
        .x_label_formatter(&tick)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    chart
        .configure_secondary_axes()
        .y_desc("ω [rad/s]")
        .y_label_formatter(&tick)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .draw()?;
    chart
        .draw_series(LineSeries::new(
            s.iter().map(|s| (s.t, s.v)),
            SOLUTION_3D.stroke_width(3),
        ))?
        .label("v achieved (left axis)")
        .legend(legend_line(SOLUTION_3D, 3));
    chart
        .draw_series(DashedLineSeries::new(
            s.iter().map(|s| (s.t, s.v_cmd)),
            8,
            5,
            BLACK.stroke_width(1),
        ))?
        .label("v commanded")
        .legend(legend_line(BLACK, 1));
    chart
        .draw_secondary_series(LineSeries::new(
            s.iter().map(|s| (s.t, s.omega)),
            PITCH.stroke_width(3),
        ))?
        .label("ω achieved (right axis)")
        .legend(legend_line(PITCH, 3));
    chart
        .draw_secondary_series(DashedLineSeries::new(
            s.iter().map(|s| (s.t, s.omega_cmd)),
            8,
            5,
            RGBColor(120, 60, 0).stroke_width(1),
        ))?
        .label("ω commanded")
        .legend(legend_line(RGBColor(120, 60, 0), 1));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .label_font((FONT, 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()?;
    Ok(())
}

fn convergence<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    f: &Figure<'_>,
) -> DrawResult<DB> {
    const FLOOR: f64 = 1e-9;
    let clamp = |e: f64| if e.is_finite() { e.max(FLOOR) } else { FLOOR };
    let flat: Vec<(f64, f64)> = f
        .flat_history
        .iter()
        .map(|h| (h.iteration as f64, clamp(h.position_error_m)))
        .collect();
    let full: Vec<(f64, f64)> = f
        .history
        .iter()
        .map(|h| (h.iteration as f64, clamp(h.position_error_m)))
        .collect();
    let tol = clamp(f.position_tolerance_m);
    let values = || flat.iter().chain(&full).map(|p| p.1).chain([tol]);
    let lo = 10f64.powf(values().fold(f64::INFINITY, f64::min).log10().floor());
    let hi = 10f64.powf(
        values()
            .fold(FLOOR, f64::max)
            .log10()
            .ceil()
            .max(lo.log10() + 1.0),
    );
    let n = flat.iter().chain(&full).map(|p| p.0).fold(1.0, f64::max);
    let mut chart = ChartBuilder::on(area)
        .caption(
            "Solver convergence: position miss at the goal per Newton iteration",
            (FONT, 19),
        )
        .margin(8)
        .margin_right(80)
        .x_label_area_size(40)
        .y_label_area_size(65)
        .build_cartesian_2d(-0.2..n + 0.2, (lo..hi).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("iteration")
        .y_desc("miss [m] (log)")
        .x_labels(n as usize + 2)
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .x_label_formatter(&|v| {
            if (v - v.round()).abs() < 1e-9 {
                format!("{}", v.round())
            } else {
                String::new()
            }
        })
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    chart
        .draw_series(DashedLineSeries::new(
            [(-0.2, tol), (n + 0.2, tol)],
            6,
            4,
            BLACK.mix(0.6).stroke_width(1),
        ))?
        .label(format!("tolerance {:.0} mm", f.position_tolerance_m * 1e3))
        .legend(legend_line(BLACK, 1));
    chart
        .draw_series(LineSeries::new(flat.clone(), PREDICTED_2D.stroke_width(2)))?
        .label("2D solve (on flat ground)")
        .legend(legend_line(PREDICTED_2D, 2));
    chart.draw_series(
        flat.iter()
            .map(|p| Circle::new(*p, 4, PREDICTED_2D.filled())),
    )?;
    chart
        .draw_series(LineSeries::new(full.clone(), SOLUTION_3D.stroke_width(3)))?
        .label("3D solve (on the terrain; iteration 0 = the 2D solution)")
        .legend(legend_line(SOLUTION_3D, 3));
    chart.draw_series(
        full.iter()
            .map(|p| Circle::new(*p, 5, SOLUTION_3D.filled())),
    )?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .label_font((FONT, 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_steps_are_one_two_or_five_times_a_power_of_ten() {
        assert_eq!(nice_step(1.9, 10.0), 0.2);
        assert_eq!(nice_step(10.0, 10.0), 1.0);
        assert_eq!(nice_step(0.04, 10.0), 0.005);
    }

    #[test]
    fn ramp_runs_from_its_first_to_its_last_stop() {
        assert_eq!(ramp(0.0), RGBColor(122, 146, 184));
        assert_eq!(ramp(1.0), RGBColor(250, 244, 230));
        assert_eq!(ramp(f64::NAN), ramp(0.0));
    }

    #[test]
    fn degenerate_ranges_are_widened() {
        let (lo, hi) = range([2.0, 2.0].into_iter(), 0.1);
        assert!(lo < 2.0 && hi > 2.0);
        assert_eq!(range(std::iter::empty(), 0.1), (-1.0, 1.0));
    }
}
