//! The bus under faults and bad input, with real processes: killed recorder, garbage
//! messages, damaged files, a slow or stalled subscriber, a vanished recorder.

use crate::procs::{
    bin, client, engine, finish, free_port, read_all, recorder, router, router_with, scene_file,
    wait_complete,
};
use gran_node::protocol;
use gran_node::protocol::keys::RunKey;
use gran_node::protocol::stream::Audit;
use std::time::Duration;

#[test]
fn a_killed_recorder_leaves_a_recoverable_file() {
    let (_router, ep) = router();
    let dir = tempfile::tempdir().expect("tempdir");
    let broken = dir.path().join("broken.mcap");
    let mut rec = recorder(&ep, broken.to_str().expect("utf-8"), &[]);
    let md = engine(&ep, "nodes/small-hcs.toml", "record");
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
    let rec = recorder(&ep, out.to_str().expect("utf-8"), &["--idle", "1.5"]);
    std::thread::sleep(Duration::from_millis(800));
    use zenoh::Wait;
    let s = client(&ep);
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
    // Kernel autotuning lets each loopback socket buffer grow to megabytes, so on every
    // hop (engine -> router -> subscriber) the test pins both socket buffers to 64 KiB:
    // then what may be in flight is bounded and known (see the assertion).
    let ep = format!(
        "tcp/127.0.0.1:{}#so_sndbuf=65536;so_rcvbuf=65536",
        free_port()
    );
    let (_router, ep) = router_with(&ep);
    let dir = tempfile::tempdir().expect("tempdir");
    // About 125 messages of 0.3 to 0.5 MB: far more than the transport buffers hold.
    let scene = scene_file(dir.path(), "heavy", 20.0, 0.5);
    let session = client(&ep);
    let received = Arc::new(AtomicU64::new(0));
    let audit = Arc::new(Mutex::new(Audit::default()));
    // When each message was consumed (and its size), and when the run end was sent (its
    // header's clock).
    let consumed = Arc::new(Mutex::new(Vec::<(u64, usize)>::new()));
    let end_sent = Arc::new(AtomicU64::new(u64::MAX));
    let (r, a, c, e, ack) = (
        received.clone(),
        audit.clone(),
        consumed.clone(),
        end_sent.clone(),
        session.clone(),
    );
    let _sub = session
        .declare_subscriber("gran/data/heavy/**")
        .callback(move |s| {
            std::thread::sleep(Duration::from_millis(50));
            let key = s.key_expr().as_str().to_string();
            let bytes = s.payload().to_bytes().into_owned();
            if let Ok((h, b)) = protocol::decode(&bytes) {
                a.lock().expect("audit").add(&h, &b, &bytes);
                if h.kind == protocol::Kind::RunEnd {
                    e.store(h.wall_ns, Ordering::SeqCst);
                    acknowledge(&ack, &key, "slow", h.producer);
                }
            }
            c.lock().expect("times").push((now_ns(), bytes.len()));
            r.fetch_add(1, Ordering::SeqCst);
        })
        .wait()
        .expect("subscribe");
    let _token = session
        .liveliness()
        .declare_token("gran/alive/slow/test")
        .wait()
        .expect("token");
    // A 1 MiB publishing queue: the engine may run only that far ahead of the subscriber.
    let md = crate::procs::spawn(&[
        "md",
        "--connect",
        &ep,
        "--scene",
        scene.to_str().expect("utf-8"),
        "--wait-for",
        "slow",
        "--queue-mib",
        "1",
    ]);
    assert!(finish(md, Duration::from_secs(120)).status.success());
    // The engine exits only after the acknowledgement, so everything has arrived now.
    wait_complete(&audit, Duration::from_secs(5), "every message arrived");
    let total = received.load(Ordering::SeqCst);
    let sent = end_sent.load(Ordering::SeqCst);
    let times = consumed.lock().expect("times");
    let late: Vec<usize> = times
        .iter()
        .filter(|&&(t, _)| t >= sent)
        .map(|&(_, n)| n)
        .collect();
    let ahead: usize = late.iter().sum();
    eprintln!(
        "slow subscriber: {} of {total} messages ({:.2} MB) not yet consumed when the run end \
         was sent",
        late.len(),
        ahead as f64 / 1e6
    );
    // Without back-pressure the engine (0.5 s of work) would send its run end while the
    // subscriber (50 ms a message) had consumed about 10 of the 125 (~40 MB ahead). With
    // it, the engine can be ahead by at most: its 1 MiB queue, the message being encoded,
    // Zenoh's batch queues (2 x 64 KiB per priority, engine and router), six 64 KiB socket
    // buffers (the kernel doubles them), the message the router is forwarding and the one
    // the subscriber is reassembling: about 3.5 MB. Allow 6 MB.
    assert!(
        ahead <= 6_000_000,
        "the run end was sent with {ahead} bytes ({} messages) not yet consumed",
        late.len()
    );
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
    let ack = session.clone();
    let _sub = session
        .declare_subscriber("gran/data/demo/**")
        .callback(move |s| {
            if !st.swap(true, std::sync::atomic::Ordering::SeqCst) {
                std::thread::sleep(Duration::from_secs(7));
            }
            let key = s.key_expr().as_str().to_string();
            let bytes = s.payload().to_bytes().into_owned();
            if let Ok((h, b)) = protocol::decode(&bytes) {
                a.lock().expect("audit").add(&h, &b, &bytes);
                if h.kind == protocol::Kind::RunEnd {
                    acknowledge(&ack, &key, "stall", h.producer);
                }
            }
        })
        .wait()
        .expect("subscribe");
    let _token = session
        .liveliness()
        .declare_token("gran/alive/stall/test")
        .wait()
        .expect("token");
    let md = engine(&ep, "nodes/demo.toml", "stall");
    let out = finish(md, Duration::from_secs(60));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    wait_complete(
        &audit,
        Duration::from_secs(30),
        "nothing lost across a 7 s stall",
    );
}

#[test]
fn an_engine_stops_when_the_recorder_it_waits_for_goes_away() {
    let (_router, ep) = router();
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = scene_file(dir.path(), "long", 200.0, 1.0);
    let file = dir.path().join("gone.mcap");
    let mut rec = recorder(&ep, file.to_str().expect("utf-8"), &[]);
    let md = engine(&ep, scene.to_str().expect("utf-8"), "record");
    std::thread::sleep(Duration::from_millis(1500));
    rec.0.kill().expect("kill the recorder");
    let out = finish(md, Duration::from_secs(60));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("record node went away mid-run"), "{err}");
    assert!(
        err.contains("publishing paused") && err.contains("did not come back within 3 s"),
        "{err}"
    );
}

fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// What a waited-for node does at a run's end: acknowledge it (from another thread, so
/// the subscriber callback never waits on a put).
fn acknowledge(session: &zenoh::Session, key: &str, role: &str, producer: u64) {
    let (rk, _) = RunKey::parse_data(key).expect("a data key");
    let (s, r) = (session.clone(), role.to_string());
    std::thread::spawn(move || gran_node::bus::listen::acknowledge(&s, &rk, &r, producer));
}

/// A listener hears other sessions only. The recorder subscribes to `gran/**` and
/// acknowledges run ends on `gran/ack/...`; delivered to itself, those puts filled its
/// own 32-message receive queue, which only the acknowledging thread drains: it hung
/// (seen under load in CI). 40 acknowledgements from the listening session must not
/// block, and only the other session's message may arrive.
#[test]
fn a_listener_never_hears_its_own_acknowledgements() {
    use zenoh::Wait;
    let (_router, ep) = router();
    let (me, other) = (client(&ep), client(&ep));
    let listener = gran_node::bus::listen::listen(&me, "gran/**", "record").expect("listen");
    std::thread::sleep(Duration::from_millis(300));
    let acker = me.clone();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for run in 0..40 {
            let key = format!("gran/data/self-test/md/{run}/run_end");
            let (rk, _) = RunKey::parse_data(&key).expect("a data key");
            gran_node::bus::listen::acknowledge(&acker, &rk, "record", 7);
        }
        let _ = tx.send(());
    });
    assert!(
        rx.recv_timeout(Duration::from_secs(10)).is_ok(),
        "acknowledging blocked: the listener's own puts filled its receive queue"
    );
    other
        .put("gran/data/self-test/md/0/status", vec![1u8])
        .wait()
        .expect("put");
    let got = listener
        .sub
        .recv_timeout(Duration::from_secs(5))
        .expect("channel")
        .expect("the other session's message");
    assert_eq!(got.key_expr().as_str(), "gran/data/self-test/md/0/status");
    let more = listener.sub.recv_timeout(Duration::from_millis(500));
    assert!(
        matches!(more, Ok(None)),
        "heard more than the other session's one message"
    );
}
