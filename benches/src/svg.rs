//! The result figures' line plots (axes, ticks, legend, polylines, circles), drawn with
//! plotters to SVG in the embedded font ([`roughtraj_figures`], as the CLI's figures).

use plotters::coord::Shift;
use plotters::prelude::*;
use roughtraj_figures::FONT;

/// One data series.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points in data coordinates.
    pub points: Vec<(f64, f64)>,
    /// Stroke colour.
    pub color: RGBColor,
    /// Dashed line.
    pub dashed: bool,
    /// Draw a dot at every point.
    pub markers: bool,
}

/// A 2D line plot.
#[derive(Debug, Clone)]
pub struct Plot {
    /// Title above the axes.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Series, drawn in order.
    pub series: Vec<Series>,
    /// Circles (centre x, centre y, radius, colour) in data coordinates, drawn under the series.
    pub circles: Vec<(f64, f64, f64, RGBColor)>,
    /// Plot the base-10 logarithm of y (non-positive values are dropped).
    pub log_y: bool,
    /// Same scale on both axes (for maps).
    pub equal_aspect: bool,
    /// Width and height in pixels.
    pub size_px: (u32, u32),
}

/// Width of the legend column right of the axes, px.
const LEGEND_W: u32 = 170;
/// Height of the x axis' label area, px.
const X_LABELS: u32 = 40;
/// Width of the y axis' label area, px.
const Y_LABELS: u32 = 55;
/// Margin around the axes, px.
const MARGIN: u32 = 10;

/// The axes' pixel rectangle: columns and rows.
type PixelArea = (std::ops::Range<i32>, std::ops::Range<i32>);

impl Plot {
    /// An empty plot of 640×480 px.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.to_string(),
            x_label: x_label.to_string(),
            y_label: y_label.to_string(),
            series: Vec::new(),
            circles: Vec::new(),
            log_y: false,
            equal_aspect: false,
            size_px: (640, 480),
        }
    }

    /// Renders the plot as an SVG document.
    pub fn to_svg(&self) -> Result<String, String> {
        Ok(self.draw()?.0)
    }

    /// y as plotted.
    fn ty(&self, y: f64) -> f64 {
        if !self.log_y {
            y
        } else if y > 0.0 {
            y.log10()
        } else {
            f64::NAN
        }
    }

    /// Data bounds of everything drawn, padded; stretched to `aspect` (px width / height of
    /// the axes) when the axes are equal.
    fn bounds(&self, aspect: f64) -> Bounds {
        let mut b = Bounds::empty();
        for s in &self.series {
            for &(x, y) in &s.points {
                b.add(x, self.ty(y));
            }
        }
        for &(cx, cy, r, _) in &self.circles {
            b.add(cx - r, self.ty(cy - r));
            b.add(cx + r, self.ty(cy + r));
        }
        b.finish();
        if self.equal_aspect {
            let (w, h) = (b.x1 - b.x0, b.y1 - b.y0);
            let (cx, cy) = (0.5 * (b.x0 + b.x1), 0.5 * (b.y0 + b.y1));
            let (hw, hh) = if w / h < aspect {
                (0.5 * h * aspect, 0.5 * h)
            } else {
                (0.5 * w, 0.5 * w / aspect)
            };
            b = Bounds {
                x0: cx - hw,
                x1: cx + hw,
                y0: cy - hh,
                y1: cy + hh,
            };
        }
        b
    }

    /// The SVG and the axes' pixel rectangle.
    fn draw(&self) -> Result<(String, PixelArea), String> {
        roughtraj_figures::draw_svg(self.size_px, |root| {
            self.draw_on(root).map_err(|e| e.to_string())
        })
    }

    fn draw_on<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<PixelArea, DrawingAreaErrorKind<DB::ErrorType>> {
        root.fill(&WHITE)?;
        let body = root.titled(&self.title, (FONT, 19))?;
        let (w, h) = body.dim_in_pixel();
        let (axes, legend) = body.split_horizontally(w.saturating_sub(LEGEND_W));
        let (aw, _) = axes.dim_in_pixel();
        let plot_w = aw.saturating_sub(Y_LABELS + 2 * MARGIN).max(10);
        let plot_h = h.saturating_sub(X_LABELS + 2 * MARGIN).max(10);
        let b = self.bounds(plot_w as f64 / plot_h as f64);
        let mut chart = ChartBuilder::on(&axes)
            .margin(MARGIN)
            .x_label_area_size(X_LABELS)
            .y_label_area_size(Y_LABELS)
            .build_cartesian_2d(b.x0..b.x1, b.y0..b.y1)?;
        let log_y = self.log_y;
        let y_tick = move |v: &f64| {
            if log_y {
                format!("1e{}", fmt_tick(*v))
            } else {
                fmt_tick(*v)
            }
        };
        chart
            .configure_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .x_label_formatter(&|v| fmt_tick(*v))
            .y_label_formatter(&y_tick)
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 15))
            .bold_line_style(RGBColor(221, 221, 221))
            .light_line_style(TRANSPARENT)
            .draw()?;
        // The axes' box.
        chart.draw_series([Rectangle::new(
            [(b.x0, b.y0), (b.x1, b.y1)],
            BLACK.stroke_width(1),
        )])?;
        for &(cx, cy, r, color) in &self.circles {
            let ring: Vec<(f64, f64)> = (0..=96)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / 96.0;
                    (cx + r * a.cos(), self.ty(cy + r * a.sin()))
                })
                .collect();
            chart.draw_series([PathElement::new(ring, color.stroke_width(2))])?;
        }
        for series in &self.series {
            let points: Vec<(f64, f64)> = series
                .points
                .iter()
                .map(|&(x, y)| (x, self.ty(y)))
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect();
            let style = series.color.stroke_width(2);
            if points.len() > 1 {
                if series.dashed {
                    chart.draw_series(DashedLineSeries::new(points.clone(), 6, 4, style))?;
                } else {
                    chart.draw_series(LineSeries::new(points.clone(), style))?;
                }
            }
            if series.markers || points.len() == 1 {
                chart.draw_series(
                    points
                        .iter()
                        .map(|&p| Circle::new(p, 3.5, series.color.filled())),
                )?;
            }
        }
        // The legend, right of the axes: a line sample and the label per series.
        for (i, series) in self.series.iter().enumerate() {
            let y = MARGIN as i32 + 12 + 20 * i as i32;
            let sample = vec![(8, y), (30, y)];
            let style = series.color.stroke_width(2);
            if series.dashed {
                legend.draw(&PathElement::new(vec![(8, y), (14, y)], style))?;
                legend.draw(&PathElement::new(vec![(18, y), (24, y)], style))?;
            } else {
                legend.draw(&PathElement::new(sample, style))?;
            }
            legend.draw(&Text::new(
                series.label.clone(),
                (36, y - 7),
                (FONT, 14).into_font(),
            ))?;
        }
        let coord = chart.as_coord_spec();
        Ok((
            coord.get_x_axis_pixel_range(),
            coord.get_y_axis_pixel_range(),
        ))
    }
}

#[derive(Debug, Clone, Copy)]
struct Bounds {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Bounds {
    fn empty() -> Self {
        Self {
            x0: f64::INFINITY,
            x1: f64::NEG_INFINITY,
            y0: f64::INFINITY,
            y1: f64::NEG_INFINITY,
        }
    }
    fn add(&mut self, x: f64, y: f64) {
        if x.is_finite() && y.is_finite() {
            self.x0 = self.x0.min(x);
            self.x1 = self.x1.max(x);
            self.y0 = self.y0.min(y);
            self.y1 = self.y1.max(y);
        }
    }
    /// Pads by 5% and makes an empty or degenerate range [v − 1, v + 1].
    fn finish(&mut self) {
        for (lo, hi) in [(&mut self.x0, &mut self.x1), (&mut self.y0, &mut self.y1)] {
            if !(lo.is_finite() && hi.is_finite()) {
                (*lo, *hi) = (0.0, 1.0);
            }
            if *hi - *lo < 1e-12 {
                *lo -= 1.0;
                *hi += 1.0;
            }
            let pad = 0.05 * (*hi - *lo);
            *lo -= pad;
            *hi += pad;
        }
    }
}

/// A tick label: three decimals at most, trailing zeros dropped, no `-0`.
fn fmt_tick(t: f64) -> String {
    let s = format!("{t:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(fmt_tick(2.0), "2");
        assert_eq!(fmt_tick(-0.25), "-0.25");
        assert_eq!(fmt_tick(-0.0001), "0");
        assert_eq!(fmt_tick(1.0 / 3.0), "0.333");
    }

    #[test]
    fn svg_is_well_formed_and_maps_points_inside_the_axes() {
        let mut plot = Plot::new("a < b & c", "x (m)", "y (m)");
        let blue = RGBColor(0, 0, 255);
        plot.series.push(Series {
            label: "line".into(),
            points: vec![(0.0, 0.0), (1.0, 2.0), (2.0, 1.0)],
            color: blue,
            dashed: false,
            markers: true,
        });
        plot.circles.push((1.0, 1.0, 0.5, RGBColor(128, 128, 128)));
        let (svg, (cols, rows)) = plot.draw().unwrap();
        assert!(svg.contains("a &lt; b &amp; c"));
        // It parses and rasterises (well-formed), text in the embedded font.
        let pixmap = roughtraj_figures::rasterise(&svg).unwrap();
        assert_eq!((pixmap.width(), pixmap.height()), (640, 480));
        // Every vertex of the blue polyline lies inside the axes rectangle.
        let line = svg
            .lines()
            .find(|l| l.starts_with("<polyline") && l.contains("#0000FF"))
            .unwrap();
        let pts = line.split("points=\"").nth(1).unwrap();
        let pts = &pts[..pts.find('"').unwrap()];
        let mut n = 0;
        for p in pts.split_whitespace() {
            let (x, y) = p.split_once(',').unwrap();
            let (x, y): (i32, i32) = (x.parse().unwrap(), y.parse().unwrap());
            assert!(cols.contains(&x) && rows.contains(&y), "{x},{y}");
            n += 1;
        }
        assert_eq!(n, 3);
    }

    #[test]
    fn equal_aspect_gives_both_axes_one_scale() {
        let mut plot = Plot::new("map", "x", "y");
        plot.equal_aspect = true;
        plot.series.push(Series {
            label: "diagonal".into(),
            points: vec![(0.0, 0.0), (1.0, 1.0)],
            color: RGBColor(0, 0, 255),
            dashed: false,
            markers: false,
        });
        let (svg, _) = plot.draw().unwrap();
        let line = svg
            .lines()
            .find(|l| l.starts_with("<polyline") && l.contains("#0000FF"))
            .unwrap();
        let pts = line.split("points=\"").nth(1).unwrap();
        let pts = &pts[..pts.find('"').unwrap()];
        let v: Vec<(f64, f64)> = pts
            .split_whitespace()
            .map(|p| {
                let (x, y) = p.split_once(',').unwrap();
                (x.parse().unwrap(), y.parse().unwrap())
            })
            .collect();
        let (dx, dy) = (v[1].0 - v[0].0, v[0].1 - v[1].1);
        assert!(
            dx > 100.0 && (dx - dy).abs() <= 2.0,
            "{dx} px across, {dy} px up"
        );
    }
}
