//! `gran-node bench --dsmc`: particle-steps and collisions per second of the DSMC
//! engine, on one thread and on all, in one run of the benchmark.
//!
//! Owns: the DSMC speed benchmark. Wall time is the clock (the point is the parallel
//! speed-up), CPU time is shown beside it; the whole run counts, start and warm-up
//! included, with no observer attached.

use crate::config::EngineKind;
use crate::engine::dsmc::Dsmc;
use crate::node::load;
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
    let bw = copy_bandwidth();
    let rate = one.steps as f64 * n / one.wall;
    println!(
        "memory: a copy loop moves {:.1} GB/s on 1 thread (read + write); a step moves {} B \
         per particle (the collide-and-stream pass reads and writes its 32-byte record, the \
         sort reads it and writes it to the other buffer), so 1 thread at that bandwidth \
         would do {:.1} M particle-steps/s; measured {:.1} M ({:.0} % of that limit)",
        bw / 1e9,
        STEP_BYTES,
        bw / STEP_BYTES as f64 / 1e6,
        rate / 1e6,
        100.0 * rate * STEP_BYTES as f64 / bw
    );
    Ok(())
}

/// Bytes one DSMC step moves per particle between memory and the core.
const STEP_BYTES: usize = 4 * 32;

/// A STREAM-style copy: bytes read plus written per second by one thread copying a
/// 256 MiB buffer into another (far beyond the caches), best of five.
fn copy_bandwidth() -> f64 {
    let n = 32 << 20;
    let src: Vec<u64> = (0..n as u64).collect();
    let mut dst = vec![0u64; n];
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t = Instant::now();
        dst.copy_from_slice(&src);
        std::hint::black_box(&mut dst);
        best = best.min(t.elapsed().as_secs_f64());
    }
    2.0 * 8.0 * n as f64 / best
}
