//! Faults seen from the listening nodes: an engine killed mid-run is reported as
//! incomplete (last tau, what arrived) by the recorder, the live analyzer and `info`,
//! while the other runs are served to their end and nobody hangs; an analyzer that
//! joins late fetches the run's metadata and names the snapshots it lacks; a recorder
//! whose disk fills up stops with one clear line, the engine stops cleanly, and what
//! was written is recovered.

use crate::procs::{bin, finish, live_analyzer, recorder, router, scene_file, spawn, summary_of};
use std::time::Duration;

#[test]
fn an_engine_killed_mid_run_is_reported_incomplete_and_the_others_go_on() {
    let (_router, ep) = router();
    let dir = tempfile::tempdir().expect("tempdir");
    let killed = scene_file(dir.path(), "killed", 200.0, 1.0);
    let short = scene_file(dir.path(), "short", 8.0, 1.0);
    let file = dir.path().join("two.mcap");
    let out = dir.path().join("analysis");
    let rec = recorder(&ep, file.to_str().expect("utf-8"), &["--runs", "2"]);
    let an = live_analyzer(&ep, &out);
    let args = |s: &std::path::Path| {
        vec![
            "md".to_string(),
            "--connect".into(),
            ep.clone(),
            "--scene".into(),
            s.to_str().expect("utf-8").into(),
            "--wait-for".into(),
            "record,analyze".into(),
        ]
    };
    let a = args(&killed);
    let mut victim = spawn(&a.iter().map(String::as_str).collect::<Vec<_>>());
    // Let it publish a few snapshots (N = 16000: about 0.1 s per tau), then SIGKILL it.
    std::thread::sleep(Duration::from_secs(4));
    victim.0.kill().expect("kill the engine");
    let b = args(&short);
    let other = spawn(&b.iter().map(String::as_str).collect::<Vec<_>>());
    let o = finish(other, Duration::from_secs(60));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Both listeners end by themselves: one run complete, one lost.
    let r = finish(rec, Duration::from_secs(30));
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(err.contains("run killed/md/0: its engine is gone"), "{err}");
    assert!(err.contains("incomplete at tau"), "{err}");
    assert!(String::from_utf8_lossy(&r.stdout).contains("run short/md/0: complete"));
    let a = finish(an, Duration::from_secs(30));
    let aerr = String::from_utf8_lossy(&a.stderr);
    // The analyzer wrote both analyses, and fails for the incomplete one.
    assert_eq!(a.status.code(), Some(1), "{aerr}");
    assert!(
        aerr.contains("run killed/md/0: its engine is gone"),
        "{aerr}"
    );
    assert!(
        aerr.contains("run killed/md/0: ") && aerr.contains("complete = false"),
        "{aerr}"
    );
    assert!(!aerr.contains("run short/md/0: "), "{aerr}");
    let lost = summary_of(&out, "killed/md");
    assert_eq!(lost["complete"], false, "{lost}");
    let why = lost["missing"][0].as_str().expect("missing");
    assert!(why.contains("engine gone at tau"), "{why}");
    assert_eq!(summary_of(&out, "short/md")["complete"], true);
    // The recording says the same.
    let info = bin()
        .args(["info", file.to_str().expect("utf-8")])
        .output()
        .expect("info");
    let text = String::from_utf8_lossy(&info.stdout);
    assert!(
        text.contains("run short/md/0") && text.contains("complete"),
        "{text}"
    );
    let line = text
        .lines()
        .find(|l| l.starts_with("run killed/md/0"))
        .expect("killed run");
    assert!(line.contains("incomplete: no run end"), "{line}");
}

#[test]
fn an_analyzer_started_late_fetches_the_metadata_and_names_what_it_lacks() {
    let (_router, ep) = router();
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = scene_file(dir.path(), "late", 200.0, 1.0);
    let file = dir.path().join("late.mcap");
    let out = dir.path().join("analysis");
    let rec = recorder(&ep, file.to_str().expect("utf-8"), &["--runs", "1"]);
    let md = crate::procs::engine(&ep, scene.to_str().expect("utf-8"), "record");
    // The run takes several seconds (N = 16000, tau 201); join it after its start.
    std::thread::sleep(Duration::from_millis(2500));
    let an = spawn(&[
        "analyze",
        "--connect",
        &ep,
        "--runs",
        "1",
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    let o = finish(md, Duration::from_secs(90));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = finish(rec, Duration::from_secs(30));
    assert!(
        r.status.success(),
        "the recorder saw it all: {}",
        String::from_utf8_lossy(&r.stderr)
    );
    let a = finish(an, Duration::from_secs(30));
    let err = String::from_utf8_lossy(&a.stderr);
    // What it lacks makes its analysis incomplete: it says so and fails.
    assert_eq!(a.status.code(), Some(1), "{err}");
    assert!(err.contains("complete = false"), "{err}");
    assert!(
        err.contains("joined after its start; metadata from gran/meta/late/md/0"),
        "{err}"
    );
    let s = summary_of(&out, "late/md");
    // The metadata arrived (the run is measured) ...
    assert_eq!(s["particles"], 16000, "{s}");
    // ... and what was missed is named: from the warm-up's first snapshot (tau -1).
    assert_eq!(s["complete"], false, "{s}");
    let why = s["missing"][0].as_str().expect("missing");
    assert!(why.contains("lacks the snapshots at tau -1.."), "{why}");
}

/// A 3 MB tmpfs mounted at `dir` (root, as in CI), unmounted on drop.
struct SmallDisk(std::path::PathBuf);

impl SmallDisk {
    fn new(dir: std::path::PathBuf) -> Self {
        std::fs::create_dir_all(&dir).expect("mount point");
        let st = std::process::Command::new("mount")
            .args(["-t", "tmpfs", "-o", "size=3m", "tmpfs"])
            .arg(&dir)
            .status()
            .expect("mount (needs root, as in CI)");
        assert!(st.success(), "mount a 3 MB tmpfs at {}", dir.display());
        SmallDisk(dir)
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_stops_the_recorder_clearly_and_what_was_written_is_recovered() {
    let dir = tempfile::tempdir().expect("tempdir");
    let disk = SmallDisk::new(dir.path().join("small"));
    let (_router, ep) = router();
    let scene = scene_file(dir.path(), "full", 200.0, 1.0);
    let file = disk.0.join("full.mcap");
    let rec = recorder(&ep, file.to_str().expect("utf-8"), &["--runs", "1"]);
    let md = crate::procs::engine(&ep, scene.to_str().expect("utf-8"), "record");
    // Each snapshot of 16000 disks is 512 KB before compression: the disk fills
    // within a few tau.
    let r = finish(rec, Duration::from_secs(60));
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    let line = err
        .lines()
        .find(|l| l.starts_with("gran-node:"))
        .expect("error line");
    assert!(
        line.contains(file.to_str().expect("utf-8")) && line.contains("No space left"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    // The engine waited for the recorder: it stops with its own clear error.
    let o = finish(md, Duration::from_secs(60));
    let eerr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{eerr}");
    assert!(eerr.contains("record node went away mid-run"), "{eerr}");
    assert!(
        eerr.contains("publishing paused") && eerr.contains("did not come back within 3 s"),
        "{eerr}"
    );
    assert!(!eerr.contains("panicked"), "{eerr}");
    // What was written stays readable.
    let saved = dir.path().join("saved.mcap");
    let rc = bin()
        .args([
            "recover",
            file.to_str().expect("utf-8"),
            "-o",
            saved.to_str().expect("utf-8"),
        ])
        .output()
        .expect("recover");
    assert!(
        rc.status.success(),
        "{}",
        String::from_utf8_lossy(&rc.stderr)
    );
    let msgs = crate::procs::read_all(&saved);
    assert!(
        msgs.iter()
            .any(|m| m.key == "gran/data/full/md/0/run_start"),
        "{} messages",
        msgs.len()
    );
    assert!(
        msgs.iter().any(|m| m.key.ends_with("/snapshot")),
        "a snapshot was kept"
    );
}

#[test]
fn an_unwritable_output_path_is_one_line_naming_it() {
    let o = bin()
        .args([
            "record",
            "-o",
            "/nonexistent-dir/x.mcap",
            "--connect",
            "tcp/127.0.0.1:9",
        ])
        .output()
        .expect("record");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("/nonexistent-dir/x.mcap"), "{err}");
}
