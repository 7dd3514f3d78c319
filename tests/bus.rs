//! The bus with real processes on loopback: router, engine, recorder, replay, recovery.
//! Each test runs its own router on its own free port, so tests run in parallel.

use crate::util::repo;
use gran_node::engine::md::Md;
use gran_node::engine::{Control, Observer, Snapshot};
use gran_node::protocol::keys::RunKey;
use gran_node::protocol::stream::Audit;
use gran_node::protocol::{self, Body, blob};
use gran_node::record;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// A child process killed when dropped.
struct Proc(Child);

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_gran-node"));
    c.current_dir(repo(""));
    c
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .expect("bind")
        .local_addr()
        .expect("addr")
        .port()
}

/// A router on a fresh loopback port; returns it and its endpoint.
fn router() -> (Proc, String) {
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let child = bin()
        .args(["router", "--listen", &ep])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("router");
    std::thread::sleep(Duration::from_millis(500));
    (Proc(child), ep)
}

fn spawn(args: &[&str]) -> Proc {
    Proc(
        bin()
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn"),
    )
}

/// Waits for a child to exit (at most `limit`), then returns its output.
fn finish(mut p: Proc, limit: Duration) -> Output {
    let end = Instant::now() + limit;
    while p.0.try_wait().expect("wait").is_none() {
        assert!(
            Instant::now() < end,
            "process did not exit within {limit:?}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let child = std::mem::replace(&mut p.0, bin().arg("--version").spawn().expect("dummy"));
    child.wait_with_output().expect("output")
}

fn read_all(path: &std::path::Path) -> Vec<record::Recorded> {
    let f = std::fs::File::open(path).expect("recording");
    record::read(std::io::BufReader::new(f))
        .collect::<Result<_, _>>()
        .expect("readable")
}

fn audit(msgs: &[record::Recorded]) -> Audit {
    let mut a = Audit::default();
    for m in msgs {
        if RunKey::parse_data(&m.key).is_some() {
            let (h, b) = protocol::decode(&m.data).expect("decodes");
            a.add(&h, &b, &m.data);
        }
    }
    a
}

struct Snaps(Vec<Vec<u8>>);

impl Observer for Snaps {
    fn on_snapshot(&mut self, s: &Snapshot<'_>) -> Control {
        self.0.push(blob::encode_snapshot(s.pos, s.vel));
        Control::Continue
    }
}

#[test]
fn a_recording_holds_every_message_and_replays_in_order() {
    let (_router, ep) = router();
    let dir = tempfile::tempdir().expect("tempdir");
    let first = dir.path().join("first.mcap");
    let rec = spawn(&[
        "record",
        "--connect",
        &ep,
        "-o",
        first.to_str().expect("utf-8"),
        "--runs",
        "1",
    ]);
    let md = spawn(&[
        "md",
        "--connect",
        &ep,
        "--scene",
        "nodes/collapse-tc.toml",
        "--wait-for",
        "record",
    ]);
    let md_out = finish(md, Duration::from_secs(60));
    assert!(
        md_out.status.success(),
        "{}",
        String::from_utf8_lossy(&md_out.stderr)
    );
    let rec_out = finish(rec, Duration::from_secs(30));
    assert!(
        rec_out.status.success(),
        "{}",
        String::from_utf8_lossy(&rec_out.stderr)
    );

    let msgs = read_all(&first);
    audit(&msgs)
        .verdict()
        .expect("every message, contiguous, checksum equal");
    // The recorded snapshots are the engine's own, bit for bit (same scene and seed).
    let scene = gran_node::config::load_scenes(repo("nodes/collapse-tc.toml")).expect("scene");
    let mut own = Snaps(vec![]);
    Md::new(scene[0].md_params(0)).expect("md").run(&mut own);
    let recorded: Vec<Vec<u8>> = msgs
        .iter()
        .filter_map(|m| match protocol::decode(&m.data) {
            Ok((_, Body::Snapshot(s))) => Some(s.data.into_vec()),
            _ => None,
        })
        .collect();
    assert_eq!(recorded.len(), own.0.len());
    assert!(
        recorded == own.0,
        "recorded snapshot data differ from the engine's"
    );

    // Replay into a second recorder: the same messages in the same order.
    let second = dir.path().join("second.mcap");
    let rec2 = spawn(&[
        "record",
        "--connect",
        &ep,
        "-o",
        second.to_str().expect("utf-8"),
        "--runs",
        "1",
    ]);
    std::thread::sleep(Duration::from_millis(800));
    let rep = finish(
        spawn(&["replay", "--connect", &ep, first.to_str().expect("utf-8")]),
        Duration::from_secs(30),
    );
    assert!(
        rep.status.success(),
        "{}",
        String::from_utf8_lossy(&rep.stderr)
    );
    assert!(finish(rec2, Duration::from_secs(30)).status.success());
    let again = read_all(&second);
    let pairs = |v: &[record::Recorded]| {
        v.iter()
            .map(|m| (m.key.clone(), m.data.clone()))
            .collect::<Vec<_>>()
    };
    assert!(
        pairs(&again) == pairs(&msgs),
        "replay changed the message sequence"
    );
}

#[test]
fn a_killed_recorder_leaves_a_recoverable_file() {
    let (_router, ep) = router();
    let dir = tempfile::tempdir().expect("tempdir");
    let broken = dir.path().join("broken.mcap");
    let mut rec = spawn(&[
        "record",
        "--connect",
        &ep,
        "-o",
        broken.to_str().expect("utf-8"),
    ]);
    let md = spawn(&[
        "md",
        "--connect",
        &ep,
        "--scene",
        "nodes/small-hcs.toml",
        "--wait-for",
        "record",
    ]);
    std::thread::sleep(Duration::from_secs(4));
    rec.0.kill().expect("SIGKILL the recorder");
    let _ = rec.0.wait();
    drop(md);
    let ok = dir.path().join("ok.mcap");
    let out = bin()
        .args([
            "recover",
            broken.to_str().expect("utf-8"),
            "-o",
            ok.to_str().expect("utf-8"),
        ])
        .output()
        .expect("recover");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let saved = read_all(&ok);
    assert!(!saved.is_empty(), "nothing recovered");
    // Every recovered data message decodes; runs that were cut are reported incomplete.
    for m in &saved {
        if RunKey::parse_data(&m.key).is_some() {
            protocol::decode(&m.data).expect("recovered messages decode");
        }
    }
    let info = bin()
        .args(["info", ok.to_str().expect("utf-8")])
        .output()
        .expect("info");
    assert!(info.status.success());
    let text = String::from_utf8_lossy(&info.stdout);
    assert!(text.contains("run small-hcs/md/0"), "{text}");
    assert!(!text.contains("damaged"), "{text}");
}

#[test]
fn garbage_on_a_data_key_is_counted_and_reported() {
    let (_router, ep) = router();
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("g.mcap");
    let rec = spawn(&[
        "record",
        "--connect",
        &ep,
        "-o",
        out.to_str().expect("utf-8"),
        "--idle",
        "1.5",
    ]);
    std::thread::sleep(Duration::from_millis(800));
    let mut cfg = zenoh::Config::default();
    cfg.insert_json5("mode", "\"client\"").expect("mode");
    cfg.insert_json5("connect/endpoints", &format!("[\"{ep}\"]"))
        .expect("connect");
    cfg.insert_json5("scouting/multicast/enabled", "false")
        .expect("scouting");
    use zenoh::Wait;
    let s = zenoh::open(cfg).wait().expect("open");
    s.put("gran/data/x/md/0/snapshot", vec![1u8, 2, 3, 4, 5])
        .wait()
        .expect("put");
    s.put("gran/data/x/md/0/snapshot", b"GRAN\x09\x00".repeat(10))
        .wait()
        .expect("put");
    let o = finish(rec, Duration::from_secs(20));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success(),
        "garbage must fail the recording's verdict"
    );
    assert!(err.contains("2 messages rejected"), "{err}");
    assert!(err.contains("v9"), "the version mismatch is named: {err}");
}

#[test]
fn bad_recordings_give_one_line_errors() {
    let dir = tempfile::tempdir().expect("tempdir");
    let junk = dir.path().join("junk.mcap");
    std::fs::write(&junk, b"this is not an mcap file").expect("write");
    let o = bin()
        .args(["info", junk.to_str().expect("utf-8")])
        .output()
        .expect("info");
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("junk.mcap") && err.contains("not an MCAP file"),
        "{err}"
    );
    let o = bin()
        .args([
            "md",
            "--scene",
            "nodes/small-elastic.toml",
            "--connect",
            "tcp/127.0.0.1:1",
        ])
        .output()
        .expect("md");
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("tcp/127.0.0.1:1") && err.contains("gran-node router"),
        "{err}"
    );
}

#[test]
fn a_slow_subscriber_slows_the_publisher_instead_of_losing_data() {
    use std::sync::atomic::{AtomicU64, Ordering};
    use std::sync::{Arc, Mutex};
    use zenoh::Wait;
    let (_router, ep) = router();
    let dir = tempfile::tempdir().expect("tempdir");
    // About 85 messages of 0.3 to 0.5 MB: far more than the transport buffers hold.
    let scene = dir.path().join("heavy.toml");
    std::fs::write(
        &scene,
        "[scene]\nname = \"heavy\"\nengine = \"md\"\ndensity = 0.05\nbox_mfp = 80.0\n\
         restitution = 0.9\nwarmup_tau = 1.0\ntau_max = 20.0\nsnapshot_every = 0.5\n\
         collision_window = 5.0\nruns = 1\nseed = 3\n",
    )
    .expect("scene");
    let mut cfg = zenoh::Config::default();
    cfg.insert_json5("mode", "\"client\"").expect("mode");
    cfg.insert_json5("connect/endpoints", &format!("[\"{ep}\"]"))
        .expect("connect");
    cfg.insert_json5("scouting/multicast/enabled", "false")
        .expect("scouting");
    let session = zenoh::open(cfg).wait().expect("open");
    let received = Arc::new(AtomicU64::new(0));
    let audit = Arc::new(Mutex::new(Audit::default()));
    let (r, a) = (received.clone(), audit.clone());
    let _sub = session
        .declare_subscriber("gran/data/heavy/**")
        .callback(move |s| {
            std::thread::sleep(Duration::from_millis(50));
            let bytes = s.payload().to_bytes().into_owned();
            if let Ok((h, b)) = protocol::decode(&bytes) {
                a.lock().expect("audit").add(&h, &b, &bytes);
            }
            r.fetch_add(1, Ordering::SeqCst);
        })
        .wait()
        .expect("subscribe");
    let _token = session
        .liveliness()
        .declare_token("gran/alive/slow/test")
        .wait()
        .expect("token");
    let md = spawn(&[
        "md",
        "--connect",
        &ep,
        "--scene",
        scene.to_str().expect("utf-8"),
        "--wait-for",
        "slow",
    ]);
    assert!(finish(md, Duration::from_secs(120)).status.success());
    let at_publisher_exit = received.load(Ordering::SeqCst);
    let end = Instant::now() + Duration::from_secs(60);
    while audit.lock().expect("audit").verdict().is_err() && Instant::now() < end {
        std::thread::sleep(Duration::from_millis(100));
    }
    audit
        .lock()
        .expect("audit")
        .verdict()
        .expect("every message arrived");
    let total = received.load(Ordering::SeqCst);
    eprintln!("slow subscriber: {at_publisher_exit} of {total} consumed when the publisher exited");
    // Without back-pressure the engine (0.5 s of work) would finish while the subscriber
    // (50 ms a message) had seen about 10; with it, it cannot run ahead by more than
    // what the transport buffers hold.
    assert!(
        at_publisher_exit * 2 >= total,
        "publisher finished when only {at_publisher_exit} of {total} messages were consumed"
    );
}

#[test]
fn the_shipped_zenoh_configs_work() {
    for f in ["router.json5", "router-lan.json5", "client.json5"] {
        let p = repo(&format!("nodes/zenoh/{f}"));
        zenoh::Config::from_file(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    }
    // A router from router.json5 with a test port, and a client of it from client.json5.
    let port = free_port();
    let ep = format!("tcp/127.0.0.1:{port}");
    let r = spawn(&[
        "router",
        "--config",
        "nodes/zenoh/router.json5",
        "--listen",
        &ep,
    ]);
    std::thread::sleep(Duration::from_millis(500));
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("c.mcap");
    let rec = spawn(&[
        "record",
        "--config",
        "nodes/zenoh/client.json5",
        "--connect",
        &ep,
        "-o",
        file.to_str().expect("utf-8"),
        "--idle",
        "0.5",
    ]);
    let md = spawn(&[
        "md",
        "--config",
        "nodes/zenoh/client.json5",
        "--connect",
        &ep,
        "--scene",
        "nodes/demo.toml",
        "--wait-for",
        "record",
    ]);
    assert!(finish(md, Duration::from_secs(60)).status.success());
    assert!(finish(rec, Duration::from_secs(30)).status.success());
    audit(&read_all(&file)).verdict().expect("complete");
    drop(r);
}

/// A client session of the router at `ep`.
fn client(ep: &str) -> zenoh::Session {
    use zenoh::Wait;
    let mut cfg = zenoh::Config::default();
    cfg.insert_json5("mode", "\"client\"").expect("mode");
    cfg.insert_json5("connect/endpoints", &format!("[\"{ep}\"]"))
        .expect("connect");
    cfg.insert_json5("scouting/multicast/enabled", "false")
        .expect("scouting");
    zenoh::open(cfg).wait().expect("open")
}

#[test]
fn a_subscriber_stalled_for_seven_seconds_loses_nothing() {
    use std::sync::{Arc, Mutex};
    use zenoh::Wait;
    // Zenoh's Block gives up after wait_before_close (5 s by default) and then drops
    // silently; the nodes raise it, so a 7 s stall must cost time, not data.
    let (_router, ep) = router();
    let session = client(&ep);
    let audit = Arc::new(Mutex::new(Audit::default()));
    let a = audit.clone();
    let stalled = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let st = stalled.clone();
    let _sub = session
        .declare_subscriber("gran/data/demo/**")
        .callback(move |s| {
            if !st.swap(true, std::sync::atomic::Ordering::SeqCst) {
                std::thread::sleep(Duration::from_secs(7));
            }
            let bytes = s.payload().to_bytes().into_owned();
            if let Ok((h, b)) = protocol::decode(&bytes) {
                a.lock().expect("audit").add(&h, &b, &bytes);
            }
        })
        .wait()
        .expect("subscribe");
    let _token = session
        .liveliness()
        .declare_token("gran/alive/stall/test")
        .wait()
        .expect("token");
    let md = spawn(&[
        "md",
        "--connect",
        &ep,
        "--scene",
        "nodes/demo.toml",
        "--wait-for",
        "stall",
    ]);
    let out = finish(md, Duration::from_secs(60));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let end = Instant::now() + Duration::from_secs(30);
    while audit.lock().expect("audit").verdict().is_err() && Instant::now() < end {
        std::thread::sleep(Duration::from_millis(100));
    }
    audit
        .lock()
        .expect("audit")
        .verdict()
        .expect("nothing lost across a 7 s stall");
}

#[test]
fn an_engine_stops_when_the_recorder_it_waits_for_goes_away() {
    let (_router, ep) = router();
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = dir.path().join("long.toml");
    std::fs::write(
        &scene,
        "[scene]\nname = \"long\"\nengine = \"md\"\ndensity = 0.05\nbox_mfp = 80.0\n\
         restitution = 0.9\nwarmup_tau = 1.0\ntau_max = 200.0\nsnapshot_every = 1.0\n\
         collision_window = 5.0\nruns = 1\nseed = 3\n",
    )
    .expect("scene");
    let file = dir.path().join("gone.mcap");
    let mut rec = spawn(&[
        "record",
        "--connect",
        &ep,
        "-o",
        file.to_str().expect("utf-8"),
    ]);
    let md = spawn(&[
        "md",
        "--connect",
        &ep,
        "--scene",
        scene.to_str().expect("utf-8"),
        "--wait-for",
        "record",
    ]);
    std::thread::sleep(Duration::from_millis(1500));
    rec.0.kill().expect("kill the recorder");
    let out = finish(md, Duration::from_secs(60));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("record node went away mid-run"), "{err}");
}
