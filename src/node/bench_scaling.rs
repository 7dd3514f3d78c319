//! `gran-node bench --scaling`: the MD engine's cost per collision against N.
//!
//! Owns: elastic equilibrium runs at n = 0.05 and 0.0125 for N = 4000 ... 256 000 (a warm-up
//! of 2 tau, then at least 10 tau: 20 collisions per disk, and 10^6 collisions at least), timed in CPU seconds
//! over the whole run like `gran-node bench`, and their files: `scaling.csv`, `table.md`
//! and the chart `ns_per_collision` (against N, one line per density), headed by the
//! machine's CPU model and cache sizes.

use super::bench::{BenchRow, bench_one};
use super::load;
use crate::config::{EngineKind, Scene};
use crate::figures::chart::{self, Chart, Corner, Mark, Series};
use crate::theory;
use anyhow::Context;
use std::fmt::Write as _;
use std::path::Path;

/// Densities of the scaling benchmark.
pub const DENSITIES: [f64; 2] = [0.05, 0.0125];
/// Disk counts (`--quick`: the first two).
pub const SIZES: [usize; 4] = [4000, 16000, 64000, 256_000];

/// The elastic scene of `n_disks` disks at density `n`, from `base`.
fn scene(base: &Scene, n: f64, n_disks: usize) -> Scene {
    let mut s = base.clone();
    s.name = format!("scaling-n{n}-N{n_disks}");
    s.density = n;
    s.particles = n_disks;
    s.box_side = (n_disks as f64 / n).sqrt();
    s.box_mfp = s.box_side / theory::lambda_h(n);
    s.restitution = 1.0;
    s.warmup_tau = 2.0;
    // At least 20 collisions per disk, and at least 10^6 collisions to time.
    s.tau_max = (1e6 / n_disks as f64).max(10.0);
    s.md.cell_size = None;
    s
}

/// The machine: CPU model and cache sizes (Linux's /proc and /sys).
pub fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|p| p.1.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let caches: Vec<String> = (0..4)
        .filter_map(|i| {
            let d = format!("/sys/devices/system/cpu/cpu0/cache/index{i}");
            let read = |f: &str| std::fs::read_to_string(format!("{d}/{f}")).ok();
            let (level, kind, size) = (read("level")?, read("type")?, read("size")?);
            Some(format!("L{} {} {}", level.trim(), kind.trim(), size.trim()))
        })
        .collect();
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    format!("{cpu}, {cores} cores; {}", caches.join(", "))
}

/// Runs the benchmark and writes `out/scaling/`.
pub fn run(nodes: &Path, out: &Path, quick: bool) -> anyhow::Result<()> {
    let base = load(&nodes.join("small-elastic.toml"), EngineKind::Md)?.remove(0);
    let sizes = if quick { &SIZES[..2] } else { &SIZES[..] };
    let mut rows = Vec::new();
    for n in DENSITIES {
        for &big_n in sizes {
            rows.push(bench_one(&scene(&base, n, big_n), 0)?);
        }
    }
    let dir = out.join("scaling");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let m = machine();
    for (name, text) in [("scaling.csv", csv(&rows)), ("table.md", table(&rows, &m))] {
        let p = dir.join(name);
        std::fs::write(&p, text).with_context(|| format!("writing {}", p.display()))?;
    }
    chart::render(&ns_chart(&rows, &m), &dir.join("ns_per_collision"))?;
    println!("{}", table(&rows, &m));
    println!("wrote {}", dir.display());
    Ok(())
}

fn ns_per_collision(r: &BenchRow) -> f64 {
    r.cpu_seconds * 1e9 / r.collisions as f64
}

fn ns_per_event(r: &BenchRow) -> f64 {
    ns_per_collision(r) / (1.0 + r.crossings_per_collision)
}

/// The columns of one row: name in the CSV, heading in the table, and the value (full
/// precision, as the table shows it).
fn columns(r: &BenchRow) -> [(&'static str, &'static str, String, String); 9] {
    let f = |v: f64, d: usize| (v.to_string(), format!("{v:.d$}"));
    let cols = [
        (
            "density",
            "n",
            (r.density.to_string(), r.density.to_string()),
        ),
        (
            "particles",
            "N",
            (r.particles.to_string(), r.particles.to_string()),
        ),
        (
            "cells_per_side",
            "cells",
            (r.cells.to_string(), r.cells.to_string()),
        ),
        (
            "collisions",
            "collisions",
            (r.collisions.to_string(), r.collisions.to_string()),
        ),
        (
            "crossings_per_collision",
            "crossings / collision",
            f(r.crossings_per_collision, 2),
        ),
        ("cpu_s", "CPU s", f(r.cpu_seconds, 2)),
        (
            "ns_per_collision",
            "ns / collision",
            f(ns_per_collision(r), 0),
        ),
        ("ns_per_event", "ns / event", f(ns_per_event(r), 0)),
        ("bytes_per_disk", "B / disk", f(r.bytes_per_disk, 0)),
    ];
    cols.map(|(c, t, (full, shown))| (c, t, full, shown))
}

fn csv(rows: &[BenchRow]) -> String {
    let Some(first) = rows.first() else {
        return String::new();
    };
    let head: Vec<&str> = columns(first).iter().map(|c| c.0).collect();
    let mut s = head.join(",") + "\n";
    for r in rows {
        let v: Vec<String> = columns(r).into_iter().map(|c| c.2).collect();
        let _ = writeln!(s, "{}", v.join(","));
    }
    s
}

fn table(rows: &[BenchRow], machine: &str) -> String {
    let mut s = format!("Machine: {machine}.\n\n");
    let Some(first) = rows.first() else {
        return s;
    };
    let head: Vec<&str> = columns(first).iter().map(|c| c.1).collect();
    let _ = writeln!(
        s,
        "| {} |\n|{}",
        head.join(" | "),
        "---|".repeat(head.len())
    );
    for r in rows {
        let v: Vec<String> = columns(r).into_iter().map(|c| c.3).collect();
        let _ = writeln!(s, "| {} |", v.join(" | "));
    }
    s
}

fn ns_chart(rows: &[BenchRow], machine: &str) -> Chart {
    let series = DENSITIES
        .iter()
        .enumerate()
        .map(|(k, &n)| Series {
            label: format!("n = {n}"),
            points: rows
                .iter()
                .filter(|r| r.density == n)
                .map(|r| (r.particles as f64, ns_per_collision(r), 0.0))
                .collect(),
            mark: Mark::Dots,
            color: k,
        })
        .collect();
    Chart {
        title: format!(
            "MD cost per collision, {}",
            machine.split([',', ';']).next().unwrap_or("")
        ),
        x: "disks N".into(),
        y: "CPU ns per collision".into(),
        log_x: true,
        log_y: true,
        x_range: None,
        series,
        legend: Corner::UpperLeft,
    }
}
