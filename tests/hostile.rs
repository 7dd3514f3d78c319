//! A hostile publisher on the bus while a real MD run and a real DSMC run flow through
//! the router into a recorder and a live analyzer: every kind with malformed bodies
//! (wrong lengths, huge declared sizes and indices, NaN and infinite floats, unknown
//! kinds, `..` ids), duplicates of the real messages, a stray run end. Both listeners
//! survive, the real runs' summaries equal byte for byte those of the same runs with no
//! hostile client, the verdict names what was rejected, and each listener stays under
//! 300 MB resident.

use crate::procs::{bin, client, finish, recorder, router, spawn};
use gran_node::protocol::{Body, Cells, CollisionBatch, Header, Kind, Status, encode};
use serde_bytes::ByteBuf;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::Wait;

const HOSTILE: u64 = 0xEE;

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8")
}

/// The MD scene (N = 4000, tau 40) and the DSMC scene (20000 simulated particles).
fn scenes(dir: &Path) -> [std::path::PathBuf; 2] {
    let common = "density = 0.0125\nrestitution = 0.9\nwarmup_tau = 2.0\n\
                  snapshot_every = 1.0\ncollision_window = 5.0\nruns = 1\nseed = 11\n";
    let md = dir.join("hmd.toml");
    std::fs::write(
        &md,
        format!(
            "[scene]\nname = \"hmd\"\nengine = \"md\"\nbox_mfp = 20.0\ntau_max = 40.0\n{common}"
        ),
    )
    .expect("md scene");
    let dsmc = dir.join("hdsmc.toml");
    std::fs::write(
        &dsmc,
        format!(
            "[scene]\nname = \"hdsmc\"\nengine = \"dsmc\"\nbox_mfp = 10.0\ntau_max = 20.0\n{common}\
             [dsmc]\nparticles = 20000\ndt = 0.1\nmodel = \"auto\"\n"
        ),
    )
    .expect("dsmc scene");
    [md, dsmc]
}

fn h(kind: Kind, seq: u64) -> Header {
    Header {
        version: 1,
        kind,
        run: 0,
        producer: HOSTILE,
        seq,
        tau: 1.0,
        wall_ns: 0,
    }
}

use crate::bodies::{run_end as end, snapshot};

fn batch(parts: u32, probability: f64, records: Vec<u8>) -> Body {
    Body::CollisionBatch(CollisionBatch {
        dimension: 2,
        interval: 0,
        time0: 0.0,
        probability,
        collisions: 1,
        part: 0,
        parts,
        records: ByteBuf::from(records),
    })
}

/// Every malformed message of one round, with its key: on the real run keys, on
/// others, and on keys that are not keys.
fn malformed(round: u32, real_start: Option<&[u8]>) -> Vec<(String, Vec<u8>)> {
    let e = |hd: Header, b: Body| encode(&hd, &b).expect("encode");
    let real = "gran/data/hmd/md/0";
    let mut out = vec![];
    let mut put = |key: &str, bytes: Vec<u8>| out.push((key.to_string(), bytes));
    let cells = Body::Cells(Cells {
        index: 0,
        time: 0.0,
        collisions: 0,
        elastic: 0,
        velocity_scale: 1.0,
        particles: 4000,
        grid: u32::MAX,
        sums: ByteBuf::new(),
    });
    put(
        "gran/data/evil/md/0/cells",
        e(h(Kind::Cells, 1), cells.clone()),
    );
    put(&format!("{real}/cells"), e(h(Kind::Cells, 2), cells));
    let mut short = e(h(Kind::Snapshot, 3), snapshot(1, 4000, vec![0; 64]));
    short.truncate(short.len() - 3);
    put(&format!("{real}/snapshot"), short);
    put(
        &format!("{real}/snapshot"),
        e(h(Kind::Snapshot, 4), snapshot(1, u32::MAX, vec![])),
    );
    let nan = f64::NAN.to_le_bytes().repeat(4);
    put(
        &format!("{real}/snapshot"),
        e(h(Kind::Snapshot, 5), snapshot(2, 1, nan)),
    );
    put(
        &format!("{real}/collisions"),
        e(h(Kind::CollisionBatch, 6), batch(0, 1.0, vec![])),
    );
    put(
        &format!("{real}/collisions"),
        e(h(Kind::CollisionBatch, 7), batch(1, f64::NAN, vec![])),
    );
    let inf = [0u8; 8]
        .into_iter()
        .chain(f32::INFINITY.to_le_bytes().repeat(8))
        .collect();
    put(
        &format!("{real}/collisions"),
        e(h(Kind::CollisionBatch, 8), batch(1, 1.0, inf)),
    );
    let status = Status {
        collisions: 0,
        rate: f64::INFINITY,
        elapsed: 0.0,
    };
    put(
        &format!("{real}/status"),
        e(h(Kind::Status, 9), Body::Status(status)),
    );
    put(&format!("{real}/run_end"), e(h(Kind::RunEnd, 10), end(200)));
    put(
        &format!("{real}/run_end"),
        e(h(Kind::RunEnd, 1 << 40), end(0)),
    );
    put(&format!("{real}/snapshot"), e(h(Kind::RunEnd, 11), end(0)));
    let mut kind99 = e(h(Kind::RunEnd, 12), end(0));
    kind99[6..8].copy_from_slice(&99u16.to_le_bytes());
    put(&format!("{real}/run_end"), kind99);
    put("gran/data/../md/0/run_end", e(h(Kind::RunEnd, 13), end(0)));
    put(
        "gran/data/./md/0/snapshot",
        e(h(Kind::Snapshot, 14), snapshot(0, 1, vec![0; 32])),
    );
    put(&format!("{real}/snapshot"), b"GRAN\x01\x00garbage".to_vec());
    if round == 0 {
        put(&format!("{real}/snapshot"), vec![0xAB; 9 << 20]);
    }
    // A hostile copy of a real run start (its own producer) on another run key, then
    // indices its run start forbids; and a run start whose window rounds to 0 snapshots.
    if let Some(start) = real_start {
        let (_, b) = gran_node::protocol::decode(start).expect("real start");
        if let Body::RunStart(mut st) = b {
            st.scene = "evil2".into();
            put(
                "gran/data/evil2/md/0/run_start",
                e(h(Kind::RunStart, 0), Body::RunStart(st.clone())),
            );
            let big = snapshot(i64::MAX, st.particles, vec![0; 32]);
            put(
                "gran/data/evil2/md/0/snapshot",
                e(h(Kind::Snapshot, 1), big),
            );
            st.scene = "evil3".into();
            st.collision_window = 0.3;
            put(
                "gran/data/evil3/md/0/run_start",
                e(h(Kind::RunStart, 0), Body::RunStart(st)),
            );
        }
    }
    out
}

/// What the hostile client saw of the real runs (to duplicate), and when to stop.
#[derive(Default)]
struct Seen {
    real: Vec<(String, Vec<u8>)>,
    start: Option<Vec<u8>>,
}

/// Publishes malformed messages and duplicates of real ones until `stop` (at most 200
/// rounds of 50 ms); returns how many messages it put.
fn hostile(ep: &str, stop: Arc<AtomicBool>) -> std::thread::JoinHandle<u64> {
    let session = client(ep);
    let seen = Arc::new(Mutex::new(Seen::default()));
    let sn = seen.clone();
    let sub = session
        .declare_subscriber("gran/data/**")
        .callback(move |smp| {
            let key = smp.key_expr().as_str().to_string();
            let bytes = smp.payload().to_bytes().into_owned();
            let Ok(head) = gran_node::protocol::decode_header(&bytes) else {
                return;
            };
            let real = key.starts_with("gran/data/hmd/") || key.starts_with("gran/data/hdsmc/");
            if !real || head.producer == HOSTILE || bytes.len() > 1 << 20 {
                return;
            }
            let mut s = sn.lock().expect("seen");
            if key == "gran/data/hmd/md/0/run_start" {
                s.start.get_or_insert(bytes.clone());
            }
            s.real.push((key, bytes));
        })
        .wait()
        .expect("subscribe");
    std::thread::spawn(move || {
        let _sub = sub;
        let mut sent = 0u64;
        for round in 0..200 {
            if stop.load(Ordering::SeqCst) {
                break;
            }
            let (dups, start) = {
                let mut s = seen.lock().expect("seen");
                (std::mem::take(&mut s.real), s.start.clone())
            };
            for (key, bytes) in malformed(round, start.as_deref()).into_iter().chain(dups) {
                session.put(&key, bytes).wait().expect("hostile put");
                sent += 1;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        session.close().wait().ok();
        sent
    })
}

/// Peak resident size (VmHWM, kB) of a process, while it lives.
fn peak_kb(pid: u32) -> Option<u64> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = text.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

struct Outcome {
    summaries: Vec<String>,
    rec_err: String,
    an_err: String,
    codes: (Option<i32>, Option<i32>),
    peak_mb: (f64, f64),
    sent: u64,
}

/// Router, recorder, live analyzer, the two engines, and the hostile client or not.
fn pipeline(dir: &Path, with_hostile: bool) -> Outcome {
    let (_router, ep) = router();
    let file = dir.join("rec.mcap");
    let out = dir.join("analysis");
    let rec = recorder(&ep, s(&file), &["--runs", "2"]);
    let an = spawn(&["analyze", "--connect", &ep, "--runs", "2", "--out", s(&out)]);
    std::thread::sleep(Duration::from_millis(1500));
    let stop = Arc::new(AtomicBool::new(false));
    let evil = with_hostile.then(|| hostile(&ep, stop.clone()));
    let [md, dsmc] = scenes(dir);
    let engines: Vec<_> = [("md", md), ("dsmc", dsmc)]
        .iter()
        .map(|(e, sc)| {
            spawn(&[
                e,
                "--connect",
                &ep,
                "--scene",
                s(sc),
                "--wait-for",
                "record,analyze",
            ])
        })
        .collect();
    let (pr, pa) = (rec.0.id(), an.0.id());
    let mut peak = (0u64, 0u64);
    let end = Instant::now() + Duration::from_secs(120);
    loop {
        let (a, b) = (peak_kb(pr), peak_kb(pa));
        peak = (peak.0.max(a.unwrap_or(0)), peak.1.max(b.unwrap_or(0)));
        if (a.is_none() && b.is_none()) || Instant::now() > end {
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    for e in engines {
        let o = finish(e, Duration::from_secs(60));
        assert!(
            o.status.success(),
            "engine: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    stop.store(true, Ordering::SeqCst);
    let sent = evil.map_or(0, |t| t.join().expect("hostile thread"));
    let (r, a) = (
        finish(rec, Duration::from_secs(30)),
        finish(an, Duration::from_secs(30)),
    );
    let summaries = ["hmd/md", "hdsmc/dsmc"]
        .iter()
        .map(|g| std::fs::read_to_string(out.join(g).join("summary.json")).expect("summary"))
        .collect();
    Outcome {
        summaries,
        rec_err: String::from_utf8_lossy(&r.stderr).into_owned(),
        an_err: String::from_utf8_lossy(&a.stderr).into_owned(),
        codes: (r.status.code(), a.status.code()),
        peak_mb: (peak.0 as f64 / 1024.0, peak.1 as f64 / 1024.0),
        sent,
    }
}

#[test]
fn a_hostile_publisher_changes_no_number_and_stops_no_listener() {
    let (d1, d2) = (
        tempfile::tempdir().expect("tmp"),
        tempfile::tempdir().expect("tmp"),
    );
    let clean = pipeline(d1.path(), false);
    assert_eq!(
        clean.codes,
        (Some(0), Some(0)),
        "{}\n{}",
        clean.rec_err,
        clean.an_err
    );
    let bad = pipeline(d2.path(), true);
    eprintln!(
        "hostile: {} messages put; peak resident: recorder {:.0} MB, analyzer {:.0} MB \
         (clean run: {:.0} MB, {:.0} MB)\nrecorder: {}\nanalyzer: {}",
        bad.sent,
        bad.peak_mb.0,
        bad.peak_mb.1,
        clean.peak_mb.0,
        clean.peak_mb.1,
        bad.rec_err
            .lines()
            .filter(|l| l.contains("rejected ("))
            .collect::<Vec<_>>()
            .join(" "),
        bad.an_err
            .lines()
            .filter(|l| l.contains("rejected (") || l.contains("dropped"))
            .collect::<Vec<_>>()
            .join(" | "),
    );
    assert!(
        bad.sent > 100,
        "the hostile client put only {} messages",
        bad.sent
    );
    // Both listeners ran to the end and said the bus was not clean (exit 1, no panic).
    assert_eq!(
        bad.codes,
        (Some(1), Some(1)),
        "{}\n{}",
        bad.rec_err,
        bad.an_err
    );
    for err in [&bad.rec_err, &bad.an_err] {
        assert!(!err.contains("panicked"), "{err}");
        for kind in [
            "cells",
            "snapshot",
            "collisions",
            "run_end",
            "unknown kind",
            "bad key",
        ] {
            assert!(
                err.contains(&format!("rejected a {kind} on")),
                "{kind} not named: {err}"
            );
        }
        assert!(err.contains("messages rejected ("), "{err}");
    }
    assert!(bad.an_err.contains("duplicates dropped"), "{}", bad.an_err);
    assert_eq!(
        bad.summaries, clean.summaries,
        "a hostile client changed the numbers"
    );
    assert!(
        bad.peak_mb.0 < 300.0 && bad.peak_mb.1 < 300.0,
        "{:?}",
        bad.peak_mb
    );
    // The recording holds every message (nothing is lost): hostile ones included.
    let info = bin()
        .args(["info", s(&d2.path().join("rec.mcap"))])
        .output()
        .expect("info");
    let text = String::from_utf8_lossy(&info.stdout);
    assert!(
        text.contains("run hmd/md/0") && text.contains("run hdsmc/dsmc/0"),
        "{text}"
    );
}
