//! A receiver's verdict on one run: what arrived, what is missing, whether it is whole.
//!
//! Owns: [`Audit`], fed with every data message of one copy of a run (one producer on one
//! run key: see [`super::ledger`]): sequence numbers seen and their message hashes,
//! duplicates dropped (and whether their bytes differed), the run end's totals, and the
//! verdict — complete, or the first missing sequence number, or a checksum or count that
//! disagrees with the run end. Nothing is sized from a declared count: missing numbers are
//! counted from what arrived. The same for both wire format versions (2D and 3D runs).

use super::{Body, Header, Kind, RunEnd, fold_checksum, message_hash};
use std::collections::BTreeMap;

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
