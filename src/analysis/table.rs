//! The run-averaged tables of one scene and engine: what the CSV files and the figures
//! show.
//!
//! Owns: averaging per-run rows and windows over the runs that have them, with the
//! standard error of the mean over runs (unknown, NaN, when only one run has the
//! point; the CSV files write 0 there). Fields
//! scaled by their elastic value use each run's own elastic reference
//! ([`RunAnalysis::elastic_mean`]).

use super::run::{RunAnalysis, Window};
use crate::protocol::RunStart;
use crate::protocol::meta::SceneMeta;

pub use super::stats::Est;

/// The mean and SE of one column (every table point has at least one run).
fn est(v: &[f64]) -> Est {
    Est::of(v).unwrap_or(Est::UNKNOWN)
}

/// One snapshot time, averaged over runs.
#[derive(Debug, Clone, PartialEq)]
pub struct SnapshotRow {
    /// Tau.
    pub tau: f64,
    /// T = <v^2>/2.
    pub temperature: Est,
    /// a2.
    pub a2: Est,
    /// delta / delta_el.
    pub delta_over_el: Est,
    /// n_M / n_H.
    pub n_max: Est,
    /// delta_u / delta_u^el.
    pub delta_u_over_el: Est,
    /// Runs that have this snapshot.
    pub runs: usize,
}

/// One Delta tau window, averaged over runs.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowRow {
    /// Start tau of the window.
    pub tau: f64,
    /// g(sigma+).
    pub g_contact: Est,
    /// Gamma.
    pub gamma: Est,
    /// <phi> / pi.
    pub phi_mean_over_pi: Est,
    /// Chi-square of P(|b|) against uniform.
    pub b_chi2: Est,
    /// P(|b|), run-averaged per bin.
    pub p_b: Vec<f64>,
    /// P(phi), run-averaged per bin.
    pub p_phi: Vec<f64>,
    /// Runs that have this window.
    pub runs: usize,
}

/// The tables of one scene and engine.
#[derive(Debug, Clone)]
pub struct Table {
    /// Scene name.
    pub scene: String,
    /// Engine name.
    pub engine: String,
    /// The first run's metadata (None if no run start arrived).
    pub start: Option<RunStart>,
    /// Its scene metadata.
    pub meta: SceneMeta,
    /// Per snapshot time.
    pub snapshots: Vec<SnapshotRow>,
    /// Per window.
    pub windows: Vec<WindowRow>,
}

/// Averages the runs of one scene and engine. Points are those of the first run,
/// each averaged over the runs that have it.
pub fn table(scene: &str, engine: &str, runs: &[&RunAnalysis]) -> Table {
    Table {
        scene: scene.into(),
        engine: engine.into(),
        start: runs.iter().find_map(|r| r.start.clone()),
        meta: runs
            .iter()
            .find(|r| r.start.is_some())
            .map(|r| r.meta.clone())
            .unwrap_or_default(),
        snapshots: snapshots(runs),
        windows: windows(runs),
    }
}

fn snapshots(runs: &[&RunAnalysis]) -> Vec<SnapshotRow> {
    let Some(first) = runs.first() else {
        return vec![];
    };
    let refs: Vec<(f64, f64)> = runs
        .iter()
        .map(|r| {
            (
                r.elastic_mean(|s| s.delta).unwrap_or(f64::NAN),
                r.elastic_mean(|s| s.delta_u).unwrap_or(f64::NAN),
            )
        })
        .collect();
    first
        .rows
        .iter()
        .map(|(k, row)| {
            let rows: Vec<_> = runs
                .iter()
                .zip(&refs)
                .filter_map(|(r, rf)| r.rows.get(k).map(|x| (x.stats, *rf)))
                .collect();
            let col = |g: &dyn Fn(&super::fields::SnapshotStats, (f64, f64)) -> f64| {
                est(&rows.iter().map(|(s, rf)| g(s, *rf)).collect::<Vec<_>>())
            };
            SnapshotRow {
                tau: row.tau,
                temperature: col(&|s, _| s.temperature),
                a2: col(&|s, _| s.a2),
                delta_over_el: col(&|s, rf| s.delta / rf.0),
                n_max: col(&|s, _| s.n_max),
                delta_u_over_el: col(&|s, rf| s.delta_u / rf.1),
                runs: rows.len(),
            }
        })
        .collect()
}

fn windows(runs: &[&RunAnalysis]) -> Vec<WindowRow> {
    let all: Vec<Vec<Window>> = runs.iter().map(|r| r.windows()).collect();
    let Some(first) = all.first() else {
        return vec![];
    };
    first
        .iter()
        .map(|w| {
            let same: Vec<&Window> = all
                .iter()
                .filter_map(|ws| ws.iter().find(|x| x.index == w.index))
                .collect();
            let col =
                |g: &dyn Fn(&Window) -> f64| est(&same.iter().map(|x| g(x)).collect::<Vec<_>>());
            let hist = |pick: &dyn Fn(&Window) -> &Vec<f64>| -> Vec<f64> {
                (0..pick(w).len())
                    .map(|k| same.iter().map(|x| pick(x)[k]).sum::<f64>() / same.len() as f64)
                    .collect()
            };
            WindowRow {
                tau: w.tau,
                g_contact: col(&|x| x.stats.g_contact),
                gamma: col(&|x| x.stats.gamma),
                phi_mean_over_pi: col(&|x| x.stats.phi_mean_over_pi),
                b_chi2: col(&|x| x.stats.b_chi2),
                p_b: hist(&|x| &x.stats.p_b),
                p_phi: hist(&|x| &x.stats.p_phi),
                runs: same.len(),
            }
        })
        .collect()
}
