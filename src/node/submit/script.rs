//! The Slurm batch scripts of `gran-node submit`: one job array per scene.
//!
//! Owns: the text of `DIR/slurm/<scene>.sbatch` — the array over the scene's runs, CPUs per
//! task (1 for MD, `--dsmc-cpus` for DSMC, which runs `--threads $SLURM_CPUS_PER_TASK`),
//! the log path, the user's `#SBATCH` lines, and the engine command with absolute paths
//! (a shared filesystem is assumed) that connects to the submitting host's router and
//! waits for its recorder and analyzer.

use crate::config::{EngineKind, Scene};
use std::path::Path;

/// What every script of one submission shares.
pub struct Common<'a> {
    /// The gran-node binary, absolute.
    pub binary: &'a Path,
    /// The router endpoint the compute nodes connect to (e.g. `tcp/10.0.0.1:7447`).
    pub endpoint: &'a str,
    /// `DIR/slurm`, absolute.
    pub slurm_dir: &'a Path,
    /// CPUs per DSMC task.
    pub dsmc_cpus: u32,
    /// Extra `#SBATCH` lines, verbatim after `#SBATCH `.
    pub sbatch_args: &'a [String],
    /// A Zenoh config file for the engines (TLS), absolute.
    pub config: Option<&'a Path>,
}

/// Single-quotes `s` for the shell.
fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// The batch script of `scene` (whose file is `scene.path`, absolute).
pub fn sbatch(scene: &Scene, c: &Common) -> String {
    let (engine, cpus) = match scene.engine {
        EngineKind::Md => ("md", 1),
        EngineKind::Dsmc => ("dsmc", c.dsmc_cpus.max(1)),
    };
    let log = c
        .slurm_dir
        .join("logs")
        .join(format!("{}-%A_%a.out", scene.name));
    let mut s = format!(
        "#!/bin/bash\n\
         # gran-node submit: scene {name} ({engine}), runs 0..{last}, one array task per run.\n\
         #SBATCH --job-name=gran-{name}\n\
         #SBATCH --array=0-{last}\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task={cpus}\n\
         #SBATCH --output={log}\n",
        name = scene.name,
        last = scene.runs.saturating_sub(1),
        log = log.display(),
    );
    for a in c.sbatch_args {
        s += &format!("#SBATCH {a}\n");
    }
    let mut cmd = vec![
        quote(&c.binary.to_string_lossy()),
        engine.to_string(),
        "--scene".into(),
        quote(&scene.path.to_string_lossy()),
        "--run".into(),
        "\"$SLURM_ARRAY_TASK_ID\"".into(),
        "--connect".into(),
        quote(c.endpoint),
        "--wait-for".into(),
        "record,analyze".into(),
    ];
    if let Some(cfg) = c.config {
        cmd.extend(["--config".into(), quote(&cfg.to_string_lossy())]);
    }
    if scene.engine == EngineKind::Dsmc {
        cmd.extend(["--threads".into(), "\"$SLURM_CPUS_PER_TASK\"".into()]);
    }
    s += &format!("exec {}\n", cmd.join(" "));
    s
}
