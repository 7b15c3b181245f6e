//! A minimal SVG line-plot writer (axes, ticks, legend, polylines, circles): enough for the
//! result figures without a plotting dependency.

use std::fmt::Write as _;

/// One data series.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points in data coordinates.
    pub points: Vec<(f64, f64)>,
    /// Stroke colour (any SVG colour).
    pub color: &'static str,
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
    pub circles: Vec<(f64, f64, f64, &'static str)>,
    /// Plot the base-10 logarithm of y (non-positive values are dropped).
    pub log_y: bool,
    /// Same scale on both axes (for maps).
    pub equal_aspect: bool,
    /// Width and height in pixels.
    pub size_px: (f64, f64),
}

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
            size_px: (640.0, 480.0),
        }
    }

    /// Renders the plot as an SVG document.
    pub fn to_svg(&self) -> String {
        let (w, h) = self.size_px;
        let (ml, mr, mt, mb) = (70.0, 170.0, 40.0, 55.0);
        let ty = |y: f64| {
            if self.log_y {
                if y > 0.0 { y.log10() } else { f64::NAN }
            } else {
                y
            }
        };
        let mut pts = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|&(x, y)| (x, ty(y))));
        let mut b = Bounds::empty();
        for (x, y) in &mut pts {
            b.add(x, y);
        }
        for &(cx, cy, r, _) in &self.circles {
            b.add(cx - r, ty(cy - r));
            b.add(cx + r, ty(cy + r));
        }
        b.finish();
        let (pw, ph) = (w - ml - mr, h - mt - mb);
        if self.equal_aspect {
            let scale = (pw / (b.x1 - b.x0)).min(ph / (b.y1 - b.y0));
            let (cx, cy) = (0.5 * (b.x0 + b.x1), 0.5 * (b.y0 + b.y1));
            let (hx, hy) = (0.5 * pw / scale, 0.5 * ph / scale);
            b = Bounds {
                x0: cx - hx,
                x1: cx + hx,
                y0: cy - hy,
                y1: cy + hy,
            };
        }
        let sx = |x: f64| ml + (x - b.x0) / (b.x1 - b.x0) * pw;
        let sy = |y: f64| mt + ph - (y - b.y0) / (b.y1 - b.y0) * ph;
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
        );
        let _ = writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
        let _ = writeln!(
            s,
            r#"<text x="{}" y="22" text-anchor="middle" font-size="15">{}</text>"#,
            ml + pw / 2.0,
            esc(&self.title)
        );
        let _ = writeln!(
            s,
            r#"<rect x="{ml}" y="{mt}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
        );
        for t in ticks(b.x0, b.x1) {
            let x = sx(t);
            let _ = writeln!(
                s,
                r##"<line x1="{x:.1}" y1="{mt}" x2="{x:.1}" y2="{:.1}" stroke="#ddd"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
                mt + ph,
                mt + ph + 16.0,
                fmt_tick(t)
            );
        }
        for t in ticks(b.y0, b.y1) {
            let y = sy(t);
            let label = if self.log_y {
                format!("1e{}", fmt_tick(t))
            } else {
                fmt_tick(t)
            };
            let _ = writeln!(
                s,
                r##"<line x1="{ml}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">{label}</text>"##,
                ml + pw,
                ml - 6.0,
                y + 4.0
            );
        }
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            ml + pw / 2.0,
            h - 14.0,
            esc(&self.x_label)
        );
        let _ = writeln!(
            s,
            r#"<text transform="translate(18 {}) rotate(-90)" text-anchor="middle">{}</text>"#,
            mt + ph / 2.0,
            esc(&self.y_label)
        );
        let _ = writeln!(
            s,
            r#"<clipPath id="area"><rect x="{ml}" y="{mt}" width="{pw}" height="{ph}"/></clipPath><g clip-path="url(#area)">"#
        );
        for &(cx, cy, r, color) in &self.circles {
            let rx = r / (b.x1 - b.x0) * pw;
            let ry = r / (b.y1 - b.y0) * ph;
            let _ = writeln!(
                s,
                r#"<ellipse cx="{:.1}" cy="{:.1}" rx="{rx:.1}" ry="{ry:.1}" fill="none" stroke="{color}" stroke-width="1.5"/>"#,
                sx(cx),
                sy(ty(cy))
            );
        }
        for series in &self.series {
            let path: Vec<String> = series
                .points
                .iter()
                .map(|&(x, y)| (x, ty(y)))
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .map(|(x, y)| format!("{:.1},{:.1}", sx(x), sy(y)))
                .collect();
            let dash = if series.dashed {
                r#" stroke-dasharray="6 4""#
            } else {
                ""
            };
            if path.len() > 1 {
                let _ = writeln!(
                    s,
                    r#"<polyline fill="none" stroke="{}" stroke-width="2"{dash} points="{}"/>"#,
                    series.color,
                    path.join(" ")
                );
            }
            if series.markers || path.len() == 1 {
                for p in &path {
                    let (x, y) = p.split_once(',').unwrap_or(("0", "0"));
                    let _ = writeln!(
                        s,
                        r#"<circle cx="{x}" cy="{y}" r="3.5" fill="{}"/>"#,
                        series.color
                    );
                }
            }
        }
        let _ = writeln!(s, "</g>");
        for (i, series) in self.series.iter().enumerate() {
            let y = mt + 12.0 + 18.0 * i as f64;
            let x = ml + pw + 12.0;
            let dash = if series.dashed {
                r#" stroke-dasharray="6 4""#
            } else {
                ""
            };
            let _ = writeln!(
                s,
                r#"<line x1="{x}" y1="{y}" x2="{}" y2="{y}" stroke="{}" stroke-width="2"{dash}/><text x="{}" y="{}">{}</text>"#,
                x + 22.0,
                series.color,
                x + 28.0,
                y + 4.0,
                esc(&series.label)
            );
        }
        let _ = writeln!(s, "</svg>");
        s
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

/// Four to eight "nice" tick values (1, 2, 5 × 10^k spacing) inside [lo, hi].
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let raw = (hi - lo) / 8.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * step && out.len() < 50 {
        out.push(if t.abs() < 1e-9 * step { 0.0 } else { t });
        t += step;
    }
    out
}

fn fmt_tick(t: f64) -> String {
    let s = format!("{t:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

fn esc(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_nice_and_cover_the_range() {
        assert_eq!(ticks(0.0, 10.0), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        let t = ticks(-0.37, 0.81);
        assert_eq!(t.first().copied(), Some(-0.2));
        assert!(t.windows(2).all(|w| ((w[1] - w[0]) - 0.2).abs() < 1e-12));
    }

    #[test]
    fn svg_is_well_formed_and_maps_points_inside_the_axes() {
        let mut plot = Plot::new("a < b & c", "x (m)", "y (m)");
        plot.series.push(Series {
            label: "line".into(),
            points: vec![(0.0, 0.0), (1.0, 2.0), (2.0, 1.0)],
            color: "blue",
            dashed: true,
            markers: true,
        });
        plot.circles.push((1.0, 1.0, 0.5, "grey"));
        let svg = plot.to_svg();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("a &lt; b &amp; c"));
        // every polyline vertex lies inside the axes rectangle (70..470 × 40..425 px)
        let line = svg.lines().find(|l| l.starts_with("<polyline")).unwrap();
        let pts = line
            .split("points=\"")
            .nth(1)
            .unwrap()
            .trim_end_matches("\"/>");
        for p in pts.split(' ') {
            let (x, y) = p.split_once(',').unwrap();
            let (x, y): (f64, f64) = (x.parse().unwrap(), y.parse().unwrap());
            assert!(
                (70.0..=470.0).contains(&x) && (40.0..=425.0).contains(&y),
                "{x},{y}"
            );
        }
    }
}
