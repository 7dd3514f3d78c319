//! Layouts of the bulk blobs, for this crate and for readers in other languages.
//!
//! Owns: the byte layout of snapshot data and collision records in each dimension, and
//! [`WireVector`], what the wire needs of a dimension's vector (its version, its record,
//! its reduced snapshot). All numbers are little-endian.
//!
//! Snapshot data is structure of arrays, d position arrays then d velocity arrays of `n`
//! f64 each: 2D (wire format v1, [`SNAPSHOT_BYTES_PER_PARTICLE`] = 32 bytes a particle)
//! `x[n]`, `y[n]`, `vx[n]`, `vy[n]` (numpy: `frombuffer(data, '<f8').reshape(4, n)`); 3D
//! (v2, 48 bytes a particle) `x[n]`, `y[n]`, `z[n]`, `vx[n]`, `vy[n]`, `vz[n]`
//! (`reshape(6, n)`).
//!
//! A 2D collision record (v1) is [`RECORD_BYTES`] = 40 bytes:
//!
//! | offset | field | type |
//! | --- | --- | --- |
//! | 0 | i | u32 |
//! | 4 | j | u32 |
//! | 8 | ci.x, ci.y (pre-collision velocity of i over v0) | 2 x f32 |
//! | 16 | cj.x, cj.y | 2 x f32 |
//! | 24 | angle of sigma_hat = (r_i - r_j)/sigma, atan2(y, x) | f32 |
//! | 28 | v0, thermal speed sqrt(2T/m) | f32 |
//! | 32 | time - batch time0 | f32 |
//! | 36 | restitution applied | f32 |
//!
//! (numpy dtype: `[('i','<u4'),('j','<u4'),('ci','<f4',2),('cj','<f4',2),('angle','<f4'),
//! ('v0','<f4'),('dt','<f4'),('alpha','<f4')]`.)
//!
//! A 3D collision record (v2) is [`RECORD3_BYTES`] = 56 bytes: no angle, sigma_hat's
//! three components instead.
//!
//! | offset | field | type |
//! | --- | --- | --- |
//! | 0 | i | u32 |
//! | 4 | j | u32 |
//! | 8 | ci.x, ci.y, ci.z (pre-collision velocity of i over v0) | 3 x f32 |
//! | 20 | cj.x, cj.y, cj.z | 3 x f32 |
//! | 32 | sigma_hat.x, .y, .z = (r_i - r_j)/sigma | 3 x f32 |
//! | 44 | v0, thermal speed sqrt(2T/m) | f32 |
//! | 48 | time - batch time0 | f32 |
//! | 52 | restitution applied | f32 |
//!
//! (numpy dtype: `[('i','<u4'),('j','<u4'),('ci','<f4',3),('cj','<f4',3),
//! ('sigma','<f4',3),('v0','<f4'),('dt','<f4'),('alpha','<f4')]`.)
//!
//! Reduced snapshots ([`CELL_BYTES`] a cell on the [`CELL_GRID`]² analysis grid) are
//! 2D only: 3D runs send none.

use super::cells::CellSums;
use crate::engine::{CollisionRecord, Vector};
use glam::{DVec2, DVec3};

/// Bytes per particle in 2D snapshot data.
pub const SNAPSHOT_BYTES_PER_PARTICLE: usize = 32;
/// Bytes per 2D collision record.
pub const RECORD_BYTES: usize = 40;
/// Bytes per 3D collision record.
pub const RECORD3_BYTES: usize = 56;

/// Bytes per particle of snapshot data in `dimension` (2 or 3): d positions and d
/// velocities as f64.
pub fn snapshot_bytes_per_particle(dimension: u8) -> usize {
    16 * usize::from(dimension.max(1))
}

/// What the wire needs of the vector of a dimension: `DVec2` (disks, wire format v1) and
/// `DVec3` (spheres, v2).
pub trait WireVector: Vector {
    /// The dimension, as a run start carries it.
    const DIMENSION: u8;
    /// The wire format version of every message of a run in this dimension.
    const VERSION: u16;
    /// A collision record as it travels.
    type Record: Record;
    /// The wire form of an engine record, its time relative to `time0`.
    fn record(c: &CollisionRecord<Self>, time0: f64) -> Self::Record;
    /// The per-cell sums of a reduced snapshot; None where the format has none (3D).
    fn cells(pos: &[Self], vel: &[Self], box_side: f64) -> Option<CellSums>;
}

/// A collision record's fixed-size layout.
pub trait Record: Copy + std::fmt::Debug + PartialEq + 'static {
    /// Bytes per record.
    const BYTES: usize;
    /// Appends the layout to `out`.
    fn write(&self, out: &mut Vec<u8>);
    /// Reads one record from exactly [`Self::BYTES`] bytes.
    fn read(b: &[u8]) -> Self;
}

impl WireVector for DVec2 {
    const DIMENSION: u8 = 2;
    const VERSION: u16 = super::VERSION_2D;
    type Record = WireRecord;
    fn record(c: &CollisionRecord<Self>, time0: f64) -> WireRecord {
        WireRecord::from_engine(c, time0)
    }
    fn cells(pos: &[Self], vel: &[Self], box_side: f64) -> Option<CellSums> {
        Some(CellSums::of(pos, vel, box_side))
    }
}

impl WireVector for DVec3 {
    const DIMENSION: u8 = 3;
    const VERSION: u16 = super::VERSION_3D;
    type Record = WireRecord3;
    fn record(c: &CollisionRecord<Self>, time0: f64) -> WireRecord3 {
        WireRecord3::from_engine(c, time0)
    }
    fn cells(_: &[Self], _: &[Self], _: f64) -> Option<CellSums> {
        None
    }
}

/// Snapshot data of `pos` and `vel` (structure of arrays, see the module doc).
pub fn encode_snapshot<V: Vector>(pos: &[V], vel: &[V]) -> Vec<u8> {
    let mut out = Vec::with_capacity(16 * V::D * pos.len());
    for points in [pos, vel] {
        for c in 0..V::D {
            for p in points {
                out.extend_from_slice(&p[c].to_le_bytes());
            }
        }
    }
    out
}

/// Positions and velocities from snapshot data of dimension `V::D` (the inverse of
/// [`encode_snapshot`]); readers go through `Snapshot::points`, which checks the
/// dimension first.
pub fn decode_snapshot<V: Vector>(data: &[u8]) -> (Vec<V>, Vec<V>) {
    let n = data.len() / (16 * V::D);
    let col = |c: usize, k: usize| {
        let at = 8 * (c * n + k);
        f64::from_le_bytes(data[at..at + 8].try_into().expect("8 bytes"))
    };
    let pos = (0..n).map(|k| V::from_fn(|c| col(c, k))).collect();
    let vel = (0..n).map(|k| V::from_fn(|c| col(V::D + c, k))).collect();
    (pos, vel)
}

/// Appends `values` as little-endian f32.
fn put_f32s(out: &mut Vec<u8>, values: &[f32]) {
    for f in values {
        out.extend_from_slice(&f.to_le_bytes());
    }
}

/// The little-endian u32 at `k` of `b`.
fn u32_at(b: &[u8], k: usize) -> u32 {
    u32::from_le_bytes(b[k..k + 4].try_into().expect("4 bytes"))
}

/// The little-endian f32 at `k` of `b`.
fn f32_at(b: &[u8], k: usize) -> f32 {
    f32::from_bits(u32_at(b, k))
}

/// The f32 components of a vector.
fn f32s<V: Vector, const D: usize>(v: V) -> [f32; D] {
    std::array::from_fn(|k| v[k] as f32)
}

/// A 2D collision record as carried on the wire (f32 precision).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WireRecord {
    /// First disk.
    pub i: u32,
    /// Second disk.
    pub j: u32,
    /// Pre-collision velocity of i over v0.
    pub ci: [f32; 2],
    /// Pre-collision velocity of j over v0.
    pub cj: [f32; 2],
    /// Angle of sigma_hat.
    pub angle: f32,
    /// Thermal speed.
    pub v0: f32,
    /// Time since the batch's time0.
    pub dt: f32,
    /// Restitution applied.
    pub restitution: f32,
}

impl WireRecord {
    /// The wire form of an engine record, times relative to `time0`.
    pub fn from_engine(c: &CollisionRecord, time0: f64) -> Self {
        Self {
            i: c.i,
            j: c.j,
            ci: f32s(c.ci),
            cj: f32s(c.cj),
            angle: c.sigma_hat.y.atan2(c.sigma_hat.x) as f32,
            v0: c.v0 as f32,
            dt: (c.time - time0) as f32,
            restitution: c.restitution as f32,
        }
    }

    /// Unit vector sigma_hat.
    pub fn sigma_hat(&self) -> DVec2 {
        let a = f64::from(self.angle);
        DVec2::new(a.cos(), a.sin())
    }
}

impl Record for WireRecord {
    const BYTES: usize = RECORD_BYTES;

    fn write(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.i.to_le_bytes());
        out.extend_from_slice(&self.j.to_le_bytes());
        put_f32s(out, &[self.ci[0], self.ci[1], self.cj[0], self.cj[1]]);
        put_f32s(out, &[self.angle, self.v0, self.dt, self.restitution]);
    }

    fn read(b: &[u8]) -> Self {
        let f = |k: usize| f32_at(b, k);
        Self {
            i: u32_at(b, 0),
            j: u32_at(b, 4),
            ci: [f(8), f(12)],
            cj: [f(16), f(20)],
            angle: f(24),
            v0: f(28),
            dt: f(32),
            restitution: f(36),
        }
    }
}

/// A 3D collision record as carried on the wire (f32 precision).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WireRecord3 {
    /// First sphere.
    pub i: u32,
    /// Second sphere.
    pub j: u32,
    /// Pre-collision velocity of i over v0.
    pub ci: [f32; 3],
    /// Pre-collision velocity of j over v0.
    pub cj: [f32; 3],
    /// Unit vector sigma_hat = (r_i - r_j)/sigma.
    pub sigma: [f32; 3],
    /// Thermal speed.
    pub v0: f32,
    /// Time since the batch's time0.
    pub dt: f32,
    /// Restitution applied.
    pub restitution: f32,
}

impl WireRecord3 {
    /// The wire form of an engine record, times relative to `time0`.
    pub fn from_engine(c: &CollisionRecord<DVec3>, time0: f64) -> Self {
        Self {
            i: c.i,
            j: c.j,
            ci: f32s(c.ci),
            cj: f32s(c.cj),
            sigma: f32s(c.sigma_hat),
            v0: c.v0 as f32,
            dt: (c.time - time0) as f32,
            restitution: c.restitution as f32,
        }
    }

    /// Unit vector sigma_hat (f32 precision).
    pub fn sigma_hat(&self) -> DVec3 {
        DVec3::from_array(self.sigma.map(f64::from))
    }
}

impl Record for WireRecord3 {
    const BYTES: usize = RECORD3_BYTES;

    fn write(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.i.to_le_bytes());
        out.extend_from_slice(&self.j.to_le_bytes());
        for v in [self.ci, self.cj, self.sigma] {
            put_f32s(out, &v);
        }
        put_f32s(out, &[self.v0, self.dt, self.restitution]);
    }

    fn read(b: &[u8]) -> Self {
        let v = |k: usize| [f32_at(b, k), f32_at(b, k + 4), f32_at(b, k + 8)];
        Self {
            i: u32_at(b, 0),
            j: u32_at(b, 4),
            ci: v(8),
            cj: v(20),
            sigma: v(32),
            v0: f32_at(b, 44),
            dt: f32_at(b, 48),
            restitution: f32_at(b, 52),
        }
    }
}

/// Iterates over the records of a batch's blob in the layout of `R`; readers go through
/// `CollisionBatch::records`, which checks the dimension first.
pub fn records<R: Record>(blob: &[u8]) -> impl Iterator<Item = R> + '_ {
    blob.chunks_exact(R::BYTES).map(R::read)
}

/// Bytes per cell of a reduced snapshot: count, sum vx, sum vy, sum v^2, sum v^4.
pub const CELL_BYTES: usize = 40;
/// Cells per side of a reduced snapshot (the paper's 30 x 30 analysis grid).
pub const CELL_GRID: usize = 30;

/// Encodes per-cell sums (`Cells::sums` layout).
pub fn encode_cells(c: &CellSums) -> Vec<u8> {
    let mut out = Vec::with_capacity(c.count.len() * CELL_BYTES);
    for i in 0..c.count.len() {
        for v in [
            c.count[i],
            c.sum_v[i].x,
            c.sum_v[i].y,
            c.sum_v2[i],
            c.sum_v4[i],
        ] {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out
}

/// Decodes per-cell sums (the length was checked on decoding the message).
pub fn decode_cells(b: &[u8]) -> CellSums {
    let f = |i: usize| f64::from_le_bytes(b[i * 8..i * 8 + 8].try_into().unwrap_or([0; 8]));
    let cells = b.len() / CELL_BYTES;
    let at = |c: usize, k: usize| f(c * 5 + k);
    CellSums {
        count: (0..cells).map(|c| at(c, 0)).collect(),
        sum_v: (0..cells).map(|c| DVec2::new(at(c, 1), at(c, 2))).collect(),
        sum_v2: (0..cells).map(|c| at(c, 3)).collect(),
        sum_v4: (0..cells).map(|c| at(c, 4)).collect(),
    }
}
