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

use std::f64::consts::{PI, SQRT_2};
use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::Deserialize;
use serde::de::IgnoredAny;

use crate::engine::md::{MdKnobs, MdParams};

/// Largest particle count a scene may ask for (memory).
pub const MAX_PARTICLES: usize = 50_000_000;

/// Smallest box side L, in sigma.
pub const MIN_BOX_SIDE: f64 = 4.0;

/// Number density of hexagonal close packing of unit disks, `2 / sqrt(3)` (area
/// fraction `pi / (2 sqrt 3)`); densities must lie below it.
pub const CLOSE_PACKING_DENSITY: f64 = 1.154_700_538_379_251_5;

/// Largest packing fraction `pi n / 4` the random initial placement can reach.
pub const MAX_START_PACKING: f64 = 0.5;

/// Relative tolerance of "collision_window is a multiple of snapshot_every".
pub const MULTIPLE_TOLERANCE: f64 = 1e-9;

/// Which engine runs a scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EngineKind {
    /// Event-driven molecular dynamics (`"md"`).
    Md,
    /// Direct simulation Monte Carlo (`"dsmc"`; not built yet).
    Dsmc,
}

impl EngineKind {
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
    /// Declared area number density n, in sigma^-2 (N / L^2 may differ from it by the
    /// rounding of N when the box was given by `box_mfp`).
    pub density: f64,
    /// Side L of the periodic square box, in sigma.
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

    /// The same scene run by `engine` (the `gran-node md|dsmc` override).
    pub fn with_engine(mut self, engine: EngineKind) -> Self {
        self.engine = engine;
        self
    }
}

/// SplitMix64 output function of state `x` (Steele, Lea & Flood; as in
/// `java.util.SplittableRandom`): a bijection of u64. `splitmix64(0)` is
/// `0xE220A8397B1DCDAF`.
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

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
    Scene(Scene),
    /// A suite file (`[suite] scenes = [...]`).
    Suite(Suite),
}

impl Loaded {
    /// The scenes: one for a scene file, the listed ones for a suite.
    pub fn into_scenes(self) -> Vec<Scene> {
        match self {
            Self::Scene(scene) => vec![scene],
            Self::Suite(suite) => suite.scenes,
        }
    }

    /// Every scene run by `engine` (the `gran-node md|dsmc` override).
    pub fn with_engine(self, engine: EngineKind) -> Self {
        match self {
            Self::Scene(scene) => Self::Scene(scene.with_engine(engine)),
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

/// Validates the text of a scene file; `path` is only used for [`Scene::path`] and in
/// messages. A suite file is rejected (use [`load`]).
pub fn parse_scene(path: impl AsRef<Path>, text: &str) -> Result<Scene, ConfigError> {
    let path = path.as_ref();
    match parse_file(path, text)? {
        Parsed::Scene(scene) => Ok(scene),
        Parsed::Suite(_) => Err(Checker { path }.fail(
            "suite",
            "[suite] found where a scene file was expected; load it with config::load".into(),
        )),
    }
}

// ---------------------------------------------------------------- stage 1: raw serde

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    scene: Option<RawScene>,
    md: Option<RawMd>,
    dsmc: Option<IgnoredAny>,
    suite: Option<RawSuite>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    name: Option<String>,
    engine: Option<String>,
    density: Option<f64>,
    box_mfp: Option<f64>,
    particles: Option<i64>,
    restitution: Option<f64>,
    warmup_tau: Option<f64>,
    tau_max: Option<f64>,
    snapshot_every: Option<f64>,
    collision_window: Option<f64>,
    runs: Option<i64>,
    seed: Option<i64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMd {
    cell_size: Option<f64>,
    tc: Option<f64>,
    collapse_collisions: Option<i64>,
    collapse_window: Option<f64>,
    rescale_below: Option<f64>,
    overlap_tolerance: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSuite {
    scenes: Option<Vec<String>>,
}

enum Parsed {
    Scene(Scene),
    Suite(Vec<String>),
}

fn read(path: &Path) -> Result<String, ConfigError> {
    std::fs::read_to_string(path).map_err(|e| ConfigError::Read {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

fn parse_file(path: &Path, text: &str) -> Result<Parsed, ConfigError> {
    let raw: RawFile = toml::from_str(text).map_err(|e| toml_error(path, text, &e))?;
    Checker { path }.file(raw)
}

/// toml's error as one line: `line L, column C in [table], `source line`: message`.
fn toml_error(path: &Path, text: &str, err: &toml::de::Error) -> ConfigError {
    let location = err
        .span()
        .map(|span| locate(text, span.start))
        .unwrap_or_default();
    ConfigError::Toml {
        path: path.to_path_buf(),
        message: format!("{location}{}", one_line(err.message())),
    }
}

fn one_line(message: &str) -> String {
    let parts: Vec<&str> = message
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    parts.join("; ")
}

fn locate(text: &str, offset: usize) -> String {
    let before = text.get(..offset).unwrap_or(text);
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line_no = before.matches('\n').count() + 1;
    let column = before[line_start..].chars().count() + 1;
    let line = text[line_start..].lines().next().unwrap_or("").trim();
    let table = if line.starts_with('[') {
        String::new()
    } else {
        enclosing_table(&text[..line_start])
    };
    let shown: String = line.chars().take(60).collect();
    format!("line {line_no}, column {column}{table}, `{shown}`: ")
}

/// ` in [name]` for the last table header in `before`, or nothing at top level.
fn enclosing_table(before: &str) -> String {
    before
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .and_then(|l| l.rfind(']').map(|end| format!(" in {}", &l[..=end])))
        .unwrap_or_default()
}

// ---------------------------------------------------------------- stage 2: validation

/// Formats a user's number for a message: plain, or exponent form when tiny or huge.
struct Num(f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        if v.is_finite() && v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e7) {
            write!(f, "{v:e}")
        } else {
            write!(f, "{v}")
        }
    }
}

struct Geometry {
    box_side: f64,
    box_mfp: f64,
    particles: usize,
}

/// Turns raw structs into typed values; every error names `path`.
struct Checker<'a> {
    path: &'a Path,
}

type Checked<T> = Result<T, ConfigError>;

impl Checker<'_> {
    fn fail(&self, key: &str, message: String) -> ConfigError {
        ConfigError::Invalid {
            path: self.path.to_path_buf(),
            key: key.to_owned(),
            message,
        }
    }

    /// `key = value, rule`.
    fn bad(&self, key: &str, value: impl fmt::Display, rule: &str) -> ConfigError {
        self.fail(key, format!("{key} = {value}, {rule}"))
    }

    /// `key = value rule`, for a rule about a value derived from it.
    fn gives(&self, key: &str, value: impl fmt::Display, rule: &str) -> ConfigError {
        self.fail(key, format!("{key} = {value} {rule}"))
    }

    fn file(&self, raw: RawFile) -> Checked<Parsed> {
        if raw.dsmc.is_some() {
            return Err(self.fail(
                "dsmc",
                "[dsmc] is not supported: DSMC is not built yet (it comes in a later issue); \
                 remove the table"
                    .into(),
            ));
        }
        match raw {
            RawFile {
                suite: Some(suite),
                scene: None,
                md: None,
                ..
            } => self.suite(suite).map(Parsed::Suite),
            RawFile { suite: Some(_), .. } => Err(self.fail(
                "suite",
                "a suite file holds only [suite]; found [scene] or [md] as well".into(),
            )),
            RawFile {
                scene: Some(scene),
                md,
                ..
            } => self.scene(scene, md.unwrap_or_default()).map(Parsed::Scene),
            RawFile { md: Some(_), .. } => Err(self.fail(
                "scene",
                "[md] given without [scene]; a scene file needs [scene]".into(),
            )),
            _ => Err(self.fail(
                "scene",
                "no [scene] or [suite] table; a scene file needs [scene], a suite file [suite]"
                    .into(),
            )),
        }
    }

    fn suite(&self, raw: RawSuite) -> Checked<Vec<String>> {
        let rule = "must list at least one scene file, relative to the suite's folder";
        match raw.scenes {
            None => Err(self.fail("suite.scenes", format!("suite.scenes is missing ({rule})"))),
            Some(list) if list.is_empty() => Err(self.bad("suite.scenes", "[]", rule)),
            Some(list) => Ok(list),
        }
    }

    fn scene(&self, raw: RawScene, md: RawMd) -> Checked<Scene> {
        let name = self.name(raw.name)?;
        let engine = self.engine(raw.engine)?;
        let density = self.density(raw.density)?;
        let geometry = self.geometry(density, raw.box_mfp, raw.particles)?;
        let (snapshot_every, collision_window) =
            self.sampling(raw.snapshot_every, raw.collision_window, geometry.particles)?;
        Ok(Scene {
            path: self.path.to_path_buf(),
            name,
            engine,
            density,
            box_side: geometry.box_side,
            box_mfp: geometry.box_mfp,
            particles: geometry.particles,
            restitution: self.restitution(raw.restitution)?,
            warmup_tau: self.float("scene.warmup_tau", raw.warmup_tau, |t| t >= 0.0, ">= 0")?,
            tau_max: self.float("scene.tau_max", raw.tau_max, |t| t > 0.0, "> 0")?,
            snapshot_every,
            collision_window,
            // In range of u32 and u64 by the bounds checked.
            runs: self.int("scene.runs", raw.runs, 1, i64::from(u32::MAX))? as u32,
            seed: self.int("scene.seed", raw.seed, 0, i64::MAX)? as u64,
            md: self.knobs(md, geometry.box_side)?,
        })
    }

    fn present<T>(&self, key: &str, value: Option<T>, rule: &str) -> Checked<T> {
        value.ok_or_else(|| self.fail(key, format!("{key} is missing (required, must be {rule})")))
    }

    /// A finite number satisfying `ok`; `rule` completes "must be ...".
    fn number(&self, key: &str, v: f64, ok: fn(f64) -> bool, rule: &str) -> Checked<f64> {
        if !v.is_finite() {
            Err(self.bad(key, Num(v), &format!("must be a finite number {rule}")))
        } else if !ok(v) {
            Err(self.bad(key, Num(v), &format!("must be {rule}")))
        } else {
            Ok(v)
        }
    }

    fn float(&self, key: &str, v: Option<f64>, ok: fn(f64) -> bool, rule: &str) -> Checked<f64> {
        let v = self.present(key, v, rule)?;
        self.number(key, v, ok, rule)
    }

    fn opt_float(
        &self,
        key: &str,
        v: Option<f64>,
        ok: fn(f64) -> bool,
        rule: &str,
    ) -> Checked<Option<f64>> {
        v.map(|v| self.number(key, v, ok, rule)).transpose()
    }

    fn int_value(&self, key: &str, v: i64, min: i64, max: i64) -> Checked<i64> {
        if v < min {
            Err(self.bad(key, v, &format!("must be >= {min}")))
        } else if v > max {
            Err(self.bad(key, v, &format!("must be <= {max}")))
        } else {
            Ok(v)
        }
    }

    fn int(&self, key: &str, v: Option<i64>, min: i64, max: i64) -> Checked<i64> {
        let v = self.present(key, v, &format!("an integer in [{min}, {max}]"))?;
        self.int_value(key, v, min, max)
    }

    fn name(&self, v: Option<String>) -> Checked<String> {
        let rule = "a non-empty Zenoh key chunk: printable ASCII, no whitespace, \
                    none of / * $ ? #";
        let name = self.present("scene.name", v, rule)?;
        let valid = !name.is_empty()
            && name
                .chars()
                .all(|c| c.is_ascii_graphic() && !"/*$?#".contains(c));
        if valid {
            Ok(name)
        } else {
            Err(self.bad(
                "scene.name",
                format!("{name:?}"),
                &format!("must be {rule}"),
            ))
        }
    }

    fn engine(&self, v: Option<String>) -> Checked<EngineKind> {
        let rule = "\"md\" or \"dsmc\"";
        let engine = self.present("scene.engine", v, rule)?;
        engine.parse().map_err(|_| {
            self.bad(
                "scene.engine",
                format!("{engine:?}"),
                &format!("must be {rule}"),
            )
        })
    }

    fn density(&self, v: Option<f64>) -> Checked<f64> {
        let rule = "in (0, 1.1547) sigma^-2 (below close packing 2/sqrt(3))";
        let n = self.float(
            "scene.density",
            v,
            |n| n > 0.0 && n < CLOSE_PACKING_DENSITY,
            rule,
        )?;
        let packing = PI * n / 4.0;
        if packing > MAX_START_PACKING {
            return Err(self.gives(
                "scene.density",
                Num(n),
                &format!(
                    "gives packing fraction pi n/4 = {packing:.4}, must be <= 0.5 \
                     (n <= 0.6366): the random start cannot place disks beyond that"
                ),
            ));
        }
        Ok(n)
    }

    fn geometry(&self, n: f64, box_mfp: Option<f64>, particles: Option<i64>) -> Checked<Geometry> {
        match (box_mfp, particles) {
            (Some(m), None) => self.box_from_mfp(n, m),
            (None, Some(p)) => self.box_from_particles(n, p),
            (Some(_), Some(_)) => Err(self.fail(
                "scene.box_mfp",
                "scene.box_mfp and scene.particles are both given; give exactly one".into(),
            )),
            (None, None) => Err(self.fail(
                "scene.box_mfp",
                "neither scene.box_mfp nor scene.particles is given; give exactly one \
                 (box side in mean free paths, or particle count)"
                    .into(),
            )),
        }
    }

    fn box_from_mfp(&self, n: f64, box_mfp: f64) -> Checked<Geometry> {
        let key = "scene.box_mfp";
        let m = self.number(key, box_mfp, |m| m > 0.0, "> 0")?;
        let box_side = m * mean_free_path(n);
        self.min_box_side(key, Num(m), box_side, n)?;
        let count = (n * box_side * box_side).round();
        if count > MAX_PARTICLES as f64 {
            let rule = format!(
                "gives N = {}, must give N <= {MAX_PARTICLES} (memory)",
                Num(count)
            );
            return Err(self.gives(key, Num(m), &rule));
        }
        if count < 2.0 {
            return Err(self.gives(key, Num(m), &format!("gives N = {count}, must give N >= 2")));
        }
        Ok(Geometry {
            box_side,
            box_mfp: m,
            // A whole number in [2, MAX_PARTICLES].
            particles: count as usize,
        })
    }

    fn box_from_particles(&self, n: f64, particles: i64) -> Checked<Geometry> {
        let key = "scene.particles";
        if particles > MAX_PARTICLES as i64 {
            let rule = format!("must be <= {MAX_PARTICLES} (memory)");
            return Err(self.bad(key, particles, &rule));
        }
        // In [2, MAX_PARTICLES] after this check.
        let count = self.int_value(key, particles, 2, MAX_PARTICLES as i64)? as usize;
        let box_side = (count as f64 / n).sqrt();
        self.min_box_side(key, count, box_side, n)?;
        Ok(Geometry {
            box_side,
            box_mfp: box_side / mean_free_path(n),
            particles: count,
        })
    }

    fn min_box_side(&self, key: &str, value: impl fmt::Display, side: f64, n: f64) -> Checked<()> {
        if side >= MIN_BOX_SIDE {
            return Ok(());
        }
        let rule = format!(
            "gives box side L = {side:.4} sigma at density {}, must give L >= 4 sigma",
            Num(n)
        );
        Err(self.gives(key, value, &rule))
    }

    fn restitution(&self, v: Option<f64>) -> Checked<f64> {
        self.float("scene.restitution", v, |a| a > 0.0 && a <= 1.0, "in (0, 1]")
    }

    /// `(snapshot_every, collision_window)`.
    fn sampling(&self, every: Option<f64>, window: Option<f64>, n: usize) -> Checked<(f64, f64)> {
        let every = self.float("scene.snapshot_every", every, |s| s > 0.0, "> 0")?;
        if every * (n as f64) < 1.0 {
            let rule = format!(
                "must be >= 1/N = {} (at least one collision between snapshots, N = {n})",
                Num(1.0 / n as f64)
            );
            return Err(self.bad("scene.snapshot_every", Num(every), &rule));
        }
        let key = "scene.collision_window";
        let window = self.float(key, window, |w| w > 0.0, "> 0")?;
        let ratio = window / every;
        let whole = ratio.round();
        if whole < 1.0 || (ratio - whole).abs() > MULTIPLE_TOLERANCE * ratio {
            let rule = format!(
                "must be a whole multiple of scene.snapshot_every = {} (within 1e-9 relative)",
                Num(every)
            );
            return Err(self.bad(key, Num(window), &rule));
        }
        Ok((every, window))
    }

    fn knobs(&self, raw: RawMd, box_side: f64) -> Checked<MdKnobs> {
        let defaults = MdKnobs::default();
        Ok(MdKnobs {
            cell_size: self.cell_size(raw.cell_size, box_side)?,
            tc: self.opt_float(
                "md.tc",
                raw.tc,
                |t| t > 0.0 && t < 1.0,
                "in (0, 1) mean free times",
            )?,
            collapse_collisions: raw
                .collapse_collisions
                .map(|c| self.int_value("md.collapse_collisions", c, 2, i64::from(u32::MAX)))
                .transpose()?
                // In range of u32 by the bounds checked.
                .map_or(defaults.collapse_collisions, |c| c as u32),
            collapse_window: self
                .opt_float(
                    "md.collapse_window",
                    raw.collapse_window,
                    |w| w > 0.0,
                    "> 0",
                )?
                .unwrap_or(defaults.collapse_window),
            rescale_below: self
                .opt_float(
                    "md.rescale_below",
                    raw.rescale_below,
                    |r| r > 0.0 && r < 1.0,
                    "in (0, 1)",
                )?
                .unwrap_or(defaults.rescale_below),
            overlap_tolerance: self
                .opt_float(
                    "md.overlap_tolerance",
                    raw.overlap_tolerance,
                    |o| o > 0.0,
                    "> 0",
                )?
                .unwrap_or(defaults.overlap_tolerance),
        })
    }

    fn cell_size(&self, v: Option<f64>, box_side: f64) -> Checked<Option<f64>> {
        let key = "md.cell_size";
        let Some(size) = self.opt_float(key, v, |c| c >= 1.0, ">= 1 sigma")? else {
            return Ok(None);
        };
        let max = box_side / 3.0;
        if size > max {
            let rule = format!("must be in [1, L/3] = [1, {max:.4}] sigma");
            return Err(self.bad(key, Num(size), &rule));
        }
        Ok(Some(size))
    }
}

/// Dilute hard-disk mean free path lambda_H = 1 / (2 sqrt(2) n sigma), sigma = 1.
fn mean_free_path(density: f64) -> f64 {
    1.0 / (2.0 * SQRT_2 * density)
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
        Parsed::Scene(scene) => Ok(scene),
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

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"
[scene]
name = "t"
engine = "md"
density = 0.05
box_mfp = 80.0
restitution = 0.9
warmup_tau = 10.0
tau_max = 200.0
snapshot_every = 1.0
collision_window = 5.0
runs = 10
seed = 1
"#;

    fn parse(text: &str) -> Result<Scene, ConfigError> {
        parse_scene("x.toml", text)
    }

    fn error(text: &str) -> String {
        match parse(text) {
            Ok(scene) => panic!("accepted: {scene:?}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn config_paper_geometry() {
        let scene = parse(BASE).unwrap();
        assert_eq!(scene.particles, 16000);
        assert!((scene.box_side - 80.0 / (2.0 * SQRT_2 * 0.05)).abs() < 1e-12);
        assert_eq!(scene.box_mfp, 80.0);
        assert_eq!(scene.md, MdKnobs::default());
        let dilute = BASE.replace("0.05", "0.0125");
        assert_eq!(parse(&dilute).unwrap().particles, 64000);
    }

    #[test]
    fn config_particles_give_box_side() {
        let text = BASE.replace("box_mfp = 80.0", "particles = 1000");
        let scene = parse(&text).unwrap();
        assert!((scene.box_side - (1000.0f64 / 0.05).sqrt()).abs() < 1e-12);
        assert!((scene.box_mfp * mean_free_path(0.05) - scene.box_side).abs() < 1e-9);
        let md = scene.md_params(3);
        assert_eq!(md.particles, 1000);
        assert!((md.density() - 0.05).abs() < 1e-12);
        assert_eq!(md.seed, scene.run_seed(3));
    }

    #[test]
    fn config_md_knobs() {
        let text = format!("{BASE}[md]\ncell_size = 2.5\ntc = 1e-5\ncollapse_collisions = 50\n");
        let knobs = parse(&text).unwrap().md;
        assert_eq!(knobs.cell_size, Some(2.5));
        assert_eq!(knobs.tc, Some(1e-5));
        assert_eq!(knobs.collapse_collisions, 50);
        assert_eq!(knobs.rescale_below, MdKnobs::default().rescale_below);
    }

    #[test]
    fn config_splitmix_reference_values() {
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
        let scene = parse(BASE).unwrap();
        assert_eq!(scene.run_seed(0), 16_860_738_450_190_168_606);
        assert_eq!(scene.run_seed(1), 16_171_810_823_986_729_605);
    }

    #[test]
    fn config_messages_are_one_line() {
        let e = error(&BASE.replace("0.9", "1.3"));
        assert_eq!(e, "x.toml: scene.restitution = 1.3, must be in (0, 1]");
        let e = error(&BASE.replace("density = 0.05", "density = \"0.05\""));
        assert!(
            e.starts_with("x.toml: line 5, column 11 in [scene], `density"),
            "{e}"
        );
        assert!(!e.contains('\n'), "{e}");
        let e = error(&BASE.replace("seed = 1", "seed = "));
        assert!(!e.contains('\n'), "{e}");
    }

    #[test]
    fn config_non_finite_rejected() {
        let e = error(&BASE.replace("tau_max = 200.0", "tau_max = inf"));
        assert!(
            e.contains("scene.tau_max = inf, must be a finite number"),
            "{e}"
        );
        let e = error(&BASE.replace("box_mfp = 80.0", "box_mfp = nan"));
        assert!(e.contains("scene.box_mfp = NaN"), "{e}");
    }

    #[test]
    fn config_window_multiple_tolerance() {
        let ok = BASE.replace("collision_window = 5.0", "collision_window = 0.3");
        let ok = ok.replace("snapshot_every = 1.0", "snapshot_every = 0.1");
        assert_eq!(parse(&ok).unwrap().collision_window, 0.3);
        let bad = BASE.replace("collision_window = 5.0", "collision_window = 0.5");
        assert!(error(&bad).contains("whole multiple"));
    }

    #[test]
    fn config_engine_override_and_parse() {
        let scene = parse(BASE).unwrap().with_engine(EngineKind::Dsmc);
        assert_eq!(scene.engine, EngineKind::Dsmc);
        assert_eq!("md".parse::<EngineKind>(), Ok(EngineKind::Md));
        assert!("mc".parse::<EngineKind>().is_err());
        assert_eq!(EngineKind::Dsmc.to_string(), "dsmc");
    }
}
