//! `gran-node md`: run the MD engine on a scene and summarise each run.
//!
//! Owns: the MD process until the transport exists: progress on a terminal, a one-line
//! summary per run on stdout, and (with `--out`) a per-snapshot CSV and a JSON report.
//! Disks and spheres go through the same code (generic over the engine's [`Vector`]).

use crate::bus::publish;
use crate::config::{Dimension, EngineKind, Scene};
use crate::engine::md::{MdCore, Outcome, RunReport};
use crate::engine::{Control, Observer, Snapshot, Vector};
use crate::node::{EXIT_COLLAPSE, progress};
use anyhow::Context;
use glam::{DVec2, DVec3};
use indicatif::ProgressBar;
use serde::Serialize;
use std::io::Write;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

/// Arguments of `gran-node md`.
#[derive(Debug, clap::Args)]
pub struct MdArgs {
    #[command(flatten)]
    engine: crate::node::engines::args::EngineArgs,
}

/// Forwards everything to two observers; stops when either asks.
pub(super) struct Both<'a, A, B>(pub(super) &'a mut A, pub(super) &'a mut B);

impl<V: Vector, A: Observer<V>, B: Observer<V>> Observer<V> for Both<'_, A, B> {
    fn on_collision(&mut self, c: &crate::engine::CollisionRecord<V>) {
        self.0.on_collision(c);
        self.1.on_collision(c);
    }
    fn on_snapshot(&mut self, s: &Snapshot<'_, V>) -> Control {
        let (a, b) = (self.0.on_snapshot(s), self.1.on_snapshot(s));
        if a == Control::Stop || b == Control::Stop {
            Control::Stop
        } else {
            Control::Continue
        }
    }
    fn wants_collisions(&self) -> bool {
        self.0.wants_collisions() || self.1.wants_collisions()
    }
}

/// One row per snapshot.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Row {
    /// Tau of the snapshot.
    pub tau: f64,
    /// Real time since the start of the run.
    pub time: f64,
    /// Binary collisions so far.
    pub collisions: u64,
    /// Temperature (T(0) = 1).
    pub temperature: f64,
    /// Kurtosis coefficient a2.
    pub a2: f64,
}

/// Collects the snapshot rows and drives the progress bar.
pub(super) struct Collector {
    pub(super) rows: Vec<Row>,
    pub(super) bar: ProgressBar,
    pub(super) start: Instant,
}

impl Collector {
    /// A collector whose bar counts the snapshots of replica `k` of `scene`: one every
    /// `every` over `tau` (warm-up and inelastic part), the one at the start included.
    pub(super) fn for_run(scene: &Scene, k: u32, tau: f64, every: f64) -> Self {
        let snapshots = (tau / every).floor() as u64 + 1;
        Collector {
            rows: Vec::new(),
            bar: progress::run_bar(&format!("{} run {k}", scene.name), snapshots),
            start: Instant::now(),
        }
    }
}

impl<V: Vector> Observer<V> for Collector {
    fn on_snapshot(&mut self, s: &Snapshot<'_, V>) -> Control {
        self.rows.push(Row {
            tau: s.tau,
            time: s.time,
            collisions: s.collisions,
            temperature: s.temperature(),
            a2: s.a2(),
        });
        let rate = s.collisions as f64 / self.start.elapsed().as_secs_f64().max(1e-9);
        self.bar.set_message(format!(
            "tau {:.1}, {:.0} k collisions/s",
            s.tau,
            rate / 1e3
        ));
        self.bar.inc(1);
        Control::Continue
    }
    fn wants_collisions(&self) -> bool {
        false
    }
}

/// The JSON report of one run.
#[derive(Debug, Serialize)]
struct RunJson<'a> {
    scene: &'a str,
    run: u32,
    seed: u64,
    particles: usize,
    outcome: String,
    collisions: u64,
    crossings: u64,
    tau: f64,
    time: f64,
    temperature: f64,
    tc_elastic_fraction: f64,
    max_overlap: f64,
    overlaps: u64,
    wall_seconds: f64,
    collisions_per_second: f64,
}

/// Runs `gran-node md`.
pub fn main(a: &MdArgs) -> anyhow::Result<ExitCode> {
    let plan = a.engine.plan(EngineKind::Md)?;
    let mut code = ExitCode::SUCCESS;
    for (scene, runs) in &plan.runs {
        for &k in runs {
            if !run_one(scene, k, a.engine.out.as_deref(), plan.bus())? {
                code = ExitCode::from(EXIT_COLLAPSE);
            }
        }
    }
    plan.close();
    Ok(code)
}

/// Runs replica `k`, publishing it on `session` if given; false if it collapsed.
fn run_one(
    scene: &Scene,
    k: u32,
    out: Option<&Path>,
    bus: crate::node::engines::args::Bus<'_>,
) -> anyhow::Result<bool> {
    match scene.dimension {
        Dimension::Two => run_in::<DVec2>(scene, k, out, bus),
        Dimension::Three => run_in::<DVec3>(scene, k, out, bus),
    }
}

/// [`run_one`] in `V::D` dimensions.
fn run_in<V: Vector>(
    scene: &Scene,
    k: u32,
    out: Option<&Path>,
    bus: crate::node::engines::args::Bus<'_>,
) -> anyhow::Result<bool>
where
    publish::Stream: Observer<V>,
{
    let p = scene.md_params(k);
    let mut md =
        MdCore::<V>::new(p).with_context(|| format!("{}: run {k}", scene.path.display()))?;
    let mut c = Collector::for_run(scene, k, p.warmup_tau + p.tau_max, p.snapshot_every);
    let report = match bus {
        None => md.run(&mut c),
        Some((s, watch, queue)) => {
            let mut stream = publish::stream(s, scene, EngineKind::Md, k, watch, queue)?;
            let report = md.run(&mut Both(&mut c, &mut stream));
            let (code, diag) = outcome_code(&report.outcome);
            let sink =
                stream.finish(code, report.events.collisions, report.tc_fraction(), &diag)?;
            sink.close()
                .with_context(|| format!("{} run {k}", scene.name))?;
            report
        }
    };
    c.bar.finish_and_clear();
    let wall = c.start.elapsed().as_secs_f64();
    println!("{}", summary_line(scene, k, &report, wall));
    if let Outcome::Collapsed(info) = report.outcome {
        eprintln!("gran-node: {}: run {k}: {info}", scene.path.display());
    }
    if report.overlaps > 0 {
        eprintln!(
            "gran-node: warning: {} run {k}: {} overlapping pairs at snapshots, deepest {:e} sigma",
            scene.name, report.overlaps, report.max_overlap
        );
    }
    if let Some(dir) = out {
        write_outputs(dir, scene, k, &report, &c.rows, wall)?;
    }
    Ok(!matches!(report.outcome, Outcome::Collapsed(_)))
}

/// The RunEnd outcome code and diagnostic of an outcome.
fn outcome_code(o: &Outcome) -> (u8, String) {
    match o {
        Outcome::Completed => (0, String::new()),
        Outcome::Stopped => (1, String::new()),
        Outcome::Collapsed(c) => (2, c.to_string()),
        Outcome::Stalled => (3, "no event left".into()),
    }
}

fn outcome_name(o: &Outcome) -> &'static str {
    match o {
        Outcome::Completed => "completed",
        Outcome::Stopped => "stopped",
        Outcome::Collapsed(_) => "collapsed",
        Outcome::Stalled => "stalled",
    }
}

fn summary_line(scene: &Scene, k: u32, r: &RunReport, wall: f64) -> String {
    format!(
        "{} run {k} (seed {}): {} at tau {:.3}, {} collisions, T = {:.4e}, \
         TC-elastic {:.3e}, overlaps {}, {:.1} s, {:.0} k collisions/s",
        scene.name,
        scene.run_seed(k),
        outcome_name(&r.outcome),
        r.tau,
        r.events.collisions,
        r.temperature,
        r.tc_fraction(),
        r.overlaps,
        wall,
        r.events.collisions as f64 / wall.max(1e-9) / 1e3
    )
}

/// Writes `DIR/<scene>/<engine>/run-K.csv` (one row per snapshot).
pub(super) fn write_rows(dir: &Path, k: u32, rows: &[Row]) -> anyhow::Result<()> {
    let csv = dir.join(format!("run-{k}.csv"));
    let mut f = std::io::BufWriter::new(
        std::fs::File::create(&csv).with_context(|| format!("creating {}", csv.display()))?,
    );
    writeln!(f, "tau,time,collisions,temperature,a2")?;
    for x in rows {
        writeln!(
            f,
            "{},{},{},{},{}",
            x.tau, x.time, x.collisions, x.temperature, x.a2
        )?;
    }
    f.flush()
        .with_context(|| format!("writing {}", csv.display()))
}

fn write_outputs(
    dir: &Path,
    scene: &Scene,
    k: u32,
    r: &RunReport,
    rows: &[Row],
    wall: f64,
) -> anyhow::Result<()> {
    let dir = dir.join(&scene.name).join(EngineKind::Md.as_str());
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    write_rows(&dir, k, rows)?;
    let json = RunJson {
        scene: &scene.name,
        run: k,
        seed: scene.run_seed(k),
        particles: scene.particles,
        outcome: outcome_name(&r.outcome).to_string(),
        collisions: r.events.collisions,
        crossings: r.events.crossings,
        tau: r.tau,
        time: r.time,
        temperature: r.temperature,
        tc_elastic_fraction: r.tc_fraction(),
        max_overlap: r.max_overlap,
        overlaps: r.overlaps,
        wall_seconds: wall,
        collisions_per_second: r.events.collisions as f64 / wall.max(1e-9),
    };
    let path = dir.join(format!("run-{k}.json"));
    std::fs::write(&path, serde_json::to_string_pretty(&json)? + "\n")
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
