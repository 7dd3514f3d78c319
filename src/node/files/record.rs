//! `gran-node record`: everything on the bus into an MCAP file, audited as it arrives.
//!
//! Owns: the recorder process. It subscribes (lossless FIFO: a slow disk slows the
//! publishers rather than dropping data), writes every sample unchanged, flushes the
//! open chunk every second (a killed recorder loses at most that second) and before it
//! acknowledges a run end (closed chunk, `sync_data`: acknowledged means durable), and
//! at the end reports per run whether every message arrived. It listens through the
//! driver of [`crate::bus::listen`]: the same admission, run identity and stop rules as
//! the analyzer. Where a sample goes is judged first: an admitted message, and an
//! acknowledgement or result of a run it saw, onto its key's channel (while the
//! channel bound allows); anything refused — a foreign key, a rejected message, a key
//! beyond the bound — onto the one rejected channel with its key inside, counted and
//! named on one line. Nothing is lost, and no key sizes the file. 3D runs (wire format
//! v2) are recorded as 2D ones are: their channels have the v2 schema, their run
//! metadata says `dimension` 3, and their scalars are those of three dimensions.

use crate::bus::listen::{Handler, Judged, Options, drive};
use crate::bus::transport::{Mode, TransportArgs};
use crate::node::signal::Stop;
use crate::protocol::keys::{self, Plane, RunKey};
use crate::protocol::ledger::Ledger;
use crate::protocol::stream::Audit;
use crate::protocol::{self, Body, Header};
use crate::record::Recorder;
use crate::record::json::{JsonKind, is_json_object};
use anyhow::Context;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Arguments of `gran-node record`.
#[derive(Debug, clap::Args)]
pub struct RecordArgs {
    #[command(flatten)]
    transport: TransportArgs,
    /// Output file (.mcap).
    #[arg(long, short = 'o', value_name = "FILE")]
    output: PathBuf,
    /// Key expression to record.
    #[arg(long, default_value = keys::ALL, value_name = "EXPR")]
    key: String,
    /// Stop after this many runs have ended (default: until SIGINT/SIGTERM).
    #[arg(long, value_name = "N")]
    runs: Option<u32>,
    /// Stop after this many seconds without a message, once one has arrived.
    #[arg(long, value_name = "SECONDS")]
    idle: Option<f64>,
}

fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// The recorder's side of the listening driver: every sample into the file.
struct Rec<'a> {
    rec: Recorder<BufWriter<std::fs::File>>,
    /// The same open file, to `sync_data` it.
    sync: std::fs::File,
    path: &'a std::path::Path,
    scalars: crate::record::scalars::Scalars,
    last_tau: BTreeMap<RunKey, f64>,
    last_flush: Instant,
}

impl Rec<'_> {
    fn named<T>(&self, r: Result<T, crate::record::RecordError>) -> anyhow::Result<T> {
        r.with_context(|| format!("writing {}", self.path.display()))
    }

    fn say(&self, line: Option<String>) {
        if let Some(l) = line {
            eprintln!("gran-node record: {l}");
        }
    }

    /// Where a message off the data plane goes: `Some(kind)` onto its own channel (a
    /// JSON kind, or `None` for the wire encoding), `None` onto the rejected channel
    /// (a foreign key, or a result of a run this recorder never saw: counted, named).
    fn place(
        &self,
        key: &str,
        bytes: &[u8],
        ledger: &mut Ledger<Audit>,
    ) -> Option<Option<JsonKind>> {
        let known = match Plane::of(key) {
            None => {
                let why = "a key of no gran-node plane (README, Keys)";
                self.say(ledger.refuse(key, "foreign key", why));
                return None;
            }
            Some(Plane::Ack(rk) | Plane::Map(rk)) => ledger.knows(&rk),
            Some(Plane::Analysis(s, e)) => ledger.knows_group(s.as_str(), e.as_str()),
            Some(Plane::Data(..)) => false,
        };
        if !known {
            let why = "an acknowledgement or result of a run no engine published here";
            self.say(ledger.refuse(key, "result of an unknown run", why));
            return None;
        }
        let kind = JsonKind::of_key(key)?;
        if is_json_object(bytes) {
            return Some(Some(kind));
        }
        // Kept, on a wire channel (as every key was before), and named.
        eprintln!(
            "gran-node record: {key}: an analysis result that is not a JSON object \
             ({} bytes); recorded as an opaque message",
            bytes.len()
        );
        Some(None)
    }

    /// Whether `key` has a channel or may get one: data keys up to the recording's
    /// bound, other keys up to half of it (a flood of results cannot crowd out runs).
    fn room(&self, key: &str, judged: Judged, ledger: &mut Ledger<Audit>) -> bool {
        let bound = match judged {
            Judged::Other => crate::record::MAX_CHANNELS / 2,
            _ => crate::record::MAX_CHANNELS,
        };
        if self.rec.has_channel(key) || self.rec.channels() < bound {
            return true;
        }
        let why = format!("the recording holds {bound} channels, the bound for its plane");
        self.say(ledger.refuse(key, "key beyond the channel bound", &why));
        false
    }

    /// Writes on the key's own channel.
    fn own(&mut self, key: &str, bytes: &[u8], json: Option<JsonKind>) -> anyhow::Result<()> {
        let r = match json {
            Some(kind) => self.rec.write_json(key, kind, bytes, now_ns()),
            None => {
                let publish = protocol::decode_header(bytes).map_or(0, |h| h.wall_ns);
                self.rec.write(key, bytes, now_ns(), publish)
            }
        };
        self.named(r)
    }

    /// Keeps a refused message on the rejected channel (while its budget lasts).
    fn apart(&mut self, key: &str, bytes: &[u8]) -> anyhow::Result<()> {
        let r = self.rec.write_rejected(key, bytes, now_ns());
        if !self.named(r)? && self.rec.rejected_dropped == 1 {
            eprintln!(
                "gran-node record: the rejected channel holds its {} MiB: further refused \
                 messages are only counted",
                crate::record::rejected::BUDGET >> 20
            );
        }
        Ok(())
    }
}

impl Handler for Rec<'_> {
    type Tally = Audit;

    fn raw(
        &mut self,
        key: &str,
        bytes: &[u8],
        judged: Judged,
        ledger: &mut Ledger<Audit>,
    ) -> anyhow::Result<()> {
        if bytes.len() > protocol::MAX_MESSAGE {
            // No reader could read it back (records are limited to a wire message): not
            // written. On a data key the ledger counts and names it; elsewhere, here.
            if judged == Judged::Other {
                let why = format!("over the {}-byte limit", protocol::MAX_MESSAGE);
                self.say(ledger.refuse(key, "oversized message", &why));
            }
            return Ok(());
        }
        let place = match judged {
            Judged::Admitted => Some(None),
            Judged::Rejected => None,
            Judged::Other => self.place(key, bytes, ledger),
        };
        match place {
            Some(json) if self.room(key, judged, ledger) => self.own(key, bytes, json),
            _ => self.apart(key, bytes),
        }
    }

    fn fresh(&mut self, rk: &RunKey, h: &Header, b: &Body) -> anyhow::Result<()> {
        self.last_tau.insert(rk.clone(), h.tau);
        match b {
            Body::RunStart(st) => {
                let mut meta = BTreeMap::from([
                    ("scene".to_string(), st.meta_json.clone()),
                    ("software".to_string(), st.software.clone()),
                    ("producer".to_string(), format!("{:016x}", h.producer)),
                ]);
                if st.dimension != 2 {
                    // A 3D run (wire format v2); 2D runs' metadata is as it always was.
                    meta.insert("dimension".into(), st.dimension.to_string());
                }
                let name = format!("run {}/{}/{}", rk.scene, rk.engine, rk.run);
                let r = self.rec.metadata(&name, meta);
                self.named(r)
            }
            Body::Snapshot(snap) => match self.scalars.add(rk, h, snap) {
                Some(json) => {
                    let topic = crate::record::scalars::topic(rk);
                    let kind = crate::record::json::JsonKind::Scalars;
                    match self.rec.write_json(&topic, kind, json.as_bytes(), now_ns()) {
                        // Derived from recorded data: at the channel bound, left out.
                        Err(crate::record::RecordError::Channels(_)) => Ok(()),
                        r => self.named(r),
                    }
                }
                None => Ok(()),
            },
            _ => Ok(()),
        }
    }

    /// Acknowledged means durable: the open chunk is closed and the file synced to disk
    /// before a run end is acknowledged, so a recorder killed right after loses nothing
    /// of that run.
    fn durable(&mut self) -> anyhow::Result<()> {
        let r = self.rec.flush();
        self.named(r)?;
        self.sync
            .sync_data()
            .with_context(|| format!("syncing {}", self.path.display()))?;
        self.last_flush = Instant::now();
        Ok(())
    }

    fn lost(&mut self, ledger: &Ledger<Audit>, rk: &RunKey) -> anyhow::Result<()> {
        let (snapshots, batches) = ledger
            .chosen(rk)
            .map_or((0, 0), |c| (c.tally.snapshots, c.tally.batches));
        eprintln!(
            "gran-node record: run {}/{}/{}: its engine is gone (liveliness token ended) \
             and no run end followed: incomplete at tau {:.2}, {snapshots} snapshots and \
             {batches} collision batches received",
            rk.scene,
            rk.engine,
            rk.run,
            self.last_tau.get(rk).copied().unwrap_or(f64::NAN),
        );
        Ok(())
    }

    fn tick(&mut self, _: &Ledger<Audit>) -> anyhow::Result<()> {
        if self.last_flush.elapsed() >= Duration::from_secs(1) {
            let r = self.rec.flush();
            self.named(r)?;
            self.last_flush = Instant::now();
        }
        Ok(())
    }
}

/// Runs the recorder.
pub fn main(a: &RecordArgs) -> anyhow::Result<ExitCode> {
    let stop = Stop::install();
    check_writable(&a.output)?;
    // The bus before the file: a node that cannot reach it must not truncate one.
    let session = a.transport.open(Mode::Client)?;
    let file = std::fs::File::create(&a.output)
        .with_context(|| format!("cannot create {}", a.output.display()))?;
    let meta = BTreeMap::from([("key".to_string(), a.key.clone())]);
    let sync = file
        .try_clone()
        .with_context(|| format!("opening {}", a.output.display()))?;
    let rec = Recorder::new(BufWriter::new(file), &meta)
        .with_context(|| format!("writing {}", a.output.display()))?;
    eprintln!(
        "gran-node record: recording {} into {}",
        a.key,
        a.output.display()
    );
    let mut h = Rec {
        rec,
        sync,
        path: &a.output,
        scalars: Default::default(),
        last_tau: BTreeMap::new(),
        last_flush: Instant::now(),
    };
    let o = Options {
        key: &a.key,
        role: "record",
        runs: a.runs,
        idle: a.idle,
        fetch_starts: false,
    };
    let ledger = drive(&session, &o, &mut h, &|| stop.requested())?;
    let (messages, bytes) = (h.rec.messages, h.rec.bytes);
    let ((apart, _), counted) = (h.rec.rejected_kept, h.rec.rejected_dropped);
    h.rec
        .finish()
        .with_context(|| format!("finishing {}", a.output.display()))?;
    crate::bus::close(&session);
    println!(
        "recorded {messages} messages ({bytes} bytes) into {}",
        a.output.display()
    );
    if apart + counted > 0 {
        println!(
            "kept {apart} refused messages apart on {} ({counted} more only counted)",
            crate::record::rejected::TOPIC
        );
    }
    Ok(report(&ledger))
}

/// That `path` can be written as a recording: a regular file (MCAP is written with
/// seeks, so not a device or pipe) or a new name in a writable folder.
fn check_writable(path: &std::path::Path) -> anyhow::Result<()> {
    use std::os::unix::ffi::OsStrExt;
    let writable = |p: &std::path::Path| {
        let c = std::ffi::CString::new(p.as_os_str().as_bytes()).unwrap_or_default();
        // SAFETY: access(2) reads a NUL-terminated path and touches nothing else.
        unsafe { libc::access(c.as_ptr(), libc::W_OK) == 0 }
    };
    let bad = |why: &str| anyhow::anyhow!("cannot create {}: {why}", path.display());
    if path.exists() {
        if !path.is_file() {
            return Err(bad(
                "not a regular file (an MCAP recording is written with seeks)",
            ));
        }
        if !writable(path) {
            return Err(bad("not writable"));
        }
        return Ok(());
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => std::path::Path::new("."),
    };
    if !dir.is_dir() {
        return Err(bad("no such folder"));
    }
    if !writable(dir) {
        return Err(bad("its folder is not writable"));
    }
    Ok(())
}

/// Prints each run's verdict; failure if any run is incomplete, lost or without a run
/// start, or any message was rejected.
fn report(ledger: &Ledger<Audit>) -> ExitCode {
    for c in ledger.verdicts().iter().filter(|c| c.used) {
        if c.complete && c.verdict == "complete" {
            println!("run {}: complete", c.run);
        }
    }
    for line in ledger.lines("").iter().skip(1) {
        eprintln!("gran-node record: {line}");
    }
    if ledger.all_clean() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
