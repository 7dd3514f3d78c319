//! `gran-node bench --dsmc`: particle-steps and collisions per second of the DSMC
//! engine, on one thread and on all, in one run of the benchmark.
//!
//! Owns: the DSMC speed benchmark. Wall time is the clock (the point is the parallel
//! speed-up), CPU time is shown beside it; the whole run counts, start and warm-up
//! included, with no observer attached.

use super::load;
use crate::config::EngineKind;
use crate::engine::dsmc::Dsmc;
use anyhow::Context;
use cpu_time::ProcessTime;
use std::path::Path;
use std::time::Instant;

/// One timed run.
struct Timed {
    steps: u64,
    collisions: u64,
    wall: f64,
    cpu: f64,
}

/// Benchmarks run 0 of the first scene of `path` on 1 thread and on `threads`.
pub fn run(path: &Path, tau_max: Option<f64>, threads: usize) -> anyhow::Result<()> {
    let mut scene = load(path, EngineKind::Dsmc)?.remove(0);
    if let Some(t) = tau_max {
        scene.tau_max = t;
    }
    let p = scene.dsmc_params(0);
    let n = p.knobs.particles as f64;
    let mut results = Vec::new();
    for t in [1, threads] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .context("starting the worker threads")?;
        let (cpu, wall) = (ProcessTime::now(), Instant::now());
        let r = pool.install(|| Dsmc::new(p).run(&mut ()));
        let x = Timed {
            steps: r.steps,
            collisions: r.collisions,
            wall: wall.elapsed().as_secs_f64(),
            cpu: cpu.elapsed().as_secs_f64(),
        };
        println!(
            "{} run 0, {t} thread(s): {} particles, {} cells, {} steps, {} collisions (tau {:.0}), \
             {:.1} s wall, {:.1} s CPU: {:.1} M particle-steps/s, {:.2} M collisions/s",
            scene.name,
            p.knobs.particles,
            r.cells_per_side.pow(2),
            x.steps,
            x.collisions,
            r.tau,
            x.wall,
            x.cpu,
            x.steps as f64 * n / x.wall / 1e6,
            x.collisions as f64 / x.wall / 1e6
        );
        results.push((x, r.cells_per_side.pow(2)));
    }
    let (one, all) = (&results[0].0, &results[1].0);
    let cells = results[0].1 as f64;
    // Two 32-byte particle buffers, and per cell g_max, carry (f64) and start (u32).
    let bytes = 64.0 + cells * 20.0 / n;
    println!(
        "speed-up on {threads} threads: {:.2}x; state {bytes:.1} B/particle",
        one.wall / all.wall
    );
    Ok(())
}
