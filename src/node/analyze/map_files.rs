//! The field-map files `gran-node analyze` writes.
//!
//! Owns: per run, `<scene>/<engine>/maps/run-K-density.png` and `run-K-vorticity.png`
//! (strips at the full-dump times, or at tau = 0, 25, 50, 75, 100, 150, 200 on the
//! 30 x 30 grid where only cell sums came), and `run-K-density.gif` and
//! `run-K-vorticity.gif` over every snapshot (run 0 only unless all are asked for); for
//! a 3D run the same for each view, `run-K-slice-<field>` (the mid-plane slice) and
//! `run-K-projection-<field>` (the projection along z; vorticity as a magnitude); and
//! the overlay strips of run 0 of every scene and engine, one row each, in
//! `figures/maps/` (`run-0-<field>.png` for the 2D groups, `run-0-slice-<field>.png`
//! for the 3D ones).

use crate::analysis::maps::FieldMap;
use crate::analysis::run::RunAnalysis;
use crate::figures::maps::{Field, StripRow, animation, panels, strips};
use crate::theory::Dim;
use anyhow::Context;
use std::collections::BTreeMap;
use std::path::Path;

/// The two fields, in file order.
const FIELDS: [Field; 2] = [Field::Density, Field::Vorticity];

/// A run's views: file-name part, name in titles, fine and coarse maps.
type View<'a> = (
    &'static str,
    &'static str,
    Vec<&'a FieldMap>,
    Vec<&'a FieldMap>,
);

fn all<'a>(
    fine: &'a BTreeMap<i64, FieldMap>,
    coarse: &'a BTreeMap<i64, FieldMap>,
) -> (Vec<&'a FieldMap>, Vec<&'a FieldMap>) {
    (fine.values().collect(), coarse.values().collect())
}

fn views(r: &RunAnalysis) -> Vec<View<'_>> {
    let m = &r.maps;
    if r.dim() == Dim::Three {
        let (f, c) = all(&m.fine, &m.coarse);
        let (pf, pc) = all(&m.projected_fine, &m.projected);
        vec![
            ("slice-", "mid-plane slice", f, c),
            ("projection-", "projection", pf, pc),
        ]
    } else {
        let (f, c) = all(&m.fine, &m.coarse);
        vec![("", "", f, c)]
    }
}

/// The panels of a strip of fine and coarse maps (tau >= 0).
fn strip_of<'a>(fine: &[&'a FieldMap], coarse: &[&'a FieldMap]) -> Vec<&'a FieldMap> {
    let fine: Vec<&FieldMap> = fine.iter().copied().filter(|m| m.tau >= 0.0).collect();
    let coarse: Vec<&FieldMap> = coarse.iter().copied().filter(|m| m.tau >= 0.0).collect();
    panels(&fine, &coarse)
}

/// The panels of a run's first view's strip (the plane of disks, the slice of spheres).
fn first_strip(r: &RunAnalysis) -> Vec<&FieldMap> {
    let v = views(r);
    v.first().map_or(vec![], |(_, _, f, c)| strip_of(f, c))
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
        for (file, name, fine, coarse) in views(r) {
            let shown = strip_of(&fine, &coarse);
            if shown.is_empty() {
                continue;
            }
            let title = match name {
                "" => format!("{scene} ({engine}), run {k}"),
                _ => format!("{scene} ({engine}), run {k}, {name}"),
            };
            for f in FIELDS {
                let row: StripRow = (format!("{title}: {}", f.name()), shown.clone());
                let stem = format!("run-{k}-{file}{}", f.name());
                strips(&[row], f, &maps.join(format!("{stem}.png")))?;
                if k == 0 || all_gifs {
                    animation(&coarse, f, &title, &maps.join(format!("{stem}.gif")))?;
                }
            }
        }
    }
    Ok(())
}

/// Writes `out/figures/maps/run-0-<field>.png` (2D groups) and `run-0-slice-<field>.png`
/// (3D groups): run 0 of every group of that dimension, a row each (a signed vorticity
/// and a magnitude share no colour scale).
pub fn write_overlay(out: &Path, groups: &[(String, String, &RunAnalysis)]) -> anyhow::Result<()> {
    for (dim, file) in [(Dim::Two, ""), (Dim::Three, "slice-")] {
        let rows: Vec<StripRow> = groups
            .iter()
            .filter(|(_, _, r)| r.dim() == dim)
            .map(|(s, e, r)| (format!("{s} ({e}), run 0"), first_strip(r)))
            .filter(|row| !row.1.is_empty())
            .collect();
        if rows.len() < 2 {
            continue;
        }
        let dir = out.join("figures").join("maps");
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        for f in FIELDS {
            strips(&rows, f, &dir.join(format!("run-0-{file}{}.png", f.name())))?;
        }
    }
    Ok(())
}

/// Run 0 of a group, if it arrived.
pub fn run_zero<'a>(runs: &[&'a RunAnalysis]) -> Option<&'a RunAnalysis> {
    runs.iter().copied().find(|r| run_index(r) == Some(0))
}
