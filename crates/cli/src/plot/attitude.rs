//! The attitude panel: roll and pitch along the path (deg), the hazard-violating spans shaded.

use plotters::coord::Shift;
use plotters::prelude::*;
use roughtraj::forward::Trajectory;

use super::Figure;
use super::chart::{
    DrawResult, HAZARD, PITCH, SOLUTION_3D, legend_line, legend_room, panel_chart, range, tick,
};
use super::raster::FONT;

/// Draws the attitude panel of `f` into `area`.
pub(super) fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    f: &Figure<'_>,
) -> DrawResult<DB> {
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
    let spans = f.violating_spans();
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
