//! `index.html` of a `gran-node run`: the figures, and this run's numbers beside the
//! paper's and beside theory.
//!
//! Owns: the paper's reference values (Brey & Ruiz-Montero, as quoted in theory.md §7)
//! and the report page. It reads what the analyzer wrote (`analysis/<scene>/<engine>/
//! summary.json` and the figures); a group the analyzer did not write is listed as
//! missing.

use crate::analysis::stats::Est;
use crate::analysis::summary::Summary;
use crate::config::{EngineKind, Scene};
use crate::theory;
use anyhow::Context;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;

/// The paper's numbers for a scene: (tau_st, tau*, s_n), by engine and density; only
/// for the paper's geometry (alpha = 0.9, L = 80 lambda_H).
fn paper(s: &Scene) -> Option<[f64; 3]> {
    if (s.restitution - 0.9).abs() > 1e-9 || (s.box_mfp - 80.0).abs() > 1e-6 {
        return None;
    }
    match s.engine {
        EngineKind::Dsmc => Some([50.0, 70.0, 0.167]),
        EngineKind::Md if (s.density - 0.05).abs() < 1e-9 => Some([15.0, 40.0, 0.13]),
        EngineKind::Md if (s.density - 0.0125).abs() < 1e-9 => Some([30.0, 50.0, 0.163]),
        EngineKind::Md => None,
    }
}

fn num(v: Option<Est>) -> String {
    match v.map(|e| (e.value, e.known_err())) {
        Some((x, Some(e))) => format!("{x:.4} ± {e:.4}"),
        Some((x, None)) => format!("{x:.4}"),
        None => "null".into(),
    }
}

fn row(out: &mut String, what: &str, ours: &str, paper: &str, theory: &str) {
    let _ = writeln!(
        out,
        "<tr><td>{what}</td><td>{ours}</td><td>{paper}</td><td>{theory}</td></tr>"
    );
}

/// The table of one scene.
fn table(out: &mut String, s: &Scene, v: &Summary) {
    let n = &v.numbers;
    let a = s.restitution;
    let a2 = theory::a2_vne(a);
    let p = paper(s).map(|p| p.map(|x| format!("∼{x}")));
    let pick = |k: usize| p.as_ref().map_or("—".to_string(), |p| p[k].clone());
    let _ = writeln!(
        out,
        "<h2>{} ({})</h2><p>{}</p><table><tr><th>quantity</th><th>this run</th>\
         <th>paper</th><th>theory</th></tr>",
        s.name,
        s.engine,
        crate::node::run::model_statement(s)
    );
    row(out, "runs", &v.runs.to_string(), "", "");
    row(out, "τ_st", &num(n.tau_st), &pick(0), "");
    row(out, "τ*", &num(n.tau_star), &pick(1), "");
    let s_perp = theory::s_perp(a, a2, s.box_mfp);
    row(out, "s_n (the paper's fit)", &num(n.s_n), &pick(2), "");
    row(
        out,
        "s_n, noise-corrected",
        &num(n.s_n_corrected),
        "",
        &format!("2 s⊥ = {:.4}", 2.0 * s_perp),
    );
    let at_most = if p.is_some() { "≤ 1.3" } else { "—" };
    row(
        out,
        "T/T_Haff at τ*",
        &num(n.t_over_haff_at_tau_star),
        at_most,
        "",
    );
    row(
        out,
        "ζ* (HCS plateau)",
        &num(n.zeta_star_measured),
        &format!("{:.4} (Haff line)", theory::zeta0(a)),
        &format!("ζ_eff = {:.4}", theory::zeta_eff(a, a2)),
    );
    row(
        out,
        "a2 (HCS plateau)",
        &num(n.a2_hcs),
        "",
        &format!("{a2:.4} (first Sonine)"),
    );
    if s.engine == EngineKind::Md {
        row(
            out,
            "g(σ⁺) HCS",
            &num(n.g_contact_hcs),
            "",
            &format!("g_HCS = {:.4}", theory::g_hcs(s.density, a)),
        );
        row(
            out,
            "g(σ⁺) elastic",
            &num(n.g_contact_elastic),
            "",
            &format!("g0 = {:.4}", theory::g0_henderson(s.density)),
        );
    }
    row(
        out,
        "⟨φ⟩_el / π",
        &num(n.phi_mean_elastic_over_pi),
        "0.59 (107°)",
        &format!("{:.4}", theory::phi_mean_elastic_over_pi()),
    );
    row(
        out,
        "elastic collision rate / theory",
        &num(n.collision_rate_elastic_over_theory),
        "",
        "1",
    );
    row(
        out,
        "L / L_c",
        &format!("{:.2}", s.box_mfp / theory::lc_over_lambda_h(a, a2)),
        "",
        &format!("L_c = {:.2} λ_H", theory::lc_over_lambda_h(a, a2)),
    );
    row(out, "complete", &v.complete.to_string(), "", "");
    out.push_str("</table>\n");
}

/// The failed and incomplete runs, other copies of runs and rejected messages (the
/// analyzer's `verdicts.json`), as a section of the report; nothing if all is well.
fn problems(out: &mut String, analysis: &Path, failures: &[String]) {
    let text = std::fs::read_to_string(analysis.join("verdicts.json")).unwrap_or_default();
    let v: Value = serde_json::from_str(&text).unwrap_or_default();
    let others: Vec<String> = v["copies"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|c| c["used"] == false)
        .map(|c| {
            let s = |k: &str| c[k].as_str().unwrap_or("").to_string();
            format!(
                "run {} (producer {}): {}; recorded, not analysed",
                s("run"),
                s("producer"),
                s("verdict")
            )
        })
        .collect();
    let rejected = v["rejected_total"].as_u64().unwrap_or(0);
    if failures.is_empty() && others.is_empty() && rejected == 0 {
        return;
    }
    out.push_str(
        "<h2>Failed runs, other copies, rejected messages</h2>\n<ul class=\"problems\">\n",
    );
    for line in failures.iter().chain(&others) {
        let _ = writeln!(out, "<li>{}</li>", html(line));
    }
    if rejected > 0 {
        let _ = writeln!(
            out,
            "<li>{rejected} messages rejected by the analyzer: {}</li>",
            html(&v["rejected"].to_string())
        );
    }
    out.push_str("</ul>\n");
}

/// Text made safe for HTML.
fn html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Writes `DIR/index.html` for the scenes of a run that took `wall` seconds, with the
/// runs that failed (`failures`, one line each).
pub fn write(dir: &Path, scenes: &[Scene], wall: f64, failures: &[String]) -> anyhow::Result<()> {
    let mut out = String::from(
        "<!doctype html><meta charset=\"utf-8\"><title>gran-node run</title>\
         <style>body{font-family:sans-serif;max-width:70em;margin:auto}\
         table{border-collapse:collapse}td,th{border:1px solid #999;padding:2px 8px}\
         img{width:32em}img.strip{width:100%;max-width:68em}</style><h1>gran-node run</h1>\n",
    );
    let _ = writeln!(
        out,
        "<p>{} scenes, {} runs, {wall:.0} s wall. Recording: <code>recording.mcap</code>; \
         analysis: <code>analysis/</code>; logs: <code>logs/</code>.</p>",
        scenes.len(),
        scenes.iter().map(|s| s.runs).sum::<u32>()
    );
    let analysis = dir.join("analysis");
    problems(&mut out, &analysis, failures);
    for s in scenes {
        let p = analysis
            .join(&s.name)
            .join(s.engine.as_str())
            .join("summary.json");
        match std::fs::read_to_string(&p) {
            Ok(text) => {
                let v: Summary = serde_json::from_str(&text)
                    .with_context(|| format!("reading {}", p.display()))?;
                table(&mut out, s, &v);
            }
            Err(_) => {
                let _ = writeln!(
                    out,
                    "<h2>{} ({})</h2><p>missing: the analyzer wrote no summary</p>",
                    s.name, s.engine
                );
            }
        }
    }
    let figs = if analysis.join("figures").is_dir() {
        "analysis/figures".to_string()
    } else {
        scenes.first().map_or(String::new(), |s| {
            format!("analysis/{}/{}", s.name, s.engine.as_str())
        })
    };
    out.push_str("<h2>Figures</h2>\n");
    for f in crate::figures::STEMS {
        let _ = writeln!(out, "<img src=\"{figs}/{f}.svg\" alt=\"{f}\">");
    }
    fields(&mut out, dir, scenes);
    let p = dir.join("index.html");
    std::fs::write(&p, out).with_context(|| format!("writing {}", p.display()))
}

/// The field strips of run 0 of each scene that has them, and links to the animations.
fn fields(out: &mut String, dir: &Path, scenes: &[Scene]) {
    let mut any = false;
    for s in scenes {
        let maps = format!("analysis/{}/{}/maps", s.name, s.engine.as_str());
        if !dir.join(&maps).join("run-0-density.png").is_file() {
            continue;
        }
        if !any {
            out.push_str("<h2>Fields</h2>\n");
            any = true;
        }
        let _ = writeln!(out, "<h3>{} ({})</h3>", html(&s.name), s.engine);
        for f in ["density", "vorticity"] {
            let _ = writeln!(
                out,
                "<p><img class=\"strip\" src=\"{maps}/run-0-{f}.png\" alt=\"{f}, run 0\"> \
                 <a href=\"{maps}/run-0-{f}.gif\">animation</a></p>"
            );
        }
    }
}
