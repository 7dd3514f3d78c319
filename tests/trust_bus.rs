//! Trust, with real processes: the reproductions of the trust issue on a real router,
//! recorder, analyzer and `gran-node run`, each failing as it should.

use crate::procs::{bin, client, finish, router, spawn};
use std::path::Path;
use std::time::{Duration, Instant};
use zenoh::Wait;

/// A one-run MD scene like nodes/demo.toml (N = 1000, tau 20: under a second).
fn demo_scene(dir: &Path, name: &str, runs: u32) -> std::path::PathBuf {
    let p = dir.join(format!("{name}.toml"));
    let text = format!(
        "[scene]\nname = \"{name}\"\nengine = \"md\"\ndensity = 0.0125\nbox_mfp = 10.0\n\
         restitution = 0.9\nwarmup_tau = 2.0\ntau_max = 20.0\nsnapshot_every = 1.0\n\
         collision_window = 5.0\nruns = {runs}\nseed = 7\n"
    );
    std::fs::write(&p, text).expect("scene file");
    p
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8")
}

/// Processes whose environment holds `GRAN_TEST_MARKER=marker`: a `run` started with
/// it, and every child it started (they inherit it).
fn processes_marked(marker: &str) -> Vec<String> {
    let want = format!("GRAN_TEST_MARKER={marker}");
    let mut found = Vec::new();
    for e in std::fs::read_dir("/proc").expect("/proc").flatten() {
        let Ok(env) = std::fs::read(e.path().join("environ")) else {
            continue;
        };
        if env.split(|b| *b == 0).any(|v| v == want.as_bytes()) {
            let cmd = std::fs::read(e.path().join("cmdline")).unwrap_or_default();
            let cmd = String::from_utf8_lossy(&cmd).replace('\0', " ");
            found.push(format!("{}: {cmd}", e.file_name().to_string_lossy()));
        }
    }
    found
}

#[test]
fn recover_refuses_to_overwrite_its_input() {
    let dir = tempfile::tempdir().expect("tempdir");
    let f = dir.path().join("only-copy.mcap");
    std::fs::copy(crate::util::repo("recordings/demo.mcap"), &f).expect("copy");
    let before = std::fs::read(&f).expect("read");
    // The same file by another path (a hard link) is the same file too.
    let link = dir.path().join("link.mcap");
    std::fs::hard_link(&f, &link).expect("link");
    for out in [&f, &link] {
        let o = bin()
            .args(["recover", s(&f), "-o", s(out)])
            .output()
            .expect("recover");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains("is the input"), "{err}");
    }
    assert_eq!(
        std::fs::read(&f).expect("read"),
        before,
        "the recording was touched"
    );
}

fn stray_end() -> Vec<u8> {
    use gran_node::protocol::{Header, Kind, encode};
    let h = Header {
        version: 1,
        kind: Kind::RunEnd,
        run: 0,
        producer: 99,
        seq: 1 << 40,
        tau: 0.0,
        wall_ns: 0,
    };
    encode(&h, &crate::bodies::run_end(0)).expect("encode")
}

/// `gran-node md --scene SCENE --wait-for analyze`, which must succeed.
fn engine_ok(ep: &str, scene: &Path) {
    let o = bin()
        .args([
            "md",
            "--connect",
            ep,
            "--scene",
            s(scene),
            "--wait-for",
            "analyze",
        ])
        .output()
        .expect("md");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_stray_run_end_and_a_second_copy_do_not_end_or_double_the_live_analysis() {
    let (_router, ep) = router();
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = demo_scene(dir.path(), "twice", 1);
    // (a) A put on `gran/data/../../0/run_end` (a path out of --out) and a stray run end
    // of seq 2^40 on the real run key: with `--runs 1` the analysis must not end on
    // them (the engine waits for the analyzer: it would find none), and must write
    // nothing outside --out.
    let out = dir.path().join("a").join("analysis");
    let an = spawn(&["analyze", "--connect", &ep, "--runs", "1", "--out", s(&out)]);
    std::thread::sleep(Duration::from_millis(1500));
    let evil = client(&ep);
    for key in ["gran/data/../../0/run_end", "gran/data/twice/md/0/run_end"] {
        evil.put(key, stray_end()).wait().expect("put");
    }
    std::thread::sleep(Duration::from_millis(500));
    engine_ok(&ep, &scene);
    let o = finish(an, Duration::from_secs(60));
    let err = String::from_utf8_lossy(&o.stderr);
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .expect("dir")
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(names.len(), 2, "written outside --out: {names:?}");
    assert!(!dir.path().join("summary.json").exists());
    assert!(
        err.contains("rejected a bad key on gran/data/../../0/run_end"),
        "{err}"
    );
    assert!(err.contains("no run start seen"), "{err}");
    assert_eq!(
        o.status.code(),
        Some(1),
        "stray messages are not a clean bus: {err}"
    );
    // (b) The same replica published twice into one live analyzer: two copies, the
    // second named, the numbers those of the run alone (today's bug doubled them).
    let out2 = dir.path().join("b");
    let an = spawn(&[
        "analyze",
        "--connect",
        &ep,
        "--idle",
        "5",
        "--out",
        s(&out2),
    ]);
    std::thread::sleep(Duration::from_millis(1500));
    engine_ok(&ep, &scene);
    engine_ok(&ep, &scene);
    let o = finish(an, Duration::from_secs(60));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("a second producer"), "{err}");
    assert!(err.contains("another copy (producer"), "{err}");
    assert_eq!(
        o.status.code(),
        Some(0),
        "two whole copies are a clean bus: {err}"
    );
    let a = std::fs::read_to_string(out.join("twice/md/summary.json")).expect("summary (a)");
    let b = std::fs::read_to_string(out2.join("twice/md/summary.json")).expect("summary (b)");
    assert_eq!(a, b, "the second copy changed the numbers");
}

#[test]
fn run_exits_3_for_a_collapse_and_1_for_a_failed_start_and_leaves_no_child() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("collapse");
    let o = bin()
        .args(["run", "nodes/collapse.toml", "--out", s(&out)])
        .output()
        .expect("run");
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(3),
        "{text}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(text.contains("1 collapsed, 0 failed"), "{text}");
    // One run of three cannot start (its log file cannot be created): that run fails,
    // the others complete, the suite exits 1 and names it, and no child is left.
    let out = dir.path().join("suite");
    let scene = demo_scene(dir.path(), "three", 3);
    std::fs::create_dir_all(out.join("logs/three-md-1.log")).expect("a folder in its way");
    let started = Instant::now();
    let marker = s(dir.path()).to_string();
    let o = bin()
        .args(["run", s(&scene), "--jobs", "1", "--out", s(&out)])
        .env("GRAN_TEST_MARKER", &marker)
        .output()
        .expect("run");
    let (text, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert_eq!(o.status.code(), Some(1), "{text}{err}");
    assert!(
        err.contains("run three/md/1 failed: could not start"),
        "{err}"
    );
    let last = text.lines().last().unwrap_or("");
    assert!(
        last.contains("2 completed, 0 collapsed, 1 failed"),
        "{text}"
    );
    assert!(
        last.contains("(run three/md/1 failed: could not start"),
        "{last}"
    );
    assert!(
        started.elapsed() < Duration::from_secs(120),
        "it waited out the listeners"
    );
    let v = crate::procs::summary_of(&out.join("analysis"), "three/md");
    assert_eq!(
        (v["runs"].as_u64(), v["complete"].as_bool()),
        (Some(2), Some(true)),
        "{v}"
    );
    let html = std::fs::read_to_string(out.join("index.html")).expect("index.html");
    assert!(
        html.contains("run three/md/1 failed: could not start"),
        "{html}"
    );
    let left = processes_marked(&marker);
    assert!(left.is_empty(), "children outlived run: {left:?}");
}

#[test]
fn a_recorder_of_one_scene_declares_no_other_scene_lost() {
    let (_router, ep) = router();
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("a.mcap");
    let rec = crate::procs::recorder(&ep, s(&file), &["--key", "gran/data/a/**", "--idle", "7"]);
    std::thread::sleep(Duration::from_millis(1500));
    // One message under its key starts its idle clock.
    client(&ep)
        .put("gran/data/a/md/0/status", vec![0u8; 4])
        .wait()
        .expect("put");
    // A run of another scene starts and ends (its liveliness token with it).
    let scene = demo_scene(dir.path(), "b", 1);
    let o = bin()
        .args(["md", "--connect", &ep, "--scene", s(&scene)])
        .output()
        .expect("md");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = finish(rec, Duration::from_secs(30));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        !err.contains("b/md/0"),
        "declared a run it never subscribed to: {err}"
    );
    assert!(
        err.contains("rejected a short message on gran/data/a/md/0/status"),
        "{err}"
    );
}
