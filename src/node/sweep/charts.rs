//! The sweeps' charts: error against wall time with each method's Pareto front, error
//! against a knob, clustering curves, and the stability maps.
//!
//! Owns: turning [`Point`]s into [`Chart`]s (plain data; `figures::chart` draws them)
//! and the error of a point against the reference.

use super::plan::Sweep;
use super::{Point, Q, q};
use crate::config::EngineKind;
use crate::figures::chart::{Chart, Corner, Mark, Series};
use crate::theory;

/// value − reference of `key` and its standard error (both errors combined);
/// `reference` None means the key's theory value `theory`.
pub fn bias(p: &Point, reference: Option<&Point>, key: Q, theory: f64) -> Option<(f64, f64)> {
    let (v, e) = p.get(key)?;
    let (r, re) = match reference {
        Some(r) => r.get(key)?,
        None => (theory, 0.0),
    };
    Some((v - r, e.hypot(re)))
}

/// |value − reference| of `key` and its standard error.
pub fn error(p: &Point, reference: Option<&Point>, key: Q, theory: f64) -> Option<(f64, f64)> {
    bias(p, reference, key, theory).map(|(b, e)| (b.abs(), e))
}

/// The two-sided 95 % normal quantile.
const Z95: f64 = 1.96;

pub(super) fn value(p: &Point, key: Q) -> Option<(f64, f64)> {
    p.get(key)
}

/// RMS over τ ≥ τ_cl,ref (the reference's clustering onset) of ln(n_M/n_H) against the reference's (the clustered part,
/// where the curves are above their homogeneous noise level).
pub fn curve_error(p: &Point, r: &Point) -> Option<f64> {
    let from = value(r, q::ONSET)?.0;
    let d: Vec<f64> = p
        .clustering
        .iter()
        .filter(|x| x.0 >= from)
        .filter_map(|x| {
            let y = r.clustering.iter().find(|z| (z.0 - x.0).abs() < 0.51)?.1;
            Some((x.1 / y).ln())
        })
        .filter(|d| d.is_finite())
        .collect();
    (!d.is_empty()).then(|| (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt())
}

pub(super) fn chart(
    title: &str,
    x: &str,
    y: &str,
    logs: (bool, bool),
    series: Vec<Series>,
) -> Chart {
    Chart {
        title: title.into(),
        x: x.into(),
        y: y.into(),
        log_x: logs.0,
        log_y: logs.1,
        x_range: None,
        series,
        legend: Corner::UpperRight,
    }
}

/// Colour of the k-th group: the palette without black and grey (kept for fronts).
fn group_color(k: usize) -> usize {
    [0, 1, 2, 3, 4, 6, 7, 9][k % 8]
}

fn groups(points: &[Point]) -> Vec<String> {
    let mut g: Vec<String> = Vec::new();
    for p in points {
        if !g.contains(&p.variant.group) {
            g.push(p.variant.group.clone());
        }
    }
    g
}

/// The non-dominated points (less wall time or less error than every other), by wall.
pub fn pareto(mut pts: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best = f64::INFINITY;
    pts.into_iter()
        .filter(|p| {
            let keep = p.1 < best;
            best = best.min(p.1);
            keep
        })
        .collect()
}

/// The bias of `metric` (value − reference) against wall time, log x: per group dots
/// with their 95 % interval, per engine the Pareto front of the interval's outer end
/// |bias| + 1.96 SE (the accuracy a point guarantees), and zero.
fn vs_wall(points: &[Point], bias: &dyn Fn(&Point) -> Option<(f64, f64)>, what: &str) -> Chart {
    let mut series = Vec::new();
    for (k, g) in groups(points).iter().enumerate() {
        if g == "reference" {
            continue;
        }
        let pts = points
            .iter()
            .filter(|p| &p.variant.group == g)
            .filter_map(|p| bias(p).map(|(b, se)| (p.wall, b, Z95 * se)))
            .collect();
        series.push(Series {
            label: g.clone(),
            points: pts,
            mark: Mark::ErrorDots,
            color: group_color(k),
        });
    }
    series.extend(fronts(points, bias));
    let walls = points.iter().map(|p| p.wall);
    let (w0, w1) = walls.fold((f64::INFINITY, 0.0f64), |(a, b), w| (a.min(w), b.max(w)));
    series.push(Series {
        label: "no bias".into(),
        points: vec![(w0, 0.0, 0.0), (w1, 0.0, 0.0)],
        mark: Mark::Dashed,
        color: 8,
    });
    chart(
        &format!("{what}: bias against wall time"),
        "wall time of the point on 2 cores (s)",
        &format!("bias of {what}, 95 % interval"),
        (true, false),
        series,
    )
}

/// Each engine's Pareto front of |bias| + 1.96 SE against wall time (MD solid black,
/// DSMC dashed grey).
fn fronts(points: &[Point], bias: &dyn Fn(&Point) -> Option<(f64, f64)>) -> Vec<Series> {
    EngineKind::ALL
        .into_iter()
        .map(|engine| {
            let pts = points
                .iter()
                .filter(|p| p.engine() == engine && p.variant.group != "reference")
                .filter_map(|p| bias(p).map(|(b, se)| (p.wall, b.abs() + Z95 * se)))
                .collect();
            let md = engine == EngineKind::Md;
            Series {
                label: format!(
                    "Pareto front, {} (|bias| + 1.96 SE)",
                    engine.as_str().to_uppercase()
                ),
                points: pareto(pts).into_iter().map(|(x, y)| (x, y, 0.0)).collect(),
                mark: if md { Mark::Line } else { Mark::Dashed },
                color: if md { 5 } else { 8 },
            }
        })
        .collect()
}

/// The charts of one sweep, with their file stems.
pub fn charts(sweep: Sweep, points: &[Point]) -> Vec<(String, Chart)> {
    match sweep {
        Sweep::Hcs => hcs(points),
        Sweep::Unstable => unstable(points),
        Sweep::Stability => super::maps::charts(points),
        Sweep::Density => super::density::charts(points),
        Sweep::Onset => super::onset_charts::charts(points),
    }
}

fn hcs(points: &[Point]) -> Vec<(String, Chart)> {
    let r = points.first();
    let z = |p: &Point| bias(p, r, q::ZETA, 0.0);
    let a = |p: &Point| bias(p, r, q::A2, 0.0);
    let rate = |p: &Point| bias(p, None, q::HCS_RATE, 1.0);
    let mut rate_chart = vs_wall(points, &rate, "HCS collision rate / Boltzmann");
    let walls: Vec<f64> = points.iter().map(|p| p.wall).collect();
    let (w0, w1) = walls
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &w| (a.min(w), b.max(w)));
    let gs = groups(points);
    for n in [0.0125, 0.05, 0.2] {
        let f = theory::g0_henderson(n) - 1.0;
        let k = gs.iter().position(|g| g == &format!("MD n = {n}"));
        rate_chart.series.push(Series {
            label: format!("Enskog floor g0 − 1, n = {n}"),
            points: vec![(w0, f, 0.0), (w1, f, 0.0)],
            mark: Mark::Dashed,
            color: k.map_or(8, group_color),
        });
    }
    let dt: Vec<&Point> = points
        .iter()
        .filter(|p| p.variant.group == "DSMC dt")
        .collect();
    let by_dt = |f: &dyn Fn(&Point) -> Option<(f64, f64)>| -> Vec<(f64, f64, f64)> {
        dt.iter()
            .filter_map(|p| Some((p.variant.x, f(p)?.0.abs(), 0.0)))
            .collect()
    };
    let dt_series = vec![
        Series {
            label: "|ζ − ζ_ref|".into(),
            points: by_dt(&z),
            mark: Mark::Dots,
            color: 0,
        },
        Series {
            label: "|a2 − a2_ref|".into(),
            points: by_dt(&a),
            mark: Mark::Dots,
            color: 1,
        },
        Series {
            label: "|rate − 1|".into(),
            points: by_dt(&rate),
            mark: Mark::Dots,
            color: 2,
        },
    ];
    vec![
        ("zeta_vs_wall".into(), vs_wall(points, &z, "ζ*")),
        ("a2_vs_wall".into(), vs_wall(points, &a, "a2")),
        ("rate_vs_wall".into(), rate_chart),
        (
            "dsmc_error_vs_dt".into(),
            chart(
                "DSMC, homogeneous model: error against the time step",
                "Δt (mean free times)",
                "|error|",
                (true, true),
                dt_series,
            ),
        ),
    ]
}

fn unstable(points: &[Point]) -> Vec<(String, Chart)> {
    let r = points.first();
    let ts = |p: &Point| bias(p, r, q::ONSET, 0.0);
    let sn = |p: &Point| bias(p, r, q::S_N_CORRECTED, 0.0);
    let cv = |p: &Point| curve_error(p, r?).map(|c| (c, 0.0));
    let by_n = |title: &str, y: &str, key: Q| {
        let x = "density n (MD); 800/N_sim (DSMC)";
        chart(title, x, y, (true, false), by_density(points, key))
    };
    vec![
        (
            "onset_vs_wall".into(),
            vs_wall(points, &ts, "clustering onset τ_cl (δ/n_H = 0.5)"),
        ),
        (
            "s_n_vs_wall".into(),
            vs_wall(points, &sn, "s_n (noise-corrected)"),
        ),
        (
            "curve_vs_wall".into(),
            vs_wall(points, &cv, "ln(n_M/n_H) for τ ≥ τ_cl,ref (RMS)"),
        ),
        (
            "md_onset_vs_density".into(),
            by_n(
                "Clustering onset: MD at its n (N = 800/n), DSMC at x = 800/N_sim",
                "τ_cl",
                q::ONSET,
            ),
        ),
        (
            "md_s_n_vs_density".into(),
            by_n(
                "s_n (noise-corrected): MD at its n (N = 800/n), DSMC at x = 800/N_sim",
                "s_n corrected",
                q::S_N_CORRECTED,
            ),
        ),
        (
            "clustering".into(),
            chart(
                "Clustering: n_M/n_H − 1, run-averaged",
                "τ",
                "n_M/n_H − 1",
                (false, true),
                clustering_curves(points),
            ),
        ),
    ]
}

/// `key` of the MD points at their density, and of the DSMC particle-count points (and
/// the reference) at the density of the MD box of L = 80 λ_H with as many disks, N =
/// (L/λ_H)²/(8n): DSMC's instability grows from its own particle noise (amplitude ~
/// N_sim^-1/2), so that is where its noise equals MD's.
fn by_density(points: &[Point], key: Q) -> Vec<Series> {
    let r = points.first();
    let noise_n =
        |p: &Point| p.variant.scene.box_mfp.powi(2) / 8.0 / p.variant.scene.dsmc.particles as f64;
    let md = points
        .iter()
        .filter(|p| p.engine() == EngineKind::Md)
        .filter_map(|p| value(p, key).map(|(v, e)| (p.variant.x, v, e)));
    let dsmc = points
        .iter()
        .filter(|p| p.variant.group == "DSMC particles" || r.is_some_and(|r| std::ptr::eq(*p, r)))
        .filter_map(|p| value(p, key).map(|(v, e)| (noise_n(p), v, e)));
    vec![
        Series {
            label: "MD, N = 800/n (L = 80 λ_H)".into(),
            points: md.collect(),
            mark: Mark::ErrorDots,
            color: 0,
        },
        Series {
            label: "DSMC (Boltzmann) at x = 800/N_sim: the same noise".into(),
            points: dsmc.collect(),
            mark: Mark::ErrorDots,
            color: 1,
        },
    ]
}

/// Every point's run-averaged n_M/n_H − 1 (the reference in black).
fn clustering_curves(points: &[Point]) -> Vec<Series> {
    points
        .iter()
        .enumerate()
        .map(|(k, p)| Series {
            label: format!("{}: {}", p.variant.group, p.variant.label),
            points: p.clustering.iter().map(|c| (c.0, c.1 - 1.0, 0.0)).collect(),
            mark: Mark::Line,
            color: if k == 0 { 5 } else { k % 5 },
        })
        .collect()
}
