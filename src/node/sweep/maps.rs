//! The stability sweep's charts: where MD collapses and where DSMC's guards fire.
//!
//! Owns: the MD collapse map over alpha and density (with and without the TC model),
//! the tau MD reached without TC, the DSMC guard-warning map over Δt and cell size, and
//! DSMC's tau_cl and s_n over the same grid.

use super::charts::{chart, value};
use super::{Point, Q, q};
use crate::config::EngineKind;
use crate::engine::dsmc::Warning;
use crate::figures::chart::{Chart, Mark, Series};

/// The charts of the stability sweep, with their file stems.
pub fn charts(points: &[Point]) -> Vec<(String, Chart)> {
    let dsmc_by_cell = |title: &str, y: &str, key: Q| {
        let x = "Δt (mean free times)";
        chart(title, x, y, (true, false), per_cell(points, key))
    };
    vec![
        (
            "md_map".into(),
            chart(
                "MD: inelastic collapse over α and density (N = 2000)",
                "restitution α",
                "density n (σ⁻²)",
                (false, true),
                md_map(points),
            ),
        ),
        (
            "md_tau_reached".into(),
            chart(
                "MD without TC: τ reached (τ_max = end of run)",
                "restitution α",
                "τ reached",
                (false, false),
                md_reached(points),
            ),
        ),
        (
            "dsmc_map".into(),
            chart(
                "DSMC on the paper box: guard warnings over Δt and cell size",
                "Δt (mean free times)",
                "cell side (λ_H)",
                (true, true),
                dsmc_map(points),
            ),
        ),
        (
            "dsmc_onset".into(),
            dsmc_by_cell(
                "DSMC on the paper box: clustering onset τ_cl over Δt and cell size",
                "τ_cl (δ/n_H = 0.5)",
                q::ONSET,
            ),
        ),
        (
            "dsmc_s_n".into(),
            dsmc_by_cell(
                "DSMC on the paper box: s_n (noise-corrected) over Δt and cell size",
                "s_n corrected",
                q::S_N_CORRECTED,
            ),
        ),
    ]
}

/// The MD points, with or without TC.
fn md(points: &[Point], tc: bool) -> impl Iterator<Item = &Point> {
    points
        .iter()
        .filter(move |p| p.engine() == EngineKind::Md && p.variant.scene.md.tc.is_some() == tc)
}

/// An invisible point that leaves room for the legend.
fn room(x: f64, y: f64) -> Series {
    Series {
        label: String::new(),
        points: vec![(x, y, 0.0)],
        mark: Mark::Line,
        color: 0,
    }
}

/// Completed (dots) and collapsed (crosses) MD points over alpha and density, the TC
/// ones shifted right a little.
fn md_map(points: &[Point]) -> Vec<Series> {
    let mut map = Vec::new();
    for (tc, shift) in [(false, 0.0), (true, 0.012)] {
        for (ok, mark) in [(true, Mark::Points), (false, Mark::Crosses)] {
            let pts = md(points, tc)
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
    map.push(room(0.6, 2.5));
    map
}

/// The tau MD without TC reached, over alpha, per density.
fn md_reached(points: &[Point]) -> Vec<Series> {
    [0.05, 0.2, 0.5]
        .into_iter()
        .enumerate()
        .map(|(k, n)| Series {
            label: format!("no TC, n = {n}"),
            points: md(points, false)
                .filter(|p| p.variant.y == n)
                .map(|p| {
                    let reached = p.runs.iter().map(|r| r.tau).fold(f64::INFINITY, f64::min);
                    (p.variant.x, reached, 0.0)
                })
                .collect(),
            mark: Mark::Dots,
            color: k,
        })
        .collect()
}

/// Which of the time-step (`dt`) or cell-size guards fired in any run of the point.
fn fired(p: &Point, dt: bool) -> bool {
    p.runs.iter().any(|r| {
        r.warnings.iter().any(|w| match w {
            Warning::TimeStep { .. } => dt,
            Warning::CellSize { .. } => !dt,
            Warning::FewParticles { .. } => false,
        })
    })
}

/// The DSMC points over Δt and cell size, by the guards that fired.
fn dsmc_map(points: &[Point]) -> Vec<Series> {
    let classes = [
        ("no warning", Mark::Points, 2, (false, false)),
        ("cell size", Mark::Crosses, 0, (false, true)),
        ("time step", Mark::Crosses, 4, (true, false)),
        ("time step and cell size", Mark::Crosses, 1, (true, true)),
    ];
    let mut map: Vec<Series> = classes
        .into_iter()
        .map(|(label, mark, color, class)| Series {
            label: label.into(),
            points: points
                .iter()
                .filter(|p| p.engine() == EngineKind::Dsmc)
                .filter(|p| (fired(p, true), fired(p, false)) == class)
                .map(|p| (p.variant.x, p.variant.y, 0.0))
                .collect(),
            mark,
            color,
        })
        .collect();
    map.push(room(0.3, 16.0));
    map
}

/// `key` of the DSMC points over Δt, one series per cell size.
fn per_cell(points: &[Point], key: Q) -> Vec<Series> {
    let ds: Vec<&Point> = points
        .iter()
        .filter(|p| p.engine() == EngineKind::Dsmc)
        .collect();
    let mut cells: Vec<f64> = ds.iter().map(|p| p.variant.y).collect();
    cells.dedup();
    cells
        .iter()
        .enumerate()
        .map(|(k, &c)| Series {
            label: format!("cells {c} λ_H"),
            points: ds
                .iter()
                .filter(|p| p.variant.y == c)
                .filter_map(|p| value(p, key).map(|(v, e)| (p.variant.x, v, e)))
                .collect(),
            mark: Mark::ErrorDots,
            color: k,
        })
        .collect()
}
