//! The report's charts: a small line/scatter chart type with error bars and log axes that
//! most figures share, panels of them, and a density colour map. The font, palette and PNG +
//! SVG output are the simulator's drawing kit, [`suspension::plot`], re-exported here.

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
pub use suspension::plot::{palette, save, Figure, OrPlot, PlotError};

/// A perceptual-ish sequential colour map on [0, 1] (white → blue → dark), for densities.
pub fn density_color(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let stops = [
        (0.0, (255.0, 255.0, 255.0)),
        (0.15, (198.0, 219.0, 239.0)),
        (0.4, (107.0, 174.0, 214.0)),
        (0.7, (33.0, 113.0, 181.0)),
        (1.0, (8.0, 29.0, 80.0)),
    ];
    for w in stops.windows(2) {
        let (t0, c0) = w[0];
        let (t1, c1) = w[1];
        if t <= t1 {
            let s = (t - t0) / (t1 - t0);
            let lerp = |a: f64, b: f64| (a + s * (b - a)).round() as u8;
            return RGBColor(lerp(c0.0, c1.0), lerp(c0.1, c1.1), lerp(c0.2, c1.2));
        }
    }
    RGBColor(8, 29, 80)
}

/// Where a chart's legend goes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Legend {
    /// Upper left corner (default).
    #[default]
    UpperLeft,
    /// Upper right corner.
    UpperRight,
    /// Lower left corner.
    LowerLeft,
    /// Lower right corner.
    LowerRight,
}

impl Legend {
    fn position(self) -> SeriesLabelPosition {
        match self {
            Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
            Legend::UpperRight => SeriesLabelPosition::UpperRight,
            Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
            Legend::LowerRight => SeriesLabelPosition::LowerRight,
        }
    }
}

/// One data series of a [`Chart`].
#[derive(Clone, Debug, Default)]
pub struct Series {
    /// Legend text (empty: no legend entry).
    pub label: String,
    /// Points (x, y); non-finite points (or non-positive on a log axis) are skipped.
    pub points: Vec<(f64, f64)>,
    /// Optional symmetric error bar on y, one per point.
    pub y_err: Option<Vec<f64>>,
    /// Palette index.
    pub color: usize,
    /// Draw a line through the points.
    pub line: bool,
    /// Draw markers at the points.
    pub markers: bool,
    /// Dashed line (drawn as short segments).
    pub dashed: bool,
}

/// A vertical or horizontal reference line with a label.
#[derive(Clone, Debug)]
pub struct RefLine {
    /// x position (vertical line) when `vertical`, else y position.
    pub at: f64,
    /// Orientation.
    pub vertical: bool,
    /// Short label drawn beside the line.
    pub label: String,
}

/// A 2D chart of series with optional log axes (data are plotted as log10 on linear axes, with
/// decade ticks labelled in the original units).
#[derive(Clone, Debug, Default)]
pub struct Chart {
    /// Caption above the plot.
    pub title: String,
    /// x-axis description, with symbol and unit.
    pub x_label: String,
    /// y-axis description, with symbol and unit.
    pub y_label: String,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// The data.
    pub series: Vec<Series>,
    /// Reference lines.
    pub ref_lines: Vec<RefLine>,
    /// Fixed x range (data units); default: from the data.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range (data units); default: from the data.
    pub y_range: Option<(f64, f64)>,
    /// Text shown in the plot when there is nothing to draw.
    pub empty_note: String,
    /// Legend position.
    pub legend: Legend,
}

fn tr(v: f64, log: bool) -> Option<f64> {
    if !v.is_finite() {
        return None;
    }
    if log {
        (v > 0.0).then(|| v.log10())
    } else {
        Some(v)
    }
}

/// Labelled and grid values of a logarithmic axis over `[lo, hi]`: 1, 2, 5 per decade over
/// less than 1.5 decades, 1 and 3 up to 3, the powers of ten beyond (plotters' own choice
/// labels only the powers, which leaves an axis of one decade with one label); the grid at
/// every 1…9 × 10^k.
fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    if !(lo > 0.0 && hi > lo && lo.is_finite() && hi.is_finite()) {
        return (Vec::new(), Vec::new());
    }
    let decades = (hi / lo).log10();
    let mantissas: &[f64] = if decades < 1.5 {
        &[1.0, 2.0, 5.0]
    } else if decades < 3.0 {
        &[1.0, 3.0]
    } else {
        &[1.0]
    };
    let inside = |v: f64| v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9);
    let (first, last) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let mut bold = Vec::new();
    let mut light = Vec::new();
    for k in first..=last {
        let p = 10f64.powi(k);
        bold.extend(mantissas.iter().map(|m| m * p).filter(|&v| inside(v)));
        light.extend((1..10).map(|m| f64::from(m) * p).filter(|&v| inside(v)));
    }
    (bold, light)
}

fn fmt_num(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        format!("{v:.0e}")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    }
}

fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        let d = if lo.abs() > 1e-12 {
            lo.abs() * 0.1
        } else {
            1.0
        };
        return (lo - d, hi + d);
    }
    let d = (hi - lo) * frac;
    (lo - d, hi + d)
}

/// (x, y, optional (low, high) error bar), in plot coordinates.
type PlotPoint = (f64, f64, Option<(f64, f64)>);

impl Chart {
    /// The transformed (x, y, yerr-low, yerr-high) of a series, in plot coordinates.
    fn plot_points(&self, s: &Series) -> Vec<PlotPoint> {
        let mut out = Vec::new();
        for (k, &(x, y)) in s.points.iter().enumerate() {
            let (Some(px), Some(py)) = (tr(x, self.log_x), tr(y, self.log_y)) else {
                continue;
            };
            let err = s.y_err.as_ref().and_then(|e| e.get(k)).and_then(|&e| {
                if !(e.is_finite() && e > 0.0) {
                    return None;
                }
                let lo = if self.log_y {
                    if y - e > 0.0 {
                        (y - e).log10()
                    } else {
                        py - 1.0
                    }
                } else {
                    y - e
                };
                let hi = tr(y + e, self.log_y)?;
                Some((lo, hi))
            });
            out.push((px, py, err));
        }
        out
    }

    /// Data bounds in plot coordinates.
    fn bounds(&self) -> Option<((f64, f64), (f64, f64))> {
        let mut xs = (f64::INFINITY, f64::NEG_INFINITY);
        let mut ys = (f64::INFINITY, f64::NEG_INFINITY);
        for s in &self.series {
            for (x, y, e) in self.plot_points(s) {
                xs = (xs.0.min(x), xs.1.max(x));
                ys = (ys.0.min(y), ys.1.max(y));
                if let Some((lo, hi)) = e {
                    ys = (ys.0.min(lo), ys.1.max(hi));
                }
            }
        }
        (xs.0.is_finite() && ys.0.is_finite()).then_some((xs, ys))
    }

    /// Draw the chart on an area (a whole figure or one panel).
    pub fn draw_on<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), PlotError> {
        let bounds = self.bounds();
        // A log axis over less than a decade would carry no tick labels: draw it linear.
        if let Some((xs, ys)) = bounds {
            let narrow_x = self.log_x && self.x_range.is_none() && xs.1 - xs.0 < 0.9;
            let narrow_y = self.log_y && self.y_range.is_none() && ys.1 - ys.0 < 0.9;
            if narrow_x || narrow_y {
                let mut c = self.clone();
                c.log_x &= !narrow_x;
                c.log_y &= !narrow_y;
                return c.draw_on(area);
            }
        }
        let (xr, yr) = match bounds {
            Some((xs, ys)) => (xs, ys),
            None => ((0.0, 1.0), (0.0, 1.0)),
        };
        let xr = match self.x_range {
            Some((a, b)) => (
                tr(a, self.log_x).unwrap_or(xr.0),
                tr(b, self.log_x).unwrap_or(xr.1),
            ),
            None => padded(xr.0, xr.1, 0.05),
        };
        let yr = match self.y_range {
            Some((a, b)) => (
                tr(a, self.log_y).unwrap_or(yr.0),
                tr(b, self.log_y).unwrap_or(yr.1),
            ),
            None => padded(yr.0, yr.1, 0.08),
        };
        let (lx, ly) = (self.log_x, self.log_y);
        let xd = (inv(xr.0, lx), inv(xr.1, lx));
        let yd = (inv(yr.0, ly), inv(yr.1, ly));
        let log_axis = |d: (f64, f64)| {
            let (bold, light) = log_ticks(d.0, d.1);
            (d.0..d.1)
                .log_scale()
                .with_key_points(bold)
                .with_light_points(light)
        };
        match (lx, ly) {
            (false, false) => self.draw_in(area, xd.0..xd.1, yd.0..yd.1, xr, yr, bounds.is_none()),
            (true, false) => self.draw_in(area, log_axis(xd), yd.0..yd.1, xr, yr, bounds.is_none()),
            (false, true) => self.draw_in(area, xd.0..xd.1, log_axis(yd), xr, yr, bounds.is_none()),
            (true, true) => {
                self.draw_in(area, log_axis(xd), log_axis(yd), xr, yr, bounds.is_none())
            }
        }
    }

    /// The drawing proper, generic over linear or logarithmic axes. `xr`, `yr` are the ranges
    /// in plot space (log10 on a log axis); every element is drawn in data units.
    fn draw_in<DB: DrawingBackend, X, Y>(
        &self,
        area: &DrawingArea<DB, Shift>,
        xspec: X,
        yspec: Y,
        xr: (f64, f64),
        yr: (f64, f64),
        empty: bool,
    ) -> Result<(), PlotError>
    where
        X: AsRangedCoord<Value = f64>,
        Y: AsRangedCoord<Value = f64>,
        X::CoordDescType: ValueFormatter<f64>,
        Y::CoordDescType: ValueFormatter<f64>,
    {
        let (log_x, log_y) = (self.log_x, self.log_y);
        let d = |p: (f64, f64)| (inv(p.0, log_x), inv(p.1, log_y));
        let mut chart = ChartBuilder::on(area)
            .caption(txt(&self.title), ("sans-serif", 19))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d(xspec, yspec)
            .or_plot()?;
        let fmt = |v: &f64| fmt_num(*v);
        chart
            .configure_mesh()
            .x_desc(txt(&self.x_label))
            .y_desc(txt(&self.y_label))
            .axis_desc_style(("sans-serif", 17))
            .label_style(("sans-serif", 14))
            .x_label_formatter(&fmt)
            .y_label_formatter(&fmt)
            .x_labels(8)
            .y_labels(8)
            .light_line_style(RGBColor(238, 238, 238))
            .draw()
            .or_plot()?;
        if empty {
            let note = if self.empty_note.is_empty() {
                "no data"
            } else {
                &self.empty_note
            };
            chart
                .draw_series(std::iter::once(Text::new(
                    txt(note),
                    d((xr.0 + 0.05 * (xr.1 - xr.0), 0.5 * (yr.0 + yr.1))),
                    ("sans-serif", 16).into_font().color(&RED),
                )))
                .or_plot()?;
        }
        let span = (xr.1 - xr.0, yr.1 - yr.0);
        for r in &self.ref_lines {
            let Some(at) = tr(r.at, if r.vertical { log_x } else { log_y }) else {
                continue;
            };
            let grey = RGBColor(90, 90, 90);
            let pts = if r.vertical {
                vec![(at, yr.0), (at, yr.1)]
            } else {
                vec![(xr.0, at), (xr.1, at)]
            };
            chart
                .draw_series(dashes(&pts, span, grey.stroke_width(1), &d))
                .or_plot()?;
            let pos = if r.vertical {
                (at + 0.005 * span.0, yr.1 - 0.03 * span.1)
            } else {
                (xr.0 + 0.01 * span.0, at + 0.04 * span.1)
            };
            chart
                .draw_series(std::iter::once(Text::new(
                    txt(&r.label),
                    d(pos),
                    ("sans-serif", 13).into_font().color(&grey),
                )))
                .or_plot()?;
        }
        let mut any_label = false;
        for s in &self.series {
            let color = palette(s.color);
            let pts = self.plot_points(s);
            let xy: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, p.1)).collect();
            let style = color.stroke_width(2);
            for &(x, _, e) in &pts {
                if let Some((lo, hi)) = e {
                    let cap = 0.006 * span.0;
                    chart
                        .draw_series([
                            PathElement::new(vec![d((x, lo)), d((x, hi))], color.stroke_width(1)),
                            PathElement::new(
                                vec![d((x - cap, lo)), d((x + cap, lo))],
                                color.stroke_width(1),
                            ),
                            PathElement::new(
                                vec![d((x - cap, hi)), d((x + cap, hi))],
                                color.stroke_width(1),
                            ),
                        ])
                        .or_plot()?;
                }
            }
            let mut legend_done = false;
            if s.line && xy.len() > 1 {
                let ann = if s.dashed {
                    chart.draw_series(dashes(&xy, span, style, &d)).or_plot()?
                } else {
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            xy.iter().map(|&p| d(p)).collect::<Vec<_>>(),
                            style,
                        )))
                        .or_plot()?
                };
                if !s.label.is_empty() {
                    let dashed = s.dashed;
                    ann.label(txt(&s.label)).legend(move |(x, y)| {
                        if dashed {
                            PathElement::new(vec![(x, y), (x + 7, y)], color.stroke_width(2))
                        } else {
                            PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                        }
                    });
                    legend_done = true;
                    any_label = true;
                }
            }
            if s.markers || xy.len() == 1 {
                let ann = chart
                    .draw_series(xy.iter().map(|&p| Circle::new(d(p), 4, color.filled())))
                    .or_plot()?;
                if !legend_done && !s.label.is_empty() {
                    ann.label(txt(&s.label))
                        .legend(move |(x, y)| Circle::new((x + 9, y), 4, color.filled()));
                    any_label = true;
                }
            }
        }
        if any_label {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .position(self.legend.position())
                .draw()
                .or_plot()?;
        }
        Ok(())
    }
}

/// Back from plot space (log10 on a log axis) to data units.
fn inv(v: f64, log: bool) -> f64 {
    if log {
        10f64.powf(v)
    } else {
        v
    }
}

/// Text as the embedded font can draw it: combining accents (σ̃, γ̇) are not positioned by
/// the renderer, so they are spelled out.
pub fn txt(s: &str) -> String {
    s.replace("f_n/σ̃", "f_n/(σ/σ₀)")
        .replace("σ̃", "σ/σ₀")
        .replace("γ̇/γ̇0", "(dγ/dt)·t₀")
        .replace("γ̇", "dγ/dt")
}

/// A polyline in plot space cut into dashes, mapped to data units by `d`.
fn dashes(
    pts: &[(f64, f64)],
    span: (f64, f64),
    style: ShapeStyle,
    d: &dyn Fn((f64, f64)) -> (f64, f64),
) -> Vec<PathElement<(f64, f64)>> {
    dash_pieces(pts, span)
        .into_iter()
        .map(|(a, b)| PathElement::new(vec![d(a), d(b)], style))
        .collect()
}

/// A polyline cut into dashes (plotters has no dashed stroke on every backend): the pieces'
/// end points, with the dash length a fixed fraction of the plot's `span`.
pub fn dash_pieces(pts: &[(f64, f64)], span: (f64, f64)) -> Vec<((f64, f64), (f64, f64))> {
    let mut out = Vec::new();
    let dash = 0.012;
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let dx = (b.0 - a.0) / span.0.max(1e-300);
        let dy = (b.1 - a.1) / span.1.max(1e-300);
        let len = (dx * dx + dy * dy).sqrt();
        let n = ((len / dash).ceil() as usize).max(1);
        for k in (0..n).step_by(2) {
            let t0 = k as f64 / n as f64;
            let t1 = ((k + 1) as f64 / n as f64).min(1.0);
            let p = |t: f64| (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            out.push((p(t0), p(t1)));
        }
    }
    out
}

/// A figure made of panels in a grid, each a [`Chart`], under an overall title.
#[derive(Clone, Debug)]
pub struct Panels {
    /// Overall title (may be empty).
    pub title: String,
    /// Grid (rows, columns).
    pub grid: (usize, usize),
    /// Pixel size of one panel.
    pub panel_size: (u32, u32),
    /// Row-major panels; missing ones are left blank.
    pub charts: Vec<Chart>,
}

impl Figure for Panels {
    fn size(&self) -> (u32, u32) {
        let top = if self.title.is_empty() { 0 } else { 40 };
        (
            self.panel_size.0 * self.grid.1 as u32,
            self.panel_size.1 * self.grid.0 as u32 + top,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let area = if self.title.is_empty() {
            root.clone()
        } else {
            root.titled(&txt(&self.title), ("sans-serif", 22))
                .or_plot()?
        };
        let cells = area.split_evenly(self.grid);
        for (cell, chart) in cells.iter().zip(&self.charts) {
            chart.draw_on(cell)?;
        }
        Ok(())
    }
}

impl Figure for Chart {
    fn size(&self) -> (u32, u32) {
        (900, 640)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        self.draw_on(root)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_axes_get_labels_in_every_decade() {
        let (bold, light) = log_ticks(13.0, 180.0);
        assert_eq!(bold, [20.0, 50.0, 100.0]);
        assert_eq!(light.len(), 9, "{light:?}"); // 20 … 90, 100
        let (bold, _) = log_ticks(0.005, 2.0);
        let want = [0.01, 0.03, 0.1, 0.3, 1.0];
        assert_eq!(bold.len(), want.len(), "{bold:?}");
        for (b, w) in bold.iter().zip(want) {
            assert!((b - w).abs() < 1e-12 * w, "{bold:?}");
        }
        assert_eq!(log_ticks(1e-3, 1e3).0.len(), 7);
        assert!(log_ticks(0.0, 1.0).0.is_empty() && log_ticks(2.0, 1.0).0.is_empty());
    }
    use std::path::Path;

    #[test]
    fn a_chart_renders_to_png_and_svg() {
        let dir = tempfile::tempdir().unwrap();
        let chart = Chart {
            title: "test σ̃ τ₁ β₀ η_r".into(),
            x_label: "σ̃".into(),
            y_label: "η_r".into(),
            log_x: true,
            log_y: true,
            series: vec![Series {
                label: "φ = 0.78".into(),
                points: vec![(0.1, 10.0), (1.0, 30.0), (10.0, 100.0)],
                y_err: Some(vec![1.0, 5.0, 20.0]),
                line: true,
                markers: true,
                ..Default::default()
            }],
            ..Default::default()
        };
        let [png, svg] = save(&chart, &dir.path().join("c")).unwrap();
        if let Ok(keep) = std::env::var("STUDY_PLOT_DIR") {
            save(&chart, &Path::new(&keep).join("chart_demo")).unwrap();
        }
        let bytes = std::fs::read(png).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let text = std::fs::read_to_string(svg).unwrap();
        assert!(text.contains("<svg"));
        assert!(text.contains("φ = 0.78"));
    }

    #[test]
    fn numbers_and_text_for_the_embedded_font() {
        assert_eq!(fmt_num(2.5), "2.5");
        assert_eq!(fmt_num(0.1), "0.1");
        assert_eq!(fmt_num(100.0), "100");
        assert_eq!(txt("σ̃ = 10, γ̇/γ̇0, γ̇"), "σ/σ₀ = 10, (dγ/dt)·t₀, dγ/dt");
    }

    #[test]
    fn dashes_cover_half_the_line() {
        let d = dash_pieces(&[(0.0, 0.0), (1.0, 0.0)], (1.0, 1.0));
        let covered: f64 = d.iter().map(|(a, b)| b.0 - a.0).sum();
        assert!((covered - 0.5).abs() < 0.02, "{covered}");
    }

    #[test]
    fn density_colours_run_from_white() {
        assert_eq!(density_color(0.0), RGBColor(255, 255, 255));
        assert_eq!(density_color(1.0), RGBColor(8, 29, 80));
    }
}
