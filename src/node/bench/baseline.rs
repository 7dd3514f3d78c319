//! `gran-node bench --scaling --baseline BIN`: the same scaling points run by another
//! build of gran-node (an older commit built in a worktree), side by side.
//!
//! Owns: running one scaling point as a child process (`BIN md --offline`), timed in the
//! child's CPU seconds (user + system, from `getrusage(RUSAGE_CHILDREN)`), and reading
//! its collision and crossing counts from the run's JSON. This build is run the same way
//! beside it, so both pay the same start-up and output costs.

use crate::config::Scene;
use crate::node::bench::BenchRow;
use anyhow::{Context, bail};
use std::path::Path;
use std::process::Command;

/// The scene as a TOML file every gran-node since the first release reads.
fn scene_toml(s: &Scene) -> String {
    format!(
        "[scene]\nname = \"{}\"\nengine = \"md\"\ndensity = {:?}\nparticles = {}\n\
         restitution = {:?}\nwarmup_tau = {:?}\ntau_max = {:?}\nsnapshot_every = {:?}\n\
         collision_window = {:?}\nruns = 1\nseed = {}\n",
        s.name,
        s.density,
        s.particles,
        s.restitution,
        s.warmup_tau,
        s.tau_max,
        s.snapshot_every,
        s.collision_window,
        s.seed
    )
}

/// CPU seconds (user + system) of all waited-for children so far.
fn children_cpu() -> f64 {
    // SAFETY: getrusage writes one rusage struct, which we own.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: RUSAGE_CHILDREN with a valid pointer.
    unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut u) };
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
    t(u.ru_utime) + t(u.ru_stime)
}

/// Runs run 0 of `scene` with the gran-node binary `bin` in `work`; one benchmark row.
pub fn child_row(bin: &Path, scene: &Scene, work: &Path) -> anyhow::Result<BenchRow> {
    let file = work.join(format!("{}.toml", scene.name));
    std::fs::write(&file, scene_toml(scene))
        .with_context(|| format!("writing {}", file.display()))?;
    let out = work.join(format!("out-{}", bin_tag(bin)));
    let (cpu, wall) = (children_cpu(), std::time::Instant::now());
    let o = Command::new(bin)
        .args(["md", "--offline", "--scene"])
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .output()
        .with_context(|| format!("running {}", bin.display()))?;
    if !o.status.success() {
        bail!(
            "{} md --offline {}: {}\n{}",
            bin.display(),
            file.display(),
            o.status,
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let (cpu_seconds, wall_seconds) = (children_cpu() - cpu, wall.elapsed().as_secs_f64());
    let json = out.join(&scene.name).join("md").join("run-0.json");
    let text =
        std::fs::read_to_string(&json).with_context(|| format!("reading {}", json.display()))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", json.display()))?;
    let count = |k: &str| {
        v[k].as_u64()
            .with_context(|| format!("{}: no whole number `{k}`", json.display()))
    };
    let (collisions, crossings) = (count("collisions")?, count("crossings")?);
    if collisions == 0 {
        bail!("{}: no collisions", json.display());
    }
    Ok(BenchRow {
        scene: scene.name.clone(),
        run: 0,
        particles: scene.particles,
        density: scene.density,
        cells: 0,
        collisions,
        crossings_per_collision: crossings as f64 / collisions as f64,
        cpu_seconds,
        wall_seconds,
        bytes_per_disk: f64::NAN,
    })
}

/// A file-name-safe tag of a binary's path.
fn bin_tag(bin: &Path) -> String {
    let s = bin.to_string_lossy();
    s.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}
