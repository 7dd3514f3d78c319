//! Trust accounting of a listener: which messages are admitted, to which copy of which
//! run, and which are rejected.
//!
//! Owns: run identity and admission. A run is (scene, engine, run index) of its key
//! plus the producer id of its header: two engine processes publishing the same run
//! key (a retried job, a replay during a live session) are two *copies*, kept apart.
//! Every message is decoded and checked ([`super::body::Check`]), then checked against
//! its copy's run start ([`Bounds`]: the wire format version of its dimension, indices,
//! particle counts), then audited (a
//! duplicate sequence number is counted and dropped); only then does the listener's
//! per-copy state (a [`Tally`]) see it. A bad message is counted and named on one line
//! ([`Rejections`]: once per producer and kind, at most [`MAX_LINES`] lines), never
//! more. What a peer can make it hold is bounded: run keys ([`MAX_RUN_KEYS`]), copies
//! per run key ([`MAX_COPIES`]: a new copy evicts one that never had a run start or
//! ended unclean, never a whole one), sequence numbers audited ([`MAX_AUDITED`]), and
//! snapshot bytes held for joining parts or waiting for a run start ([`HELD_BUDGET`]),
//! all across every copy. Only a checked run end of a copy whose run start was seen
//! counts a run key as ended, once. Must not touch: transport or files.

use super::body::MAX_PARTS;
use super::keys::RunKey;
use super::stream::Audit;
use super::{Body, Header, RunStart};
use std::collections::{BTreeMap, BTreeSet, HashSet};

/// Most copies (producers) of one run key that are kept apart: a new one beyond evicts a
/// copy without a run start or one that ended unclean, or is rejected.
pub const MAX_COPIES: usize = 8;
/// Most run keys a listener keeps (the paper suite has 23); messages of more are
/// rejected.
pub const MAX_RUN_KEYS: usize = 2048;
/// Most sequence numbers audited over all copies (a paper run sends a few thousand
/// messages); messages beyond are rejected.
pub const MAX_AUDITED: usize = 1 << 21;
/// Most bytes of snapshot data held, over all copies, for joining parts or waiting
/// for a run start (a paper DSMC snapshot is 64 MiB).
pub const HELD_BUDGET: usize = 256 << 20;
/// Most rejection lines a listener prints; after that they are only counted.
pub const MAX_LINES: u64 = 100;
/// Highest sequence number a message may carry.
pub const MAX_SEQ: u64 = 1 << 40;

/// What a listener keeps per copy of a run.
pub trait Tally: Default {
    /// The copy's sequence audit.
    fn audit(&self) -> &Audit;
    /// The copy's sequence audit, to add to.
    fn audit_mut(&mut self) -> &mut Audit;
    /// Takes one admitted (checked, not duplicate) message.
    fn take(&mut self, h: &Header, b: &Body);
    /// A line about the copy the listener is to print once (as the admission's line),
    /// taken when it is read: a run this tally cannot measure, say.
    fn remark(&mut self) -> Option<String> {
        None
    }
    /// Bytes of snapshot data held (parts being joined, snapshots before the start).
    fn held(&self) -> usize {
        0
    }
    /// The engine of this copy went away before its run end.
    fn set_lost(&mut self);
}

impl Tally for Audit {
    fn audit(&self) -> &Audit {
        self
    }
    fn audit_mut(&mut self) -> &mut Audit {
        self
    }
    fn take(&mut self, _: &Header, _: &Body) {}
    fn set_lost(&mut self) {}
}

/// What a run start allows of the rest of its run.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    particles: u32,
    lo: i64,
    hi: i64,
    /// The run's dimension, and the wire format version all its messages carry.
    dimension: u8,
    version: u16,
}

impl Bounds {
    /// The bounds of a checked run start: snapshot indices from the warm-up's first
    /// (`-warmup_tau / snapshot_every`) to `tau_max / snapshot_every`, one of slack each
    /// side; without those keys in `meta_json`, |index| <= 2^24. Every message of the
    /// run must be of the wire format version of its dimension.
    pub fn of(start: &RunStart) -> Self {
        let meta = super::meta::SceneMeta::parse(&start.meta_json);
        let every = start.snapshot_every;
        let steps = |t: Option<f64>| {
            t.filter(|t| t.is_finite() && *t >= 0.0)
                .map(|t| ((t / every).ceil() + 1.0).min(f64::from(1u32 << 24)) as i64)
        };
        let (lo, hi) = match (steps(meta.warmup_tau), steps(meta.tau_max)) {
            (Some(w), Some(t)) => (-w, t),
            _ => (-(1 << 24), 1 << 24),
        };
        Self {
            particles: start.particles,
            lo,
            hi,
            dimension: start.dimension,
            version: super::version_for(start.dimension).unwrap_or(0),
        }
    }

    fn index(&self, what: &str, k: i64) -> Result<(), String> {
        if k < self.lo || k > self.hi {
            return Err(format!(
                "{what} {k} is outside the run's {}..={}",
                self.lo, self.hi
            ));
        }
        Ok(())
    }

    /// `Err(reason)` if message `h`, `b` contradicts the run start.
    pub fn check(&self, h: &Header, b: &Body) -> Result<(), String> {
        if h.version != self.version {
            return Err(format!(
                "a wire format v{} message in a {}D run (its run start is v{})",
                h.version, self.dimension, self.version
            ));
        }
        match b {
            Body::Snapshot(s) => {
                self.index("snapshot index", s.index)?;
                self.same_particles(s.particles)?;
                if s.parts > self.particles.clamp(1, MAX_PARTS) {
                    return Err(format!(
                        "{} parts for {} particles",
                        s.parts, self.particles
                    ));
                }
                Ok(())
            }
            Body::Cells(c) => {
                self.index("snapshot index", c.index)?;
                self.same_particles(c.particles)
            }
            Body::CollisionBatch(c) => self.index("interval", c.interval),
            Body::RunStart(_) => Err("a second run start".into()),
            Body::Status(_) | Body::RunEnd(_) => Ok(()),
        }
    }

    fn same_particles(&self, n: u32) -> Result<(), String> {
        if n != self.particles {
            return Err(format!(
                "{n} particles, the run start says {}",
                self.particles
            ));
        }
        Ok(())
    }
}

/// One copy of a run: what one producer published on one run key.
#[derive(Debug)]
pub struct Copy<T> {
    /// Producer id of its headers.
    pub producer: u64,
    /// Its run start, once seen (or fetched).
    pub start: Option<RunStart>,
    bounds: Option<Bounds>,
    /// The listener's state of this copy.
    pub tally: T,
    held: usize,
    /// Its engine went away before its run end.
    pub lost: bool,
}

impl<T: Tally> Copy<T> {
    fn new(producer: u64) -> Self {
        Self {
            producer,
            start: None,
            bounds: None,
            tally: T::default(),
            held: 0,
            lost: false,
        }
    }

    /// Whether this copy ended and arrived whole.
    pub fn clean(&self) -> bool {
        self.start.is_some() && self.tally.audit().verdict().is_ok()
    }

    /// Why this copy may make room for a new one (no run start, or over and not whole).
    fn evictable(&self) -> Option<&'static str> {
        let over = self.lost || self.tally.audit().end.is_some();
        match (self.start.is_some(), over && !self.clean()) {
            (false, _) => Some("it never had a run start"),
            (true, true) => Some("it ended unclean"),
            (true, false) => None,
        }
    }
}

/// Rejected messages: counted by kind, named once per producer and kind.
#[derive(Debug, Default)]
pub struct Rejections {
    /// Rejected messages per kind name ("undecodable" where no header decoded).
    pub by_kind: BTreeMap<String, u64>,
    named: HashSet<(u64, String)>,
    lines: u64,
}

impl Rejections {
    /// Messages rejected in all.
    pub fn total(&self) -> u64 {
        self.by_kind.values().sum()
    }

    /// Counts one rejection; the line to print, if this one is to be named.
    pub fn note(&mut self, key: &str, producer: u64, kind: &str, why: &str) -> Option<String> {
        *self.by_kind.entry(kind.to_string()).or_default() += 1;
        if self.lines > MAX_LINES || !self.named.insert((producer, kind.to_string())) {
            return None;
        }
        self.lines += 1;
        Some(if self.lines > MAX_LINES {
            format!("more than {MAX_LINES} kinds of bad message: the rest are only counted")
        } else {
            format!("rejected a {kind} on {key} (producer {producer:016x}): {why}")
        })
    }

    /// One line: "5 messages rejected (cells 2, run_start 3)", if any were.
    pub fn summary(&self) -> Option<String> {
        let n = self.total();
        let kinds: Vec<String> = self
            .by_kind
            .iter()
            .map(|(k, c)| format!("{k} {c}"))
            .collect();
        (n > 0).then(|| format!("{n} messages rejected ({})", kinds.join(", ")))
    }
}

/// What became of one message.
// The body is moved out once per message, never stored in bulk: no box needed.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum Outcome {
    /// Not on a data key (analysis results, acknowledgements): no business of the ledger.
    Ignored,
    /// Counted in [`Ledger::rejects`].
    Rejected,
    /// A sequence number that had arrived already: counted in its copy's audit, dropped.
    Duplicate,
    /// A status message (progress: not audited, not kept).
    Status,
    /// Admitted and handed to the copy's tally.
    Fresh {
        /// Its run key.
        run: RunKey,
        /// Its header.
        header: Header,
        /// Its body.
        body: Body,
        /// This run end is the first of its run key to count (see [`Ledger`]).
        counted_end: bool,
    },
}

/// An outcome, and the line to print about it, if any.
#[derive(Debug)]
pub struct Admission {
    /// What became of the message.
    pub outcome: Outcome,
    /// A line for stderr (a rejection, a new copy of a run key).
    pub line: Option<String>,
}

impl Admission {
    fn quiet(outcome: Outcome) -> Self {
        Self {
            outcome,
            line: None,
        }
    }
}

/// Every copy of every run a listener has seen, and what it rejected.
#[derive(Debug)]
pub struct Ledger<T> {
    runs: BTreeMap<RunKey, Vec<Copy<T>>>,
    ended: BTreeSet<RunKey>,
    lost_unseen: BTreeSet<RunKey>,
    /// Rejected messages.
    pub rejects: Rejections,
    held: usize,
    audited: usize,
    /// Copies evicted to make room for new ones, one line each.
    pub evicted: Vec<String>,
}

impl<T> Default for Ledger<T> {
    fn default() -> Self {
        Self {
            runs: BTreeMap::new(),
            ended: BTreeSet::new(),
            lost_unseen: BTreeSet::new(),
            rejects: Rejections::default(),
            held: 0,
            audited: 0,
            evicted: Vec::new(),
        }
    }
}

mod admit;
mod report;
