//! `gran-node dsmc`: run the DSMC engine on a scene, publish it, summarise each run.
//!
//! Owns: the DSMC process: the thread pool (`--threads`; results do not depend on it),
//! the model choice printed before each run, progress on a terminal, a one-line summary
//! per run with the guard warnings, and (with `--out`) a per-snapshot CSV and a JSON
//! report.

use crate::bus::publish;
use crate::config::{Dimension, EngineKind, Scene};
use crate::engine::dsmc::{DsmcCore, DsmcReport, Model, Outcome};
use crate::engine::{Observer, Vector};
use crate::node::engines::md::{Both, Collector};
use anyhow::Context;
use glam::{DVec2, DVec3};
use serde::Serialize;
use std::path::Path;
use std::process::ExitCode;

/// Arguments of `gran-node dsmc`.
#[derive(Debug, clap::Args)]
pub struct DsmcArgs {
    #[command(flatten)]
    engine: crate::node::engines::args::EngineArgs,
    /// Worker threads (default: one per core). The output does not depend on it.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
}

/// The JSON report of one run.
#[derive(Debug, Serialize)]
struct RunJson<'a> {
    scene: &'a str,
    run: u32,
    seed: u64,
    model: &'a str,
    model_reason: &'a str,
    particles: usize,
    cells_per_side: usize,
    outcome: &'a str,
    collisions: u64,
    steps: u64,
    tau: f64,
    time: f64,
    temperature: f64,
    recollisions: u64,
    warnings: Vec<String>,
    wall_seconds: f64,
    particle_steps_per_second: f64,
    collisions_per_second: f64,
}

/// Runs `gran-node dsmc`.
pub fn main(a: &DsmcArgs) -> anyhow::Result<ExitCode> {
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = a.threads {
        anyhow::ensure!(n >= 1, "--threads must be at least 1");
        pool = pool.num_threads(n);
    }
    let pool = pool.build().context("starting the worker threads")?;
    let plan = a.engine.plan(EngineKind::Dsmc)?;
    for (scene, runs) in &plan.runs {
        for &k in runs {
            pool.install(|| run_one(scene, k, a.engine.out.as_deref(), plan.bus()))?;
        }
    }
    plan.close();
    Ok(ExitCode::SUCCESS)
}

fn model_name(m: Model) -> &'static str {
    match m {
        Model::Auto => "auto",
        Model::Homogeneous => "homogeneous",
        Model::Spatial => "spatial",
    }
}

/// Runs replica `k`, publishing it on the bus if given.
fn run_one(
    scene: &Scene,
    k: u32,
    out: Option<&Path>,
    bus: crate::node::engines::args::Bus<'_>,
) -> anyhow::Result<()> {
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
) -> anyhow::Result<()>
where
    publish::Stream: Observer<V>,
{
    let p = scene.dsmc_params(k);
    let mut dsmc = DsmcCore::<V>::new(p);
    let (model, why) = dsmc.model().clone();
    eprintln!("{} run {k}: DSMC model {}", scene.name, why);
    let mut c = Collector::for_run(scene, k, p.warmup_tau + p.tau_max, p.snapshot_every);
    let report = match bus {
        None => dsmc.run(&mut c),
        Some((s, watch, queue)) => {
            let mut stream = publish::stream(s, scene, EngineKind::Dsmc, k, watch, queue)?;
            let report = dsmc.run(&mut Both(&mut c, &mut stream));
            let code = u8::from(report.outcome == Outcome::Stopped);
            let sink = stream.finish(code, report.collisions, 0.0, &joined(&report.warnings))?;
            sink.close()
                .with_context(|| format!("{} run {k}", scene.name))?;
            report
        }
    };
    c.bar.finish_and_clear();
    let wall = c.start.elapsed().as_secs_f64();
    println!("{}", summary_line(scene, k, &report, model, wall));
    for w in &report.warnings {
        eprintln!("gran-node: warning: {} run {k}: {w}", scene.name);
    }
    if let Some(dir) = out {
        let dir = dir.join(&scene.name).join(EngineKind::Dsmc.as_str());
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        crate::node::engines::md::write_rows(&dir, k, &c.rows)?;
        let json = RunJson {
            scene: &scene.name,
            run: k,
            seed: scene.run_seed(k),
            model: model_name(model),
            model_reason: &why,
            particles: p.knobs.particles,
            cells_per_side: report.cells_per_side,
            outcome: outcome_name(report.outcome),
            collisions: report.collisions,
            steps: report.steps,
            tau: report.tau,
            time: report.time,
            temperature: report.temperature,
            recollisions: report.recollisions,
            warnings: report.warnings.iter().map(ToString::to_string).collect(),
            wall_seconds: wall,
            particle_steps_per_second: report.steps as f64 * p.knobs.particles as f64 / wall,
            collisions_per_second: report.collisions as f64 / wall,
        };
        let path = dir.join(format!("run-{k}.json"));
        std::fs::write(&path, serde_json::to_string_pretty(&json)? + "\n")
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

fn outcome_name(o: Outcome) -> &'static str {
    match o {
        Outcome::Completed => "completed",
        Outcome::Stopped => "stopped",
    }
}

fn summary_line(scene: &Scene, k: u32, r: &DsmcReport, model: Model, wall: f64) -> String {
    let n = scene.dsmc.particles as f64;
    format!(
        "{} run {k} (seed {}): {} at tau {:.3}, {} model, {} particles, {} collisions in {} \
         steps, T = {:.4e}, re-collisions {}, warnings {}, {:.1} s, {:.1} M particle-steps/s",
        scene.name,
        scene.run_seed(k),
        outcome_name(r.outcome),
        r.tau,
        model_name(model),
        scene.dsmc.particles,
        r.collisions,
        r.steps,
        r.temperature,
        r.recollisions,
        r.warnings.len(),
        wall,
        r.steps as f64 * n / wall.max(1e-9) / 1e6
    )
}

/// The warnings as the run end's text carries them.
pub fn joined(w: &[crate::engine::dsmc::Warning]) -> String {
    w.iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("; ")
}
