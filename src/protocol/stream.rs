//! From engine reports to wire messages, and back to a verdict on completeness.
//!
//! Owns: [`RunStream`], an [`Observer`] that turns one run's collisions and snapshots
//! into encoded messages (sequence numbers, collision batches per snapshot interval,
//! parts under [`MAX_MESSAGE`], the [`RunEnd`] totals and checksum) and hands them to a
//! [`Sink`]; and [`Audit`], which a receiver feeds with every message of a run to learn
//! whether anything is missing.
//!
//! Collision records are kept with the run start's `record_probability` p (a Bernoulli
//! subsample drawn from the stream's own random stream, seeded by the run seed, so
//! the same run gives the same records); batches carry p and the full count.
//!
//! Sequence numbers: one counter for a run's data messages (run start, snapshots,
//! collision batches, run end), contiguous from 0; status messages count separately.

use super::blob::{self, WireRecord};
use super::{
    Body, Cells, CollisionBatch, Header, Kind, MAX_MESSAGE, ProtocolError, RunEnd, RunStart,
    Snapshot, encode, fold_checksum, message_hash,
};
use crate::engine::{CollisionRecord, Control, Observer, Snapshot as EngineSnapshot};
use serde_bytes::ByteBuf;
use std::collections::BTreeMap;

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

impl<S: Sink> RunStream<S> {
    /// A stream that starts by sending `start`.
    pub fn new(sink: S, start: &RunStart, producer: u64) -> Result<Self, ProtocolError> {
        let mut s = Self {
            sink,
            run: start.run,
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
    fn flush_batch(&mut self, interval: i64, time0: f64) -> Result<(), ProtocolError> {
        let per_part = (MAX_MESSAGE - PART_SLACK) / blob::RECORD_BYTES * blob::RECORD_BYTES;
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
            };
            self.data(interval as f64 * self.every, Body::CollisionBatch(body))?;
            self.batches += 1;
        }
        self.interval_collisions = 0;
        self.records = records;
        self.records.clear();
        Ok(())
    }

    fn send_snapshot(&mut self, s: &EngineSnapshot<'_>) -> Result<(), ProtocolError> {
        if self.full_every > 1 {
            let sums = super::cells::CellSums::of(s.pos, s.vel, self.box_side);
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
            if s.index.rem_euclid(self.full_every) != 0 {
                return Ok(());
            }
        }
        let per_part = (MAX_MESSAGE - PART_SLACK) / blob::SNAPSHOT_BYTES_PER_PARTICLE;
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

impl<S: Sink> Observer for RunStream<S> {
    fn on_collision(&mut self, c: &CollisionRecord) {
        self.interval_collisions += 1;
        if self.keep < 1.0 {
            let u = (rand::Rng::next_u64(&mut self.sampler) >> 11) as f64 / (1u64 << 53) as f64;
            if u >= self.keep {
                return;
            }
        }
        let time0 = self.last.map_or(0.0, |(_, t, _)| t);
        WireRecord::from_engine(c, time0).write(&mut self.records);
    }

    fn on_snapshot(&mut self, s: &EngineSnapshot<'_>) -> Control {
        let result = (|| {
            if let Some((k, t, _)) = self.last {
                self.flush_batch(k, t)?;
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

/// What a receiver saw of one run (of one producer: see [`super::ledger`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Audit {
    seen: BTreeMap<u64, u64>,
    /// Totals announced by the run's end, once received.
    pub end: Option<RunEnd>,
    /// Snapshot messages received (full parts and reduced snapshots).
    pub snapshots: u64,
    /// Collision-batch messages received.
    pub batches: u64,
    /// Messages dropped because their sequence number had arrived already.
    pub duplicates: u64,
    /// Of those, the ones whose bytes differed from the first arrival's.
    pub conflicts: u64,
    end_seq: Option<u64>,
}

impl Audit {
    /// Records one data message (status messages are not audited); false if its
    /// sequence number arrived before (a duplicate: counted, and to be dropped).
    pub fn add(&mut self, header: &Header, body: &Body, message: &[u8]) -> bool {
        if header.kind == Kind::Status {
            return true;
        }
        let hash = message_hash(message);
        if let Some(&first) = self.seen.get(&header.seq) {
            self.duplicates += 1;
            if first != hash {
                self.conflicts += 1;
            }
            return false;
        }
        self.seen.insert(header.seq, hash);
        match body {
            Body::Snapshot(_) | Body::Cells(_) => self.snapshots += 1,
            Body::CollisionBatch(_) => self.batches += 1,
            Body::RunEnd(e) => {
                self.end = Some(e.clone());
                self.end_seq = Some(header.seq);
            }
            _ => {}
        }
        true
    }

    /// Whether sequence number `seq` arrived already.
    pub fn has(&self, seq: u64) -> bool {
        self.seen.contains_key(&seq)
    }

    /// How many distinct sequence numbers arrived (what this audit holds).
    pub fn seen(&self) -> usize {
        self.seen.len()
    }

    /// Sequence numbers below which every message should have arrived: the run end's,
    /// or one past the highest seen.
    fn top(&self) -> u64 {
        self.end_seq
            .or(self.seen.keys().next_back().map(|&s| s.saturating_add(1)))
            .unwrap_or(0)
    }

    /// How many sequence numbers are missing below the run end (or the highest seen);
    /// counted from what arrived, never by walking a declared range.
    pub fn missing_count(&self) -> u64 {
        let top = self.top();
        top - self.seen.range(..top).count() as u64
    }

    /// The lowest missing sequence number, if any.
    pub fn first_missing(&self) -> Option<u64> {
        let top = self.top();
        let mut want = 0;
        for &s in self.seen.keys() {
            if s >= top || s != want {
                break;
            }
            want += 1;
        }
        (want < top).then_some(want)
    }

    /// Every message of the run arrived, but their contents disagree with the run
    /// end's checksum or counts: damaged data, not a cut-off run.
    pub fn corrupted(&self) -> bool {
        self.end.is_some() && self.missing_count() == 0 && self.verdict().is_err()
    }

    /// What the audit dropped, for the verdict line: "3 duplicates dropped".
    pub fn dropped(&self) -> Option<String> {
        match (self.duplicates, self.conflicts) {
            (0, _) => None,
            (d, 0) => Some(format!("{d} duplicates dropped")),
            (d, c) => Some(format!(
                "{d} duplicates dropped ({c} with other bytes than the first copy)"
            )),
        }
    }

    /// The verdict as one line: "complete", or why not; with what was dropped.
    pub fn line(&self) -> String {
        let v = self.verdict().map_or_else(|e| e, |()| "complete".into());
        match self.dropped() {
            Some(d) => format!("{v}; {d}"),
            None => v,
        }
    }

    /// `Ok` if the run ended and every message before its end arrived intact.
    pub fn verdict(&self) -> Result<(), String> {
        let Some(end) = &self.end else {
            return Err(format!(
                "incomplete: no run end ({} messages seen)",
                self.seen.len()
            ));
        };
        if let Some(first) = self.first_missing() {
            return Err(format!(
                "{} messages missing (first seq {first})",
                self.missing_count()
            ));
        }
        let end_seq = self.end_seq.unwrap_or(0);
        let sum = self
            .seen
            .range(..end_seq)
            .fold(0, |a, (_, &h)| fold_checksum(a, h));
        if sum != end.checksum {
            return Err(format!(
                "checksum differs: {sum:016x} received, run end says {:016x}",
                end.checksum
            ));
        }
        if (self.snapshots, self.batches) != (end.snapshots, end.batches) {
            return Err(format!(
                "counts differ: {} snapshots and {} batches received, run end says {} and {}",
                self.snapshots, self.batches, end.snapshots, end.batches
            ));
        }
        Ok(())
    }
}
