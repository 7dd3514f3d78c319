//! The sweeps' charts: error against wall time with each method's Pareto front, error
//! against a knob, clustering curves, and the stability maps.
//!
//! Owns: turning [`Point`]s into [`Chart`]s (plain data; `figures::chart` draws them)
//! and the error of a point against the reference.

use super::plan::Sweep;
use super::{Point, Q, q};
use crate::engine::dsmc::Warning;
use crate::figures::chart::{Chart, Corner, Mark, Series};
use crate::theory;

/// |value − reference| of `key` and its standard error (both errors combined);
/// `reference` None means the key's theory value `theory`.
pub fn error(p: &Point, reference: Option<&Point>, key: Q, theory: f64) -> Option<(f64, f64)> {
    let (v, e) = p.get(key)?;
    let (r, re) = match reference {
        Some(r) => r.get(key)?,
        None => (theory, 0.0),
    };
    Some(((v - r).abs(), e.hypot(re)))
}

fn value(p: &Point, key: Q) -> Option<(f64, f64)> {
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

fn chart(title: &str, x: &str, y: &str, logs: (bool, bool), series: Vec<Series>) -> Chart {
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

/// Error of `metric` against wall time: one dot series per group and a Pareto front
/// per engine.
fn vs_wall(points: &[Point], err: &dyn Fn(&Point) -> Option<(f64, f64)>, what: &str) -> Chart {
    let mut series = Vec::new();
    for (k, g) in groups(points).iter().enumerate() {
        if g == "reference" {
            continue;
        }
        let pts = points
            .iter()
            .filter(|p| &p.variant.group == g)
            .filter_map(|p| {
                let (e, se) = err(p)?;
                Some((p.wall, e, se))
            })
            .collect();
        series.push(Series {
            label: g.clone(),
            points: pts,
            mark: Mark::ErrorDots,
            color: group_color(k),
        });
    }
    for (k, engine) in ["md", "dsmc"].into_iter().enumerate() {
        let pts = points
            .iter()
            .filter(|p| p.engine() == engine && p.variant.group != "reference")
            .filter_map(|p| Some((p.wall, err(p)?.0)))
            .collect();
        let front = pareto(pts).into_iter().map(|(x, y)| (x, y, 0.0)).collect();
        let label = format!("Pareto front, {}", engine.to_uppercase());
        series.push(Series {
            label,
            points: front,
            mark: Mark::Line,
            color: [5, 8][k],
        });
    }
    let title = format!("{what}: error against wall time");
    chart(
        &title,
        "wall time of the point on 2 cores (s)",
        &format!("|error of {what}|"),
        (true, true),
        series,
    )
}

/// The charts of one sweep, with their file stems.
pub fn charts(sweep: Sweep, points: &[Point]) -> Vec<(String, Chart)> {
    match sweep {
        Sweep::Hcs => hcs(points),
        Sweep::Unstable => unstable(points),
        Sweep::Stability => stability(points),
        Sweep::Density => super::density::charts(points),
    }
}

fn hcs(points: &[Point]) -> Vec<(String, Chart)> {
    let r = points.first();
    let z = |p: &Point| error(p, r, q::ZETA, 0.0);
    let a = |p: &Point| error(p, r, q::A2, 0.0);
    let rate = |p: &Point| error(p, None, q::HCS_RATE, 1.0);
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
            .filter_map(|p| Some((p.variant.x, f(p)?.0, 0.0)))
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
    let ts = |p: &Point| error(p, r, q::ONSET, 0.0);
    let sn = |p: &Point| error(p, r, q::S_N_CORRECTED, 0.0);
    let cv = |p: &Point| curve_error(p, r?).map(|c| (c, 0.0));
    let md: Vec<&Point> = points.iter().filter(|p| p.engine() == "md").collect();
    // DSMC's instability grows from its own particle noise (amplitude ~ N_sim^-1/2),
    // so a DSMC point is drawn at the density of the MD box of L = 80 λ_H with as
    // many disks, N = (L/λ_H)²/(8n): the same noise level.
    let noise_n =
        |p: &Point| p.variant.scene.box_mfp.powi(2) / 8.0 / p.variant.scene.dsmc.particles as f64;
    let by_n = |key: Q| -> Vec<Series> {
        let pts = md.iter().filter_map(|p| {
            let (v, e) = value(p, key)?;
            Some((p.variant.x, v, e))
        });
        let mut s = vec![Series {
            label: "MD, N = 800/n (L = 80 λ_H)".into(),
            points: pts.collect(),
            mark: Mark::ErrorDots,
            color: 0,
        }];
        let dsmc: Vec<(f64, f64, f64)> = points
            .iter()
            .filter(|p| {
                p.variant.group == "DSMC particles" || r.is_some_and(|r| std::ptr::eq(*p, r))
            })
            .filter_map(|p| {
                let (v, e) = value(p, key)?;
                Some((noise_n(p), v, e))
            })
            .collect();
        s.push(Series {
            label: "DSMC (Boltzmann) at x = 800/N_sim: the same noise".into(),
            points: dsmc,
            mark: Mark::ErrorDots,
            color: 1,
        });
        s
    };
    let curves = points
        .iter()
        .enumerate()
        .map(|(k, p)| Series {
            label: format!("{}: {}", p.variant.group, p.variant.label),
            points: p.clustering.iter().map(|c| (c.0, c.1 - 1.0, 0.0)).collect(),
            mark: Mark::Line,
            color: if k == 0 { 5 } else { k % 5 },
        })
        .collect();
    vec![
        (
            "onset_vs_wall".into(),
            vs_wall(points, &ts, "clustering onset τ_cl (δ/n_H = 0.5)"),
        ),
        ("s_n_vs_wall".into(), vs_wall(points, &sn, "s_n_corrected")),
        (
            "curve_vs_wall".into(),
            vs_wall(points, &cv, "ln(n_M/n_H) for τ ≥ τ_cl,ref (RMS)"),
        ),
        (
            "md_onset_vs_density".into(),
            chart(
                "Clustering onset: MD at its n (N = 800/n), DSMC at x = 800/N_sim",
                "density n (MD); 800/N_sim (DSMC)",
                "τ_cl",
                (true, false),
                by_n(q::ONSET),
            ),
        ),
        (
            "md_s_n_vs_density".into(),
            chart(
                "s_n (noise-corrected): MD at its n (N = 800/n), DSMC at x = 800/N_sim",
                "density n (MD); 800/N_sim (DSMC)",
                "s_n corrected",
                (true, false),
                by_n(q::S_N_CORRECTED),
            ),
        ),
        (
            "clustering".into(),
            chart(
                "Clustering: n_M/n_H − 1, run-averaged",
                "τ",
                "n_M/n_H − 1",
                (false, true),
                curves,
            ),
        ),
    ]
}

fn stability(points: &[Point]) -> Vec<(String, Chart)> {
    let mut map = Vec::new();
    let md = |tc: bool| {
        points
            .iter()
            .filter(move |p| p.engine() == "md" && p.variant.scene.md.tc.is_some() == tc)
    };
    for (tc, shift) in [(false, 0.0), (true, 0.012)] {
        for (ok, mark) in [(true, Mark::Points), (false, Mark::Crosses)] {
            let pts = md(tc)
                .filter(|p| p.runs.iter().all(|r| r.outcome == "completed") == ok)
                .map(|p| (p.variant.x + shift, p.variant.y, 0.0))
                .collect();
            let label = format!(
                "{} ({})",
                if ok { "completed" } else { "collapsed" },
                if tc { "TC t_c = 1e-3" } else { "no TC" }
            );
            map.push(Series {
                label,
                points: pts,
                mark,
                color: usize::from(tc),
            });
        }
    }
    // Room above the grid for the legend.
    let room = |x: f64, y: f64| Series {
        label: String::new(),
        points: vec![(x, y, 0.0)],
        mark: Mark::Line,
        color: 0,
    };
    map.push(room(0.6, 2.5));
    let mut reached = Vec::new();
    for (k, n) in [0.05, 0.2, 0.5].into_iter().enumerate() {
        let pts = md(false)
            .filter(|p| p.variant.y == n)
            .map(|p| {
                (
                    p.variant.x,
                    p.runs.iter().map(|r| r.tau).fold(f64::INFINITY, f64::min),
                    0.0,
                )
            })
            .collect();
        reached.push(Series {
            label: format!("no TC, n = {n}"),
            points: pts,
            mark: Mark::Dots,
            color: k,
        });
    }
    let ds: Vec<&Point> = points.iter().filter(|p| p.engine() == "dsmc").collect();
    let mut dmap = Vec::new();
    // Which guards fired in any run of the point (at any tau).
    let fired = |p: &Point, dt: bool| {
        p.runs.iter().any(|r| {
            r.warnings.iter().any(|w| match w {
                Warning::TimeStep { .. } => dt,
                Warning::CellSize { .. } => !dt,
                Warning::FewParticles { .. } => false,
            })
        })
    };
    let classes = [
        ("no warning", Mark::Points, 2, (false, false)),
        ("cell size", Mark::Crosses, 0, (false, true)),
        ("time step", Mark::Crosses, 4, (true, false)),
        ("time step and cell size", Mark::Crosses, 1, (true, true)),
    ];
    for (label, mark, color, class) in classes {
        let pts = ds
            .iter()
            .filter(|p| (fired(p, true), fired(p, false)) == class)
            .map(|p| (p.variant.x, p.variant.y, 0.0))
            .collect();
        dmap.push(Series {
            label: label.into(),
            points: pts,
            mark,
            color,
        });
    }
    dmap.push(room(0.3, 16.0));
    let mut cells: Vec<f64> = ds.iter().map(|p| p.variant.y).collect();
    cells.dedup();
    let per_cell = |key: Q| -> Vec<Series> {
        cells
            .iter()
            .enumerate()
            .map(|(k, &c)| Series {
                label: format!("cells {c} λ_H"),
                points: ds
                    .iter()
                    .filter(|p| p.variant.y == c)
                    .filter_map(|p| {
                        let (v, e) = value(p, key)?;
                        Some((p.variant.x, v, e))
                    })
                    .collect(),
                mark: Mark::ErrorDots,
                color: k,
            })
            .collect()
    };
    vec![
        (
            "md_map".into(),
            chart(
                "MD: inelastic collapse over α and density (N = 2000)",
                "restitution α",
                "density n (σ⁻²)",
                (false, true),
                map,
            ),
        ),
        (
            "md_tau_reached".into(),
            chart(
                "MD without TC: τ reached (τ_max = end of run)",
                "restitution α",
                "τ reached",
                (false, false),
                reached,
            ),
        ),
        (
            "dsmc_map".into(),
            chart(
                "DSMC on the paper box: guard warnings over Δt and cell size",
                "Δt (mean free times)",
                "cell side (λ_H)",
                (true, true),
                dmap,
            ),
        ),
        (
            "dsmc_onset".into(),
            chart(
                "DSMC on the paper box: clustering onset τ_cl over Δt and cell size",
                "Δt (mean free times)",
                "τ_cl (δ/n_H = 0.5)",
                (true, false),
                per_cell(q::ONSET),
            ),
        ),
        (
            "dsmc_s_n".into(),
            chart(
                "DSMC on the paper box: s_n (noise-corrected) over Δt and cell size",
                "Δt (mean free times)",
                "s_n corrected",
                (true, false),
                per_cell(q::S_N_CORRECTED),
            ),
        ),
    ]
}
