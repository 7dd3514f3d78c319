//! Extended XYZ files (for OVITO and ASE): one text frame per snapshot.
//!
//! Owns: the frame layout — the particle count, then a comment line with
//! `Lattice="L 0 0 0 L 0 0 0 1"`,
//! `Properties=species:S:1:pos:R:3:velo:R:3:momenta:R:3:masses:R:1:radius:R:1`,
//! `pbc="T T F"`, `tau`, `time`, `step` (binary collisions) and `contact_pairs` (the ids
//! of the pairs in contact, two by two; see [`super::contacts`]), then one line per disk:
//! species `X` (ASE's dummy element), position, real velocity, momentum (m = 1: ASE
//! reads velocities from momenta and masses), mass 1 and radius 0.5, with z = 0. Floats
//! are written in Rust's shortest round-trip form, so they read back exactly.

use super::Frame;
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
    pub fn push(&mut self, f: &Frame) -> anyhow::Result<()> {
        let l = self.box_side;
        let mut w = || -> std::io::Result<()> {
            writeln!(self.out, "{}", f.pos.len())?;
            let pairs: Vec<String> = f.contacts.iter().map(|(i, j)| format!("{i} {j}")).collect();
            writeln!(
                self.out,
                "Lattice=\"{l:?} 0 0 0 {l:?} 0 0 0 1\" \
                 Properties=species:S:1:pos:R:3:velo:R:3:momenta:R:3:masses:R:1:radius:R:1 \
                 pbc=\"T T F\" tau={:?} time={:?} step={} contact_pairs=\"{}\"",
                f.tau,
                f.time,
                f.collisions,
                pairs.join(" ")
            )?;
            for (p, v) in f.pos.iter().zip(&f.vel) {
                let (x, y, vx, vy) = (p.x, p.y, v.x, v.y);
                writeln!(
                    self.out,
                    "X {x:?} {y:?} 0 {vx:?} {vy:?} 0 {vx:?} {vy:?} 0 1 0.5"
                )?;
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
