//! The files `gran-node analyze` writes for each scene and engine.
//!
//! Owns: `timeseries.csv` (per snapshot), `runs.csv` (per run and snapshot, not
//! averaged), `collisional.csv` (per window), `p_b.csv` and
//! `p_phi.csv` (histograms per window), `summary.json`, all from the run-averaged
//! [`Table`] and the summary; and calling the figure renderer. Every write error names
//! its file.

use crate::analysis::collisions::{B_BINS, PHI_BINS};
use crate::analysis::groups;
use crate::analysis::run::RunAnalysis;
use crate::analysis::summary::summary;
use crate::analysis::table::{Est, Table, WindowRow, table};
use crate::protocol::ledger::Ledger;
use anyhow::Context;
use std::io::Write;
use std::path::Path;

/// Which field-map files a write of the outputs includes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapFiles {
    /// None: the live analyzer's rewrite at each run end (strips and animations of every
    /// run cost as much as a small run, and the engines wait while it draws them).
    Skip,
    /// Strips of every run, animations of run 0.
    Run0,
    /// Strips and animations of every run.
    AllRuns,
}

/// Writes every group's files under `out/<scene>/<engine>/`, the overlay figures of
/// all groups under `out/figures/`, and the verdict on every copy of every run in
/// `out/verdicts.json`; `announce` prints a line per group. The field maps go to
/// `maps/` of each group, as `maps` says.
pub fn write_all(
    ledger: &Ledger<RunAnalysis>,
    out: &Path,
    announce: bool,
    maps: MapFiles,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let v = out.join("verdicts.json");
    std::fs::write(&v, serde_json::to_string_pretty(&ledger.json())? + "\n")
        .with_context(|| format!("writing {}", v.display()))?;
    let mut tables = Vec::new();
    let mut zeros = Vec::new();
    for ((scene, engine), runs) in groups(ledger) {
        let dir = under(out, &[&scene, &engine])?;
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let t = table(&scene, &engine, &runs);
        let s = summary(&scene, &engine, &runs);
        write_timeseries(&dir.join("timeseries.csv"), &t)?;
        write_collisional(&dir.join("collisional.csv"), &t)?;
        write_runs(&dir.join("runs.csv"), &runs)?;
        write_histogram(&dir.join("p_b.csv"), &t.windows, B_BINS, 0.5, |w| &w.p_b)?;
        write_histogram(&dir.join("p_phi.csv"), &t.windows, PHI_BINS, 1.0, |w| {
            &w.p_phi
        })?;
        let p = dir.join("summary.json");
        std::fs::write(&p, serde_json::to_string_pretty(&s)? + "\n")
            .with_context(|| format!("writing {}", p.display()))?;
        crate::figures::draw(&dir, &[(&t, &s)])?;
        if maps != MapFiles::Skip {
            let all = maps == MapFiles::AllRuns;
            crate::node::analyze::map_files::write_group(&dir, &scene, &engine, &runs, all)?;
        }
        if let Some(r) = crate::node::analyze::map_files::run_zero(&runs) {
            zeros.push((scene.clone(), engine.clone(), r));
        }
        if announce {
            println!("{scene}/{engine}: {} runs -> {}", runs.len(), dir.display());
        }
        tables.push((t, s));
    }
    if tables.len() > 1 {
        let all: Vec<_> = tables.iter().map(|(t, s)| (t, s)).collect();
        crate::figures::draw(&out.join("figures"), &all)?;
    }
    if maps != MapFiles::Skip {
        crate::node::analyze::map_files::write_overlay(out, &zeros)?;
    }
    Ok(())
}

/// `out/a/b/...`, refusing any part that is not a plain name (the parts come off the
/// wire: a `..` or a `/` must never lead outside `out`).
pub fn under(out: &Path, parts: &[&str]) -> anyhow::Result<std::path::PathBuf> {
    let mut p = out.to_path_buf();
    for part in parts {
        let mut c = Path::new(part).components();
        match (c.next(), c.next()) {
            (Some(std::path::Component::Normal(n)), None) if n == std::ffi::OsStr::new(part) => {
                p.push(part)
            }
            _ => anyhow::bail!(
                "refusing to write under {}: {part:?} is not a plain name",
                out.display()
            ),
        }
    }
    Ok(p)
}

/// A buffered output file, its creation error naming the path.
fn create(path: &Path) -> anyhow::Result<std::io::BufWriter<std::fs::File>> {
    let f = std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    Ok(std::io::BufWriter::new(f))
}

fn est(e: Est) -> String {
    format!("{},{}", e.value, e.err_or_zero())
}

fn write_timeseries(path: &Path, t: &Table) -> anyhow::Result<()> {
    let mut f = create(path)?;
    let mut body = || -> std::io::Result<()> {
        writeln!(
            f,
            "tau,temperature,temperature_err,a2,a2_err,delta_over_el,delta_over_el_err,\
             n_max,n_max_err,delta_u_over_el,delta_u_over_el_err,runs"
        )?;
        for r in &t.snapshots {
            writeln!(
                f,
                "{},{},{},{},{},{},{}",
                r.tau,
                est(r.temperature),
                est(r.a2),
                est(r.delta_over_el),
                est(r.n_max),
                est(r.delta_u_over_el),
                r.runs
            )?;
        }
        f.flush()
    };
    body().with_context(|| format!("writing {}", path.display()))
}

fn write_collisional(path: &Path, t: &Table) -> anyhow::Result<()> {
    let mut f = create(path)?;
    let mut body = || -> std::io::Result<()> {
        writeln!(
            f,
            "tau,g_contact,g_contact_err,gamma,gamma_err,phi_mean_over_pi,\
             phi_mean_over_pi_err,b_chi2,b_chi2_err,runs"
        )?;
        for w in &t.windows {
            writeln!(
                f,
                "{},{},{},{},{},{}",
                w.tau,
                est(w.g_contact),
                est(w.gamma),
                est(w.phi_mean_over_pi),
                est(w.b_chi2),
                w.runs
            )?;
        }
        f.flush()
    };
    body().with_context(|| format!("writing {}", path.display()))
}

/// One row per window, the run-averaged density per bin (bin centres in the header:
/// |b| in sigma for P(b), phi in units of pi for P(phi)).
fn write_histogram(
    path: &Path,
    windows: &[WindowRow],
    bins: usize,
    top: f64,
    pick: fn(&WindowRow) -> &Vec<f64>,
) -> anyhow::Result<()> {
    let mut f = create(path)?;
    let mut body = || -> std::io::Result<()> {
        let head: Vec<String> = (0..bins)
            .map(|k| format!("{}", (k as f64 + 0.5) * top / bins as f64))
            .collect();
        writeln!(f, "tau,{}", head.join(","))?;
        for w in windows {
            let cols: Vec<String> = pick(w).iter().map(|v| v.to_string()).collect();
            writeln!(f, "{},{}", w.tau, cols.join(","))?;
        }
        f.flush()
    };
    body().with_context(|| format!("writing {}", path.display()))
}

/// Every run's own snapshot rows: the fields that the paper does not average over runs.
fn write_runs(path: &Path, runs: &[&RunAnalysis]) -> anyhow::Result<()> {
    let mut f = create(path)?;
    let mut body = || -> std::io::Result<()> {
        writeln!(
            f,
            "run,tau,temperature,a2,delta_over_el,n_max,delta_u_over_el"
        )?;
        for r in runs {
            let run = r.start.as_ref().map_or(0, |s| s.run);
            let d = r.elastic_mean(|s| s.delta).unwrap_or(f64::NAN);
            let du = r.elastic_mean(|s| s.delta_u).unwrap_or(f64::NAN);
            for x in r.rows.values() {
                let s = &x.stats;
                writeln!(
                    f,
                    "{run},{},{},{},{},{},{}",
                    x.tau,
                    s.temperature,
                    s.a2,
                    s.delta / d,
                    s.n_max,
                    s.delta_u / du
                )?;
            }
        }
        f.flush()
    };
    body().with_context(|| format!("writing {}", path.display()))
}
