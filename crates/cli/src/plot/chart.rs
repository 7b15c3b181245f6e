//! What the panels share: colours, axis ranges and tick labels, the height colour ramp, legend
//! entries and the side panels' chart frame.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::raster::FONT;

/// What a panel's drawing returns.
pub(crate) type DrawResult<DB> =
    Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// The 3D solution (rough-terrain model).
pub const SOLUTION_3D: RGBColor = RGBColor(0, 82, 204);
/// The 2D solution driven on the terrain.
pub(crate) const DRIVEN_2D: RGBColor = RGBColor(214, 39, 40);
/// The 2D solution as predicted on flat ground.
pub(crate) const PREDICTED_2D: RGBColor = RGBColor(70, 70, 70);
/// Pitch (and ω) curves.
pub(crate) const PITCH: RGBColor = RGBColor(230, 120, 0);
/// The start posture.
pub(crate) const START: RGBColor = RGBColor(0, 140, 60);
/// The goal posture.
pub(crate) const GOAL: RGBColor = RGBColor(0, 0, 0);
/// Samples violating a hazard limit (crimson).
pub const HAZARD: RGBColor = RGBColor(220, 20, 60);
/// Opacity of the hazard markers in the top view.
pub const HAZARD_MARKER_OPACITY: f64 = 0.55;

/// Lowers a range's bottom so a legend fits under the curves.
pub(crate) fn legend_room((lo, hi): (f64, f64)) -> (f64, f64) {
    (lo - 0.7 * (hi - lo), hi)
}

/// Tick label without `-0` and float noise.
pub(crate) fn tick(v: &f64) -> String {
    let r = (v * 1e4).round() / 1e4;
    if r == 0.0 {
        "0".to_string()
    } else {
        format!("{r}")
    }
}

/// `[lo, hi]` of the finite values, widened when degenerate.
pub(crate) fn range(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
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
pub(crate) fn nice_step(span: f64, target: f64) -> f64 {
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

/// A legend entry's line sample.
pub(crate) fn legend_line(
    color: RGBColor,
    width: u32,
) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(width))
}

/// A linear x/y chart of one side panel.
pub(crate) type PanelChart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// The frame of a side panel: caption, margins, label areas, linear axes over `x` and `y`.
pub(crate) fn panel_chart<'a, DB: DrawingBackend>(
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
