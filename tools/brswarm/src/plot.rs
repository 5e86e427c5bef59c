//! PNG figures (plotters, bitmap backend) with a bundled font: no system fonts needed.
//!
//! The font is DejaVu Sans (`assets/DejaVuSans.ttf`, Bitstream Vera licence with public
//! domain DejaVu changes, redistributable; see `assets/DejaVuSans-LICENSE.txt`),
//! registered as plotters' `sans-serif` on first use.
//!
//! A figure is a grid of [`Chart`]s: lines (solid or dashed) with optional markers and
//! vertical error bars, horizontal reference lines, point marks, linear or log axes.
//!
//! # Example
//! ```
//! use brswarm::plot::{Chart, Point, Scale, Series, save_charts, EGO_RED};
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("demo.png");
//! let mut chart = Chart::new("travelled", "samples K", "distance (m)");
//! chart.x_scale = Scale::Log;
//! chart.series.push(Series::line("β = 0.1", EGO_RED).with_points(
//!     [(1e2, 7.2, 0.3), (1e3, 6.6, 0.2), (1e4, 6.3, 0.1)].map(|(x, y, e)| Point::with_err(x, y, e)),
//! ));
//! save_charts(&path, &[chart], 1, (640, 480), None).unwrap();
//! assert!(std::fs::metadata(&path).unwrap().len() > 1000);
//! ```

use std::path::Path;
use std::sync::OnceLock;

use anyhow::{Context, anyhow};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use crate::format::{plain, sci};

/// The bundled font (DejaVu Sans).
static FONT_TTF: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The ego agent's colour (red, as the paper).
pub const EGO_RED: RGBColor = RGBColor(214, 39, 40);
/// The other agents' colour in the ego sweep (green, as the paper).
pub const OTHERS_GREEN: RGBColor = RGBColor(44, 160, 44);
/// Reference lines (safety distance): grey.
pub const REFERENCE_GREY: RGBColor = RGBColor(128, 128, 128);

/// Distinct colours for agents and series (matplotlib's tab10, then two more).
pub const PALETTE: [RGBColor; 12] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(0, 0, 128),
    RGBColor(128, 128, 0),
];

/// The colour of agent or series `i` (the palette repeats after 12).
pub fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Registers the bundled font as `sans-serif` (once per process).
pub fn ensure_font() -> anyhow::Result<()> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font("sans-serif", FontStyle::Normal, FONT_TTF)
                .map_err(|_| "the bundled DejaVuSans.ttf is not a valid font".to_string())
        })
        .clone()
        .map_err(|e| anyhow!(e))
}

/// Axis scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scale {
    /// Linear.
    #[default]
    Linear,
    /// Logarithmic (base 10); values must be > 0.
    Log,
}

/// One data point of a [`Series`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// Abscissa.
    pub x: f64,
    /// Ordinate.
    pub y: f64,
    /// Half-length of the vertical error bar (same unit as `y`); 0: none.
    pub err: f64,
    /// Draw the marker hollow (e.g. a censored value).
    pub open: bool,
}

impl Point {
    /// A point without error bar.
    pub fn new(x: f64, y: f64) -> Self {
        Self { x, y, err: 0.0, open: false }
    }

    /// A point with an error bar of ± `err`.
    pub fn with_err(x: f64, y: f64, err: f64) -> Self {
        Self { x, y, err, open: false }
    }
}

/// A line through points.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text; empty: not in the legend.
    pub label: String,
    /// Line, marker and error-bar colour.
    pub color: RGBAColor,
    /// Dashed instead of solid.
    pub dashed: bool,
    /// Line width (px). Default 2.
    pub width: u32,
    /// Draw a marker on every point.
    pub markers: bool,
    /// The points, in drawing order; non-finite points are skipped.
    pub points: Vec<Point>,
}

impl Series {
    /// A solid line of width 2 with markers and no points yet.
    pub fn line(label: impl Into<String>, color: RGBColor) -> Self {
        Self { label: label.into(), color: color.to_rgba(), dashed: false, width: 2, markers: true, points: Vec::new() }
    }

    /// The same series with these points.
    pub fn with_points(mut self, points: impl IntoIterator<Item = Point>) -> Self {
        self.points = points.into_iter().collect();
        self
    }

    /// The same series, dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
}

/// A horizontal reference line across the whole chart.
#[derive(Debug, Clone, PartialEq)]
pub struct HLine {
    /// Height.
    pub y: f64,
    /// Legend text; empty: not in the legend.
    pub label: String,
    /// Colour.
    pub color: RGBColor,
    /// Dashed instead of solid.
    pub dashed: bool,
}

/// Shape of a [`Mark`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarkShape {
    /// A filled disc.
    Dot,
    /// An × cross.
    Cross,
    /// A ring.
    Ring,
}

/// A single marker at a data position (agent position, goal).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mark {
    /// Abscissa.
    pub x: f64,
    /// Ordinate.
    pub y: f64,
    /// Colour.
    pub color: RGBColor,
    /// Shape.
    pub shape: MarkShape,
    /// Size (px).
    pub size: u32,
}

/// One chart of a figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    /// Caption above the chart.
    pub title: String,
    /// X axis description.
    pub x_label: String,
    /// Y axis description.
    pub y_label: String,
    /// X axis scale.
    pub x_scale: Scale,
    /// Y axis scale.
    pub y_scale: Scale,
    /// X range; `None`: from the data with a margin.
    pub x_range: Option<(f64, f64)>,
    /// Y range; `None`: from the data (error bars and reference lines included) with a margin.
    pub y_range: Option<(f64, f64)>,
    /// The lines.
    pub series: Vec<Series>,
    /// Horizontal reference lines.
    pub hlines: Vec<HLine>,
    /// Single markers.
    pub marks: Vec<Mark>,
    /// Where the legend goes (`None`: no legend). Default upper right.
    pub legend: Option<SeriesLabelPosition>,
}

impl Chart {
    /// An empty linear chart with a legend in the upper right.
    pub fn new(title: impl Into<String>, x_label: impl Into<String>, y_label: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_scale: Scale::Linear,
            y_scale: Scale::Linear,
            x_range: None,
            y_range: None,
            series: Vec::new(),
            hlines: Vec::new(),
            marks: Vec::new(),
            legend: Some(SeriesLabelPosition::UpperRight),
        }
    }

    fn data_x(&self) -> Vec<f64> {
        let xs = self.series.iter().flat_map(|s| s.points.iter().map(|p| p.x));
        xs.chain(self.marks.iter().map(|m| m.x)).filter(|v| v.is_finite()).collect()
    }

    fn data_y(&self) -> Vec<f64> {
        let ys = self.series.iter().flat_map(|s| s.points.iter().flat_map(|p| [p.y - p.err, p.y + p.err]));
        ys.chain(self.marks.iter().map(|m| m.y))
            .chain(self.hlines.iter().map(|h| h.y))
            .filter(|v| v.is_finite())
            .collect()
    }
}

/// The range of `values` with a margin: 5 % each side (linear) or a factor 1.4 (log).
/// A degenerate range is widened; log ranges ignore values ≤ 0.
pub fn padded_range(values: &[f64], scale: Scale) -> (f64, f64) {
    let vals: Vec<f64> =
        values.iter().copied().filter(|v| v.is_finite() && (scale == Scale::Linear || *v > 0.0)).collect();
    let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    match scale {
        _ if vals.is_empty() => (if scale == Scale::Log { 1.0 } else { 0.0 }, 10.0),
        Scale::Linear if hi - lo < 1e-12 => (lo - 0.5 * lo.abs().max(1.0), hi + 0.5 * hi.abs().max(1.0)),
        Scale::Linear => (lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo)),
        Scale::Log if hi / lo < 1.0 + 1e-9 => (lo / 2.0, hi * 2.0),
        Scale::Log => (lo / 1.4, hi * 1.4),
    }
}

/// Draws `charts` in a grid of `cols` columns, each panel `panel_px` (width, height)
/// pixels, under an optional figure title, and saves the PNG at `path`.
pub fn save_charts(
    path: &Path,
    charts: &[Chart],
    cols: usize,
    panel_px: (u32, u32),
    title: Option<&str>,
) -> anyhow::Result<()> {
    ensure_font()?;
    let cols = cols.clamp(1, charts.len().max(1));
    let rows = charts.len().div_ceil(cols).max(1);
    let title_px = if title.is_some() { 40 } else { 0 };
    let size = (panel_px.0 * cols as u32, panel_px.1 * rows as u32 + title_px);
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    let body = match title {
        Some(t) => root.titled(t, ("sans-serif", 24)).map_err(|e| anyhow!("{e}"))?,
        None => root.clone(),
    };
    let panels = body.split_evenly((rows, cols));
    for (chart, area) in charts.iter().zip(&panels) {
        draw_chart(area, chart).with_context(|| format!("drawing chart '{}'", chart.title))?;
    }
    root.present().map_err(|e| anyhow!("{e}")).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// Draws one chart into `area`.
pub fn draw_chart(area: &DrawingArea<BitMapBackend<'_>, Shift>, chart: &Chart) -> anyhow::Result<()> {
    let (x0, x1) = chart.x_range.unwrap_or_else(|| padded_range(&chart.data_x(), chart.x_scale));
    let (y0, y1) = chart.y_range.unwrap_or_else(|| padded_range(&chart.data_y(), chart.y_scale));
    match (chart.x_scale, chart.y_scale) {
        (Scale::Linear, Scale::Linear) => draw_on(area, chart, x0..x1, y0..y1),
        (Scale::Log, Scale::Linear) => draw_on(area, chart, (x0..x1).log_scale(), y0..y1),
        (Scale::Linear, Scale::Log) => draw_on(area, chart, x0..x1, (y0..y1).log_scale()),
        (Scale::Log, Scale::Log) => draw_on(area, chart, (x0..x1).log_scale(), (y0..y1).log_scale()),
    }
}

/// Sets the legend sample of a drawn series: a 24 px line, dashed or solid, with an
/// optional centre marker (one closure per combination: plotters needs concrete types).
macro_rules! legend {
    ($drawn:expr, $label:expr, $st:expr, $dashed:expr, $marker:expr) => {{
        let st: ShapeStyle = $st;
        let anno = $drawn.label($label);
        match ($dashed, $marker) {
            (false, false) => anno.legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], st)),
            (true, false) => anno.legend(move |(x, y)| DashedPathElement::new(vec![(x, y), (x + 24, y)], 6, 4, st)),
            (false, true) => anno.legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (24, 0)], st)
                    + Circle::new((12, 0), 3, st.filled())
            }),
            (true, true) => anno.legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + DashedPathElement::new(vec![(0, 0), (24, 0)], 6, 4, st)
                    + Circle::new((12, 0), 3, st.filled())
            }),
        };
    }};
}

fn style(color: RGBAColor, width: u32) -> ShapeStyle {
    ShapeStyle { color, filled: false, stroke_width: width }
}

fn draw_on<X, Y>(area: &DrawingArea<BitMapBackend<'_>, Shift>, c: &Chart, x: X, y: Y) -> anyhow::Result<()>
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let err = |e: plotters::drawing::DrawingAreaErrorKind<_>| anyhow!("{e}");
    let mut ctx = ChartBuilder::on(area)
        .caption(&c.title, ("sans-serif", 17))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(58)
        .build_cartesian_2d(x, y)
        .map_err(err)?;
    let x_fmt = |v: &f64| if c.x_scale == Scale::Log { sci(*v) } else { plain(*v) };
    let y_fmt = |v: &f64| if c.y_scale == Scale::Log { sci(*v) } else { plain(*v) };
    let mut mesh = ctx.configure_mesh();
    mesh.x_desc(c.x_label.as_str())
        .y_desc(c.y_label.as_str())
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215))
        .max_light_lines(1)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt);
    mesh.draw().map_err(err)?;
    let (xmin, xmax) = {
        let r = ctx.x_range();
        (r.start, r.end)
    };
    let mut labelled = false;
    for h in &c.hlines {
        let s = style(h.color.to_rgba(), 2);
        let pts = vec![(xmin, h.y), (xmax, h.y)];
        let drawn = if h.dashed {
            ctx.draw_series(DashedLineSeries::new(pts, 8, 6, s)).map_err(err)?
        } else {
            ctx.draw_series(LineSeries::new(pts, s)).map_err(err)?
        };
        if !h.label.is_empty() {
            labelled = true;
            legend!(drawn, h.label.as_str(), s, h.dashed, false);
        }
    }
    for s in &c.series {
        let st = style(s.color, s.width);
        let pts: Vec<(f64, f64)> =
            s.points.iter().filter(|p| p.x.is_finite() && p.y.is_finite()).map(|p| (p.x, p.y)).collect();
        let drawn = if s.dashed {
            ctx.draw_series(DashedLineSeries::new(pts.clone(), 9, 6, st)).map_err(err)?
        } else {
            ctx.draw_series(LineSeries::new(pts.clone(), st)).map_err(err)?
        };
        if !s.label.is_empty() {
            labelled = true;
            legend!(drawn, s.label.as_str(), st, s.dashed, s.markers);
        }
        let bars = s.points.iter().filter(|p| p.err > 0.0 && p.x.is_finite() && p.y.is_finite());
        ctx.draw_series(bars.map(|p| {
            let lo = if c.y_scale == Scale::Log { (p.y - p.err).max(p.y * 1e-3) } else { p.y - p.err };
            PathElement::new(vec![(p.x, lo), (p.x, p.y + p.err)], style(s.color, 1))
        }))
        .map_err(err)?;
        let caps = s.points.iter().filter(|p| p.err > 0.0 && p.x.is_finite() && p.y.is_finite()).flat_map(|p| {
            let lo = if c.y_scale == Scale::Log { (p.y - p.err).max(p.y * 1e-3) } else { p.y - p.err };
            [lo, p.y + p.err]
                .map(|yy| EmptyElement::at((p.x, yy)) + PathElement::new(vec![(-4, 0), (4, 0)], style(s.color, 1)))
        });
        ctx.draw_series(caps).map_err(err)?;
        if s.markers {
            ctx.draw_series(
                s.points
                    .iter()
                    .filter(|p| p.x.is_finite() && p.y.is_finite())
                    .map(|p| Circle::new((p.x, p.y), 4, if p.open { style(s.color, 2) } else { st.filled() })),
            )
            .map_err(err)?;
        }
    }
    for m in &c.marks {
        let st = style(m.color.to_rgba(), 2);
        let size = m.size as i32;
        let elem: DynElement<'static, BitMapBackend<'_>, (f64, f64)> = match m.shape {
            MarkShape::Dot => Circle::new((m.x, m.y), size, st.filled()).into_dyn(),
            MarkShape::Ring => Circle::new((m.x, m.y), size, st).into_dyn(),
            MarkShape::Cross => Cross::new((m.x, m.y), size, st).into_dyn(),
        };
        ctx.draw_series(std::iter::once(elem)).map_err(err)?;
    }
    if labelled && let Some(pos) = &c.legend {
        ctx.configure_series_labels()
            .position(pos.clone())
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn font_registers() {
        ensure_font().expect("bundled font");
        ensure_font().expect("idempotent");
    }

    #[test]
    fn tick_labels() {
        assert_eq!(plain(10.0), "10");
        assert_eq!(plain(2.5), "2.5");
        assert_eq!(plain(-0.0001), "0");
        assert_eq!(plain(0.125), "0.125");
    }

    #[test]
    fn ranges() {
        assert_eq!(padded_range(&[0.0, 10.0], Scale::Linear), (-0.5, 10.5));
        let (lo, hi) = padded_range(&[100.0, 10_000.0], Scale::Log);
        assert!((lo - 100.0 / 1.4).abs() < 1e-9 && (hi - 14_000.0).abs() < 1e-9);
        assert_eq!(padded_range(&[], Scale::Linear), (0.0, 10.0));
        let (lo, hi) = padded_range(&[2.0, 2.0], Scale::Linear);
        assert!(lo < 2.0 && hi > 2.0);
        // log ranges ignore non-positive values
        let (lo, _) = padded_range(&[-1.0, 0.0, 10.0, 100.0], Scale::Log);
        assert!(lo > 0.0);
    }

    #[test]
    fn draws_every_kind_of_element() {
        let dir = tempfile::tempdir().expect("temp dir");
        let mut a = Chart::new("a", "x", "y");
        a.series
            .push(Series::line("solid", EGO_RED).with_points([Point::with_err(1.0, 2.0, 0.5), Point::new(2.0, 3.0)]));
        let mut dashed = Series::line("dashed", OTHERS_GREEN).dashed();
        dashed.points = vec![Point { x: 1.0, y: 1.0, err: 0.2, open: true }, Point::new(2.0, f64::NAN)];
        a.series.push(dashed);
        a.hlines.push(HLine { y: 0.25, label: "safety".into(), color: REFERENCE_GREY, dashed: true });
        a.marks.push(Mark { x: 1.5, y: 1.5, color: color(3), shape: MarkShape::Cross, size: 5 });
        a.marks.push(Mark { x: 1.5, y: 2.5, color: color(4), shape: MarkShape::Dot, size: 4 });
        let mut b = a.clone();
        b.x_scale = Scale::Log;
        b.y_scale = Scale::Log;
        b.legend = None;
        let path = dir.path().join("t.png");
        save_charts(&path, &[a, b], 2, (400, 300), Some("title")).expect("drawn");
        assert!(std::fs::metadata(&path).expect("written").len() > 1000);
    }
}
