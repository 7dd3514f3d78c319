//! The Slurm batch scripts of `gran-node submit`: one job array per scene.
//!
//! Owns: the text of `DIR/slurm/<scene>.sbatch` (the engine command with absolute, shell-
//! quoted paths — a shared filesystem is assumed — that connects to the submitting
//! host's router and waits for its recorder and analyzer) and the `sbatch` directives
//! of each scene: the array over its runs, CPUs per task (1 for MD, `--dsmc-cpus` for
//! DSMC, which runs `--threads $SLURM_CPUS_PER_TASK`), job name, log path and the
//! user's `--sbatch-arg`s. Directives go on the `sbatch` command line, never into
//! `#SBATCH` lines: argv needs no quoting, while sbatch splits `#SBATCH` lines on
//! blanks (a log path with a space) and a value holding a newline would become a line
//! of shell. The script says in a comment how it was submitted.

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
    /// Extra `sbatch` options, each one argument (`--time=10`).
    pub sbatch_args: &'a [String],
    /// A Zenoh config file for the engines (TLS), absolute.
    pub config: Option<&'a Path>,
}

/// Single-quotes `s` for the shell.
pub fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// The `sbatch` options of `scene`'s array (before the script's path), `array`
/// narrowing it to some indices (a resubmission).
pub fn directives(scene: &Scene, c: &Common, array: Option<&str>) -> Vec<String> {
    let cpus = match scene.engine {
        EngineKind::Md => 1,
        EngineKind::Dsmc => c.dsmc_cpus.max(1),
    };
    let log = c
        .slurm_dir
        .join("logs")
        .join(format!("{}-%A_%a.out", scene.name));
    let all = format!("0-{}", scene.runs.saturating_sub(1));
    let mut d = vec![
        format!("--job-name=gran-{}", scene.name),
        format!("--array={}", array.unwrap_or(&all)),
        "--ntasks=1".to_string(),
        format!("--cpus-per-task={cpus}"),
        format!("--output={}", log.display()),
    ];
    d.extend(c.sbatch_args.iter().cloned());
    d
}

/// The batch script of `scene` (whose file is `scene.path`, absolute).
pub fn sbatch(scene: &Scene, c: &Common, script: &Path) -> String {
    let engine = scene.engine.as_str();
    let submit: Vec<String> = ["sbatch", "--parsable"]
        .into_iter()
        .map(String::from)
        .chain(directives(scene, c, None))
        .chain([script.to_string_lossy().into_owned()])
        .map(|a| quote(&a))
        .collect();
    let mut s = format!(
        "#!/bin/bash\n\
         # gran-node submit: scene {name} ({engine}), runs 0..{last}, one array task per run.\n\
         # Submitted with its directives on the command line (none in this file):\n\
         # {submit}\n",
        name = scene.name,
        last = scene.runs.saturating_sub(1),
        submit = submit.join(" ").replace('\n', " "),
    );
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
