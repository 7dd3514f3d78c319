//! `gran-node bench --scaling`: the MD engine's cost per collision against N.
//!
//! Owns: elastic equilibrium runs at n = 0.05 and 0.0125 for N = 4000 ... 256 000 (a warm-up
//! of 2 tau, then at least 10 tau: 20 collisions per disk, and 10^6 collisions at least), timed in CPU seconds
//! over the whole run like `gran-node bench`, and their files: `scaling.csv`, `table.md`
//! and the chart `ns_per_collision` (against N, one line per density), headed by the
//! machine's CPU model and cache sizes.

use crate::config::{EngineKind, Scene};
use crate::engine::md::Md;
use crate::figures::chart::{self, Chart, Corner, Mark, Series};
use crate::node::bench::baseline::child_row;
use crate::node::bench::{BenchRow, bench_one};
use crate::node::load;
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

/// Runs the benchmark and writes `out/scaling/`. With a `baseline` binary, every point
/// runs as a child process of that binary and of this one, `runs` times alternating
/// which goes first; each point keeps the repetition of median CPU time.
pub fn run(
    nodes: &Path,
    out: &Path,
    quick: bool,
    baseline: Option<&Path>,
    runs: u32,
) -> anyhow::Result<()> {
    let base = load(&nodes.join("small-elastic.toml"), EngineKind::Md)?.remove(0);
    let sizes = if quick { &SIZES[..2] } else { &SIZES[..] };
    let (mut rows, mut old) = (Vec::new(), Vec::new());
    let work = std::env::temp_dir().join(format!("gran-node-scaling-{}", std::process::id()));
    for n in DENSITIES {
        for &big_n in sizes {
            let s = scene(&base, n, big_n);
            let Some(b) = baseline else {
                rows.push(bench_one(&s, 0)?);
                continue;
            };
            std::fs::create_dir_all(&work)
                .with_context(|| format!("creating {}", work.display()))?;
            let (this, that) = side_by_side(b, &s, &work, runs)?;
            rows.push(with_memory(this, &s)?);
            old.push(that);
            println!(
                "{}",
                speedup_line(&rows[rows.len() - 1], &old[old.len() - 1])
            );
        }
    }
    let _ = std::fs::remove_dir_all(&work);
    write(&out.join("scaling"), &rows, &old, baseline)
}

/// `runs` repetitions of scene `s` by this binary and `b`, alternating which runs
/// first: the rows of median CPU time (this, baseline).
fn side_by_side(
    b: &Path,
    s: &Scene,
    work: &Path,
    runs: u32,
) -> anyhow::Result<(BenchRow, BenchRow)> {
    let this = std::env::current_exe().context("locating this binary")?;
    let (mut mine, mut theirs) = (Vec::new(), Vec::new());
    for k in 0..runs.max(1) {
        if k % 2 == 0 {
            theirs.push(child_row(b, s, work)?);
            mine.push(child_row(&this, s, work)?);
        } else {
            mine.push(child_row(&this, s, work)?);
            theirs.push(child_row(b, s, work)?);
        }
        let (a, o) = (&mine[mine.len() - 1], &theirs[theirs.len() - 1]);
        eprintln!(
            "  {} repetition {}: {:.2} s, baseline {:.2} s",
            s.name,
            k + 1,
            a.cpu_seconds,
            o.cpu_seconds
        );
    }
    Ok((median(mine), median(theirs)))
}

/// The row of median CPU time (the upper one of an even count).
fn median(mut rows: Vec<BenchRow>) -> BenchRow {
    rows.sort_by(|a, b| a.cpu_seconds.total_cmp(&b.cpu_seconds));
    let k = rows.len() / 2;
    rows.swap_remove(k)
}

fn write(dir: &Path, rows: &[BenchRow], old: &[BenchRow], b: Option<&Path>) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let m = machine();
    let mut text = table(rows, &m);
    let mut files = vec![("scaling.csv", csv(rows))];
    if let Some(b) = b {
        let _ = writeln!(
            text,
            "
Baseline `{}`, same points, same session:
",
            b.display()
        );
        text += &table(old, &m)
            .split_once("\n\n")
            .map_or(String::new(), |p| p.1.into());
        text += &speedups(rows, old);
        files.push(("baseline.csv", csv(old)));
    }
    files.push(("table.md", text.clone()));
    for (name, t) in files {
        let p = dir.join(name);
        std::fs::write(&p, t).with_context(|| format!("writing {}", p.display()))?;
    }
    chart::render(&ns_chart(rows, old, &m), &dir.join("ns_per_collision"))?;
    println!("{text}");
    println!("wrote {}", dir.display());
    Ok(())
}

/// Fills in what a child run's JSON does not say: cells per side and bytes per disk of
/// this build's engine for the scene.
fn with_memory(mut r: BenchRow, s: &Scene) -> anyhow::Result<BenchRow> {
    let md = Md::new(s.md_params(0))?;
    (r.cells, r.bytes_per_disk) = (md.cells_per_side(), md.bytes_per_disk());
    Ok(r)
}

fn speedup_line(new: &BenchRow, old: &BenchRow) -> String {
    format!(
        "n = {}, N = {}: {:.0} ns/collision against the baseline's {:.0} ({:.2}x)",
        new.density,
        new.particles,
        ns_per_collision(new),
        ns_per_collision(old),
        ns_per_collision(old) / ns_per_collision(new)
    )
}

fn speedups(rows: &[BenchRow], old: &[BenchRow]) -> String {
    let mut s = String::from(
        "\n| n | N | ns / collision | baseline ns / collision | speed-up |\n|---|---|---|---|---|\n",
    );
    for (r, o) in rows.iter().zip(old) {
        let (a, b) = (ns_per_collision(r), ns_per_collision(o));
        let _ = writeln!(
            s,
            "| {} | {} | {a:.0} | {b:.0} | {:.2} |",
            r.density,
            r.particles,
            b / a
        );
    }
    for (name, set) in [("this build", rows), ("baseline", old)] {
        for n in DENSITIES {
            let mine: Vec<&BenchRow> = set.iter().filter(|r| r.density == n).collect();
            if let (Some(a), Some(b)) = (mine.first(), mine.last()) {
                let ratio = ns_per_collision(b) / ns_per_collision(a);
                let _ = writeln!(
                    s,
                    "\n{name}, n = {n}: ns/collision at N = {} over N = {}: {ratio:.2} (target 1.5)",
                    b.particles, a.particles
                );
            }
        }
    }
    s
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
            (r.cells.to_string(), shown_or_dash(r.cells > 0, r.cells)),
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
        ("bytes_per_disk", "B / disk", {
            let (full, shown) = f(r.bytes_per_disk, 0);
            (full, shown_or_dash(r.bytes_per_disk.is_finite(), shown))
        }),
    ];
    cols.map(|(c, t, (full, shown))| (c, t, full, shown))
}

/// `v` as the table shows it, or a dash where a baseline run does not report it.
fn shown_or_dash(known: bool, v: impl std::fmt::Display) -> String {
    if known { v.to_string() } else { "—".into() }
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

fn ns_chart(rows: &[BenchRow], old: &[BenchRow], machine: &str) -> Chart {
    let mut series = Vec::new();
    for (set, tag, mark) in [(rows, "", Mark::Dots), (old, ", baseline", Mark::Line)] {
        for (k, &n) in DENSITIES.iter().enumerate() {
            let points: Vec<(f64, f64, f64)> = set
                .iter()
                .filter(|r| r.density == n)
                .map(|r| (r.particles as f64, ns_per_collision(r), 0.0))
                .collect();
            if !points.is_empty() {
                let label = format!("n = {n}{tag}");
                series.push(Series {
                    label,
                    points,
                    mark,
                    color: k,
                });
            }
        }
    }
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
