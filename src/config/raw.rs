//! Stage 1: serde parses the text into raw structs (`deny_unknown_fields`, every key
//! optional); syntax, type and unknown-key errors from `toml` become one-line
//! [`ConfigError::Toml`]s.

use std::path::Path;

use serde::Deserialize;

use super::check::Checker;
use super::{ConfigError, Scene};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawFile {
    pub(super) scene: Option<RawScene>,
    pub(super) md: Option<RawMd>,
    pub(super) output: Option<RawOutput>,
    pub(super) dsmc: Option<RawDsmc>,
    pub(super) suite: Option<RawSuite>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScene {
    pub(super) name: Option<String>,
    pub(super) engine: Option<String>,
    pub(super) dimension: Option<i64>,
    pub(super) density: Option<f64>,
    pub(super) box_mfp: Option<f64>,
    pub(super) particles: Option<i64>,
    pub(super) restitution: Option<f64>,
    pub(super) warmup_tau: Option<f64>,
    pub(super) tau_max: Option<f64>,
    pub(super) snapshot_every: Option<f64>,
    pub(super) collision_window: Option<f64>,
    pub(super) runs: Option<i64>,
    pub(super) seed: Option<i64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMd {
    pub(super) cell_size: Option<f64>,
    pub(super) tc: Option<f64>,
    pub(super) collapse_collisions: Option<i64>,
    pub(super) collapse_window: Option<f64>,
    pub(super) rescale_below: Option<f64>,
    pub(super) overlap_tolerance: Option<f64>,
    pub(super) renumber_every: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawOutput {
    pub(super) full_snapshot_every: Option<f64>,
    pub(super) record_probability: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDsmc {
    pub(super) particles: Option<i64>,
    pub(super) cell_size: Option<f64>,
    pub(super) dt: Option<f64>,
    pub(super) model: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSuite {
    pub(super) scenes: Option<Vec<String>>,
}

pub(super) enum Parsed {
    Scene(Box<Scene>),
    Suite(Vec<String>),
}

pub(super) fn read(path: &Path) -> Result<String, ConfigError> {
    std::fs::read_to_string(path).map_err(|e| ConfigError::Read {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

pub(super) fn parse_file(path: &Path, text: &str) -> Result<Parsed, ConfigError> {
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
