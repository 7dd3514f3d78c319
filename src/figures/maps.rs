//! Field figures: strips of density and vorticity maps, and their animations.
//!
//! Owns: which snapshots a strip shows ([`panels`]), the colour scales (density
//! sequential from 0, vorticity diverging about 0 or, for the magnitudes of 3D views,
//! sequential from 0; shared by every panel of a figure),
//! the colour bar, the flow arrows on a coarser grid, and writing the PNG strips and the
//! GIF animations. The maps come from `analysis::maps`.

use crate::analysis::maps::FieldMap;
use anyhow::Context;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Default tau of the panels of a strip.
pub const TAUS: [f64; 7] = [0.0, 25.0, 50.0, 75.0, 100.0, 150.0, 200.0];
/// Most panels in a strip.
pub const MAX_PANELS: usize = crate::analysis::maps::STRIP_PANELS;
/// Side of one panel, pixels.
const PANEL: i32 = 200;
/// Flow arrows per side on the vorticity maps.
const ARROWS: usize = 10;

/// Which field a figure shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Field {
    /// n / n_H.
    Density,
    /// Vorticity of the momentum density, with flow arrows.
    Vorticity,
}

impl Field {
    /// File-name part.
    pub fn name(self) -> &'static str {
        match self {
            Self::Density => "density",
            Self::Vorticity => "vorticity",
        }
    }

    fn values(self, m: &FieldMap) -> Vec<f64> {
        match self {
            Self::Density => m.density(),
            Self::Vorticity => m.vorticity(),
        }
    }

    /// The colour bar's label; a vorticity range from 0 is a magnitude's.
    fn label(self, (lo, _): (f64, f64)) -> &'static str {
        match self {
            Self::Density => "n / n_H",
            Self::Vorticity if lo >= 0.0 => "|vorticity| (n_H v0 / lambda_H)",
            Self::Vorticity => "vorticity (n_H v0 / lambda_H)",
        }
    }

    /// The shared colour range of these maps: density from 0 to its 99.9th percentile,
    /// vorticity symmetric to the 99th percentile of |w| (values beyond saturate), or
    /// from 0 to it for the magnitudes of 3D views.
    fn range(self, maps: &[&FieldMap]) -> (f64, f64) {
        let all: Vec<f64> = maps.iter().flat_map(|m| self.values(m)).collect();
        let magnitude = maps.iter().any(|m| m.magnitude.is_some());
        match self {
            // To the 99.9th percentile: one packed cell must not wash out the clusters.
            Self::Density => (0.0, percentile(all, 0.999).max(1.0)),
            Self::Vorticity if magnitude => {
                let q = percentile(all, 0.99);
                (0.0, if q > 0.0 { q } else { 1.0 })
            }
            Self::Vorticity => {
                let q = percentile(all.iter().map(|w| w.abs()).collect(), 0.99);
                let q = if q > 0.0 { q } else { 1.0 };
                (-q, q)
            }
        }
    }

    fn colour(self, v: f64, (lo, hi): (f64, f64)) -> RGBColor {
        let t = ((v - lo) / (hi - lo)).clamp(0.0, 1.0);
        match self {
            Self::Density => ramp(&VIRIDIS, t),
            Self::Vorticity if lo >= 0.0 => ramp(&MAGNITUDE, t),
            Self::Vorticity => ramp(&DIVERGING, t),
        }
    }
}

/// The `q` quantile of `v` (0 if empty).
fn percentile(mut v: Vec<f64>, q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    let k = ((v.len() as f64 * q) as usize).min(v.len().saturating_sub(1));
    v.get(k).copied().unwrap_or(0.0)
}

/// Anchors of a viridis-like sequential map.
const VIRIDIS: [(u8, u8, u8); 5] = [
    (68, 1, 84),
    (59, 82, 139),
    (33, 145, 140),
    (94, 201, 98),
    (253, 231, 37),
];
/// Anchors of a white-to-dark-red sequential map (vorticity magnitudes).
const MAGNITUDE: [(u8, u8, u8); 4] = [(250, 250, 245), (252, 174, 96), (215, 48, 31), (103, 0, 13)];
/// Anchors of a blue-white-red diverging map.
const DIVERGING: [(u8, u8, u8); 3] = [(59, 76, 192), (242, 242, 242), (180, 4, 38)];

fn ramp(anchors: &[(u8, u8, u8)], t: f64) -> RGBColor {
    let x = t * (anchors.len() - 1) as f64;
    let k = (x.floor() as usize).min(anchors.len() - 2);
    let f = x - k as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + f * (f64::from(b) - f64::from(a))).round() as u8;
    let (a, b) = (anchors[k], anchors[k + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The snapshots a strip shows: every fine map (full dumps) if there are any, else the
/// map nearest each of [`TAUS`] within the run; at most [`MAX_PANELS`], evenly spaced.
pub fn panels<'a>(fine: &[&'a FieldMap], coarse: &[&'a FieldMap]) -> Vec<&'a FieldMap> {
    let mut picked: Vec<&FieldMap> = if fine.is_empty() {
        let last = coarse
            .iter()
            .map(|m| m.tau)
            .fold(f64::NEG_INFINITY, f64::max);
        let mut v: Vec<&FieldMap> = TAUS
            .iter()
            .filter(|&&t| t <= last + 1e-9)
            .filter_map(|&t| {
                coarse
                    .iter()
                    .copied()
                    .min_by(|a, b| (a.tau - t).abs().total_cmp(&(b.tau - t).abs()))
            })
            .collect();
        v.dedup_by(|a, b| a.tau == b.tau);
        v
    } else {
        fine.to_vec()
    };
    if picked.len() > MAX_PANELS {
        let n = picked.len();
        picked = (0..MAX_PANELS)
            .map(|k| picked[k * (n - 1) / (MAX_PANELS - 1)])
            .collect();
    }
    picked
}

/// Height of one row of panels with its title, pixels.
const ROW: i32 = PANEL + 56;

fn size(panels: usize, rows: usize) -> (u32, u32) {
    let w = panels.max(1) as i32 * (PANEL + 8) + 110;
    (w as u32, (rows.max(1) as i32 * ROW + 24) as u32)
}

/// One row of a strip figure: its title and its maps.
pub type StripRow<'a> = (String, Vec<&'a FieldMap>);

/// Writes one row of panels per entry of `rows` (shared scale, one colour bar per row)
/// to `path` (PNG).
pub fn strips(rows: &[StripRow], field: Field, path: &Path) -> anyhow::Result<()> {
    super::chart::register_font();
    let widest = rows.iter().map(|r| r.1.len()).max().unwrap_or(1);
    let root = BitMapBackend::new(path, size(widest, rows.len())).into_drawing_area();
    let all: Vec<&FieldMap> = rows.iter().flat_map(|r| r.1.iter().copied()).collect();
    let range = field.range(&all);
    let draw = || -> Drawn {
        root.fill(&WHITE)?;
        for (k, (title, maps)) in rows.iter().enumerate() {
            draw_row(&root, maps, field, range, title, k as i32 * ROW)?;
        }
        Ok(())
    };
    draw().with_context(|| format!("drawing {}", path.display()))?;
    root.present()
        .with_context(|| format!("writing {}", path.display()))
}

/// Writes an animated GIF of `maps` (one frame each, shared scale) to `path`.
pub fn animation(maps: &[&FieldMap], field: Field, title: &str, path: &Path) -> anyhow::Result<()> {
    super::chart::register_font();
    let root = BitMapBackend::gif(path, size(1, 1), 120)
        .with_context(|| format!("creating {}", path.display()))?
        .into_drawing_area();
    let range = field.range(maps);
    for m in maps {
        let frame = || -> Drawn {
            root.fill(&WHITE)?;
            draw_row(&root, &[m], field, range, title, 0)
        };
        frame().with_context(|| format!("drawing {}", path.display()))?;
        root.present()
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

/// One map as a PNG in memory (one panel, its colour bar), for the live channels.
pub fn png(map: &FieldMap, field: Field, title: &str) -> anyhow::Result<Vec<u8>> {
    super::chart::register_font();
    let (w, h) = size(1, 1);
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        let range = field.range(&[map]);
        let frame = || -> Drawn {
            root.fill(&WHITE)?;
            draw_row(&root, &[map], field, range, title, 0)
        };
        frame().context("drawing a map")?;
        root.present().context("drawing a map")?;
    }
    let img = image::RgbImage::from_raw(w, h, rgb).context("map buffer size")?;
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png)
        .context("encoding a map as PNG")?;
    Ok(out.into_inner())
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
type Drawn =
    Result<(), DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>>;

fn draw_row(
    root: &Area,
    maps: &[&FieldMap],
    field: Field,
    range: (f64, f64),
    title: &str,
    top: i32,
) -> Drawn {
    root.draw(&Text::new(
        title.to_string(),
        (8, top + 6),
        ("sans-serif", 15).into_font(),
    ))?;
    for (k, m) in maps.iter().enumerate() {
        let x0 = 8 + k as i32 * (PANEL + 8);
        panel(root, m, field, range, (x0, top + 40))?;
        let label = format!("tau = {:.0}", m.tau);
        root.draw(&Text::new(
            label,
            (x0, top + 24),
            ("sans-serif", 13).into_font(),
        ))?;
    }
    let bar_x = 8 + maps.len().max(1) as i32 * (PANEL + 8) + 4;
    colour_bar(root, field, range, (bar_x, top + 40))
}

fn panel(
    root: &Area,
    m: &FieldMap,
    field: Field,
    range: (f64, f64),
    (x0, y0): (i32, i32),
) -> Drawn {
    let s = m.side as i32;
    let px = |k: i32| k * PANEL / s;
    for (c, v) in field.values(m).into_iter().enumerate() {
        let (cx, cy) = (c as i32 % s, c as i32 / s);
        // y grows upwards in the box, downwards on screen.
        let (a, b) = (
            (x0 + px(cx), y0 + PANEL - px(cy + 1)),
            (x0 + px(cx + 1), y0 + PANEL - px(cy)),
        );
        root.draw(&Rectangle::new([a, b], field.colour(v, range).filled()))?;
    }
    if field == Field::Vorticity {
        arrows(root, m, (x0, y0))?;
    }
    Ok(())
}

/// Flow arrows: the momentum density averaged over blocks of an `ARROWS` x `ARROWS` grid,
/// the longest drawn 0.9 of a block long.
fn arrows(root: &Area, m: &FieldMap, (x0, y0): (i32, i32)) -> Drawn {
    let (s, j) = (m.side, m.momentum());
    let b = ARROWS.min(s);
    let mut mean = vec![glam::DVec2::ZERO; b * b];
    for (c, v) in j.iter().enumerate() {
        let (x, y) = ((c % s) * b / s, (c / s) * b / s);
        mean[y * b + x] += *v;
    }
    let longest = mean.iter().map(|v| v.length()).fold(0.0, f64::max);
    if longest <= 0.0 {
        return Ok(());
    }
    let cell = f64::from(PANEL) / b as f64;
    for (k, v) in mean.iter().enumerate() {
        let centre = ((k % b) as f64 + 0.5, (k / b) as f64 + 0.5);
        let d = *v / longest * 0.9 * cell;
        let from = (
            x0 + (centre.0 * cell - d.x / 2.0) as i32,
            y0 + PANEL - (centre.1 * cell - d.y / 2.0) as i32,
        );
        let to = (
            x0 + (centre.0 * cell + d.x / 2.0) as i32,
            y0 + PANEL - (centre.1 * cell + d.y / 2.0) as i32,
        );
        root.draw(&PathElement::new(vec![from, to], BLACK.stroke_width(1)))?;
        root.draw(&Circle::new(to, 1, BLACK.filled()))?;
    }
    Ok(())
}

fn colour_bar(root: &Area, field: Field, (lo, hi): (f64, f64), (x0, y0): (i32, i32)) -> Drawn {
    for k in 0..PANEL {
        let v = lo + (hi - lo) * f64::from(PANEL - k) / f64::from(PANEL);
        let c = field.colour(v, (lo, hi));
        root.draw(&Rectangle::new(
            [(x0, y0 + k), (x0 + 14, y0 + k + 1)],
            c.filled(),
        ))?;
    }
    let font = ("sans-serif", 12).into_font();
    for (v, y) in [
        (hi, y0),
        ((lo + hi) / 2.0, y0 + PANEL / 2),
        (lo, y0 + PANEL - 10),
    ] {
        root.draw(&Text::new(format!("{v:.2}"), (x0 + 18, y), font.clone()))?;
    }
    root.draw(&Text::new(
        field.label((lo, hi)).to_string(),
        (x0 - 100, y0 + PANEL + 10),
        font,
    ))
}
