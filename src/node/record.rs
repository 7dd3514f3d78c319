//! `gran-node record`: everything on the bus into an MCAP file, audited as it arrives.
//!
//! Owns: the recorder process. It subscribes (lossless FIFO: a slow disk slows the
//! publishers rather than dropping data), writes every sample unchanged, flushes the
//! open chunk every second (a killed recorder loses at most that second), and at the
//! end reports per run whether every message arrived.

use super::signal::Stop;
use crate::protocol::keys::{self, RunKey};
use crate::protocol::stream::Audit;
use crate::protocol::{self, Kind};
use crate::record::Recorder;
use crate::transport::{Mode, TransportArgs};
use anyhow::Context;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};
use zenoh::Wait;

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

/// Runs the recorder.
pub fn main(a: &RecordArgs) -> anyhow::Result<ExitCode> {
    let stop = Stop::install();
    check_writable(&a.output)?;
    // The bus before the file: a node that cannot reach it must not truncate one.
    let session = a.transport.open(Mode::Client)?;
    let file = std::fs::File::create(&a.output)
        .with_context(|| format!("cannot create {}", a.output.display()))?;
    let meta = BTreeMap::from([("key".to_string(), a.key.clone())]);
    let mut rec = Recorder::new(BufWriter::new(file), &meta)
        .with_context(|| format!("writing {}", a.output.display()))?;
    let listener = super::listen(&session, &a.key, "record")?;
    let sub = &listener.sub;
    eprintln!(
        "gran-node record: recording {} into {}",
        a.key,
        a.output.display()
    );
    let mut audits: BTreeMap<RunKey, Audit> = BTreeMap::new();
    let (mut ended, mut last_msg, mut last_flush) = (0u32, None::<Instant>, Instant::now());
    let mut rejected = 0u64;
    let mut scalars = crate::record::scalars::Scalars::default();
    let mut engines = super::engines::EngineWatch::new(&session)?;
    let mut last_tau: BTreeMap<RunKey, (f64, Instant)> = BTreeMap::new();
    let mut lost = std::collections::BTreeSet::new();
    while !stop.requested() {
        if let Some(sample) = sub.recv_timeout(Duration::from_millis(100)).ok().flatten() {
            let key = sample.key_expr().as_str().to_string();
            let bytes = sample.payload().to_bytes().into_owned();
            let publish = protocol::decode_header(&bytes).map_or(0, |h| h.wall_ns);
            rec.write(&key, &bytes, now_ns(), publish)
                .with_context(|| format!("writing {}", a.output.display()))?;
            last_msg = Some(Instant::now());
            if let Some((rk, _)) = RunKey::parse_data(&key) {
                match protocol::decode(&bytes) {
                    Ok((h, b)) => {
                        if let protocol::Body::RunStart(st) = &b {
                            let meta = BTreeMap::from([
                                ("scene".to_string(), st.meta_json.clone()),
                                ("software".to_string(), st.software.clone()),
                            ]);
                            rec.metadata(
                                &format!("run {}/{}/{}", rk.scene, rk.engine, rk.run),
                                meta,
                            )
                            .with_context(|| format!("writing {}", a.output.display()))?;
                        }
                        if let protocol::Body::Snapshot(snap) = &b {
                            if let Some(json) = scalars.add(&rk, &h, snap) {
                                rec.write_json(
                                    &crate::record::scalars::topic(&rk),
                                    &json,
                                    now_ns(),
                                )
                                .with_context(|| format!("writing {}", a.output.display()))?;
                            }
                        }
                        last_tau.insert(rk.clone(), (h.tau, Instant::now()));
                        audits.entry(rk.clone()).or_default().add(&h, &b, &bytes);
                        if h.kind == Kind::RunEnd {
                            // A run declared lost whose end arrives after all was counted.
                            if !lost.remove(&rk) {
                                ended += 1;
                            }
                            super::acknowledge(&session, &key, "record");
                        }
                    }
                    Err(e) => {
                        rejected += 1;
                        eprintln!("gran-node record: rejected a message on {key}: {e}");
                    }
                }
            }
        }
        let quiet = |rk: &RunKey| {
            last_tau
                .get(rk)
                .is_none_or(|(_, t)| t.elapsed() >= super::engines::GRACE)
        };
        for rk in engines.lost(|rk| audits.get(rk).is_some_and(|a| a.end.is_some()), quiet) {
            ended += 1;
            lost.insert(rk.clone());
            let a = audits.entry(rk.clone()).or_default();
            eprintln!(
                "gran-node record: run {}/{}/{}: its engine is gone (liveliness token ended) \
                 and no run end followed: incomplete at tau {:.2}, {} snapshots and {} \
                 collision batches received",
                rk.scene,
                rk.engine,
                rk.run,
                last_tau.get(&rk).map_or(f64::NAN, |x| x.0),
                a.snapshots,
                a.batches
            );
        }
        if last_flush.elapsed() >= Duration::from_secs(1) {
            rec.flush()
                .with_context(|| format!("writing {}", a.output.display()))?;
            last_flush = Instant::now();
        }
        if super::listening_done(a.runs, a.idle, ended, last_msg) {
            break;
        }
    }
    let (messages, bytes) = (rec.messages, rec.bytes);
    rec.finish()
        .with_context(|| format!("finishing {}", a.output.display()))?;
    session.close().wait().ok();
    println!(
        "recorded {messages} messages ({bytes} bytes) into {}",
        a.output.display()
    );
    Ok(report(&audits, rejected))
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

/// Prints each run's verdict; failure if any run is incomplete.
fn report(audits: &BTreeMap<RunKey, Audit>, rejected: u64) -> ExitCode {
    let mut ok = rejected == 0;
    for (rk, audit) in audits {
        let name = format!("{}/{}/{}", rk.scene, rk.engine, rk.run);
        match audit.verdict() {
            Ok(()) => println!("run {name}: complete"),
            Err(e) => {
                ok = false;
                eprintln!("gran-node record: run {name}: {e}");
            }
        }
    }
    if rejected > 0 {
        eprintln!("gran-node record: {rejected} messages rejected (not valid wire messages)");
    }
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
