//! The field-map files `gran-node analyze` writes.
//!
//! Owns: per run, `<scene>/<engine>/maps/run-K-density.png` and `run-K-vorticity.png`
//! (strips at the full-dump times, or at tau = 0, 25, 50, 75, 100, 150, 200 on the
//! 30 x 30 grid where only cell sums came), and `run-K-density.gif` and
//! `run-K-vorticity.gif` over every snapshot (run 0 only unless all are asked for); and
//! the overlay strips of run 0 of every scene and engine, one row each, in
//! `figures/maps/`.

use crate::analysis::maps::FieldMap;
use crate::analysis::run::RunAnalysis;
use crate::figures::maps::{Field, StripRow, animation, panels, strips};
use anyhow::Context;
use std::path::Path;

/// The two fields, in file order.
const FIELDS: [Field; 2] = [Field::Density, Field::Vorticity];

/// The panels of a run's strip.
fn strip_of(r: &RunAnalysis) -> Vec<&FieldMap> {
    let fine: Vec<&FieldMap> = r.maps.fine.values().filter(|m| m.tau >= 0.0).collect();
    let coarse: Vec<&FieldMap> = r.maps.coarse.values().filter(|m| m.tau >= 0.0).collect();
    panels(&fine, &coarse)
}

fn run_index(r: &RunAnalysis) -> Option<u32> {
    r.start.as_ref().map(|s| s.run)
}

/// Writes the maps of the runs of one scene and engine under `dir/maps/`.
pub fn write_group(
    dir: &Path,
    scene: &str,
    engine: &str,
    runs: &[&RunAnalysis],
    all_gifs: bool,
) -> anyhow::Result<()> {
    let maps = dir.join("maps");
    std::fs::create_dir_all(&maps).with_context(|| format!("creating {}", maps.display()))?;
    for r in runs {
        let Some(k) = run_index(r) else { continue };
        let shown = strip_of(r);
        if shown.is_empty() {
            continue;
        }
        let title = format!("{scene} ({engine}), run {k}");
        for f in FIELDS {
            let row: StripRow = (format!("{title}: {}", f.name()), shown.clone());
            strips(&[row], f, &maps.join(format!("run-{k}-{}.png", f.name())))?;
            if k == 0 || all_gifs {
                let frames: Vec<&FieldMap> = r.maps.coarse.values().collect();
                let gif = maps.join(format!("run-{k}-{}.gif", f.name()));
                animation(&frames, f, &title, &gif)?;
            }
        }
    }
    Ok(())
}

/// Writes `out/figures/maps/run-0-<field>.png`: run 0 of every group, a row each.
pub fn write_overlay(out: &Path, groups: &[(String, String, &RunAnalysis)]) -> anyhow::Result<()> {
    let rows: Vec<StripRow> = groups
        .iter()
        .map(|(s, e, r)| (format!("{s} ({e}), run 0"), strip_of(r)))
        .filter(|row| !row.1.is_empty())
        .collect();
    if rows.len() < 2 {
        return Ok(());
    }
    let dir = out.join("figures").join("maps");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    for f in FIELDS {
        strips(&rows, f, &dir.join(format!("run-0-{}.png", f.name())))?;
    }
    Ok(())
}

/// Run 0 of a group, if it arrived.
pub fn run_zero<'a>(runs: &[&'a RunAnalysis]) -> Option<&'a RunAnalysis> {
    runs.iter().copied().find(|r| run_index(r) == Some(0))
}
