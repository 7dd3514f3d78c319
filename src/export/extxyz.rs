//! Extended XYZ files (for OVITO and ASE): one text frame per snapshot.
//!
//! Owns: the frame layout — the particle count, then a comment line with
//! `Lattice="L 0 0 0 L 0 0 0 1"` and `pbc="T T F"` for disks (`Lattice="L 0 0 0 L 0 0 0
//! L"` and `pbc="T T T"` for spheres),
//! `Properties=species:S:1:pos:R:3:velo:R:3:momenta:R:3:masses:R:1:radius:R:1`,
//! `tau`, `time`, `step` (binary collisions) and `contact_pairs` (the ids of the pairs in
//! contact, two by two; see [`super::contacts`]), then one line per particle: species `X`
//! (ASE's dummy element), position, real velocity, momentum (m = 1: ASE reads velocities
//! from momenta and masses), mass 1 and radius 0.5, with z = 0 (written `0`) for disks.
//! Floats are written in Rust's shortest round-trip form, so they read back exactly.

use super::Frame;
use crate::engine::Vector;
use anyhow::Context;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// An open extended-XYZ file.
pub struct ExtXyz {
    out: BufWriter<std::fs::File>,
    path: PathBuf,
    box_side: f64,
}

impl ExtXyz {
    /// Creates `path` for frames in a box of side `box_side`.
    pub fn create(path: &Path, box_side: f64) -> anyhow::Result<Self> {
        let f =
            std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
        Ok(Self {
            out: BufWriter::new(f),
            path: path.to_path_buf(),
            box_side,
        })
    }

    /// Appends one frame.
    pub fn push<V: Vector>(&mut self, f: &Frame<V>) -> anyhow::Result<()> {
        let (l, d) = (self.box_side, V::D);
        let (lz, pbc) = match d {
            3 => (format!("{l:?}"), "T T T"),
            _ => ("1".to_string(), "T T F"),
        };
        // Three components, `0` beyond the dimension.
        let xyz = |p: &V| -> String {
            (0..3)
                .map(|k| match k < d {
                    true => format!("{:?}", p[k]),
                    false => "0".into(),
                })
                .collect::<Vec<_>>()
                .join(" ")
        };
        let mut w = || -> std::io::Result<()> {
            writeln!(self.out, "{}", f.pos.len())?;
            let pairs: Vec<String> = f.contacts.iter().map(|(i, j)| format!("{i} {j}")).collect();
            writeln!(
                self.out,
                "Lattice=\"{l:?} 0 0 0 {l:?} 0 0 0 {lz}\" \
                 Properties=species:S:1:pos:R:3:velo:R:3:momenta:R:3:masses:R:1:radius:R:1 \
                 pbc=\"{pbc}\" tau={:?} time={:?} step={} contact_pairs=\"{}\"",
                f.tau,
                f.time,
                f.collisions,
                pairs.join(" ")
            )?;
            for (p, v) in f.pos.iter().zip(&f.vel) {
                let (r, u) = (xyz(p), xyz(v));
                writeln!(self.out, "X {r} {u} {u} 1 0.5")?;
            }
            Ok(())
        };
        w().with_context(|| format!("writing {}", self.path.display()))
    }

    /// Flushes and closes the file.
    pub fn finish(mut self) -> anyhow::Result<()> {
        self.out
            .flush()
            .with_context(|| format!("writing {}", self.path.display()))
    }
}
