//! The velocities panel: the 3D solution's commanded and achieved speed v (left axis) and yaw rate ω (right axis) over time.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::Figure;
use super::chart::{DrawResult, PITCH, SOLUTION_3D, legend_line, legend_room, range, tick};
use super::raster::FONT;

/// Draws the velocities panel of `f` into `area`.
pub(super) fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    f: &Figure<'_>,
) -> DrawResult<DB> {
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
