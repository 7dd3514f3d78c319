//! Scene files: TOML text in, validated, typed params out.
//!
//! Owns: the public scene-file format (`[scene]`, optional `[md]`, or a `[suite]` of
//! scene files), its parsing and its validation, and the derivation of per-run seeds
//! and [`MdParams`]. Engines never see TOML: they get typed params from here and trust
//! them.
//!
//! Two stages:
//!
//! 1. serde parses the text into raw structs (`deny_unknown_fields`, every key
//!    optional) so that syntax, type and unknown-key errors come from `toml`;
//! 2. a checker turns the raw structs into a [`Scene`], rejecting the first value out of
//!    range.
//!
//! Every failure is a [`ConfigError`] whose `Display` is one line that starts with the
//! file path and names the key and its allowed range, e.g.
//! `nodes/x.toml: scene.restitution = 1.3, must be in (0, 1]`.
//!
//! Geometry: with `box_mfp`, the box side is `L = box_mfp * lambda_H` exactly, where
//! `lambda_H = 1 / (2 sqrt(2) n sigma)`, and `N = round(n L^2)`; with `particles`,
//! `L = sqrt(N / n)`. Lengths are in units of the disk diameter sigma.

mod check;
mod geometry;
mod raw;
#[cfg(test)]
mod tests;

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use crate::engine::dsmc::{DsmcKnobs, DsmcParams};
use crate::engine::md::{MdKnobs, MdParams};

use check::{Checked, Checker};
use raw::{Parsed, parse_file, read};

/// Largest particle count a scene may ask for (memory).
pub const MAX_PARTICLES: usize = 50_000_000;

/// Smallest box side L, in sigma.
pub const MIN_BOX_SIDE: f64 = 4.0;

/// The dimension of a scene (`scene.dimension`, default 2): disks or spheres; the one
/// dimension type of the crate. What it means for a scene's box is in `geometry.rs`.
pub use crate::theory::Dim as Dimension;

/// Relative tolerance of "collision_window is a multiple of snapshot_every".
pub const MULTIPLE_TOLERANCE: f64 = 1e-9;

/// Which engine runs a scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EngineKind {
    /// Event-driven molecular dynamics (`"md"`).
    Md,
    /// Direct simulation Monte Carlo (`"dsmc"`).
    Dsmc,
}

impl EngineKind {
    /// Both engines.
    pub const ALL: [EngineKind; 2] = [EngineKind::Md, EngineKind::Dsmc];

    /// The engine a name off the wire or out of a file names, if any.
    pub fn named(name: &str) -> Option<Self> {
        name.parse().ok()
    }

    /// The name used in scene files and on the command line: `"md"` or `"dsmc"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Md => "md",
            Self::Dsmc => "dsmc",
        }
    }
}

impl fmt::Display for EngineKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A string that is neither `"md"` nor `"dsmc"`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown engine {0:?}, expected \"md\" or \"dsmc\"")]
pub struct UnknownEngine(pub String);

impl FromStr for EngineKind {
    type Err = UnknownEngine;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "md" => Ok(Self::Md),
            "dsmc" => Ok(Self::Dsmc),
            other => Err(UnknownEngine(other.to_owned())),
        }
    }
}

/// One validated scene: every value is in range and consistent.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// File the scene was read from (as given, or joined to its suite's folder).
    pub path: PathBuf,
    /// Scene name; a valid Zenoh key chunk.
    pub name: String,
    /// Engine that runs it (the file's `engine`, unless overridden by [`Scene::with_engine`]).
    pub engine: EngineKind,
    /// Disks (2, the default) or spheres (3).
    pub dimension: Dimension,
    /// Declared number density n, in sigma^-d (N / L^d may differ from it by the
    /// rounding of N when the box was given by `box_mfp`).
    pub density: f64,
    /// Side L of the periodic square (cubic) box, in sigma.
    pub box_side: f64,
    /// Box side in mean free paths, L / lambda_H.
    pub box_mfp: f64,
    /// Number of disks N.
    pub particles: usize,
    /// Normal restitution alpha in (0, 1].
    pub restitution: f64,
    /// Elastic warm-up before alpha is switched on, in tau.
    pub warmup_tau: f64,
    /// Length of the inelastic part, in tau.
    pub tau_max: f64,
    /// Tau between snapshots.
    pub snapshot_every: f64,
    /// Delta tau of the collisional averages; a multiple of `snapshot_every`.
    pub collision_window: f64,
    /// Number of independent runs (replicas).
    pub runs: u32,
    /// Scene seed; run seeds are derived from it by [`Scene::run_seed`].
    pub seed: u64,
    /// MD engine settings (`[md]`, defaults of [`MdKnobs`] for omitted keys).
    pub md: MdKnobs,
    /// Full particle dumps every this many snapshots (`[output] full_snapshot_every`
    /// over `snapshot_every`); above 1, a reduced snapshot (per-cell sums on the 30 x 30
    /// grid) goes out at every snapshot. 1 by default: full dumps only.
    pub full_every: u32,
    /// Probability with which each collision record is published (`[output]
    /// record_probability`, default 1); estimators divide by it.
    pub record_probability: f64,
    /// DSMC engine settings (`[dsmc]`; simulated particles default to N).
    pub dsmc: DsmcKnobs,
}

impl Scene {
    /// Seed of run `k` (0-based, meant for `k < runs`):
    ///
    /// `run_seed(k) = splitmix64(seed ^ splitmix64(k as u64 + 1))`
    ///
    /// with [`splitmix64`] the SplitMix64 output function (all arithmetic mod 2^64):
    ///
    /// ```text
    /// z = x + 0x9E3779B97F4A7C15
    /// z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9
    /// z = (z ^ (z >> 27)) * 0x94D049BB133111EB
    /// return z ^ (z >> 31)
    /// ```
    ///
    /// In Python: `M = 2**64 - 1`, apply `& M` after the addition and each product.
    /// Example: seed 1, k 0 gives 16860738450190168606.
    /// Both steps are bijections of u64, so distinct k give distinct seeds.
    pub fn run_seed(&self, k: u32) -> u64 {
        splitmix64(self.seed ^ splitmix64(u64::from(k) + 1))
    }

    /// Params of MD run `k` (0-based): the scene's physics, knobs and [`Scene::run_seed`].
    pub fn md_params(&self, k: u32) -> MdParams {
        MdParams {
            particles: self.particles,
            box_side: self.box_side,
            restitution: self.restitution,
            warmup_tau: self.warmup_tau,
            tau_max: self.tau_max,
            snapshot_every: self.snapshot_every,
            seed: self.run_seed(k),
            knobs: self.md,
        }
    }

    /// The DSMC parameters of run `k` (`density` sets the collision rate; the
    /// simulated particle count is `[dsmc] particles`).
    pub fn dsmc_params(&self, k: u32) -> DsmcParams {
        DsmcParams {
            density: self.density,
            box_side: self.box_side,
            restitution: self.restitution,
            warmup_tau: self.warmup_tau,
            tau_max: self.tau_max,
            snapshot_every: self.snapshot_every,
            seed: self.run_seed(k),
            knobs: self.dsmc,
        }
    }

    /// The same scene run by `engine` (the `gran-node md|dsmc` override).
    pub fn with_engine(mut self, engine: EngineKind) -> Self {
        self.engine = engine;
        self
    }
}

/// The seed mixer of run seeds (it lives with the engines, which use it too).
pub use crate::engine::splitmix64;

/// A suite file: its path and its scenes, in the listed order.
#[derive(Debug, Clone, PartialEq)]
pub struct Suite {
    /// File the suite was read from.
    pub path: PathBuf,
    /// The listed scenes, each loaded and validated.
    pub scenes: Vec<Scene>,
}

/// What a file holds: one scene or a suite of scenes.
#[derive(Debug, Clone, PartialEq)]
pub enum Loaded {
    /// A scene file (`[scene]`, optional `[md]`).
    Scene(Box<Scene>),
    /// A suite file (`[suite] scenes = [...]`).
    Suite(Suite),
}

impl Loaded {
    /// The scenes: one for a scene file, the listed ones for a suite.
    pub fn into_scenes(self) -> Vec<Scene> {
        match self {
            Self::Scene(scene) => vec![*scene],
            Self::Suite(suite) => suite.scenes,
        }
    }

    /// Every scene run by `engine` (the `gran-node md|dsmc` override).
    pub fn with_engine(self, engine: EngineKind) -> Self {
        match self {
            Self::Scene(scene) => Self::Scene(Box::new(scene.with_engine(engine))),
            Self::Suite(Suite { path, scenes }) => Self::Suite(Suite {
                path,
                scenes: scenes.into_iter().map(|s| s.with_engine(engine)).collect(),
            }),
        }
    }
}

/// A scene or suite file that cannot be used. `Display` is one line starting with the
/// file path.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ConfigError {
    /// The file cannot be read.
    #[error("{}: cannot read: {message}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        message: String,
    },
    /// TOML syntax, type or unknown-key error, collapsed to one line with its location.
    #[error("{}: {message}", path.display())]
    Toml {
        /// The file.
        path: PathBuf,
        /// Location and toml's message.
        message: String,
    },
    /// A value out of range, missing, or inconsistent with others.
    #[error("{}: {message}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The offending key, e.g. `scene.restitution` (or the table, e.g. `dsmc`).
        key: String,
        /// What is wrong and what is allowed; names the key.
        message: String,
    },
}

impl ConfigError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            Self::Read { path, .. } | Self::Toml { path, .. } | Self::Invalid { path, .. } => path,
        }
    }
}

/// Reads and validates a scene or suite file. Suite entries are paths relative to the
/// suite file's folder; suites do not nest and scene names in a suite must be distinct.
pub fn load(path: impl AsRef<Path>) -> Result<Loaded, ConfigError> {
    let path = path.as_ref();
    let text = read(path)?;
    match parse_file(path, &text)? {
        Parsed::Scene(scene) => Ok(Loaded::Scene(scene)),
        Parsed::Suite(list) => load_suite(path, &list).map(Loaded::Suite),
    }
}

/// [`load`], flattened: the scenes of a scene or suite file.
pub fn load_scenes(path: impl AsRef<Path>) -> Result<Vec<Scene>, ConfigError> {
    load(path).map(Loaded::into_scenes)
}

/// The scenes of every file of a command line (`run`, `submit`), in order: scene names
/// must be distinct across all of them (a run is named by its scene, so two scenes of
/// one name would be one run twice, and one of them silently lost).
pub fn load_all(paths: &[PathBuf]) -> Result<Vec<Scene>, ConfigError> {
    let mut scenes: Vec<Scene> = Vec::new();
    for p in paths {
        for s in load_scenes(p)? {
            if let Some(first) = scenes.iter().find(|f| f.name == s.name) {
                let message = format!(
                    "scene.name {:?} is used by both {} and {}; names must be distinct",
                    s.name,
                    first.path.display(),
                    s.path.display()
                );
                return Err(Checker { path: &s.path }.fail("scene.name", message));
            }
            scenes.push(s);
        }
    }
    Ok(scenes)
}

/// Validates the text of a scene file; `path` is only used for [`Scene::path`] and in
/// messages. A suite file is rejected (use [`load`]).
pub fn parse_scene(path: impl AsRef<Path>, text: &str) -> Result<Scene, ConfigError> {
    let path = path.as_ref();
    match parse_file(path, text)? {
        Parsed::Scene(scene) => Ok(*scene),
        Parsed::Suite(_) => Err(Checker { path }.fail(
            "suite",
            "[suite] found where a scene file was expected; load it with config::load".into(),
        )),
    }
}

// ---------------------------------------------------------------- suites

fn load_suite(path: &Path, list: &[String]) -> Checked<Suite> {
    let dir = path.parent().unwrap_or(Path::new(""));
    let scenes = list
        .iter()
        .enumerate()
        .map(|(i, entry)| suite_member(path, dir, i, entry))
        .collect::<Checked<Vec<_>>>()?;
    unique_names(path, &scenes)?;
    Ok(Suite {
        path: path.to_path_buf(),
        scenes,
    })
}

fn suite_member(suite: &Path, dir: &Path, i: usize, entry: &str) -> Checked<Scene> {
    let checker = Checker { path: suite };
    let key = format!("suite.scenes[{i}]");
    let member = dir.join(entry);
    let text = std::fs::read_to_string(&member).map_err(|e| {
        let rule = format!("cannot read {}: {e}", member.display());
        checker.bad(&key, format!("{entry:?}"), &rule)
    })?;
    match parse_file(&member, &text)? {
        Parsed::Scene(scene) => Ok(*scene),
        Parsed::Suite(_) => {
            let rule = "is itself a suite; suites do not nest";
            Err(checker.fail(&key, format!("{key} = {entry:?} {rule}")))
        }
    }
}

fn unique_names(suite: &Path, scenes: &[Scene]) -> Checked<()> {
    for (i, scene) in scenes.iter().enumerate() {
        if let Some(first) = scenes[..i].iter().find(|s| s.name == scene.name) {
            let message = format!(
                "suite.scenes: scene name {:?} is used by both {} and {}; names must be distinct",
                scene.name,
                first.path.display(),
                scene.path.display()
            );
            return Err(Checker { path: suite }.fail("suite.scenes", message));
        }
    }
    Ok(())
}
