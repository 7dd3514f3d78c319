//! Extended XYZ files (for OVITO and ASE): one text frame per snapshot.
//!
//! Owns: the frame layout — the particle count, then a comment line with
//! `Lattice="L 0 0 0 L 0 0 0 1"`, `Properties=species:S:1:pos:R:3:velo:R:3`,
//! `pbc="T T F"`, `tau`, `time` and `step` (binary collisions), then one line per disk:
//! species `X` (ASE's dummy element), position and real velocity with z = 0. Floats are
//! written in Rust's shortest round-trip form, so they read back exactly.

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
            writeln!(
                self.out,
                "Lattice=\"{l:?} 0 0 0 {l:?} 0 0 0 1\" Properties=species:S:1:pos:R:3:velo:R:3 \
                 pbc=\"T T F\" tau={:?} time={:?} step={}",
                f.tau, f.time, f.collisions
            )?;
            for (p, v) in f.pos.iter().zip(&f.vel) {
                writeln!(self.out, "X {:?} {:?} 0 {:?} {:?} 0", p.x, p.y, v.x, v.y)?;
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
