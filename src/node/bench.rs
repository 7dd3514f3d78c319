//! `gran-node bench`: collisions per CPU-second of the MD engine over whole runs.
//!
//! Owns: the speed benchmark. CPU time (user + sys of this process) is the clock, since
//! these machines are shared; the figure covers the whole run, random start and
//! warm-up included, with no observer attached.

use super::load;
use crate::config::EngineKind;
use crate::engine::md::Md;
use anyhow::Context;
use cpu_time::ProcessTime;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// Arguments of `gran-node bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Scene or suite files to benchmark (run 0 of each scene).
    #[arg(long = "scene", short = 's', value_name = "FILE", default_values = [
        "nodes/paper-md-n0.05.toml", "nodes/paper-md-n0.0125.toml"])]
    scenes: Vec<PathBuf>,
    /// Override the length of the inelastic part (tau).
    #[arg(long, value_name = "TAU")]
    tau_max: Option<f64>,
    /// Override the neighbour-cell side (sigma).
    #[arg(long, value_name = "SIGMA")]
    cell_size: Option<f64>,
    /// Append the result rows to this CSV file.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
}

/// One benchmark result.
#[derive(Debug, Clone)]
pub struct BenchRow {
    /// Scene name.
    pub scene: String,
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
    let mut rows = Vec::new();
    for path in &a.scenes {
        for mut scene in load(path, EngineKind::Md)? {
            if let Some(t) = a.tau_max {
                scene.tau_max = t;
            }
            if a.cell_size.is_some() {
                scene.md.cell_size = a.cell_size;
            }
            let cpu = ProcessTime::now();
            let wall = Instant::now();
            let mut md = Md::new(scene.md_params(0))?;
            let r = md.run(&mut ());
            let row = BenchRow {
                scene: scene.name.clone(),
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
                "{}: N = {}, n = {}, {} collisions (tau {:.0}), {:.3} M collisions/CPU-s, \
                 {:.2} s CPU, {:.2} s wall, {:.2} crossings/collision, {:.0} B/disk, {}^2 cells",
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
                row.cells
            );
            rows.push(row);
        }
    }
    if let Some(path) = &a.csv {
        append_csv(path, &rows).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(ExitCode::SUCCESS)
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
