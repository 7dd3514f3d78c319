//! Load: four MD runs and one DSMC run publishing at once to one recorder and one live
//! analyzer. Every message is accounted for, and the listeners' memory stays bounded.
//!
//! The bound: a listener holds at most its 32-message receive queue (messages of at
//! most 8 MiB: 256 MiB in the worst case, here ~0.5 MB each) plus its own state; the
//! recorder's state is one open MCAP chunk (1 MiB) and per-run audits, the analyzer's
//! per-run rows. So the peak resident size must stay below 300 MB however long the
//! runs are; it is measured from /proc while they run.

use crate::procs::{
    audit, finish, kill, read_all, recorder, router, scene_file, spawn, summary_of,
};
use std::time::{Duration, Instant};

/// Peak resident set (VmHWM, bytes) of a running process.
fn peak_rss(pid: u32) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

#[test]
fn five_engines_at_once_lose_nothing_and_the_listeners_stay_bounded() {
    let (_router, ep) = router();
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("load.mcap");
    let out = dir.path().join("analysis");
    let rec = recorder(&ep, file.to_str().expect("utf-8"), &["--runs", "5"]);
    let an = spawn(&[
        "analyze",
        "--connect",
        &ep,
        "--runs",
        "5",
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    let (rec_pid, an_pid) = (rec.0.id(), an.0.id());
    let mut engines = Vec::new();
    for k in 0..4 {
        let s = scene_file(dir.path(), &format!("load{k}"), 40.0, 1.0);
        let s = s.to_str().expect("utf-8").to_string();
        engines.push(spawn(&[
            "md",
            "--connect",
            &ep,
            "--scene",
            &s,
            "--wait-for",
            "record,analyze",
        ]));
    }
    engines.push(spawn(&[
        "dsmc",
        "--connect",
        &ep,
        "--scene",
        "nodes/small-dsmc-hcs.toml",
        "--run",
        "0",
        "--wait-for",
        "record,analyze",
        "--threads",
        "1",
    ]));
    // Sample the listeners' peak memory while the engines run (bounded loop).
    let (mut rec_peak, mut an_peak) = (0u64, 0u64);
    let end = Instant::now() + Duration::from_secs(240);
    let mut left: Vec<_> = engines.into_iter().map(Some).collect();
    let mut failed = Vec::new();
    while left.iter().any(Option::is_some) && Instant::now() < end {
        rec_peak = rec_peak.max(peak_rss(rec_pid).unwrap_or(0));
        an_peak = an_peak.max(peak_rss(an_pid).unwrap_or(0));
        for slot in left.iter_mut() {
            if let Some(p) = slot
                && p.0.try_wait().expect("wait").is_some()
            {
                let o = finish(slot.take().expect("engine"), Duration::from_secs(1));
                if !o.status.success() {
                    failed.push(String::from_utf8_lossy(&o.stderr).into_owned());
                }
            }
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    assert!(
        left.iter().all(Option::is_none),
        "engines did not finish within 240 s"
    );
    if !failed.is_empty() {
        let (r, a) = (kill(rec), kill(an));
        panic!(
            "engines failed: {failed:?}\nrecorder: {}\nanalyzer: {}",
            String::from_utf8_lossy(&r.stderr),
            String::from_utf8_lossy(&a.stderr)
        );
    }
    let r = finish(rec, Duration::from_secs(30));
    let a = finish(an, Duration::from_secs(30));
    let (rerr, aerr) = (
        String::from_utf8_lossy(&r.stderr),
        String::from_utf8_lossy(&a.stderr),
    );
    assert!(r.status.success(), "{rerr}");
    assert!(a.status.success(), "{aerr}");
    eprintln!(
        "peak resident: recorder {} MB, analyzer {} MB",
        rec_peak >> 20,
        an_peak >> 20
    );
    assert!(rec_peak > 0 && an_peak > 0, "measured");
    assert!(rec_peak < 300 << 20, "recorder peak {} MB", rec_peak >> 20);
    assert!(an_peak < 300 << 20, "analyzer peak {} MB", an_peak >> 20);
    // Every message of every run, in the recording and in the analysis.
    let msgs = read_all(&file);
    let mut runs = std::collections::BTreeMap::<String, Vec<_>>::new();
    for m in msgs {
        if let Some((rk, _)) = gran_node::protocol::keys::RunKey::parse_data(&m.key) {
            runs.entry(format!("{}/{}", rk.scene, rk.engine))
                .or_default()
                .push(m);
        }
    }
    assert_eq!(runs.len(), 5, "{:?}", runs.keys().collect::<Vec<_>>());
    for (name, m) in &runs {
        audit(m).verdict().unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(summary_of(&out, name)["complete"], true, "{name}");
    }
}
