//! The message bodies, one struct per [`super::Kind`], in wire order.
//!
//! Owns: what each message carries. Bulk data travels as little-endian blobs whose
//! layouts [`super::blob`] defines; [`Check`] verifies that a decoded body is
//! self-consistent (blob lengths match their counts) before anyone reads it.

use serde::{Deserialize, Serialize};
use serde_bytes::ByteBuf;

/// Consistency checks run on every decoded body.
pub trait Check {
    /// `Err(reason)` if the body contradicts itself.
    fn check(&self) -> Result<(), String> {
        Ok(())
    }
}

/// The metadata of a run, sent first (and answered to late joiners).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunStart {
    /// Scene name.
    pub scene: String,
    /// Engine name (`md` or `dsmc`).
    pub engine: String,
    /// Replica index.
    pub run: u32,
    /// Seed of this run.
    pub seed: u64,
    /// Number of particles.
    pub particles: u32,
    /// Box side L (sigma).
    pub box_side: f64,
    /// Restitution alpha.
    pub restitution: f64,
    /// Tau between snapshots.
    pub snapshot_every: f64,
    /// Delta tau of the collisional averages.
    pub collision_window: f64,
    /// Probability with which collision records were kept (1 = all).
    pub record_probability: f64,
    /// gran-node version that produced the run.
    pub software: String,
    /// The scene and engine knobs as JSON (every key of the scene file).
    pub meta_json: String,
}

impl Check for RunStart {}

/// All positions and velocities at one snapshot, or one numbered part of them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// Snapshot index k (tau = k * snapshot_every).
    pub index: i64,
    /// Real time since the start of the run.
    pub time: f64,
    /// Binary collisions since the start of the run.
    pub collisions: u64,
    /// 1 while the gas is elastic (tau <= 0), else 0.
    pub elastic: u8,
    /// Real velocity = velocity_scale * stored velocity.
    pub velocity_scale: f64,
    /// Real energy = energy_scale * energy of the stored velocities.
    pub energy_scale: f64,
    /// Particles in the whole snapshot.
    pub particles: u32,
    /// Index of the first particle in this part.
    pub first: u32,
    /// This part's number and the number of parts.
    pub part: u32,
    /// Number of parts.
    pub parts: u32,
    /// `blob::SNAPSHOT` layout: x, y, vx, vy as f64 arrays of this part's count.
    pub data: ByteBuf,
}

impl Snapshot {
    /// Particles in this part.
    pub fn count(&self) -> usize {
        self.data.len() / super::blob::SNAPSHOT_BYTES_PER_PARTICLE
    }
}

impl Check for Snapshot {
    fn check(&self) -> Result<(), String> {
        let per = super::blob::SNAPSHOT_BYTES_PER_PARTICLE;
        if self.data.len() % per != 0 {
            return Err(format!(
                "data of {} bytes is not a multiple of {per}",
                self.data.len()
            ));
        }
        if self.part >= self.parts || self.first as usize + self.count() > self.particles as usize {
            return Err(format!(
                "part {}/{} with particles {}+{} of {}",
                self.part,
                self.parts,
                self.first,
                self.count(),
                self.particles
            ));
        }
        Ok(())
    }
}

/// The collision records of one interval, or one numbered part of them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CollisionBatch {
    /// Snapshot interval: the records fall between snapshots `interval` and `interval + 1`.
    pub interval: i64,
    /// Real time the record times are offsets from.
    pub time0: f64,
    /// Probability with which records were kept (estimators divide by it).
    pub probability: f64,
    /// Collisions the engine had in the interval (kept or not).
    pub collisions: u64,
    /// This part's number.
    pub part: u32,
    /// Number of parts.
    pub parts: u32,
    /// `blob::RECORD_BYTES`-byte records (`blob::encode_record` layout).
    pub records: ByteBuf,
}

impl CollisionBatch {
    /// Records in this part.
    pub fn count(&self) -> usize {
        self.records.len() / super::blob::RECORD_BYTES
    }
}

impl Check for CollisionBatch {
    fn check(&self) -> Result<(), String> {
        let per = super::blob::RECORD_BYTES;
        if self.records.len() % per != 0 {
            return Err(format!(
                "records of {} bytes are not a multiple of {per}",
                self.records.len()
            ));
        }
        if self.part >= self.parts {
            return Err(format!("part {} of {}", self.part, self.parts));
        }
        Ok(())
    }
}

/// Progress of a run (its own sequence numbers; may be dropped under load).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Status {
    /// Binary collisions so far.
    pub collisions: u64,
    /// Collisions per wall-second since the start.
    pub rate: f64,
    /// Wall seconds since the start.
    pub elapsed: f64,
}

impl Check for Status {}

/// Totals of a finished run: what a receiver must have seen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunEnd {
    /// 0 completed, 1 stopped, 2 collapsed, 3 stalled, 4 failed.
    pub outcome: u8,
    /// Binary collisions of the run.
    pub collisions: u64,
    /// Snapshot messages sent (parts and reduced snapshots counted).
    pub snapshots: u64,
    /// Collision-batch messages sent (parts counted).
    pub batches: u64,
    /// Checksum of all data messages before this one, in sequence order: start from 0
    /// and apply `super::fold_checksum` with each `super::message_hash`.
    pub checksum: u64,
    /// Fraction of inelastic-phase collisions made elastic by the TC model.
    pub tc_fraction: f64,
    /// Human-readable diagnostic (collapse, failure), empty otherwise.
    pub diagnostic: String,
}

impl Check for RunEnd {}

/// A reduced snapshot: exact per-cell sums on the analysis grid, in the stored (scaled)
/// velocities. Engines send one at every snapshot when full dumps are sparser.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cells {
    /// Snapshot index k (tau = k * snapshot_every).
    pub index: i64,
    /// Real time since the start of the run.
    pub time: f64,
    /// Binary collisions since the start of the run.
    pub collisions: u64,
    /// 1 while the gas is elastic (tau <= 0), else 0.
    pub elastic: u8,
    /// Real velocity = velocity_scale * stored velocity.
    pub velocity_scale: f64,
    /// Particles in the snapshot.
    pub particles: u32,
    /// Cells per side.
    pub grid: u32,
    /// `blob::CELL_BYTES` per cell, row-major (cell = y * grid + x): count, sum vx,
    /// sum vy, sum v^2, sum v^4 as f64.
    pub sums: ByteBuf,
}

impl Check for Cells {
    fn check(&self) -> Result<(), String> {
        let want = (self.grid as usize).pow(2) * super::blob::CELL_BYTES;
        if self.sums.len() != want {
            return Err(format!(
                "sums of {} bytes for a {}x{} grid (want {want})",
                self.sums.len(),
                self.grid,
                self.grid
            ));
        }
        Ok(())
    }
}
