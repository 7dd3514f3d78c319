//! The paper's nine figures, from run-averaged tables.
//!
//! Owns: which curves each figure shows and the reference lines drawn with them
//! (Haff's law with the paper's zeta*, the Sonine a2, g_HCS per MD density, the elastic
//! <phi> and P(phi)). Several scenes and engines on one figure share its axes, as the
//! paper overlays MD and DSMC. Rendering is [`chart`]'s.
//!
//! | file | paper | shows |
//! |---|---|---|
//! | `fig1_energy` | Fig. 1 | T(tau) against Haff's law, log axis |
//! | `fig2a_a2_early`, `fig2b_a2` | Fig. 2 (a), (b) | a2, tau <= 30 and whole run |
//! | `fig3_delta` | Fig. 3 | delta / delta_el |
//! | `fig4_n_max` | Fig. 4 | n_M / n_H (symbols, dotted guide) |
//! | `fig5_delta_u` | Fig. 5 | delta_u / delta_u^el, log axis |
//! | `fig6_g_contact` | Fig. 6 | g(sigma+) per window (MD only), g_HCS lines |
//! | `fig7_gamma` | Fig. 7 | Gamma per window |
//! | `fig8_p_phi` | Fig. 8 | P(phi) at a few windows of the lowest-density MD |
//! | `fig9_phi_mean` | Fig. 9 | <phi> / pi per window |

pub mod chart;

/// The file stems of the figures, in the paper's order.
pub const STEMS: [&str; 10] = [
    "fig1_energy",
    "fig2a_a2_early",
    "fig2b_a2",
    "fig3_delta",
    "fig4_n_max",
    "fig5_delta_u",
    "fig6_g_contact",
    "fig7_gamma",
    "fig8_p_phi",
    "fig9_phi_mean",
];

use crate::analysis::summary::Summary;
use crate::analysis::table::{Est, SnapshotRow, Table, WindowRow};
use crate::theory;
use anyhow::Context;
use chart::{Chart, Corner, Mark, Series};
use std::path::Path;

/// Draws every figure of `groups` (each a table and its summary) into `dir`.
pub fn draw(dir: &Path, groups: &[(&Table, &Summary)]) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let tables: Vec<&Table> = groups.iter().map(|g| g.0).collect();
    let summaries: Vec<&Summary> = groups.iter().map(|g| g.1).collect();
    for (name, c) in charts(&tables, &summaries) {
        chart::render(&c, &dir.join(name))?;
    }
    Ok(())
}

/// The charts, by file stem.
pub fn charts(t: &[&Table], summaries: &[&Summary]) -> Vec<(&'static str, Chart)> {
    let alpha = t
        .iter()
        .find_map(|x| x.start.as_ref())
        .map_or(0.9, |s| s.restitution);
    let tau_end = t
        .iter()
        .filter_map(|x| x.snapshots.last())
        .map(|r| r.tau)
        .fold(0.0, f64::max);
    let snap = |f: fn(&SnapshotRow) -> Est, mark: Mark| -> Vec<Series> {
        t.iter()
            .enumerate()
            .map(|(k, x)| Series {
                label: label(x),
                points: x
                    .snapshots
                    .iter()
                    .filter(|r| r.tau >= 0.0)
                    .map(|r| (r.tau, f(r).value, f(r).err_or_zero()))
                    .collect(),
                mark,
                color: k,
            })
            .collect()
    };
    let haff = Series {
        label: format!("Haff, zeta* = {:.4}", theory::zeta0(alpha)),
        points: (0..=100)
            .map(|i| {
                let tau = tau_end * f64::from(i) / 100.0;
                (
                    tau,
                    theory::haff_temperature(tau, theory::zeta0(alpha)),
                    0.0,
                )
            })
            .collect(),
        mark: Mark::Dashed,
        color: 5,
    };
    let a2_line = flat(
        &format!("Sonine a2 (van Noije-Ernst) = {:.4}", theory::a2_vne(alpha)),
        theory::a2_vne(alpha),
        (0.0, tau_end),
    );
    let mut energy = snap(|r| r.temperature, Mark::Line);
    energy.push(haff);
    let mut a2 = snap(|r| r.a2, Mark::Line);
    a2.push(a2_line);
    let tau = "τ (binary collisions / N)";
    vec![
        (
            "fig1_energy",
            chart("Kinetic energy per particle", tau, "T / T(0)", true, energy),
        ),
        (
            "fig2a_a2_early",
            Chart {
                x_range: Some((0.0, 30.0)),
                ..chart("a2, early evolution", tau, "a2", false, a2.clone())
            },
        ),
        ("fig2b_a2", chart("a2, whole run", tau, "a2", false, a2)),
        (
            "fig3_delta",
            chart(
                "Density fluctuations",
                tau,
                "delta / delta_el",
                false,
                snap(|r| r.delta_over_el, Mark::Line),
            ),
        ),
        (
            "fig4_n_max",
            chart(
                "Maximum cell density",
                tau,
                "n_M / n_H",
                false,
                snap(|r| r.n_max, Mark::Dots),
            ),
        ),
        (
            "fig5_delta_u",
            chart(
                "Velocity-field fluctuations",
                tau,
                "delta_u / delta_u^el",
                true,
                snap(|r| r.delta_u_over_el, Mark::Line),
            ),
        ),
        ("fig6_g_contact", g_contact(t)),
        (
            "fig7_gamma",
            chart(
                "Velocity correlation at collision",
                tau,
                "Gamma",
                false,
                windows(t, |w| w.gamma),
            ),
        ),
        ("fig8_p_phi", p_phi(t, summaries)),
        ("fig9_phi_mean", phi_mean(t)),
    ]
}

fn chart(title: &str, x: &str, y: &str, log_y: bool, series: Vec<Series>) -> Chart {
    // Curves that fall leave the upper left free... except a cooling curve on a log axis.
    let legend = if log_y && title.starts_with("Kinetic") {
        Corner::UpperRight
    } else if title.starts_with("a2") || title.starts_with("Mean angle") {
        Corner::LowerLeft
    } else {
        Corner::UpperLeft
    };
    Chart {
        legend,
        title: title.into(),
        x: x.into(),
        y: y.into(),
        log_y,
        log_x: false,
        x_range: None,
        series,
    }
}

/// The scene's density (from the run's metadata: DSMC's simulated particles per area
/// differ from it), else N / L^2.
fn density(t: &Table) -> Option<f64> {
    let s = t.start.as_ref()?;
    crate::analysis::run::scene_density(s)
        .or(Some(f64::from(s.particles) / (s.box_side * s.box_side)))
}

/// "MD, n = 0.05": the engine and the density.
fn label(t: &Table) -> String {
    match density(t) {
        Some(n) => format!("{}, n = {}", t.engine.to_uppercase(), short(n)),
        None => format!("{} {}", t.scene, t.engine),
    }
}

/// A number with at most four significant digits and no trailing zeros.
fn short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (3.0 - v.abs().log10().floor()).clamp(0.0, 12.0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').into()
    } else {
        s
    }
}

fn flat(label: &str, y: f64, (x0, x1): (f64, f64)) -> Series {
    Series {
        label: label.into(),
        // Many points, so that a chart clipped to part of the range still draws it.
        points: (0..=200)
            .map(|i| (x0 + (x1 - x0) * f64::from(i) / 200.0, y, 0.0))
            .collect(),
        mark: Mark::Dashed,
        color: 5,
    }
}

/// The centre tau of a window.
fn centre(t: &Table, w: &WindowRow) -> f64 {
    w.tau + t.start.as_ref().map_or(5.0, |s| s.collision_window) / 2.0
}

/// One error-dot series per table of a per-window value (inelastic windows only).
fn windows(t: &[&Table], f: fn(&WindowRow) -> Est) -> Vec<Series> {
    t.iter()
        .enumerate()
        .map(|(k, x)| Series {
            label: label(x),
            points: x
                .windows
                .iter()
                .filter(|w| w.tau >= 0.0)
                .map(|w| (centre(x, w), f(w).value, f(w).err_or_zero()))
                .collect(),
            mark: Mark::ErrorDots,
            color: k,
        })
        .collect()
}

/// Fig. 6: g(sigma+) of the MD tables, with g_HCS at each MD density.
fn g_contact(t: &[&Table]) -> Chart {
    let md: Vec<&Table> = t.iter().copied().filter(|x| x.engine == "md").collect();
    let mut s = windows(&md, |w| w.g_contact);
    let end = md
        .iter()
        .filter_map(|x| x.windows.last().map(|w| centre(x, w)))
        .fold(0.0, f64::max);
    for x in &md {
        if let (Some(n), Some(st)) = (density(x), &x.start) {
            let g = theory::g_hcs(n, st.restitution);
            s.push(flat(
                &format!("g_HCS = {g:.4} (n = {})", short(n)),
                g,
                (0.0, end),
            ));
        }
    }
    chart("Pair correlation at contact", "tau", "g(sigma+)", false, s)
}

/// Fig. 9: <phi>/pi per window, with the elastic value.
fn phi_mean(t: &[&Table]) -> Chart {
    let mut s = windows(t, |w| w.phi_mean_over_pi);
    let end = t
        .iter()
        .filter_map(|x| x.windows.last().map(|w| centre(x, w)))
        .fold(0.0, f64::max);
    let el = theory::phi_mean_elastic_over_pi();
    s.push(flat(&format!("elastic, {el:.4}"), el, (0.0, end)));
    chart(
        "Mean angle between colliding velocities",
        "tau",
        "<phi> / pi",
        false,
        s,
    )
}

/// Fig. 8: P(phi) of the lowest-density MD table (or the first table) at the last
/// elastic window and at the windows holding tau_st, tau*, the middle and the end of
/// the rest of the run, with the elastic theory.
fn p_phi(t: &[&Table], summaries: &[&Summary]) -> Chart {
    let pick = (0..t.len())
        .filter(|&k| t[k].engine == "md")
        .min_by(|&a, &b| {
            let d = |k: usize| density(t[k]).unwrap_or(1.0);
            d(a).total_cmp(&d(b))
        })
        .or((!t.is_empty()).then_some(0));
    let mut s = Vec::new();
    if let Some(k) = pick {
        let x = t[k];
        let el = x.windows.iter().rev().find(|w| w.tau < 0.0);
        let cool: Vec<&WindowRow> = x.windows.iter().filter(|w| w.tau >= 0.0).collect();
        let mut chosen: Vec<&WindowRow> = el.into_iter().collect();
        if let (Some(first), Some(last)) = (cool.first(), cool.last()) {
            let sm = summaries.get(k);
            let star = sm.and_then(|v| v.numbers.tau_star).map(|e| e.value);
            let st = sm.and_then(|v| v.numbers.tau_st).map(|e| e.value);
            let from = star.unwrap_or(first.tau);
            let mut times: Vec<f64> = [st, star].into_iter().flatten().collect();
            times.extend([(from + last.tau) / 2.0, last.tau]);
            for tau in times {
                let w = cool.iter().rev().find(|w| w.tau <= tau).unwrap_or(first);
                if !chosen.iter().any(|c| c.tau == w.tau) {
                    chosen.push(w);
                }
            }
        }
        let dt = x.start.as_ref().map_or(5.0, |st| st.collision_window);
        for (k, w) in chosen.into_iter().enumerate() {
            let bins = w.p_phi.len() as f64;
            s.push(Series {
                label: format!("tau in [{}, {})", short(w.tau), short(w.tau + dt)),
                points: w
                    .p_phi
                    .iter()
                    .enumerate()
                    .map(|(b, &p)| ((b as f64 + 0.5) / bins, p, 0.0))
                    .collect(),
                mark: Mark::Line,
                color: k,
            });
        }
        s.push(Series {
            label: "elastic theory".into(),
            points: (0..=100)
                .map(|i| {
                    let f = f64::from(i) / 100.0;
                    (f, theory::p_phi_elastic(f * std::f64::consts::PI), 0.0)
                })
                .collect(),
            mark: Mark::Dashed,
            color: 5,
        });
    }
    let title = pick.map_or("P(phi)".into(), |k| format!("P(phi), {}", label(t[k])));
    chart(&title, "phi / pi", "P(phi) per radian", false, s)
}
