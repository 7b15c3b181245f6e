//! The convergence panel: the position miss at the goal per Newton iteration (log scale), flat and 3D solves, with the tolerance.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::Figure;
use super::chart::{DrawResult, PREDICTED_2D, SOLUTION_3D, legend_line};
use super::raster::FONT;

/// Draws the convergence panel of `f` into `area`.
pub(super) fn draw<DB: DrawingBackend>(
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
