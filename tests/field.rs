//! A shared bus and a user's shell cannot break a run: a flood of keys, two scenes of
//! one name, a hang-up, `kill -9` of `run`, squatting producers of a run key. Every
//! part is real: router, recorder, analyzer and engines as child processes on loopback,
//! a pseudo-terminal for the hang-up, MCAP files read back with `info`.

use crate::procs::{bin, client, finish, recorder, router, spawn};
use gran_node::protocol::{Body, CollisionBatch, Header, Kind, encode};
use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};
use zenoh::Wait;

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8")
}

/// `gran-node info FILE`: exit status and stdout.
fn info(file: &Path) -> (bool, String) {
    let o = bin().args(["info", s(file)]).output().expect("info");
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    (
        o.status.success(),
        format!("{text}{}", String::from_utf8_lossy(&o.stderr)),
    )
}

/// The demo scene (N = 1000, tau 20) under another name.
fn demo_as(dir: &Path, name: &str, restitution: f64) -> PathBuf {
    let text = std::fs::read_to_string(crate::util::repo("nodes/demo.toml")).expect("demo");
    let text = text
        .replace("name = \"demo\"", &format!("name = \"{name}\""))
        .replace("restitution = 0.9", &format!("restitution = {restitution}"));
    let p = dir.join(format!("{name}-{restitution}.toml"));
    std::fs::write(&p, text).expect("scene");
    p
}

/// Runs the demo scene as `name` through the router at `ep`, waiting for `roles`; it
/// must end well.
fn run_demo_as(dir: &Path, name: &str, ep: &str, roles: &str) {
    let scene = demo_as(dir, name, 0.9);
    let md = spawn(&[
        "md",
        "--connect",
        ep,
        "--scene",
        s(&scene),
        "--wait-for",
        roles,
    ]);
    let md = finish(md, Duration::from_secs(120));
    assert!(
        md.status.success(),
        "{}",
        String::from_utf8_lossy(&md.stderr)
    );
}

#[test]
fn a_flood_of_keys_stops_no_recorder_and_spoils_no_run() {
    let dir = tempfile::tempdir().expect("tmp");
    let (_router, ep) = router();
    let file = dir.path().join("rec.mcap");
    let rec = recorder(&ep, s(&file), &["--runs", "1"]);
    std::thread::sleep(Duration::from_millis(1500));
    // More distinct keys than an MCAP file holds channels (65 535): foreign keys, and
    // garbage on data keys of as many runs; every put waits for room (nothing dropped).
    let flood = client(&ep);
    let (foreign, data) = (68_000u32, 2_000u32);
    for i in 0..foreign + data {
        let key = match i < foreign {
            true => format!("gran/x/{i}"),
            false => format!("gran/data/f{i}/md/0/snapshot"),
        };
        flood
            .put(&key, b"{}".to_vec())
            .congestion_control(zenoh::qos::CongestionControl::Block)
            .wait()
            .expect("put");
    }
    // Puts return once queued: the run starts when the recorder has had them all (its
    // file, flushed every second, says how many it refused so far).
    let refused = |text: &str| -> u32 {
        text.lines()
            .find_map(|l| {
                l.split(" messages the recorder refused")
                    .next()?
                    .parse()
                    .ok()
            })
            .unwrap_or(0)
    };
    let end = Instant::now() + Duration::from_secs(60);
    while refused(&info(&file).1) < foreign + data && Instant::now() < end {
        std::thread::sleep(Duration::from_millis(500));
    }
    run_demo_as(dir.path(), "flooded", &ep, "record");
    let r = finish(rec, Duration::from_secs(60));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(!err.contains("panicked"), "{err}");
    // Not clean (it refused 70 000 messages: exit 1), each kind named once, not per key.
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(err.contains("rejected a foreign key on gran/x/0"), "{err}");
    assert!(err.lines().count() < 200, "{} lines", err.lines().count());
    let (ok, text) = info(&file);
    assert!(ok, "{text}");
    assert!(text.contains("run flooded/md/0"), "{text}");
    assert!(
        text.lines()
            .any(|l| l.starts_with("run flooded/md/0") && l.ends_with("complete")),
        "{text}"
    );
    // A handful of channels (the run's kinds, its scalars), not one per key; every
    // refused message kept apart with its key.
    let channels: u64 = text
        .lines()
        .find_map(|l| l.split(" payload bytes, ").nth(1))
        .and_then(|c| c.trim_end_matches(" channels").parse().ok())
        .expect("channel count");
    assert!(channels < 20, "{channels} channels");
    assert!(
        text.contains(&format!("{} messages the recorder refused", foreign + data)),
        "{text}"
    );
}

#[test]
fn two_files_with_one_scene_name_are_refused_before_anything_starts() {
    let dir = tempfile::tempdir().expect("tmp");
    let (a, b) = (
        demo_as(dir.path(), "twin", 0.9),
        demo_as(dir.path(), "twin", 0.8),
    );
    let out = dir.path().join("out");
    for cmd in [
        vec!["run", s(&a), s(&b), "--out", s(&out)],
        vec![
            "submit",
            s(&a),
            s(&b),
            "--out",
            s(&out),
            "--listen",
            "tcp/127.0.0.1:7447",
            "--dry-run",
        ],
    ] {
        let o = bin().args(&cmd).output().expect("gran-node");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{cmd:?}: {err}");
        assert!(
            err.contains("\"twin\" is used by both") && err.contains(s(&a)) && err.contains(s(&b)),
            "{err}"
        );
        assert!(!out.exists(), "{cmd:?} started something");
    }
}

/// A child's children (the main thread's: `run` starts them all from there).
fn children_of(pid: u32) -> Vec<u32> {
    std::fs::read_to_string(format!("/proc/{pid}/task/{pid}/children"))
        .unwrap_or_default()
        .split_whitespace()
        .filter_map(|p| p.parse().ok())
        .collect()
}

/// Whether process `pid` still runs (a zombie nobody reaps has ended).
fn alive(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|st| {
        st.rsplit(')')
            .next()
            .is_some_and(|r| !r.trim().starts_with('Z'))
    })
}

/// `gran-node run` of the N = 16000 paper scene, with its stdio as given; once it
/// recorded 3 MB: the process and its four children (router, recorder, analyzer, MD).
fn run_until_recording(out: &Path, stdio: impl Fn() -> Stdio, pre: PreExec) -> (Child, Vec<u32>) {
    let mut cmd = bin();
    cmd.args([
        "run",
        "nodes/paper-md-n0.05.toml",
        "--jobs",
        "1",
        "--out",
        s(out),
    ])
    .stdin(stdio())
    .stdout(stdio())
    .stderr(stdio());
    if let Some(f) = pre {
        use std::os::unix::process::CommandExt;
        // SAFETY: the hook makes only async-signal-safe calls (setsid, ioctl).
        unsafe {
            cmd.pre_exec(f);
        }
    }
    let child = cmd.spawn().expect("run");
    let file = out.join("recording.mcap");
    let end = Instant::now() + Duration::from_secs(90);
    let mut kids = vec![];
    while Instant::now() < end {
        kids = children_of(child.id());
        if kids.len() == 4 && std::fs::metadata(&file).map_or(0, |m| m.len()) > 3_000_000 {
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    assert_eq!(kids.len(), 4, "children of run: {kids:?}");
    (child, kids)
}

type PreExec = Option<fn() -> std::io::Result<()>>;

/// Waits for `child` (at most `limit`); its exit code.
fn exit_of(child: &mut Child, limit: Duration) -> Option<i32> {
    let end = Instant::now() + limit;
    loop {
        if let Some(st) = child.try_wait().expect("wait") {
            return st.code();
        }
        assert!(Instant::now() < end, "did not exit within {limit:?}");
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Every pid in `kids` ends within `limit`.
fn all_gone(kids: &[u32], limit: Duration) {
    let end = Instant::now() + limit;
    while kids.iter().any(|&p| alive(p)) {
        assert!(Instant::now() < end, "children left: {kids:?}");
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// The session leader of a new session whose controlling terminal is its stdin.
fn own_terminal() -> std::io::Result<()> {
    // SAFETY: setsid and ioctl(TIOCSCTTY) on this (forked) process's own descriptors.
    unsafe {
        if libc::setsid() < 0 || libc::ioctl(0, libc::TIOCSCTTY, 0) < 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}

#[test]
fn a_hang_up_stops_run_cleanly_and_keeps_the_recording_whole() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("out");
    let (mut master, mut slave) = (0, 0);
    // SAFETY: openpty writes two descriptors into the given ints.
    let rc = unsafe {
        libc::openpty(
            &mut master,
            &mut slave,
            std::ptr::null_mut(),
            std::ptr::null(),
            std::ptr::null(),
        )
    };
    assert_eq!(rc, 0, "openpty");
    // What `run` writes to its terminal is drained until the hang-up.
    let drain = std::thread::spawn(move || {
        let mut buf = [0u8; 4096];
        let end = Instant::now() + Duration::from_secs(120);
        while Instant::now() < end {
            let mut p = libc::pollfd {
                fd: master,
                events: libc::POLLIN,
                revents: 0,
            };
            // SAFETY: poll and read on the pty master this thread owns.
            let n = unsafe { libc::poll(&mut p, 1, 100) };
            if n > 0 && unsafe { libc::read(master, buf.as_mut_ptr().cast(), buf.len()) } <= 0 {
                break;
            }
            if HANG_UP.load(std::sync::atomic::Ordering::SeqCst) {
                break;
            }
        }
        // The terminal goes away: the kernel sends SIGHUP to the session leader.
        // SAFETY: closing the descriptor this thread owns.
        unsafe { libc::close(master) };
    });
    let tty = move || {
        // SAFETY: dup of the slave descriptor, owned by the Stdio made from it.
        unsafe { <Stdio as std::os::fd::FromRawFd>::from_raw_fd(libc::dup(slave)) }
    };
    let (mut child, kids) = run_until_recording(&out, tty, Some(own_terminal));
    // SAFETY: closing our copy of the slave.
    unsafe { libc::close(slave) };
    HANG_UP.store(true, std::sync::atomic::Ordering::SeqCst);
    drain.join().expect("drain");
    // As a login shell does on a hang-up: SIGHUP to the job's whole process group.
    // SAFETY: killpg on the process group of our own child.
    unsafe { libc::killpg(child.id() as libc::pid_t, libc::SIGHUP) };
    assert_eq!(exit_of(&mut child, Duration::from_secs(90)), Some(130));
    all_gone(&kids, Duration::from_secs(10));
    let (ok, text) = info(&out.join("recording.mcap"));
    assert!(ok, "{text}");
    assert!(text.contains("run paper-md-n0.05/md/0"), "{text}");
    // What run said after the terminal was gone is in its log.
    let log = std::fs::read_to_string(out.join("logs/run.log")).expect("run.log");
    assert!(log.contains("runs in"), "{log}");
}

static HANG_UP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

#[test]
fn kill_9_of_run_leaves_no_child_and_a_whole_recording() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("out");
    let (mut child, kids) = run_until_recording(&out, Stdio::null, None);
    child.kill().expect("SIGKILL");
    child.wait().expect("reaped");
    all_gone(&kids, Duration::from_secs(30));
    let (ok, text) = info(&out.join("recording.mcap"));
    assert!(ok, "{text}");
    assert!(text.contains("run paper-md-n0.05/md/0"), "{text}");
}

#[test]
fn eight_squatting_producers_do_not_keep_a_clean_copy_out() {
    let dir = tempfile::tempdir().expect("tmp");
    let (_router, ep) = router();
    let (file, out) = (dir.path().join("rec.mcap"), dir.path().join("analysis"));
    let rec = recorder(&ep, s(&file), &["--runs", "1"]);
    let an = spawn(&["analyze", "--connect", &ep, "--runs", "1", "--out", s(&out)]);
    std::thread::sleep(Duration::from_millis(1500));
    // Eight producers claim the run key with a message each and no run start.
    let squat = client(&ep);
    for producer in 1..=8u64 {
        let h = Header {
            version: 1,
            kind: Kind::CollisionBatch,
            run: 0,
            producer,
            seq: 1,
            tau: 0.0,
            wall_ns: 0,
        };
        let b = Body::CollisionBatch(CollisionBatch {
            dimension: 2,
            interval: 0,
            time0: 0.0,
            probability: 1.0,
            collisions: 0,
            part: 0,
            parts: 1,
            records: serde_bytes::ByteBuf::new(),
        });
        squat
            .put(
                "gran/data/squat/md/0/collisions",
                encode(&h, &b).expect("encode"),
            )
            .congestion_control(zenoh::qos::CongestionControl::Block)
            .wait()
            .expect("put");
    }
    std::thread::sleep(Duration::from_millis(500));
    run_demo_as(dir.path(), "squat", &ep, "record,analyze");
    for (p, what) in [(rec, "recorder"), (an, "analyzer")] {
        let o = finish(p, Duration::from_secs(30));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{what}: {err}");
        assert!(
            err.contains(
                "evicted the copy of producer 0000000000000001 (it never had a run start)"
            ),
            "{what}: {err}"
        );
    }
    let summary = crate::procs::summary_of(&out, "squat/md");
    assert!(summary["complete"] == true, "{summary}");
}
