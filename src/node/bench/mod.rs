//! `gran-node bench`: collisions per CPU-second of the MD engine over whole runs.
//!
//! Owns: the speed benchmark. CPU time (user + sys of this process) is the clock, since
//! these machines are shared; the figure covers the whole run, random start and
//! warm-up included, with no observer attached.

pub(crate) mod baseline;
pub(crate) mod bus;
pub(crate) mod dsmc;
pub(crate) mod scaling;
pub(crate) mod sweep;

use crate::config::{EngineKind, Scene};
use crate::node::load;
use anyhow::Context;
use cpu_time::ProcessTime;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// Arguments of `gran-node bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Scene or suite files to benchmark (run 0 of each scene). Default: the MD paper
    /// scenes (nodes/paper-md-n0.05.toml and nodes/paper-md-n0.0125.toml), or
    /// nodes/paper-dsmc.toml with --dsmc.
    #[arg(long = "scene", short = 's', value_name = "FILE")]
    scenes: Vec<PathBuf>,
    /// Override the length of the inelastic part (tau).
    #[arg(long, value_name = "TAU")]
    tau_max: Option<f64>,
    /// Runs per scene (replicas 0..R): whole-run rates vary from run to run with how
    /// the clustering develops, so average a few. With --bus, or --scaling beside
    /// --baseline: repetitions, alternating which binary goes first (medians).
    #[arg(long, default_value_t = 1, value_name = "R")]
    runs: u32,
    /// Override the neighbour-cell side (sigma).
    #[arg(long, value_name = "SIGMA")]
    cell_size: Option<f64>,
    /// Instead: the bus benchmark (engine alone, alone beside a busy core, and with
    /// router and recorder; recorder and replay throughput) on run 0 of the first
    /// scene, repeated --runs times (medians), beside --baseline BIN if given.
    #[arg(long)]
    bus: bool,
    /// Instead: the DSMC benchmark on run 0 of the first scene (default
    /// nodes/paper-dsmc.toml when no --scene is given), on 1 thread and on --threads.
    #[arg(long)]
    dsmc: bool,
    /// Threads for the DSMC benchmark's parallel run (default: one per core).
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Instead: time the analysis of this recording (collision records/s and snapshot
    /// particle rows/s), to compare with the time the engine took to produce it.
    #[arg(long, value_name = "FILE")]
    analyze: Option<PathBuf>,
    /// Append the result rows to this CSV file.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Instead: speed-against-accuracy and stability sweeps (repeatable): every point a
    /// real run; writes OUT/<sweep>/points.csv, charts (SVG, PNG) and index.html.
    #[arg(long, value_enum, value_name = "SWEEP")]
    sweep: Vec<crate::node::sweep::plan::Sweep>,
    /// Output folder of the sweeps.
    #[arg(long, default_value = "bench-out", value_name = "DIR")]
    out: PathBuf,
    /// Instead: the MD scaling benchmark (elastic, n = 0.05 and 0.0125, N = 4000 to
    /// 256000): ns per collision and per event against N; writes OUT/scaling/.
    #[arg(long)]
    scaling: bool,
    /// --scaling and --bus: also run every point with this gran-node binary (an older
    /// build, e.g. a commit built in a git worktree), as child processes of both builds.
    #[arg(long, value_name = "BIN")]
    baseline: Option<PathBuf>,
    /// Sweeps and --scaling: a corner of each grid with fewer particles and runs (a
    /// minute or so; --scaling: N = 4000 and 16000 only).
    #[arg(long)]
    quick: bool,
    /// Sweeps: the folder holding the shipped scenes they start from.
    #[arg(long, default_value = "nodes", value_name = "DIR")]
    nodes: PathBuf,
}

/// One benchmark result.
#[derive(Debug, Clone)]
pub struct BenchRow {
    /// Scene name.
    pub scene: String,
    /// Replica index.
    pub run: u32,
    /// Disks.
    pub particles: usize,
    /// Density.
    pub density: f64,
    /// Cells per side.
    pub cells: u32,
    /// Binary collisions of the run.
    pub collisions: u64,
    /// Cell crossings per collision.
    pub crossings_per_collision: f64,
    /// CPU seconds of the whole run.
    pub cpu_seconds: f64,
    /// Wall seconds of the whole run.
    pub wall_seconds: f64,
    /// Memory per disk.
    pub bytes_per_disk: f64,
}

impl BenchRow {
    /// Collisions per CPU-second.
    pub fn rate(&self) -> f64 {
        self.collisions as f64 / self.cpu_seconds
    }
}

/// Runs `gran-node bench`.
pub fn main(a: &BenchArgs) -> anyhow::Result<ExitCode> {
    let defaults: &[&str] = if a.dsmc {
        &["nodes/paper-dsmc.toml"]
    } else {
        &["nodes/paper-md-n0.05.toml", "nodes/paper-md-n0.0125.toml"]
    };
    let scenes: Vec<PathBuf> = if a.scenes.is_empty() {
        defaults.iter().map(PathBuf::from).collect()
    } else {
        a.scenes.clone()
    };
    if a.baseline.is_some() && !a.scaling && !a.bus {
        return Err(
            crate::node::BadInput("--baseline BIN goes with --scaling or --bus".into()).into(),
        );
    }
    if !a.sweep.is_empty() {
        crate::node::bench::sweep::run(&a.sweep, &a.nodes, &a.out, a.quick)?;
        return Ok(ExitCode::SUCCESS);
    }
    if a.scaling {
        crate::node::bench::scaling::run(&a.nodes, &a.out, a.quick, a.baseline.as_deref(), a.runs)?;
        return Ok(ExitCode::SUCCESS);
    }
    if a.bus {
        crate::node::bench::bus::run(&scenes[0], a.runs, a.baseline.as_deref())?;
        return Ok(ExitCode::SUCCESS);
    }
    if let Some(f) = &a.analyze {
        return bench_analyze(f);
    }
    if a.dsmc {
        let threads = a.threads.unwrap_or_else(rayon::current_num_threads);
        crate::node::bench::dsmc::run(&scenes[0], a.tau_max, threads)?;
        return Ok(ExitCode::SUCCESS);
    }
    let mut rows = Vec::new();
    for path in &scenes {
        for mut scene in load(path, EngineKind::Md)? {
            if let Some(t) = a.tau_max {
                scene.tau_max = t;
            }
            if a.cell_size.is_some() {
                scene.md.cell_size = a.cell_size;
            }
            for k in 0..a.runs {
                rows.push(bench_one(&scene, k)?);
            }
        }
    }
    summarize(&rows);
    if let Some(path) = &a.csv {
        append_csv(path, &rows).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(ExitCode::SUCCESS)
}

/// Runs replica `k` of `scene` with no observer and times it.
pub(super) fn bench_one(scene: &Scene, k: u32) -> anyhow::Result<BenchRow> {
    match scene.dimension {
        crate::config::Dimension::Two => bench_in::<glam::DVec2>(scene, k),
        crate::config::Dimension::Three => bench_in::<glam::DVec3>(scene, k),
    }
}

/// [`bench_one`] in `V::D` dimensions.
fn bench_in<V: crate::engine::Vector>(scene: &Scene, k: u32) -> anyhow::Result<BenchRow> {
    let cpu = ProcessTime::now();
    let wall = Instant::now();
    let mut md = crate::engine::md::MdCore::<V>::new(scene.md_params(k))?;
    let r = md.run(&mut ());
    let row = BenchRow {
        scene: scene.name.clone(),
        run: k,
        particles: scene.particles,
        density: scene.density,
        cells: md.cells_per_side(),
        collisions: r.events.collisions,
        crossings_per_collision: r.events.crossings as f64 / r.events.collisions as f64,
        cpu_seconds: cpu.elapsed().as_secs_f64(),
        wall_seconds: wall.elapsed().as_secs_f64(),
        bytes_per_disk: r.bytes_per_disk,
    };
    println!(
        "{} run {k}: N = {}, n = {}, {} collisions (tau {:.0}), {:.3} M collisions/CPU-s, \
         {:.2} s CPU, {:.2} s wall, {:.2} crossings/collision, {:.0} B/disk, {}^{} cells",
        row.scene,
        row.particles,
        row.density,
        row.collisions,
        r.tau,
        row.rate() / 1e6,
        row.cpu_seconds,
        row.wall_seconds,
        row.crossings_per_collision,
        row.bytes_per_disk,
        row.cells,
        V::D
    );
    Ok(row)
}

/// Per scene: collisions over CPU seconds summed over its runs.
fn summarize(rows: &[BenchRow]) {
    let mut names: Vec<&str> = rows.iter().map(|r| r.scene.as_str()).collect();
    names.dedup();
    for name in names {
        let mine: Vec<&BenchRow> = rows.iter().filter(|r| r.scene == name).collect();
        let coll: u64 = mine.iter().map(|r| r.collisions).sum();
        let cpu: f64 = mine.iter().map(|r| r.cpu_seconds).sum();
        let (lo, hi) = mine.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), r| {
            (lo.min(r.rate()), hi.max(r.rate()))
        });
        println!(
            "{name}: {} runs, {:.3} M collisions/CPU-s overall (runs {:.3} to {:.3}), \
             {:.1} CPU-s per run",
            mine.len(),
            coll as f64 / cpu / 1e6,
            lo / 1e6,
            hi / 1e6,
            cpu / mine.len() as f64
        );
    }
}

fn append_csv(path: &PathBuf, rows: &[BenchRow]) -> std::io::Result<()> {
    let new = !path.exists();
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)?;
    if new {
        writeln!(
            f,
            "scene,particles,density,cells,collisions,crossings_per_collision,cpu_seconds,wall_seconds,collisions_per_cpu_second,bytes_per_disk"
        )?;
    }
    for r in rows {
        writeln!(
            f,
            "{},{},{},{},{},{},{},{},{},{}",
            r.scene,
            r.particles,
            r.density,
            r.cells,
            r.collisions,
            r.crossings_per_collision,
            r.cpu_seconds,
            r.wall_seconds,
            r.rate(),
            r.bytes_per_disk
        )?;
    }
    Ok(())
}

/// Times reading and analysing a recording.
fn bench_analyze(path: &std::path::Path) -> anyhow::Result<ExitCode> {
    use crate::protocol::Body;
    use crate::protocol::ledger::Outcome;
    let cpu = ProcessTime::now();
    let wall = Instant::now();
    let f = crate::node::open_recording(path)?;
    let mut an = crate::analysis::Analyzer::default();
    let (mut records, mut rows, mut bytes) = (0u64, 0u64, 0u64);
    for m in crate::record::read(std::io::BufReader::new(f)) {
        let m = m.with_context(|| path.display().to_string())?;
        bytes += m.data.len() as u64;
        let adm = an.add(&m.key, &m.data);
        match &adm.outcome {
            Outcome::Fresh {
                body: Body::CollisionBatch(c),
                ..
            } => records += c.count() as u64,
            Outcome::Fresh {
                body: Body::Snapshot(s),
                ..
            } => rows += s.count() as u64,
            _ => {}
        }
    }
    let groups = an.groups();
    for ((scene, engine), runs) in &groups {
        let _ = crate::analysis::summary::summary(scene, engine, runs);
    }
    let (c, w) = (cpu.elapsed().as_secs_f64(), wall.elapsed().as_secs_f64());
    println!(
        "analyzed {}: {:.0} MB, {records} collision records, {rows} snapshot rows in {c:.2} CPU-s \
         ({w:.2} s wall): {:.2} M records/s, {:.2} M rows/s",
        path.display(),
        bytes as f64 / 1e6,
        records as f64 / c / 1e6,
        rows as f64 / c / 1e6
    );
    Ok(ExitCode::SUCCESS)
}
