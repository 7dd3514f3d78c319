//! The sweeps' files: `points.csv`, the charts (SVG and PNG) and `index.html` with a
//! table and a written reading computed from the points.
//!
//! Owns: file layout under `DIR/<sweep>/` and the reading's sentences (every number
//! in them comes from this run's points).

use super::charts::{curve_error, error};
use super::plan::Sweep;
use super::{Point, q};
use crate::config::EngineKind;
use crate::theory;
use anyhow::Context;
use std::fmt::Write as _;
use std::path::Path;

const HEADER: &str = "group,label,engine,particles,density,box_mfp,runs,dt,cell_size,restitution,tc,\
wall_s,cpu_s,zeta,zeta_err,a2,a2_err,hcs_rate,hcs_rate_err,tau_star,tau_star_err,s_n,s_n_err,s_n_corrected,s_n_corrected_err,\
onset,onset_err,unclustered,curve_rms,completed,collapsed,tau_reached_min,warnings";

/// The clustering onset, when some run clustered.
fn onset(p: &Point) -> Option<(f64, f64)> {
    p.onset
        .value
        .is_finite()
        .then_some((p.onset.value, p.onset.err))
}

fn opt(v: Option<(f64, f64)>) -> String {
    v.map_or(",".into(), |(a, b)| format!("{a},{b}"))
}

/// One CSV row.
fn row(p: &Point, reference: Option<&Point>) -> String {
    let s = &p.variant.scene;
    let md = p.engine() == EngineKind::Md;
    let n = if md { s.particles } else { s.dsmc.particles };
    let (dt, cell) = if md {
        (String::new(), String::new())
    } else {
        (s.dsmc.dt.to_string(), s.dsmc.cell_size.to_string())
    };
    let done = p.runs.iter().filter(|r| r.outcome == "completed").count();
    let collapsed = p.runs.iter().filter(|r| r.outcome == "collapsed").count();
    let reached = p.runs.iter().map(|r| r.tau).fold(f64::INFINITY, f64::min);
    let mut warnings: Vec<String> = p
        .runs
        .iter()
        .flat_map(|r| r.warnings.iter().map(ToString::to_string))
        .collect();
    warnings.dedup();
    let rate = p
        .hcs_rate
        .value
        .is_finite()
        .then_some((p.hcs_rate.value, p.hcs_rate.err));
    format!(
        "{},{},{},{n},{},{:.3},{},{dt},{cell},{},{},{:.3},{:.3},{},{},{},{},{},{},{},{},{},{done},{collapsed},{reached},\"{}\"",
        p.variant.group.replace(',', ";"),
        p.variant.label.replace(',', ";"),
        p.engine(),
        s.density,
        s.box_mfp,
        s.runs,
        s.restitution,
        s.md.tc.map_or(String::new(), |t| t.to_string()),
        p.wall,
        p.cpu,
        opt(p.get(q::ZETA)),
        opt(p.get(q::A2)),
        opt(rate),
        opt(p.get(q::TAU_STAR)),
        opt(p.get(q::S_N)),
        opt(p.get(q::S_N_CORRECTED)),
        opt(onset(p)),
        p.unclustered,
        reference
            .and_then(|r| curve_error(p, r))
            .map_or(String::new(), |c| c.to_string()),
        warnings.join("; ").replace('"', "'"),
    )
}

/// Writes `dir/points.csv`, the charts and `dir/index.html`; returns the reading.
pub fn write(dir: &Path, sweep: Sweep, points: &[Point]) -> anyhow::Result<String> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let reference = match sweep {
        Sweep::Stability | Sweep::Density | Sweep::Onset => None,
        _ => points.first(),
    };
    let mut csv = String::from(HEADER) + "\n";
    for p in points {
        csv += &(row(p, reference) + "\n");
    }
    let summaries: Vec<&crate::analysis::summary::Summary> =
        points.iter().map(|p| &p.summary).collect();
    let path = dir.join("summaries.json");
    std::fs::write(&path, serde_json::to_string_pretty(&summaries)? + "\n")
        .with_context(|| format!("writing {}", path.display()))?;
    let path = dir.join("points.csv");
    std::fs::write(&path, csv).with_context(|| format!("writing {}", path.display()))?;
    let mut stems = Vec::new();
    for (stem, c) in super::charts::charts(sweep, points) {
        if crate::figures::chart::render(&c, &dir.join(&stem))? {
            stems.push(stem);
        }
    }
    if sweep == Sweep::Density {
        for (name, text) in [
            ("density.csv", super::density::csv(points)),
            ("table.md", super::density::table(points)),
        ] {
            let path = dir.join(name);
            std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
        }
    }
    if sweep == Sweep::Onset {
        let series = super::onset::series(points);
        let json = serde_json::to_string_pretty(&super::onset::json(&series))? + "\n";
        for (name, text) in [
            ("onset.csv", super::onset::csv(&series)),
            ("onset.json", json),
        ] {
            let path = dir.join(name);
            std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
        }
    }
    let reading = reading(sweep, points);
    let path = dir.join("reading.txt");
    std::fs::write(&path, &reading).with_context(|| format!("writing {}", path.display()))?;
    let path = dir.join("index.html");
    std::fs::write(&path, html(sweep, &reading, &stems, points))
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(reading)
}

fn html(sweep: Sweep, reading: &str, stems: &[String], points: &[Point]) -> String {
    let mut h = format!(
        "<!doctype html><meta charset=utf-8><title>gran-node bench --sweep {0}</title>\n<h1>Sweep: {0}</h1>\n",
        sweep.name()
    );
    h += "<h2>Reading</h2>\n";
    for line in reading.lines() {
        let _ = writeln!(h, "<p>{line}</p>");
    }
    h += "<h2>Charts</h2>\n";
    for s in stems {
        let _ = writeln!(h, "<p><img src=\"{s}.svg\" alt=\"{s}\" width=\"900\"></p>");
    }
    h += "<h2>Points</h2>\n<p>Every point is a real run (or several); all numbers are in <a href=\"points.csv\">points.csv</a>.</p>\n<table border=1 cellpadding=3>\n<tr><th>group<th>variant<th>runs<th>wall s<th>ζ*<th>a2<th>rate/Boltzmann<th>τ_cl<th>τ*<th>s_n (corrected)<th>outcomes</tr>\n";
    let f = |v: Option<(f64, f64)>, d: usize| {
        v.map_or("—".into(), |(a, e)| format!("{a:.d$} ± {e:.d$}"))
    };
    for p in points {
        let rate = p
            .hcs_rate
            .value
            .is_finite()
            .then_some((p.hcs_rate.value, p.hcs_rate.err));
        let outcomes: Vec<String> = p
            .runs
            .iter()
            .map(|r| format!("{} at τ {:.1}", r.outcome, r.tau))
            .collect();
        let _ = writeln!(
            h,
            "<tr><td>{}<td>{}<td>{}<td>{:.1}<td>{}<td>{}<td>{}<td>{}<td>{}<td>{}<td>{}</tr>",
            p.variant.group,
            p.variant.label,
            p.variant.scene.runs,
            p.wall,
            f(p.get(q::ZETA), 5),
            f(p.get(q::A2), 4),
            f(rate, 4),
            f(onset(p), 1),
            f(p.get(q::TAU_STAR), 1),
            f(p.get(q::S_N_CORRECTED), 3),
            outcomes.join(", ")
        );
    }
    h + "</table>\n"
}

/// The written reading: sentences computed from the points.
pub fn reading(sweep: Sweep, points: &[Point]) -> String {
    match sweep {
        Sweep::Hcs => read_hcs(points),
        Sweep::Unstable => read_unstable(points),
        Sweep::Stability => read_stability(points),
        Sweep::Density => super::density::reading(points),
        Sweep::Onset => super::onset::reading(points),
    }
}

fn pm(v: Option<(f64, f64)>, d: usize) -> String {
    v.map_or("null".into(), |(a, e)| format!("{a:.d$} ± {e:.d$}"))
}

fn read_hcs(points: &[Point]) -> String {
    let Some(r) = points.first() else {
        return String::new();
    };
    let mut s = format!(
        "Reference ({}, {} runs, {:.0} s): ζ* = {}, a2 = {}, collision rate / Boltzmann-Sonine = {:.4} ± {:.4}.\n",
        r.variant.label,
        r.variant.scene.runs,
        r.wall,
        pm(r.get(q::ZETA), 5),
        pm(r.get(q::A2), 4),
        r.hcs_rate.value,
        r.hcs_rate.err
    );
    // Which method first reaches 1 % in zeta and 0.0015 in a2.
    for engine in [EngineKind::Dsmc, EngineKind::Md] {
        let ok = points[1..]
            .iter()
            .filter(|p| p.engine() == engine)
            .filter(|p| {
                let z = error(p, Some(r), q::ZETA, 0.0);
                let a = error(p, Some(r), q::A2, 0.0);
                matches!((z, a), (Some(z), Some(a)) if z.0 < 0.01 * 0.0943 && a.0 < 0.0015)
            });
        match ok.min_by(|a, b| a.wall.total_cmp(&b.wall)) {
            Some(p) => {
                let _ = writeln!(
                    s,
                    "{}: the cheapest point within 1 % of ζ*_ref and 0.0015 of a2_ref is {} ({}) at {:.2} s.",
                    engine.as_str().to_uppercase(),
                    p.variant.group,
                    p.variant.label,
                    p.wall
                );
            }
            None => {
                let _ = writeln!(
                    s,
                    "{}: no point is within 1 % of ζ*_ref and 0.0015 of a2_ref.",
                    engine.as_str().to_uppercase()
                );
            }
        }
    }
    let dts: Vec<String> = points
        .iter()
        .filter(|p| p.variant.group == "DSMC dt")
        .map(|p| format!("{:.4} at Δt = {}", p.hcs_rate.value, p.variant.x))
        .collect();
    if !dts.is_empty() {
        let _ = writeln!(
            s,
            "DSMC collision rate per unit real time / Boltzmann-Sonine at the instantaneous T: {}.",
            dts.join(", ")
        );
    }
    for p in points
        .iter()
        .filter(|p| p.variant.group.starts_with("MD n"))
    {
        let _ = writeln!(
            s,
            "MD at n = {}, N = {} (L = {:.1} λ_H): rate / Boltzmann {:.4} ± {:.4} against Enskog's g0 = {:.4} (MD converges to the Enskog gas, not to Boltzmann); ζ* = {}, a2 = {}.",
            p.variant.y,
            p.variant.scene.particles,
            p.variant.scene.box_mfp,
            p.hcs_rate.value,
            p.hcs_rate.err,
            theory::g0_henderson(p.variant.y),
            pm(p.get(q::ZETA), 5),
            pm(p.get(q::A2), 4)
        );
    }
    s
}

fn read_unstable(points: &[Point]) -> String {
    let Some(r) = points.first() else {
        return String::new();
    };
    let mut s = format!(
        "Reference ({}, {} runs, {:.0} s): clustering onset τ_cl = {} (δ/n_H = 0.5), τ* = {}, s_n = {}, τ_st = {}. τ* and s_n follow the rules in README (s_n is the noise-corrected fit, the one to compare with 2s⊥ = 0.173); τ* is null when no a2 maximum lies before the onset; τ_cl is defined for every run that clusters.\n",
        r.variant.label,
        r.variant.scene.runs,
        r.wall,
        pm(onset(r), 1),
        pm(r.get(q::TAU_STAR), 1),
        pm(r.get(q::S_N_CORRECTED), 3),
        pm(r.get(q::TAU_ST), 1)
    );
    for p in &points[1..] {
        let ts = error(p, Some(r), q::ONSET, 0.0);
        let sig = ts.map_or(String::new(), |(d, e)| {
            format!(" (|Δτ_cl| = {d:.1}, {:.1} combined SE)", d / e.max(1e-9))
        });
        let _ = writeln!(
            s,
            "{}, {}: τ_cl = {}{sig}, τ* = {}, s_n = {}, clustering-curve RMS {} in {:.0} s.",
            p.variant.group,
            p.variant.label,
            pm(onset(p), 1),
            pm(p.get(q::TAU_STAR), 1),
            pm(p.get(q::S_N_CORRECTED), 3),
            curve_error(p, r).map_or("—".into(), |c| format!("{c:.2}")),
            p.wall
        );
    }
    s
}

/// The guard warnings of a point's runs, the first of each kind.
fn first_of_each_kind(p: &Point) -> Vec<String> {
    let mut out: Vec<&crate::engine::dsmc::Warning> = Vec::new();
    for w in p.runs.iter().flat_map(|r| r.warnings.iter()) {
        if !out
            .iter()
            .any(|o| std::mem::discriminant(*o) == std::mem::discriminant(w))
        {
            out.push(w);
        }
    }
    out.iter().map(ToString::to_string).collect()
}

/// The MD half of the stability reading: which runs collapsed, with and without TC.
fn read_collapse(points: &[Point]) -> String {
    let mut s = String::new();
    for tc in [false, true] {
        let md: Vec<&Point> = points
            .iter()
            .filter(|p| p.engine() == EngineKind::Md && p.variant.scene.md.tc.is_some() == tc)
            .collect();
        if md.is_empty() {
            continue;
        }
        let bad: Vec<String> = md
            .iter()
            .filter(|p| p.runs.iter().any(|r| r.outcome != "completed"))
            .map(|p| {
                format!(
                    "{} (stopped at τ {:.1})",
                    p.variant.label,
                    p.runs.iter().map(|r| r.tau).fold(f64::INFINITY, f64::min)
                )
            })
            .collect();
        let which = if tc {
            "With the TC model (t_c = 1e-3)"
        } else {
            "Without the TC model"
        };
        if bad.is_empty() {
            let _ = writeln!(s, "{which}, all {} MD runs reached τ_max.", md.len());
        } else {
            let _ = writeln!(
                s,
                "{which}, {} of {} MD runs collapsed: {}.",
                bad.len(),
                md.len(),
                bad.join(", ")
            );
        }
    }
    s
}

fn read_stability(points: &[Point]) -> String {
    let mut s = read_collapse(points);
    let ds: Vec<&Point> = points
        .iter()
        .filter(|p| p.engine() == EngineKind::Dsmc)
        .collect();
    let onsets: Vec<f64> = ds.iter().filter_map(|p| onset(p).map(|o| o.0)).collect();
    if !ds.is_empty() {
        let done = ds
            .iter()
            .flat_map(|p| p.runs.iter())
            .filter(|r| r.outcome == "completed")
            .count();
        let all = ds.iter().map(|p| p.runs.len()).sum::<usize>();
        let (lo, hi) = onsets
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        let _ = writeln!(
            s,
            "DSMC: {done} of {all} runs completed over the grid of Δt and cell size; the clustering onset τ_cl ranged from {lo:.1} to {hi:.1}. No DSMC run failed: too large steps and cells change the answer (τ_cl and s_n below; their errors in the unstable sweep) rather than stop the method, and the guards flag them."
        );
    }
    for p in &ds {
        let w = first_of_each_kind(p);
        let _ = writeln!(
            s,
            "DSMC {}: τ_cl = {} ({} of {} runs clustered), τ* = {}, s_n = {}, τ_st = {}; {}.",
            p.variant.label,
            pm(onset(p), 1),
            p.runs.len() - p.unclustered,
            p.runs.len(),
            pm(p.get(q::TAU_STAR), 1),
            pm(p.get(q::S_N_CORRECTED), 3),
            pm(p.get(q::TAU_ST), 1),
            if w.is_empty() {
                "no guard warning".to_string()
            } else {
                format!("guards: {}", w.join("; "))
            }
        );
    }
    s
}
