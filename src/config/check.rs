//! Stage 2: a checker turns the raw structs into a [`Scene`], rejecting the first value
//! out of range with a [`ConfigError::Invalid`] that names the key and its allowed range.

use std::fmt;
use std::path::Path;

use crate::engine::md::MdKnobs;

use super::raw::{Parsed, RawDsmc, RawFile, RawMd, RawOutput, RawScene, RawSuite};
use super::{ConfigError, Dimension, EngineKind, MAX_PARTICLES, MULTIPLE_TOLERANCE, Scene};
use crate::engine::dsmc::{DsmcKnobs, Model as DsmcModel};

/// Formats a user's number for a message: plain, or exponent form when tiny or huge.
pub(super) struct Num(pub(super) f64);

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

/// Turns raw structs into typed values; every error names `path`.
pub(super) struct Checker<'a> {
    pub(super) path: &'a Path,
}

pub(super) type Checked<T> = Result<T, ConfigError>;

impl Checker<'_> {
    pub(super) fn fail(&self, key: &str, message: String) -> ConfigError {
        ConfigError::Invalid {
            path: self.path.to_path_buf(),
            key: key.to_owned(),
            message,
        }
    }

    /// `key = value, rule`.
    pub(super) fn bad(&self, key: &str, value: impl fmt::Display, rule: &str) -> ConfigError {
        self.fail(key, format!("{key} = {value}, {rule}"))
    }

    /// `key = value rule`, for a rule about a value derived from it.
    pub(super) fn gives(&self, key: &str, value: impl fmt::Display, rule: &str) -> ConfigError {
        self.fail(key, format!("{key} = {value} {rule}"))
    }

    pub(super) fn file(&self, raw: RawFile) -> Checked<Parsed> {
        match raw {
            RawFile {
                suite: Some(suite),
                scene: None,
                md: None,
                dsmc: None,
                output: None,
            } => self.suite(suite).map(Parsed::Suite),
            RawFile { suite: Some(_), .. } => Err(self.fail(
                "suite",
                "a suite file holds only [suite]; found [scene], [md], [dsmc] or [output] as well"
                    .into(),
            )),
            RawFile {
                scene: Some(scene),
                md,
                dsmc,
                output,
                ..
            } => self
                .scene(scene, md.unwrap_or_default(), output.unwrap_or_default())
                .and_then(|sc| self.with_dsmc(sc, dsmc.unwrap_or_default()))
                .map(|s| Parsed::Scene(Box::new(s))),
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

    fn scene(&self, raw: RawScene, md: RawMd, output: RawOutput) -> Checked<Scene> {
        let name = self.name(raw.name)?;
        let engine = self.engine(raw.engine)?;
        let dimension = self.dimension(raw.dimension)?;
        let density = self.density(dimension, raw.density)?;
        let geometry = self.geometry(dimension, density, raw.box_mfp, raw.particles)?;
        let (snapshot_every, collision_window) =
            self.sampling(raw.snapshot_every, raw.collision_window, geometry.particles)?;
        Ok(Scene {
            path: self.path.to_path_buf(),
            name,
            engine,
            dimension,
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
            full_every: self.full_every(dimension, output.full_snapshot_every, snapshot_every)?,
            record_probability: self
                .opt_float(
                    "output.record_probability",
                    output.record_probability,
                    |p| p > 0.0 && p <= 1.0,
                    "in (0, 1]",
                )?
                .unwrap_or(1.0),
            dsmc: DsmcKnobs::default(),
        })
    }

    /// The `[dsmc]` knobs of a checked scene (simulated particles default to the
    /// scene's N).
    fn with_dsmc(&self, mut sc: Scene, raw: RawDsmc) -> Checked<Scene> {
        let d = DsmcKnobs::default();
        let particles = raw
            .particles
            .map(|n| self.int_value("dsmc.particles", n, 2, MAX_PARTICLES as i64))
            .transpose()?
            .map_or(sc.particles, |n| n as usize);
        let model = match raw.model.as_deref() {
            None | Some("auto") => DsmcModel::Auto,
            Some("homogeneous") => DsmcModel::Homogeneous,
            Some("spatial") => DsmcModel::Spatial,
            Some(other) => {
                return Err(self.bad(
                    "dsmc.model",
                    format!("{other:?}"),
                    "must be \"auto\", \"homogeneous\" or \"spatial\"",
                ));
            }
        };
        let cell_size = self
            .opt_float("dsmc.cell_size", raw.cell_size, |c| c > 0.0, "> 0 lambda_H")?
            .unwrap_or(d.cell_size);
        if cell_size > sc.box_mfp {
            let rule = format!("must be at most the box, {} lambda_H", Num(sc.box_mfp));
            return Err(self.bad("dsmc.cell_size", Num(cell_size), &rule));
        }
        let dt = self
            .opt_float(
                "dsmc.dt",
                raw.dt,
                |t| t > 0.0 && t <= 10.0,
                "in (0, 10] mean free times",
            )?
            .unwrap_or(d.dt);
        sc.dsmc = DsmcKnobs {
            particles,
            cell_size,
            dt,
            model,
        };
        Ok(sc)
    }

    /// `[output] full_snapshot_every` in snapshot intervals (1 when omitted).
    fn full_every(&self, d: Dimension, v: Option<f64>, every: f64) -> Checked<u32> {
        let key = "output.full_snapshot_every";
        let Some(full) = v else {
            return Ok(1);
        };
        if d == Dimension::Three && (full - every).abs() > MULTIPLE_TOLERANCE * every {
            let rule = format!(
                "must equal scene.snapshot_every = {} in 3D (reduced snapshots on the \
                 30 x 30 grid are 2D only; a 3D run sends every snapshot in full)",
                Num(every)
            );
            return Err(self.bad(key, Num(full), &rule));
        }
        let ratio = full / every;
        let whole = ratio.round();
        if !(1.0..=1e6).contains(&whole) || (ratio - whole).abs() > MULTIPLE_TOLERANCE * ratio {
            let rule = format!(
                "must be a whole multiple of scene.snapshot_every = {} (within 1e-9 relative)",
                Num(every)
            );
            return Err(self.bad(key, Num(full), &rule));
        }
        Ok(whole as u32)
    }

    fn present<T>(&self, key: &str, value: Option<T>, rule: &str) -> Checked<T> {
        value.ok_or_else(|| self.fail(key, format!("{key} is missing (required, must be {rule})")))
    }

    /// A finite number satisfying `ok`; `rule` completes "must be ...".
    pub(super) fn number(
        &self,
        key: &str,
        v: f64,
        ok: fn(f64) -> bool,
        rule: &str,
    ) -> Checked<f64> {
        if !v.is_finite() {
            Err(self.bad(key, Num(v), &format!("must be a finite number {rule}")))
        } else if !ok(v) {
            Err(self.bad(key, Num(v), &format!("must be {rule}")))
        } else {
            Ok(v)
        }
    }

    pub(super) fn float(
        &self,
        key: &str,
        v: Option<f64>,
        ok: fn(f64) -> bool,
        rule: &str,
    ) -> Checked<f64> {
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

    pub(super) fn int_value(&self, key: &str, v: i64, min: i64, max: i64) -> Checked<i64> {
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
            renumber_every: self
                .opt_float(
                    "md.renumber_every",
                    raw.renumber_every,
                    |r| r >= 0.0,
                    ">= 0 tau",
                )?
                .unwrap_or(defaults.renumber_every),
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
