//! Process plumbing shared by the subcommands: loading scenes, exit codes, progress.
//!
//! Owns: everything between the command line and the engines (files, terminals), in
//! folders by what each part is: the engine nodes (`engines/`), the analyzer and its
//! outputs (`analyze/`), recordings (`files/`: record, replay, info, export), the suite
//! runner with its children and report (`run/`), the benchmarks (`bench/`), the sweeps
//! (`sweep/`) and the Slurm submitter (`submit/`); here only what they all share
//! (exit codes, loading scenes, signals, progress bars).

pub mod analyze;
pub mod bench;
pub mod engines;
pub mod files;
mod progress;
pub mod router;
pub mod run;
mod signal;
pub mod submit;
pub mod sweep;

use crate::config::{self, ConfigError, EngineKind, Scene};
use std::path::Path;

/// Exit code for bad input (scene files, arguments).
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code of a run that ended in inelastic collapse.
pub const EXIT_COLLAPSE: u8 = 3;

/// Maps an error to the process exit code: 2 for bad input, 1 otherwise.
pub fn exit_code(e: &anyhow::Error) -> u8 {
    if e.downcast_ref::<ConfigError>().is_some()
        || e.downcast_ref::<BadInput>().is_some()
        || e.downcast_ref::<crate::bus::BadConfig>().is_some()
    {
        EXIT_BAD_INPUT
    } else {
        1
    }
}

/// An input problem found after the scene file was read (e.g. `--run` out of range).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BadInput(pub String);

/// Loads the scenes of a scene or suite file, forcing `engine`.
pub fn load(path: &Path, engine: EngineKind) -> anyhow::Result<Vec<Scene>> {
    Ok(config::load(path)?.with_engine(engine).into_scenes())
}

/// The replica indices to run: `only` if given (checked against `runs`), else all.
pub fn runs_of(scene: &Scene, only: Option<u32>) -> anyhow::Result<Vec<u32>> {
    match only {
        Some(k) if k >= scene.runs => Err(BadInput(format!(
            "{}: --run {k} is out of range: scene.runs = {}, so K must be in 0..={}",
            scene.path.display(),
            scene.runs,
            scene.runs - 1
        ))
        .into()),
        Some(k) => Ok(vec![k]),
        None => Ok((0..scene.runs).collect()),
    }
}

/// Opens a recording, refusing files that are not MCAP with a one-line error.
pub fn open_recording(path: &Path) -> anyhow::Result<std::fs::File> {
    use anyhow::Context;
    let f = std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    crate::record::check_magic(&f).map_err(|e| BadInput(format!("{}: {e}", path.display())))?;
    std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))
}
