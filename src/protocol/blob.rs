//! Layouts of the bulk blobs, for this crate and for readers in other languages.
//!
//! Owns: the byte layout of snapshot data and collision records. All numbers are
//! little-endian.
//!
//! Snapshot data ([`SNAPSHOT_BYTES_PER_PARTICLE`] = 32 bytes a particle) is structure
//! of arrays: `x[n]`, `y[n]`, `vx[n]`, `vy[n]`, each `n` f64 (numpy: `frombuffer(data,
//! '<f8').reshape(4, n)`).
//!
//! A collision record is [`RECORD_BYTES`] = 40 bytes:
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

use crate::engine::CollisionRecord;
use glam::DVec2;

/// Bytes per particle in snapshot data.
pub const SNAPSHOT_BYTES_PER_PARTICLE: usize = 32;
/// Bytes per collision record.
pub const RECORD_BYTES: usize = 40;

/// Snapshot data of `pos` and `vel` (structure of arrays, see the module doc).
pub fn encode_snapshot(pos: &[DVec2], vel: &[DVec2]) -> Vec<u8> {
    let mut out = Vec::with_capacity(SNAPSHOT_BYTES_PER_PARTICLE * pos.len());
    for f in [
        |p: &DVec2, _: &DVec2| p.x,
        |p: &DVec2, _: &DVec2| p.y,
        |_: &DVec2, v: &DVec2| v.x,
        |_: &DVec2, v: &DVec2| v.y,
    ] {
        for (p, v) in pos.iter().zip(vel) {
            out.extend_from_slice(&f(p, v).to_le_bytes());
        }
    }
    out
}

/// Positions and velocities from snapshot data (the inverse of [`encode_snapshot`]).
pub fn decode_snapshot(data: &[u8]) -> (Vec<DVec2>, Vec<DVec2>) {
    let n = data.len() / SNAPSHOT_BYTES_PER_PARTICLE;
    let col = |c: usize, k: usize| {
        let at = 8 * (c * n + k);
        f64::from_le_bytes(data[at..at + 8].try_into().expect("8 bytes"))
    };
    let pos = (0..n).map(|k| DVec2::new(col(0, k), col(1, k))).collect();
    let vel = (0..n).map(|k| DVec2::new(col(2, k), col(3, k))).collect();
    (pos, vel)
}

/// A collision record as carried on the wire (f32 precision).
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
            ci: [c.ci.x as f32, c.ci.y as f32],
            cj: [c.cj.x as f32, c.cj.y as f32],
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

    /// Appends the 40-byte layout to `out`.
    pub fn write(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.i.to_le_bytes());
        out.extend_from_slice(&self.j.to_le_bytes());
        for f in [self.ci[0], self.ci[1], self.cj[0], self.cj[1]] {
            out.extend_from_slice(&f.to_le_bytes());
        }
        for f in [self.angle, self.v0, self.dt, self.restitution] {
            out.extend_from_slice(&f.to_le_bytes());
        }
    }

    /// Reads one record from exactly [`RECORD_BYTES`] bytes.
    pub fn read(b: &[u8]) -> Self {
        let u = |k: usize| u32::from_le_bytes(b[k..k + 4].try_into().expect("4 bytes"));
        let f = |k: usize| f32::from_bits(u(k));
        Self {
            i: u(0),
            j: u(4),
            ci: [f(8), f(12)],
            cj: [f(16), f(20)],
            angle: f(24),
            v0: f(28),
            dt: f(32),
            restitution: f(36),
        }
    }
}

/// Iterates over the records of a batch's blob.
pub fn records(blob: &[u8]) -> impl Iterator<Item = WireRecord> + '_ {
    blob.chunks_exact(RECORD_BYTES).map(WireRecord::read)
}

/// Bytes per cell of a reduced snapshot: count, sum vx, sum vy, sum v^2, sum v^4.
pub const CELL_BYTES: usize = 40;
/// Cells per side of a reduced snapshot (the paper's 30 x 30 analysis grid).
pub const CELL_GRID: usize = 30;

/// Encodes per-cell sums (`Cells::sums` layout).
pub fn encode_cells(c: &super::cells::CellSums) -> Vec<u8> {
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
pub fn decode_cells(b: &[u8]) -> super::cells::CellSums {
    let f = |i: usize| f64::from_le_bytes(b[i * 8..i * 8 + 8].try_into().unwrap_or([0; 8]));
    let cells = b.len() / CELL_BYTES;
    let at = |c: usize, k: usize| f(c * 5 + k);
    super::cells::CellSums {
        count: (0..cells).map(|c| at(c, 0)).collect(),
        sum_v: (0..cells).map(|c| DVec2::new(at(c, 1), at(c, 2))).collect(),
        sum_v2: (0..cells).map(|c| at(c, 3)).collect(),
        sum_v4: (0..cells).map(|c| at(c, 4)).collect(),
    }
}
