//! The message bodies, one struct per [`super::Kind`], in wire order.
//!
//! Owns: what each message carries. Bulk data travels as little-endian blobs whose
//! layouts [`super::blob`] defines; [`Check`] verifies that a decoded body is
//! self-consistent before anyone reads it: blob lengths match their counts (checked
//! arithmetic, nothing sized from a declared count), every float is finite, every code is
//! one the format defines. What a body can only be checked against its run's start
//! (snapshot indices, particle counts, the dimension) is [`super::ledger::Bounds`]'s.
//!
//! The dimension: a run start says it (`dimension`, on the wire in format v2 only: v1
//! is 2D), and the snapshots and collision batches of a run carry it too, set on
//! decoding from the header's version (it is not a field of their layout). Their blobs
//! are read through [`Snapshot::points`] and [`CollisionBatch::records`], which refuse
//! a body of another dimension than the reader's with one line ([`OtherDimension`]).

use super::blob::{self, CELL_BYTES, CELL_GRID, WireVector};
use serde::{Deserialize, Serialize};
use serde_bytes::ByteBuf;

/// Most particles a run may declare: the memory cap of scene files
/// (`config::MAX_PARTICLES`).
pub const MAX_PARTICLES: u32 = 50_000_000;
/// Most parts one snapshot or collision batch may be split into.
pub const MAX_PARTS: u32 = 1 << 12;
/// Highest [`RunEnd::outcome`] code.
pub const MAX_OUTCOME: u8 = 4;

/// Consistency checks run on every decoded body.
pub trait Check {
    /// `Err(reason)` if the body contradicts itself.
    fn check(&self) -> Result<(), String>;
}

/// `Err` naming `what` unless every value is finite.
fn finite(what: &str, values: &[f64]) -> Result<(), String> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(v) => Err(format!("{what} is {v}, not a finite number")),
        None => Ok(()),
    }
}

/// `Err` unless every little-endian f64 of `blob` is finite.
fn finite_f64s(what: &str, blob: &[u8]) -> Result<(), String> {
    let bad = blob
        .chunks_exact(8)
        .position(|c| !f64::from_le_bytes(c.try_into().unwrap_or([0; 8])).is_finite());
    match bad {
        Some(k) => Err(format!("{what} holds a non-finite number at value {k}")),
        None => Ok(()),
    }
}

/// A body of another dimension than its reader takes: one line, never a misread.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("a {what} of a {found}D run (wire format v{version}): this reader takes {want}D only")]
pub struct OtherDimension {
    /// What was refused ("snapshot", "collision batch").
    pub what: &'static str,
    /// Its dimension.
    pub found: u8,
    /// The wire format version of that dimension.
    pub version: u16,
    /// The reader's.
    pub want: u8,
}

impl OtherDimension {
    /// `Ok` if a `what` of `found` dimensions is of `V`'s.
    fn check<V: WireVector>(what: &'static str, found: u8) -> Result<(), Self> {
        if found == V::DIMENSION {
            return Ok(());
        }
        Err(Self {
            what,
            found,
            version: super::version_for(found).unwrap_or(0),
            want: V::DIMENSION,
        })
    }
}

fn parts_ok(part: u32, parts: u32) -> Result<(), String> {
    if part >= parts || parts > MAX_PARTS {
        return Err(format!(
            "part {part} of {parts} (parts must be 1..={MAX_PARTS})"
        ));
    }
    Ok(())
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
    /// 2 (disks, wire format v1) or 3 (spheres, v2): on the wire only in v2, as a u8
    /// before the other fields.
    #[serde(skip)]
    pub dimension: u8,
}

impl Check for RunStart {
    fn check(&self) -> Result<(), String> {
        finite(
            "a float of the run start",
            &[
                self.box_side,
                self.restitution,
                self.snapshot_every,
                self.collision_window,
                self.record_probability,
            ],
        )?;
        if self.particles == 0 || self.particles > MAX_PARTICLES {
            return Err(format!(
                "particles = {} (must be 1..={MAX_PARTICLES})",
                self.particles
            ));
        }
        if self.box_side <= 0.0 || self.snapshot_every <= 0.0 {
            return Err(format!(
                "box_side = {} and snapshot_every = {} must be positive",
                self.box_side, self.snapshot_every
            ));
        }
        let per = self.collision_window / self.snapshot_every;
        if per.round() < 1.0 || (per - per.round()).abs() > 1e-6 * per || per > 1e6 {
            return Err(format!(
                "collision_window = {} is not a positive multiple of snapshot_every = {}",
                self.collision_window, self.snapshot_every
            ));
        }
        if !(self.record_probability > 0.0 && self.record_probability <= 1.0) {
            return Err(format!(
                "record_probability = {} is not in (0, 1]",
                self.record_probability
            ));
        }
        if !(self.restitution > 0.0 && self.restitution <= 1.0) {
            return Err(format!(
                "restitution = {} is not in (0, 1]",
                self.restitution
            ));
        }
        if super::version_for(self.dimension).is_none() {
            return Err(format!("dimension = {} (must be 2 or 3)", self.dimension));
        }
        Ok(())
    }
}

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
    /// [`blob`] layout: x, y (, z), vx, vy (, vz) as f64 arrays of this part's count.
    pub data: ByteBuf,
    /// 2 or 3, from the header's version (not part of the layout).
    #[serde(skip)]
    pub dimension: u8,
}

impl Snapshot {
    /// Particles in this part.
    pub fn count(&self) -> usize {
        self.data.len() / blob::snapshot_bytes_per_particle(self.dimension)
    }

    /// This part's positions and stored velocities, if the snapshot is of `V`'s
    /// dimension.
    pub fn points<V: WireVector>(&self) -> Result<(Vec<V>, Vec<V>), OtherDimension> {
        OtherDimension::check::<V>("snapshot", self.dimension)?;
        Ok(blob::decode_snapshot(&self.data))
    }
}

impl Check for Snapshot {
    fn check(&self) -> Result<(), String> {
        let per = blob::snapshot_bytes_per_particle(self.dimension);
        if !self.data.len().is_multiple_of(per) {
            return Err(format!(
                "data of {} bytes is not a multiple of {per}",
                self.data.len()
            ));
        }
        parts_ok(self.part, self.parts)?;
        let end = u64::from(self.first) + self.count() as u64;
        if self.particles > MAX_PARTICLES || end > u64::from(self.particles) {
            return Err(format!(
                "part {}/{} with particles {}+{} of {}",
                self.part,
                self.parts,
                self.first,
                self.count(),
                self.particles
            ));
        }
        if self.elastic > 1 {
            return Err(format!("elastic = {} (must be 0 or 1)", self.elastic));
        }
        finite(
            "a float of the snapshot",
            &[self.time, self.velocity_scale, self.energy_scale],
        )?;
        finite_f64s("the snapshot data", &self.data)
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
    /// Records of the [`blob`] layout of the run's dimension (40 bytes in 2D, 56 in 3D).
    pub records: ByteBuf,
    /// 2 or 3, from the header's version (not part of the layout).
    #[serde(skip)]
    pub dimension: u8,
}

impl CollisionBatch {
    /// Bytes per record of this batch's dimension.
    pub fn record_bytes(&self) -> usize {
        match self.dimension {
            3 => blob::RECORD3_BYTES,
            _ => blob::RECORD_BYTES,
        }
    }

    /// Records in this part.
    pub fn count(&self) -> usize {
        self.records.len() / self.record_bytes()
    }

    /// The records, if the batch is of `V`'s dimension.
    pub fn records<V: WireVector>(
        &self,
    ) -> Result<impl Iterator<Item = V::Record> + '_, OtherDimension> {
        OtherDimension::check::<V>("collision batch", self.dimension)?;
        Ok(blob::records::<V::Record>(&self.records))
    }
}

impl Check for CollisionBatch {
    fn check(&self) -> Result<(), String> {
        let per = self.record_bytes();
        if !self.records.len().is_multiple_of(per) {
            return Err(format!(
                "records of {} bytes are not a multiple of {per}",
                self.records.len()
            ));
        }
        parts_ok(self.part, self.parts)?;
        finite("a float of the batch", &[self.time0, self.probability])?;
        if !(self.probability > 0.0 && self.probability <= 1.0) {
            return Err(format!(
                "probability = {} is not in (0, 1]",
                self.probability
            ));
        }
        // Every field after i and j is an f32, in both layouts.
        let bad = self.records.chunks_exact(per).position(|r| {
            r[8..]
                .chunks_exact(4)
                .any(|c| !f32::from_le_bytes(c.try_into().unwrap_or([0; 4])).is_finite())
        });
        match bad {
            Some(k) => Err(format!("collision record {k} holds a non-finite number")),
            None => Ok(()),
        }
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

impl Check for Status {
    fn check(&self) -> Result<(), String> {
        finite("a float of the status", &[self.rate, self.elapsed])
    }
}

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

impl Check for RunEnd {
    fn check(&self) -> Result<(), String> {
        if self.outcome > MAX_OUTCOME {
            return Err(format!(
                "outcome {} (codes are 0..={MAX_OUTCOME})",
                self.outcome
            ));
        }
        finite("tc_fraction", &[self.tc_fraction])?;
        if !(0.0..=1.0).contains(&self.tc_fraction) {
            return Err(format!(
                "tc_fraction = {} is not in [0, 1]",
                self.tc_fraction
            ));
        }
        Ok(())
    }
}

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
        // The grid is the analysis grid: nothing is sized from the declared value.
        if self.grid as usize != CELL_GRID {
            return Err(format!(
                "grid = {} (reduced snapshots are on the {CELL_GRID} x {CELL_GRID} grid)",
                self.grid
            ));
        }
        let want = CELL_GRID * CELL_GRID * CELL_BYTES;
        if self.sums.len() != want {
            return Err(format!(
                "sums of {} bytes for a {CELL_GRID}x{CELL_GRID} grid (want {want})",
                self.sums.len(),
            ));
        }
        if self.particles > MAX_PARTICLES || self.elastic > 1 {
            return Err(format!(
                "particles = {}, elastic = {}",
                self.particles, self.elastic
            ));
        }
        finite("a float of the cells", &[self.time, self.velocity_scale])?;
        finite_f64s("the cell sums", &self.sums)
    }
}
