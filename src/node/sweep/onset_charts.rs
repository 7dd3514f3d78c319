//! The onset sweep's charts: the shear growth rate against the box size with the theory
//! curves and both critical lengths, per dimension, and the clustering onset τ_cl against
//! the box size.
//!
//! Owns: turning the onset [`Series`] into [`Chart`]s (`onset_growth_2d`,
//! `onset_growth_3d`, `onset_tau_cl`); the numbers come from [`super::onset`].

use super::Point;
use super::onset::{Series, s_theory, series};
use crate::config::{Dimension, EngineKind};
use crate::figures::chart::{Chart, Corner, Mark, Series as Curve};

/// The onset sweep's charts, with their file stems.
pub fn charts(points: &[Point]) -> Vec<(String, Chart)> {
    let all = series(points);
    let mut out = Vec::new();
    for dim in [Dimension::Two, Dimension::Three] {
        let of: Vec<&Series> = all.iter().filter(|x| x.dim == dim).collect();
        if !of.is_empty() {
            out.push((format!("onset_growth_{}d", dim.d()), growth_chart(dim, &of)));
        }
    }
    if !all.is_empty() {
        out.push(("onset_tau_cl".into(), tau_cl_chart(points, &all)));
    }
    out
}

/// MD in blue, DSMC in orange; 3D keeps the same colours (one chart per dimension).
fn color(engine: EngineKind) -> usize {
    match engine {
        EngineKind::Md => 0,
        EngineKind::Dsmc => 1,
    }
}

fn theory_name(x: &Series) -> String {
    match x.engine {
        EngineKind::Md => format!("Enskog, n = {}", x.n),
        EngineKind::Dsmc => "dilute (Boltzmann)".into(),
    }
}

fn vertical(label: String, x: f64, (y0, y1): (f64, f64), mark: Mark, color: usize) -> Curve {
    Curve {
        label,
        points: vec![(x, y0, 0.0), (x, y1, 0.0)],
        mark,
        color,
    }
}

/// The y range the vertical lines span: the measured points and the theory curves.
fn y_range(of: &[&Series], x1: f64) -> (f64, f64) {
    let mut ys = vec![0.0];
    for x in of {
        let x0 = x.boxes.first().map_or(x1, |b| b.x);
        ys.push(s_theory(x.engine, x.dim, x.n, x0));
        ys.push(s_theory(x.engine, x.dim, x.n, x1));
        ys.extend(x.boxes.iter().filter_map(|b| b.s.map(|s| s.0 + s.1)));
    }
    let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // Room above the data for the legend.
    (lo, hi + 0.9 * (hi - lo))
}

fn growth_chart(dim: Dimension, of: &[&Series]) -> Chart {
    let x1 = of
        .iter()
        .flat_map(|x| x.boxes.iter().map(|b| b.x))
        .fold(0.0, f64::max)
        * 1.05;
    let x0 = of
        .iter()
        .flat_map(|x| x.boxes.iter().map(|b| b.x))
        .fold(f64::INFINITY, f64::min)
        * 0.95;
    let ys = y_range(of, x1);
    let mut curves: Vec<Curve> = of.iter().flat_map(|x| curves_of(x, (x0, x1), ys)).collect();
    let none: Vec<(f64, f64, f64)> = of
        .iter()
        .flat_map(|x| x.boxes.iter().filter(|b| b.s.is_none()))
        .map(|b| (b.x, 0.0, 0.0))
        .collect();
    if !none.is_empty() {
        curves.push(Curve {
            label: "no sustained growth (at s = 0)".into(),
            points: none,
            mark: Mark::Crosses,
            color: 5,
        });
    }
    curves.push(Curve {
        label: String::new(),
        points: vec![(x0, 0.0, 0.0), (x1, 0.0, 0.0)],
        mark: Mark::Dashed,
        color: 8,
    });
    Chart {
        title: format!(
            "Shear mode growth rate against the box, {} (α = 0.9)",
            if dim == Dimension::Two {
                "disks"
            } else {
                "spheres"
            }
        ),
        x: "box side L/λ_H".into(),
        y: "growth rate s per unit τ (velocity over thermal speed)".into(),
        log_x: false,
        log_y: false,
        x_range: Some((x0, x1)),
        series: curves,
        legend: Corner::UpperLeft,
    }
}

/// One series' measured points, theory curve and critical lengths.
fn curves_of(x: &Series, (x0, x1): (f64, f64), ys: (f64, f64)) -> Vec<Curve> {
    let mut curves = Vec::new();
    let c = color(x.engine);
    curves.push(Curve {
        label: format!("{} measured s (mean ± SE over runs)", x.group),
        points: x
            .boxes
            .iter()
            .filter_map(|b| b.s.map(|s| (b.x, s.0, s.1)))
            .collect(),
        mark: Mark::ErrorDots,
        color: c,
    });
    curves.push(Curve {
        label: format!("s⊥ theory, {}", theory_name(x)),
        points: (0..=60)
            .map(|i| {
                let l = x0 + (x1 - x0) * f64::from(i) / 60.0;
                (l, s_theory(x.engine, x.dim, x.n, l), 0.0)
            })
            .collect(),
        mark: Mark::Line,
        color: c,
    });
    let lc = x.lc_theory();
    curves.push(vertical(
        format!("L_c theory {lc:.1}"),
        lc,
        ys,
        Mark::Dashed,
        c,
    ));
    if let Ok(l) = &x.lc {
        let label = format!("{} L_c measured {:.1} ± {:.1}", x.group, l.value, l.err);
        curves.push(vertical(label, l.value, ys, Mark::Line, c));
    }
    curves
}

fn tau_cl_chart(points: &[Point], all: &[Series]) -> Chart {
    let tau_max = points
        .iter()
        .map(|p| p.variant.scene.tau_max)
        .fold(0.0, f64::max);
    let mut curves = Vec::new();
    for (k, x) in all.iter().enumerate() {
        let c = [0, 1, 2, 3][k % 4];
        if x.boxes.iter().all(|b| !b.contrast) {
            continue;
        }
        curves.push(Curve {
            label: format!("{} τ_cl (mean ± SE over the runs that clustered)", x.group),
            points: x
                .boxes
                .iter()
                .filter_map(|b| b.tau_cl.map(|t| (b.x, t.0, t.1)))
                .collect(),
            mark: Mark::ErrorDots,
            color: c,
        });
        let never: Vec<(f64, f64, f64)> = x
            .boxes
            .iter()
            .filter(|b| b.contrast && b.clustered() == 0)
            .map(|b| (b.x, tau_max, 0.0))
            .collect();
        if !never.is_empty() {
            curves.push(Curve {
                label: format!("{}: no run clustered by τ = {tau_max}", x.group),
                points: never,
                mark: Mark::Crosses,
                color: c,
            });
        }
    }
    // Room above tau_max for the legend, and tau = 0 in range.
    for y in [0.0, 1.6 * tau_max] {
        curves.push(Curve {
            label: String::new(),
            points: vec![(x_of(all), y, 0.0)],
            mark: Mark::Line,
            color: 8,
        });
    }
    Chart {
        title: "Clustering onset τ_cl (density contrast above noise reaches 0.5) against the box"
            .into(),
        x: "box side L/λ_H".into(),
        y: "τ_cl".into(),
        log_x: false,
        log_y: false,
        x_range: None,
        series: curves,
        legend: Corner::UpperLeft,
    }
}

/// The smallest box of all series (where the invisible range points sit).
fn x_of(all: &[Series]) -> f64 {
    all.iter()
        .flat_map(|x| x.boxes.iter().map(|b| b.x))
        .fold(f64::INFINITY, f64::min)
}
