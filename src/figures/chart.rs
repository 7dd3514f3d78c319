//! One line chart, drawn the same way to SVG and to PNG.
//!
//! Owns: the plotters calls. A [`Chart`] is plain data (series of points, axis labels,
//! linear or log y); [`render`] writes `<stem>.svg` and `<stem>.png`. Text uses the
//! bundled DejaVu Sans (registered once), so PNGs need no system fonts.

use anyhow::anyhow;
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;
use std::path::Path;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// A solid line.
    Line,
    /// A solid line in a band of +-1 standard error (run averages).
    Band,
    /// A dashed line (theory and reference values).
    Dashed,
    /// Dots joined by a thin dotted line.
    Dots,
    /// Dots with vertical error bars.
    ErrorDots,
    /// Filled dots, not joined.
    Points,
    /// Crosses, not joined (failed runs on maps).
    Crosses,
}

/// One curve: points (x, y, y standard error).
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text; empty: not in the legend (a one-point line of this kind is
    /// invisible and only widens the axes, e.g. to leave room for the legend).
    pub label: String,
    /// The points; non-finite ones (and, on a log axis, non-positive ones) are skipped.
    pub points: Vec<(f64, f64, f64)>,
    /// How it is drawn.
    pub mark: Mark,
    /// Index into the palette of 10 (one colour per scene and engine; 5 is black, 8
    /// grey).
    pub color: usize,
}

/// A chart: what to draw, not how.
#[derive(Debug, Clone)]
pub struct Chart {
    /// Title above the plot.
    pub title: String,
    /// X axis label.
    pub x: String,
    /// Y axis label.
    pub y: String,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// X range (None: from the data).
    pub x_range: Option<(f64, f64)>,
    /// The curves.
    pub series: Vec<Series>,
    /// Where the legend goes: the corner the curves leave free.
    pub legend: Corner,
}

/// A corner of the plot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Corner {
    /// Upper left.
    UpperLeft,
    /// Upper right.
    UpperRight,
    /// Lower left.
    LowerLeft,
}

const SIZE: (u32, u32) = (900, 600);
const FONT: &[u8] = include_bytes!("font/DejaVuSans.ttf");

fn palette(k: usize) -> RGBColor {
    const C: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(255, 127, 14),
        RGBColor(0, 0, 0),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(23, 190, 207),
    ];
    C[k % C.len()]
}

/// Registers the bundled font under "sans-serif" (once).
pub fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The bundled font is a valid TrueType file; a failure here is a build defect.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Writes `<stem>.svg` and `<stem>.png`. A chart with no drawable point is skipped
/// (returns false).
pub fn render(c: &Chart, stem: &Path) -> anyhow::Result<bool> {
    register_font();
    let Some((x0, x1, y0, y1)) = bounds(c) else {
        return Ok(false);
    };
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    let err = |p: &Path, e: String| anyhow!("drawing {}: {e}", p.display());
    {
        let root = SVGBackend::new(&svg, SIZE).into_drawing_area();
        draw_any(&root, c, (x0, x1, y0, y1)).map_err(|e| err(&svg, e))?;
        root.present().map_err(|e| err(&svg, e.to_string()))?;
    }
    let root = BitMapBackend::new(&png, SIZE).into_drawing_area();
    draw_any(&root, c, (x0, x1, y0, y1)).map_err(|e| err(&png, e))?;
    root.present().map_err(|e| err(&png, e.to_string()))?;
    Ok(true)
}

fn keep(c: &Chart, p: &(f64, f64, f64)) -> bool {
    let in_x = c.x_range.is_none_or(|(a, b)| p.0 >= a && p.0 <= b);
    let positive = (!c.log_y || p.1 > 0.0) && (!c.log_x || p.0 > 0.0);
    p.0.is_finite() && p.1.is_finite() && in_x && positive
}

/// x and y ranges of the drawable points, padded.
fn bounds(c: &Chart) -> Option<(f64, f64, f64, f64)> {
    let pts: Vec<&(f64, f64, f64)> = c
        .series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| keep(c, p))
        .collect();
    if pts.is_empty() {
        return None;
    }
    let fold = |f: fn(&(f64, f64, f64)) -> f64| {
        pts.iter()
            .map(|p| f(p))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            })
    };
    let (mut x0, mut x1) = c.x_range.unwrap_or_else(|| fold(|p| p.0));
    let (mut y0, mut y1) = fold(|p| p.1);
    let markers = c
        .series
        .iter()
        .any(|s| matches!(s.mark, Mark::Points | Mark::Crosses));
    if c.log_x {
        (x0, x1) = (x0 / 1.3, x1 * 1.3);
        if x1 / x0 < 10.0 {
            let mid = (x0 * x1).sqrt();
            (x0, x1) = (mid / 3.2, mid * 3.2);
        }
    } else if x1 <= x0 {
        (x0, x1) = (x0 - 1.0, x1 + 1.0);
    } else if markers {
        let pad = 0.04 * (x1 - x0);
        (x0, x1) = (x0 - pad, x1 + pad);
    }
    if c.log_y {
        (y0, y1) = (y0 / 1.5, y1 * 1.5);
        if y1 / y0 < 10.0 {
            let mid = (y0 * y1).sqrt();
            (y0, y1) = (mid / 3.2, mid * 3.2);
        }
    } else {
        let pad = if y1 > y0 {
            0.06 * (y1 - y0)
        } else {
            0.05 * y0.abs().max(1e-3)
        };
        (y0, y1) = (y0 - pad, y1 + pad);
    }
    Some((x0, x1, y0, y1))
}

fn draw_any<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: &Chart,
    (x0, x1, y0, y1): (f64, f64, f64, f64),
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    match (c.log_x, c.log_y) {
        (false, false) => draw(root, c, x0..x1, y0..y1),
        (false, true) => draw(root, c, x0..x1, (y0..y1).log_scale()),
        (true, false) => draw(root, c, (x0..x1).log_scale(), y0..y1),
        (true, true) => draw(root, c, (x0..x1).log_scale(), (y0..y1).log_scale()),
    }
    .map_err(|e| e.to_string())
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn draw<DB, X, Y>(root: &DrawingArea<DB, Shift>, c: &Chart, xr: X, yr: Y) -> DrawResult<DB>
where
    DB: DrawingBackend,
    X: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(root)
        .caption(&c.title, ("sans-serif", 24))
        .margin(14)
        .margin_right(34)
        .x_label_area_size(48)
        .y_label_area_size(78)
        .build_cartesian_2d(xr, yr)?;
    let (log_x, log_y) = (c.log_x, c.log_y);
    let y_tick = move |v: &f64| {
        if log_y { log_tick(*v) } else { tick(*v) }
    };
    let x_tick = move |v: &f64| {
        if log_x { log_tick(*v) } else { tick(*v) }
    };
    chart
        .configure_mesh()
        .x_label_formatter(&x_tick)
        .y_label_formatter(&y_tick)
        .x_desc(&c.x)
        .y_desc(&c.y)
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 19))
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    for s in &c.series {
        let pts: Vec<(f64, f64, f64)> = s.points.iter().copied().filter(|p| keep(c, p)).collect();
        let drawn = draw_series(&mut chart, s, &pts, log_y)?;
        if !s.label.is_empty() {
            label(drawn, s);
        }
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(match c.legend {
            Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
            Corner::UpperRight => SeriesLabelPosition::UpperRight,
            Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
        })
        .draw()?;
    Ok(())
}

type Ctx<'a, DB, X, Y> = ChartContext<'a, DB, Cartesian2d<X, Y>>;
type Anno<'a, DB> = plotters::chart::SeriesAnno<'a, DB>;

/// The lower end of an error bar or band: on a log axis cut at a tenth of the value.
fn low(p: &(f64, f64, f64), log_y: bool) -> f64 {
    if log_y {
        (p.1 - p.2).max(p.1 / 10.0)
    } else {
        p.1 - p.2
    }
}

/// Draws one series as its mark says.
fn draw_series<'a, 'b, DB, X, Y>(
    chart: &'b mut Ctx<'a, DB, X, Y>,
    s: &Series,
    pts: &[(f64, f64, f64)],
    log_y: bool,
) -> Result<&'b mut Anno<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend + 'a,
    X: plotters::coord::ranged1d::Ranged<ValueType = f64>,
    Y: plotters::coord::ranged1d::Ranged<ValueType = f64>,
{
    let color = palette(s.color);
    let xy = pts.iter().map(|p| (p.0, p.1));
    Ok(match s.mark {
        Mark::Line => chart.draw_series(LineSeries::new(xy, color.stroke_width(2)))?,
        Mark::Band => {
            let mut ring: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, p.1 + p.2)).collect();
            ring.extend(pts.iter().rev().map(|p| (p.0, low(p, log_y))));
            chart.draw_series(std::iter::once(Polygon::new(ring, color.mix(0.2).filled())))?;
            chart.draw_series(LineSeries::new(xy, color.stroke_width(2)))?
        }
        Mark::Dashed => {
            chart.draw_series(DashedLineSeries::new(xy, 8, 5, color.stroke_width(2)))?
        }
        Mark::Dots => {
            chart.draw_series(LineSeries::new(xy, color.mix(0.35)))?;
            chart.draw_series(
                pts.iter()
                    .map(|p| Circle::new((p.0, p.1), 3, color.filled())),
            )?
        }
        Mark::ErrorDots => chart.draw_series(pts.iter().map(|p| {
            ErrorBar::new_vertical(p.0, low(p, log_y), p.1, p.1 + p.2, color.filled(), 6)
        }))?,
        Mark::Points => chart.draw_series(
            pts.iter()
                .map(|p| Circle::new((p.0, p.1), 5, color.filled())),
        )?,
        Mark::Crosses => chart.draw_series(
            pts.iter()
                .map(|p| Cross::new((p.0, p.1), 6, color.stroke_width(2))),
        )?,
    })
}

/// The legend entry of a drawn series.
fn label<'a, DB: DrawingBackend + 'a>(drawn: &mut Anno<'a, DB>, s: &Series) {
    let (color, mark) = (palette(s.color), s.mark);
    drawn
        .label(s.label.clone())
        .legend(move |(x, y)| -> DynElement<'static, DB, (i32, i32)> {
            match mark {
                Mark::Points => Circle::new((x + 11, y), 5, color.filled()).into_dyn(),
                Mark::Crosses => Cross::new((x + 11, y), 6, color.stroke_width(2)).into_dyn(),
                _ => PathElement::new(vec![(x, y), (x + 22, y)], color.stroke_width(2)).into_dyn(),
            }
        });
}

/// A log-axis label at 1, 2 and 5 times a power of ten (the ticks between are left
/// unlabelled): plain for 0.01 to 1e4, else scientific.
fn log_tick(v: f64) -> String {
    let mantissa = v.abs() / 10f64.powf(v.abs().log10().floor());
    if ![1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 1e-6) {
        String::new()
    } else if (0.01..1e4).contains(&v.abs()) {
        tick(v)
    } else {
        format!("{v:.0e}")
    }
}

/// An axis label: few digits, no trailing zeros.
fn tick(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}
