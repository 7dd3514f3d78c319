//! H5MD files (de Buyl et al., Comput. Phys. Commun. 185, 1546 (2014), version 1.1).
//!
//! Owns: the layout of one run in one file — `h5md` (version, author, creator),
//! `particles/all/box` (dimension d = 2 or 3 as the run start says, d periodic boundaries,
//! d edges L; position and velocity values N x d a frame), time series
//! `particles/all/{position,velocity}` and `observables/{tau,temperature,a2}` as groups
//! of `step` (binary collisions), `time` and `value`, grown by one frame at a time, each
//! `value` and `time` with its H5MD `unit` attribute (sigma = m = 1, T(0) = 1, so times
//! are in t0 = sigma (m / T(0))^1/2); `observables/contact_pairs/value`, rows of
//! (frame, i, j) for the pairs in contact at each frame (see [`super::contacts`]); and
//! the scene in `parameters` (attributes, and the run start's scene JSON).

use super::Frame;
use crate::engine::Vector;
use crate::protocol::RunStart;
use anyhow::Context;
use hdf5::types::VarLenUnicode;
use hdf5::{Dataset, File, Group};
use std::path::Path;
use std::str::FromStr;

/// One time series: its `step`, `time` and `value` datasets.
struct Series {
    step: Dataset,
    time: Dataset,
    value: Dataset,
}

/// An open H5MD file of one run.
pub struct H5md {
    file: File,
    position: Series,
    velocity: Series,
    temperature: Series,
    a2: Series,
    tau: Series,
    contacts: Dataset,
    n: usize,
    /// The dimension.
    d: usize,
    frames: usize,
}

fn text(s: &str) -> anyhow::Result<VarLenUnicode> {
    VarLenUnicode::from_str(s).map_err(|e| anyhow::anyhow!("{e}"))
}

fn attr_str(g: &hdf5::Location, name: &str, v: &str) -> anyhow::Result<()> {
    g.new_attr::<VarLenUnicode>()
        .shape(())
        .create(name)?
        .write_scalar(&text(v)?)?;
    Ok(())
}

/// A series in `g` whose values have per-frame shape `shape` (empty: scalars), values
/// in `unit`.
fn series(g: &Group, shape: &[usize], unit: &str) -> anyhow::Result<Series> {
    let s = bare_series(g, shape)?;
    attr_str(&s.value, "unit", unit)?;
    attr_str(&s.time, "unit", "t0")?;
    Ok(s)
}

fn bare_series(g: &Group, shape: &[usize]) -> anyhow::Result<Series> {
    let step = g
        .new_dataset::<i64>()
        .shape((0..,))
        .chunk(256)
        .create("step")?;
    let time = g
        .new_dataset::<f64>()
        .shape((0..,))
        .chunk(256)
        .create("time")?;
    let value = match shape {
        [] => g
            .new_dataset::<f64>()
            .shape((0..,))
            .chunk(256)
            .create("value")?,
        [n, d] => g
            .new_dataset::<f64>()
            .shape((0.., *n, *d))
            .chunk((1, *n, *d))
            .create("value")?,
        _ => anyhow::bail!("unsupported series shape {shape:?}"),
    };
    Ok(Series { step, time, value })
}

impl Series {
    fn push<V>(
        &self,
        k: usize,
        f: &Frame<V>,
        flat: Option<(&[f64], usize, usize)>,
        scalar: f64,
    ) -> anyhow::Result<()> {
        self.step.resize(k + 1)?;
        self.step
            .write_slice(&[f.collisions as i64][..], k..k + 1)?;
        self.time.resize(k + 1)?;
        self.time.write_slice(&[f.time][..], k..k + 1)?;
        match flat {
            Some((v, n, d)) => {
                self.value.resize((k + 1, n, d))?;
                let a = ndarray::ArrayView2::from_shape((n, d), v)?;
                self.value.write_slice(a, (k, .., ..))?;
            }
            None => {
                self.value.resize(k + 1)?;
                self.value.write_slice(&[scalar][..], k..k + 1)?;
            }
        }
        Ok(())
    }
}

impl H5md {
    /// Creates `path` for the run that `start` opened (`scene`, `engine` from its key).
    pub fn create(path: &Path, start: &RunStart, engine: &str) -> anyhow::Result<Self> {
        let make = || -> anyhow::Result<Self> {
            let file = File::create(path)?;
            let h5md = file.create_group("h5md")?;
            h5md.new_attr::<i32>()
                .shape(2)
                .create("version")?
                .write(&[1, 1])?;
            let author = h5md.create_group("author")?;
            attr_str(&author, "name", "gran-node export")?;
            let creator = h5md.create_group("creator")?;
            attr_str(&creator, "name", "gran-node")?;
            attr_str(&creator, "version", env!("CARGO_PKG_VERSION"))?;
            let all = file.create_group("particles")?.create_group("all")?;
            let bx = all.create_group("box")?;
            let d = usize::from(start.dimension);
            bx.new_attr::<i32>()
                .shape(())
                .create("dimension")?
                .write_scalar(&i32::from(start.dimension))?;
            let periodic = vec![text("periodic")?; d];
            bx.new_attr::<VarLenUnicode>()
                .shape(d)
                .create("boundary")?
                .write(&periodic)?;
            let l = start.box_side;
            let edges = bx.new_dataset::<f64>().shape(d).create("edges")?;
            edges.write(&vec![l; d])?;
            attr_str(&edges, "unit", "sigma")?;
            let n = start.particles as usize;
            let obs = file.create_group("observables")?;
            let params = file.create_group("parameters")?;
            Self::scene(&params, start, engine)?;
            Ok(Self {
                position: series(&all.create_group("position")?, &[n, d], "sigma")?,
                velocity: series(&all.create_group("velocity")?, &[n, d], "sigma t0-1")?,
                temperature: series(&obs.create_group("temperature")?, &[], "T0")?,
                a2: series(&obs.create_group("a2")?, &[], "1")?,
                tau: series(&obs.create_group("tau")?, &[], "1")?,
                contacts: obs
                    .create_group("contact_pairs")?
                    .new_dataset::<i64>()
                    .shape((0.., 3))
                    .chunk((256, 3))
                    .create("value")?,
                file,
                n,
                d,
                frames: 0,
            })
        };
        make().with_context(|| format!("creating {}", path.display()))
    }

    fn scene(p: &Group, s: &RunStart, engine: &str) -> anyhow::Result<()> {
        attr_str(p, "scene", &s.scene)?;
        attr_str(p, "engine", engine)?;
        attr_str(p, "software", &s.software)?;
        attr_str(p, "scene_json", &s.meta_json)?;
        p.new_attr::<u32>()
            .shape(())
            .create("run")?
            .write_scalar(&s.run)?;
        p.new_attr::<u64>()
            .shape(())
            .create("seed")?
            .write_scalar(&s.seed)?;
        p.new_attr::<u32>()
            .shape(())
            .create("particles")?
            .write_scalar(&s.particles)?;
        for (k, v) in [
            ("box_side", s.box_side),
            ("restitution", s.restitution),
            ("snapshot_every", s.snapshot_every),
        ] {
            p.new_attr::<f64>().shape(()).create(k)?.write_scalar(&v)?;
        }
        Ok(())
    }

    /// Appends one frame (of the run start's dimension).
    pub fn push<V: Vector>(&mut self, f: &Frame<V>) -> anyhow::Result<()> {
        anyhow::ensure!(V::D == self.d, "a {}D frame in a {}D file", V::D, self.d);
        let k = self.frames;
        let flat = |v: &[V]| {
            v.iter()
                .flat_map(|p| p.as_slice().iter().copied())
                .collect::<Vec<f64>>()
        };
        let (pos, vel) = (flat(&f.pos), flat(&f.vel));
        self.position
            .push(k, f, Some((&pos, self.n, self.d)), 0.0)?;
        self.velocity
            .push(k, f, Some((&vel, self.n, self.d)), 0.0)?;
        self.temperature.push(k, f, None, f.temperature)?;
        self.a2.push(k, f, None, f.a2)?;
        self.tau.push(k, f, None, f.tau)?;
        if !f.contacts.is_empty() {
            let at = self.contacts.shape()[0];
            let rows: Vec<i64> = f
                .contacts
                .iter()
                .flat_map(|&(i, j)| [k as i64, i64::from(i), i64::from(j)])
                .collect();
            self.contacts.resize((at + f.contacts.len(), 3))?;
            let a = ndarray::ArrayView2::from_shape((f.contacts.len(), 3), &rows)?;
            self.contacts
                .write_slice(a, (at..at + f.contacts.len(), ..))?;
        }
        self.frames += 1;
        Ok(())
    }

    /// Flushes and closes the file.
    pub fn finish(self) -> anyhow::Result<()> {
        self.file.flush()?;
        Ok(())
    }
}
