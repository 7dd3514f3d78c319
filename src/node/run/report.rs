//! `index.html` of a `gran-node run`: the figures, and this run's numbers beside the
//! paper's and beside theory.
//!
//! Owns: the report page (each scene's table is [`super::table`]'s), with a caption
//! under every figure. It reads what the analyzer wrote (`analysis/<scene>/<engine>/
//! summary.json` and the figures); a group the analyzer did not write is listed as
//! missing.

use crate::analysis::summary::Summary;
use crate::config::Scene;
use anyhow::Context;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;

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
pub(super) fn html(s: &str) -> String {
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
         img{width:32em}img.strip{width:100%;max-width:68em}\
         figure{display:inline-block;width:32em;margin:0.5em;vertical-align:top}\
         figcaption{font-size:90%}td.why{color:#555}</style><h1>gran-node run</h1>\n",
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
                super::table::table(&mut out, s, &v);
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
        let _ = writeln!(
            out,
            "<figure><img src=\"{figs}/{f}.svg\" alt=\"{f}\"><figcaption>{}</figcaption></figure>",
            html(crate::figures::caption(f))
        );
    }
    fields(&mut out, dir, scenes);
    let p = dir.join("index.html");
    std::fs::write(&p, out).with_context(|| format!("writing {}", p.display()))
}

/// The field strips of run 0 of each scene that has them (a 3D scene: its mid-plane
/// slice and its projection), and links to the animations.
fn fields(out: &mut String, dir: &Path, scenes: &[Scene]) {
    let mut any = false;
    for s in scenes {
        let maps = format!("analysis/{}/{}/maps", s.name, s.engine.as_str());
        let views: Vec<(&str, &str)> = [
            ("", ""),
            ("slice-", "mid-plane slice: "),
            ("projection-", "projection along z: "),
        ]
        .into_iter()
        .filter(|(v, _)| {
            dir.join(&maps)
                .join(format!("run-0-{v}density.png"))
                .is_file()
        })
        .collect();
        if views.is_empty() {
            continue;
        }
        if !any {
            out.push_str("<h2>Fields</h2>\n");
            any = true;
        }
        let _ = writeln!(out, "<h3>{} ({})</h3>", html(&s.name), s.engine);
        for (v, name) in views {
            for f in ["density", "vorticity"] {
                let _ = writeln!(
                    out,
                    "<p>{name}<img class=\"strip\" src=\"{maps}/run-0-{v}{f}.png\" \
                     alt=\"{name}{f}, run 0\"> <a href=\"{maps}/run-0-{v}{f}.gif\">animation</a></p>"
                );
            }
        }
    }
}
