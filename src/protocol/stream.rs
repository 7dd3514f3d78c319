//! From engine reports to wire messages (and, re-exported from [`super::audit`], back to
//! a verdict on completeness).
//!
//! Owns: [`RunStream`], an [`Observer`] that turns one run's collisions and snapshots
//! into encoded messages (sequence numbers, collision batches per snapshot interval,
//! parts under [`MAX_MESSAGE`], the [`RunEnd`] totals and checksum) and hands them to a
//! [`Sink`]; a receiver feeds [`Audit`] with every message of a run to learn whether
//! anything is missing.
//!
//! Collision records are kept with the run start's `record_probability` p (a Bernoulli
//! subsample drawn from the stream's own random stream, seeded by the run seed, so
//! the same run gives the same records); batches carry p and the full count.
//!
//! Sequence numbers: one counter for a run's data messages (run start, snapshots,
//! collision batches, run end), contiguous from 0; status messages count separately.
//!
//! The dimension: a stream is an [`Observer`] of 2D and of 3D engines alike, and every
//! message it sends carries the wire format version of its run start's `dimension`
//! (v1 for 2D, byte for byte as always; v2 for 3D). An engine of another dimension than
//! the run start's stops the run with an error. 3D runs send no reduced snapshots: with
//! [`RunStream::with_full_every`] they send full dumps at every k-th snapshot and
//! nothing between (scene files refuse such a 3D scene: `output.full_snapshot_every`
//! must equal `snapshot_every` there).

use super::blob::{self, Record, WireVector};
use super::{
    Body, Cells, CollisionBatch, Header, Kind, MAX_MESSAGE, ProtocolError, RunEnd, RunStart,
    Snapshot, encode, fold_checksum, message_hash,
};
use crate::engine::{CollisionRecord, Control, Observer, Snapshot as EngineSnapshot};
use serde_bytes::ByteBuf;

pub use super::audit::Audit;

/// Where encoded messages go (a Zenoh publisher, a file, a test vector).
pub trait Sink {
    /// Takes one encoded message of `kind`; `Control::Stop` asks the run to stop.
    fn send(&mut self, kind: Kind, message: Vec<u8>) -> Control;
}

/// Room left for the envelope and body fields when splitting blobs into parts.
const PART_SLACK: usize = 4096;

/// Encodes one run's reports into messages.
pub struct RunStream<S: Sink> {
    sink: S,
    run: u32,
    /// The run's dimension and its wire format version.
    dimension: u8,
    version: u16,
    producer: u64,
    seq: u64,
    status_seq: u64,
    checksum: u64,
    snapshots: u64,
    batches: u64,
    every: f64,
    /// Full dumps at snapshot indices that are multiples of this; with more than 1, a
    /// reduced snapshot ([`Cells`]) goes out at every snapshot.
    full_every: i64,
    box_side: f64,
    /// Keep each collision record with this probability (its own random stream).
    keep: f64,
    sampler: rand_xoshiro::Xoshiro256PlusPlus,
    records: Vec<u8>,
    interval_collisions: u64,
    last: Option<(i64, f64, u64)>,
    failed: Option<ProtocolError>,
    stop: bool,
    started: std::time::Instant,
}

/// The run start message exactly as [`RunStream::new`] sends it (seq 0, tau 0), with the
/// wall-clock field 0 (checksums leave it out): what a late joiner's request is answered
/// with, so its copy audits the same.
pub fn start_message(start: &RunStart, producer: u64) -> Result<Vec<u8>, ProtocolError> {
    let header = Header {
        version: version_of(start)?,
        kind: Kind::RunStart,
        run: start.run,
        producer,
        seq: 0,
        tau: 0.0,
        wall_ns: 0,
    };
    encode(&header, &Body::RunStart(start.clone()))
}

/// The wire format version of the run `start` begins.
fn version_of(start: &RunStart) -> Result<u16, ProtocolError> {
    super::version_for(start.dimension).ok_or_else(|| {
        ProtocolError::Encode(format!(
            "a run start of dimension {} (runs are 2D or 3D)",
            start.dimension
        ))
    })
}

impl<S: Sink> RunStream<S> {
    /// A stream that starts by sending `start`; its messages are of the wire format
    /// version of `start.dimension` (2 or 3, else an error).
    pub fn new(sink: S, start: &RunStart, producer: u64) -> Result<Self, ProtocolError> {
        let version = version_of(start)?;
        let mut s = Self {
            sink,
            run: start.run,
            dimension: start.dimension,
            version,
            producer,
            seq: 0,
            status_seq: 0,
            checksum: 0,
            snapshots: 0,
            batches: 0,
            every: start.snapshot_every,
            full_every: 1,
            box_side: start.box_side,
            keep: start.record_probability,
            sampler: rand::SeedableRng::seed_from_u64(crate::engine::splitmix64(
                start.seed ^ 0x5EED_5A3F_1E00_0001,
            )),
            records: Vec::new(),
            interval_collisions: 0,
            last: None,
            failed: None,
            stop: false,
            started: std::time::Instant::now(),
        };
        s.data(0.0, Body::RunStart(start.clone()))?;
        Ok(s)
    }

    /// Sends full particle dumps only at every `k`-th snapshot (tau = multiples of k
    /// snapshot intervals) and a reduced snapshot at every snapshot; `k = 1` (the
    /// default) sends full dumps only.
    pub fn with_full_every(mut self, k: u32) -> Self {
        self.full_every = i64::from(k.max(1));
        self
    }

    fn header(&self, kind: Kind, seq: u64, tau: f64) -> Header {
        Header {
            version: self.version,
            kind,
            run: self.run,
            producer: self.producer,
            seq,
            tau,
            wall_ns: wall_ns(),
        }
    }

    /// Encodes and sends one data message (counted in the checksum).
    fn data(&mut self, tau: f64, body: Body) -> Result<(), ProtocolError> {
        let kind = body.kind();
        let bytes = encode(&self.header(kind, self.seq, tau), &body)?;
        self.seq += 1;
        if kind != Kind::RunEnd {
            self.checksum = fold_checksum(self.checksum, message_hash(&bytes));
        }
        if self.sink.send(kind, bytes) == Control::Stop {
            self.stop = true;
        }
        Ok(())
    }

    /// Sends a status message (own sequence numbers, not in the checksum).
    pub fn status(&mut self, tau: f64, status: super::Status) -> Result<(), ProtocolError> {
        let bytes = encode(
            &self.header(Kind::Status, self.status_seq, tau),
            &Body::Status(status),
        )?;
        self.status_seq += 1;
        self.sink.send(Kind::Status, bytes);
        Ok(())
    }

    /// Sends the collision records gathered since the last snapshot.
    fn flush_batch<V: WireVector>(
        &mut self,
        interval: i64,
        time0: f64,
    ) -> Result<(), ProtocolError> {
        let per = V::Record::BYTES;
        let per_part = (MAX_MESSAGE - PART_SLACK) / per * per;
        let records = std::mem::take(&mut self.records);
        let parts = records.len().div_ceil(per_part).max(1);
        for (part, chunk) in chunks(&records, per_part, parts).enumerate() {
            let body = CollisionBatch {
                interval,
                time0,
                probability: self.keep,
                collisions: self.interval_collisions,
                part: part as u32,
                parts: parts as u32,
                records: ByteBuf::from(chunk.to_vec()),
                dimension: V::DIMENSION,
            };
            self.data(interval as f64 * self.every, Body::CollisionBatch(body))?;
            self.batches += 1;
        }
        self.interval_collisions = 0;
        self.records = records;
        self.records.clear();
        Ok(())
    }

    /// Sends a reduced snapshot where the format has them (2D) and full dumps are
    /// sparser; true if the full dump is to be left out.
    fn send_cells<V: WireVector>(
        &mut self,
        s: &EngineSnapshot<'_, V>,
    ) -> Result<bool, ProtocolError> {
        if self.full_every <= 1 {
            return Ok(false);
        }
        if let Some(sums) = V::cells(s.pos, s.vel, self.box_side) {
            let body = Cells {
                index: s.index,
                time: s.time,
                collisions: s.collisions,
                elastic: u8::from(s.elastic),
                velocity_scale: s.velocity_scale,
                particles: s.pos.len() as u32,
                grid: super::blob::CELL_GRID as u32,
                sums: ByteBuf::from(blob::encode_cells(&sums)),
            };
            self.data(s.tau, Body::Cells(body))?;
            self.snapshots += 1;
        }
        Ok(s.index.rem_euclid(self.full_every) != 0)
    }

    fn send_snapshot<V: WireVector>(
        &mut self,
        s: &EngineSnapshot<'_, V>,
    ) -> Result<(), ProtocolError> {
        if self.send_cells(s)? {
            return Ok(());
        }
        let per_part = (MAX_MESSAGE - PART_SLACK) / blob::snapshot_bytes_per_particle(V::DIMENSION);
        let n = s.pos.len();
        let parts = n.div_ceil(per_part).max(1);
        for part in 0..parts {
            let (a, b) = (part * per_part, ((part + 1) * per_part).min(n));
            let body = Snapshot {
                index: s.index,
                time: s.time,
                collisions: s.collisions,
                elastic: u8::from(s.elastic),
                velocity_scale: s.velocity_scale,
                energy_scale: s.energy_scale,
                particles: n as u32,
                first: a as u32,
                part: part as u32,
                parts: parts as u32,
                data: ByteBuf::from(blob::encode_snapshot(&s.pos[a..b], &s.vel[a..b])),
                dimension: V::DIMENSION,
            };
            self.data(s.tau, Body::Snapshot(body))?;
            self.snapshots += 1;
        }
        Ok(())
    }

    /// Sends [`RunEnd`] and returns the sink.
    pub fn finish(
        mut self,
        outcome: u8,
        collisions: u64,
        tc: f64,
        diag: &str,
    ) -> Result<S, ProtocolError> {
        if let Some(e) = self.failed.take() {
            return Err(e);
        }
        let end = RunEnd {
            outcome,
            collisions,
            snapshots: self.snapshots,
            batches: self.batches,
            checksum: self.checksum,
            tc_fraction: tc,
            diagnostic: diag.to_string(),
        };
        let tau = self.last.map_or(0.0, |(k, _, _)| k as f64 * self.every);
        self.data(tau, Body::RunEnd(end))?;
        Ok(self.sink)
    }
}

/// `parts` slices of at most `per` bytes covering `b` (one empty slice if `b` is empty).
fn chunks(b: &[u8], per: usize, parts: usize) -> impl Iterator<Item = &[u8]> {
    (0..parts).map(move |k| &b[(k * per).min(b.len())..((k + 1) * per).min(b.len())])
}

fn wall_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

impl<S: Sink> RunStream<S> {
    /// Whether this collision's record is kept (a Bernoulli draw with the run start's
    /// record probability).
    fn kept(&mut self) -> bool {
        if self.keep >= 1.0 {
            return true;
        }
        let u = (rand::Rng::next_u64(&mut self.sampler) >> 11) as f64 / (1u64 << 53) as f64;
        u < self.keep
    }

    /// `Err` unless an engine of `V`'s dimension reports to this run.
    fn same_dimension<V: WireVector>(&self) -> Result<(), ProtocolError> {
        if V::DIMENSION == self.dimension {
            return Ok(());
        }
        Err(ProtocolError::Encode(format!(
            "a {}D engine reports to a run whose run start says dimension {}",
            V::DIMENSION,
            self.dimension
        )))
    }
}

impl<S: Sink, V: WireVector> Observer<V> for RunStream<S> {
    fn on_collision(&mut self, c: &CollisionRecord<V>) {
        if let Err(e) = self.same_dimension::<V>() {
            self.failed.get_or_insert(e);
            return;
        }
        self.interval_collisions += 1;
        if self.kept() {
            let time0 = self.last.map_or(0.0, |(_, t, _)| t);
            V::record(c, time0).write(&mut self.records);
        }
    }

    fn on_snapshot(&mut self, s: &EngineSnapshot<'_, V>) -> Control {
        let result = (|| {
            self.same_dimension::<V>()?;
            if let Some((k, t, _)) = self.last {
                self.flush_batch::<V>(k, t)?;
            }
            self.send_snapshot(s)?;
            let elapsed = self.started.elapsed().as_secs_f64();
            let rate = s.collisions as f64 / elapsed.max(1e-9);
            self.status(
                s.tau,
                super::Status {
                    collisions: s.collisions,
                    rate,
                    elapsed,
                },
            )
        })();
        self.last = Some((s.index, s.time, s.collisions));
        if let Err(e) = result {
            self.failed = Some(e);
            return Control::Stop;
        }
        if self.stop {
            Control::Stop
        } else {
            Control::Continue
        }
    }
}
