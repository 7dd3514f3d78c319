//! `gran-node bench --sweep`: runs the sweeps and writes their files and an index.
//!
//! Owns: loading the shipped scenes the sweeps start from, progress lines, and
//! `OUT/index.html` linking every sweep with its reading.

use crate::config::EngineKind;
use crate::node::load;
use crate::node::sweep::plan::{Bases, Sweep, variants};
use crate::node::sweep::{self, output};
use anyhow::Context;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

fn bases(nodes: &Path) -> anyhow::Result<Bases> {
    let one = |f: &str, e| -> anyhow::Result<_> { Ok(load(&nodes.join(f), e)?.remove(0)) };
    Ok(Bases {
        md_hcs: one("small-hcs.toml", EngineKind::Md)?,
        dsmc_hcs: one("small-dsmc-hcs.toml", EngineKind::Dsmc)?,
        unstable: one("unstable-dsmc.toml", EngineKind::Dsmc)?,
        paper_md: one("paper-md-n0.05.toml", EngineKind::Md)?,
        collapse: one("collapse.toml", EngineKind::Md)?,
        md3: one("3d-small-hcs.toml", EngineKind::Md)?,
        dsmc3: one("3d-dsmc-unstable.toml", EngineKind::Dsmc)?,
    })
}

/// Runs `sweeps` and writes `out/<sweep>/...` and `out/index.html`.
pub fn run(sweeps: &[Sweep], nodes: &Path, out: &Path, quick: bool) -> anyhow::Result<()> {
    let b = bases(nodes)?;
    let mut index = String::from(
        "<!doctype html><meta charset=utf-8><title>gran-node bench sweeps</title>\n<h1>Speed against accuracy, and stability</h1>\n",
    );
    let started = Instant::now();
    for &sw in sweeps {
        let vs = variants(sw, &b, quick);
        let total = vs.len();
        let mut points = Vec::with_capacity(total);
        for (k, v) in vs.into_iter().enumerate() {
            let what = format!("{} {}: {}", sw.name(), v.group, v.label);
            let p = sweep::run(v).with_context(|| what.clone())?;
            eprintln!(
                "[{}/{total}] {what}: {} runs in {:.1} s wall ({:.0} s elapsed)",
                k + 1,
                p.variant.scene.runs,
                p.wall,
                started.elapsed().as_secs_f64()
            );
            points.push(p);
        }
        let dir = out.join(sw.name());
        let reading = output::write(&dir, sw, &points)?;
        println!("== {}: {}\n{reading}", sw.name(), dir.display());
    }
    // Every sweep found in OUT, from this run or an earlier one.
    for sw in [
        Sweep::Hcs,
        Sweep::Unstable,
        Sweep::Stability,
        Sweep::Density,
        Sweep::Onset,
    ] {
        let Ok(reading) = std::fs::read_to_string(out.join(sw.name()).join("reading.txt")) else {
            continue;
        };
        let _ = writeln!(
            index,
            "<h2><a href=\"{0}/index.html\">{0}</a></h2>",
            sw.name()
        );
        for line in reading.lines() {
            let _ = writeln!(index, "<p>{line}</p>");
        }
    }
    let path = out.join("index.html");
    std::fs::write(&path, index).with_context(|| format!("writing {}", path.display()))?;
    println!("wrote {}", path.display());
    Ok(())
}
