//! The altitude panel: the rover's altitude z along its path (arc length), 3D solution and the 2D solution driven on the terrain.

use plotters::coord::Shift;
use plotters::prelude::*;
use roughtraj::forward::Trajectory;

use super::Figure;
use super::chart::{DRIVEN_2D, DrawResult, SOLUTION_3D, legend_line, panel_chart, range, tick};
use super::raster::FONT;

/// Draws the altitude panel of `f` into `area`.
pub(super) fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    f: &Figure<'_>,
) -> DrawResult<DB> {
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
