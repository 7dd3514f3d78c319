//! GSD files (HOOMD-blue's format; OVITO, MDAnalysis, freud and HOOMD read it): one frame
//! per full snapshot, 2D or 3D natively.
//!
//! Owns: the container (GSD file layer 2.1, little-endian: a 256-byte header, data chunks
//! packed back to back, then the namelist and the index, which the header points to when
//! the file is finished) and the frame layout (HOOMD schema 1.4): every frame holds
//! `configuration/{step,dimensions,box}` (step = binary collisions; disks: dimensions 2,
//! box [L, L, 0, 0, 0, 0]; spheres: dimensions 3, box [L, L, L, 0, 0, 0]),
//! `particles/{N,types,typeid,diameter,position,velocity}` (one type `A`, diameter 1 =
//! sigma, positions shifted to the box centred on 0 as HOOMD's box is, z = 0 for disks;
//! float32 as the schema says) and `log/{tau,time,temperature,a2}` (float64) and
//! `log/contact_count` and `log/contact_pair` (uint32: how many pairs are in contact, and
//! their ids, 2 per row; one row of u32::MAX when there are none; see
//! [`super::contacts`]).

use super::Frame;
use crate::engine::Vector;
use anyhow::Context;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

const MAGIC: u64 = 0x65DF_65DF_65DF_65DF;
const HEADER: u64 = 256;
/// File layer 2.1.
const GSD_VERSION: u32 = 2 << 16 | 1;
/// HOOMD schema 1.4.
const SCHEMA_VERSION: u32 = 1 << 16 | 4;

/// GSD type codes.
#[derive(Clone, Copy)]
enum Type {
    U8 = 1,
    U32 = 3,
    U64 = 4,
    I8 = 5,
    F32 = 9,
    F64 = 10,
}

/// One index entry: frame, rows, location, columns, name id, type.
struct Entry {
    frame: u64,
    n: u64,
    location: u64,
    m: u32,
    id: u16,
    kind: Type,
}

/// An open GSD file.
pub struct Gsd {
    out: BufWriter<std::fs::File>,
    path: PathBuf,
    box_side: f64,
    at: u64,
    frame: u64,
    names: Vec<&'static str>,
    index: Vec<Entry>,
}

impl Gsd {
    /// Creates `path` for frames in a box of side `box_side`.
    pub fn create(path: &Path, box_side: f64) -> anyhow::Result<Self> {
        let f =
            std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
        let mut g = Self {
            out: BufWriter::new(f),
            path: path.to_path_buf(),
            box_side,
            at: HEADER,
            frame: 0,
            names: Vec::new(),
            index: Vec::new(),
        };
        // The header is written when the file is finished; until then it is zeros, which
        // no reader takes for a GSD file.
        g.io(|o| o.write_all(&[0; HEADER as usize]))?;
        Ok(g)
    }

    fn io(
        &mut self,
        f: impl FnOnce(&mut BufWriter<std::fs::File>) -> std::io::Result<()>,
    ) -> anyhow::Result<()> {
        f(&mut self.out).with_context(|| format!("writing {}", self.path.display()))
    }

    /// Writes one chunk of `n` rows and `m` columns.
    fn chunk(
        &mut self,
        name: &'static str,
        kind: Type,
        n: u64,
        m: u32,
        bytes: &[u8],
    ) -> anyhow::Result<()> {
        let id = match self.names.iter().position(|x| *x == name) {
            Some(k) => k,
            None => {
                self.names.push(name);
                self.names.len() - 1
            }
        };
        self.index.push(Entry {
            frame: self.frame,
            n,
            location: self.at,
            m,
            // Fewer than 20 names: fits.
            id: id as u16,
            kind,
        });
        self.at += bytes.len() as u64;
        self.io(|o| o.write_all(bytes))
    }

    /// Appends one frame.
    pub fn push<V: Vector>(&mut self, f: &Frame<V>) -> anyhow::Result<()> {
        let (l, n, d) = (self.box_side, f.pos.len(), V::D);
        // Component k of a point, 0 beyond the dimension.
        let at = |p: &V, k: usize| if k < d { p[k] } else { 0.0 };
        let le32 = |v: &mut Vec<u8>, x: f64| v.extend_from_slice(&(x as f32).to_le_bytes());
        self.chunk(
            "configuration/step",
            Type::U64,
            1,
            1,
            &f.collisions.to_le_bytes(),
        )?;
        self.chunk("configuration/dimensions", Type::U8, 1, 1, &[d as u8])?;
        let mut b = Vec::with_capacity(24);
        let lz = if d == 3 { l } else { 0.0 };
        for x in [l, l, lz, 0.0, 0.0, 0.0] {
            le32(&mut b, x);
        }
        self.chunk("configuration/box", Type::F32, 6, 1, &b)?;
        self.chunk("particles/N", Type::U32, 1, 1, &(n as u32).to_le_bytes())?;
        self.chunk("particles/types", Type::I8, 1, 2, b"A\0")?;
        self.chunk("particles/typeid", Type::U32, n as u64, 1, &vec![0; 4 * n])?;
        let mut diameter = Vec::with_capacity(4 * n);
        (0..n).for_each(|_| le32(&mut diameter, 1.0));
        self.chunk("particles/diameter", Type::F32, n as u64, 1, &diameter)?;
        let mut p = Vec::with_capacity(12 * n);
        for r in &f.pos {
            (0..3)
                .map(|k| if k < d { r[k] - 0.5 * l } else { 0.0 })
                .for_each(|x| le32(&mut p, x));
        }
        self.chunk("particles/position", Type::F32, n as u64, 3, &p)?;
        let mut v = Vec::with_capacity(12 * n);
        for u in &f.vel {
            (0..3).map(|k| at(u, k)).for_each(|x| le32(&mut v, x));
        }
        self.chunk("particles/velocity", Type::F32, n as u64, 3, &v)?;
        for (name, x) in [
            ("log/tau", f.tau),
            ("log/time", f.time),
            ("log/temperature", f.temperature),
            ("log/a2", f.a2),
        ] {
            self.chunk(name, Type::F64, 1, 1, &x.to_le_bytes())?;
        }
        // GSD has no empty chunk, and gsd.hoomd fails on a frame that lacks a log chunk
        // frame 0 lacks too: every frame has both, the pairs padded to one row of
        // u32::MAX when there are none (the count says how many rows are pairs).
        let count = f.contacts.len() as u32;
        self.chunk("log/contact_count", Type::U32, 1, 1, &count.to_le_bytes())?;
        let rows: Vec<(u32, u32)> = match f.contacts.is_empty() {
            true => vec![(u32::MAX, u32::MAX)],
            false => f.contacts.clone(),
        };
        let pairs: Vec<u8> = rows
            .iter()
            .flat_map(|&(i, j)| [i, j])
            .flat_map(u32::to_le_bytes)
            .collect();
        self.chunk("log/contact_pair", Type::U32, rows.len() as u64, 2, &pairs)?;
        self.frame += 1;
        Ok(())
    }

    /// Writes the namelist, the index and the header, and closes the file.
    pub fn finish(mut self) -> anyhow::Result<()> {
        let mut names: Vec<u8> = self
            .names
            .iter()
            .flat_map(|s| s.bytes().chain([0]))
            .collect();
        // Whole 64-byte entries, the last byte 0 (the list ends at an empty name).
        names.resize((names.len() / 64 + 1) * 64, 0);
        let (names_at, names_entries) = (self.at, names.len() as u64 / 64);
        let mut index = Vec::with_capacity(32 * self.index.len());
        for e in &self.index {
            index.extend_from_slice(&e.frame.to_le_bytes());
            index.extend_from_slice(&e.n.to_le_bytes());
            index.extend_from_slice(&e.location.to_le_bytes());
            index.extend_from_slice(&e.m.to_le_bytes());
            index.extend_from_slice(&e.id.to_le_bytes());
            index.extend_from_slice(&[e.kind as u8, 0]);
        }
        if index.is_empty() {
            // No frame: one empty entry (location 0 ends the list).
            index.resize(32, 0);
        }
        let index_at = names_at + names.len() as u64;
        let mut h = Vec::with_capacity(HEADER as usize);
        for x in [
            MAGIC,
            index_at,
            self.index.len().max(1) as u64,
            names_at,
            names_entries,
        ] {
            h.extend_from_slice(&x.to_le_bytes());
        }
        h.extend_from_slice(&SCHEMA_VERSION.to_le_bytes());
        h.extend_from_slice(&GSD_VERSION.to_le_bytes());
        let mut text = |s: &str, width: usize| {
            let mut b = s.as_bytes()[..s.len().min(width - 1)].to_vec();
            b.resize(width, 0);
            h.extend_from_slice(&b);
        };
        text(concat!("gran-node ", env!("CARGO_PKG_VERSION")), 64);
        text("hoomd", 64);
        h.resize(HEADER as usize, 0);
        self.io(|o| {
            o.write_all(&names)?;
            o.write_all(&index)?;
            o.seek(SeekFrom::Start(0))?;
            o.write_all(&h)?;
            o.flush()
        })
    }
}
