//! The bus with real processes on loopback: engine to recorder, replay, shipped configs.
//! Each test runs its own router on its own free port, so tests run in parallel.

use crate::procs::{audit, engine, finish, free_port, read_all, recorder, router, spawn};
use crate::util::repo;
use gran_node::engine::md::Md;
use gran_node::engine::{Control, Observer, Snapshot};
use gran_node::protocol::{self, Body, blob};
use gran_node::record;
use std::time::Duration;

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
    let rec = recorder(&ep, first.to_str().expect("utf-8"), &["--runs", "1"]);
    let md = engine(&ep, "nodes/collapse-tc.toml", "record");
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
    let rec2 = recorder(&ep, second.to_str().expect("utf-8"), &["--runs", "1"]);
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
fn the_shipped_zenoh_configs_work() {
    for f in [
        "router.json5",
        "router-lan.json5",
        "client.json5",
        "router-tls.json5",
        "engine-tls.json5",
        "analyzer-tls.json5",
        "recorder-tls.json5",
    ] {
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

#[test]
fn live_analysis_and_analysis_of_the_recording_agree_exactly() {
    let (_router, ep) = router();
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("run.mcap");
    let (live_out, rec_out) = (dir.path().join("live"), dir.path().join("rec"));
    let rec = recorder(&ep, file.to_str().expect("utf-8"), &["--idle", "2"]);
    let live = spawn(&[
        "analyze",
        "--connect",
        &ep,
        "--runs",
        "1",
        "--every",
        "0.3",
        "--out",
        live_out.to_str().expect("utf-8"),
    ]);
    let md = engine(&ep, "nodes/demo.toml", "record,analyze");
    assert!(finish(md, Duration::from_secs(60)).status.success());
    assert!(finish(rec, Duration::from_secs(30)).status.success());
    let l = finish(live, Duration::from_secs(30));
    assert!(l.status.success(), "{}", String::from_utf8_lossy(&l.stderr));
    crate::procs::analyze_file(&file, &rec_out);
    // The live analyzer published its summary and field maps on the analysis plane, and
    // the recorder, subscribed to gran/**, recorded them on JSON channels (analysis keys
    // are never analyzed as data: `read` leaves them out, `read_any` names their kind).
    use gran_node::record::json::JsonKind;
    let f = std::fs::File::open(&file).expect("recording");
    let json: Vec<(String, JsonKind)> = gran_node::record::read_any(std::io::BufReader::new(f))
        .map(|m| m.expect("readable"))
        .filter_map(|(m, k)| match k {
            gran_node::record::Channel::Json(k) => Some((m.key, k)),
            _ => None,
        })
        .collect();
    for (key, kind) in [
        ("gran/analysis/demo/md/summary", JsonKind::Analysis),
        ("gran/analysis/demo/md/0/map/density", JsonKind::Image),
        ("gran/analysis/demo/md/0/map/vorticity", JsonKind::Image),
    ] {
        assert!(json.contains(&(key.to_string(), kind)), "{key}: {json:?}");
    }
    assert!(
        read_all(&file)
            .iter()
            .all(|m| !m.key.starts_with("gran/analysis/demo/md/summary"))
    );
    for f in [
        "summary.json",
        "timeseries.csv",
        "collisional.csv",
        "runs.csv",
        "p_b.csv",
        "p_phi.csv",
        "fig1_energy.svg",
        "fig6_g_contact.svg",
        "maps/run-0-density.png",
        "maps/run-0-vorticity.gif",
    ] {
        let a = std::fs::read(live_out.join("demo/md").join(f)).expect("live output");
        let b = std::fs::read(rec_out.join("demo/md").join(f)).expect("recording output");
        assert_eq!(a, b, "{f} differs between live and recorded analysis");
    }
}

#[test]
fn a_dsmc_run_goes_over_the_bus_and_its_recording_analyzes_to_theory() {
    // The stable DSMC scene (homogeneous model, 1e5 particles), 3 runs, live to a
    // recorder, then `gran-node analyze` on the file.
    let (_router, ep) = router();
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("dsmc.mcap");
    let rec = recorder(&ep, file.to_str().expect("utf-8"), &["--runs", "3"]);
    let d = spawn(&[
        "dsmc",
        "--connect",
        &ep,
        "--scene",
        "nodes/small-dsmc-hcs.toml",
        "--wait-for",
        "record",
    ]);
    let o = finish(d, Duration::from_secs(120));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("auto: homogeneous"),
        "the model choice is printed"
    );
    assert!(finish(rec, Duration::from_secs(60)).status.success());
    let out = dir.path().join("out");
    crate::procs::analyze_file(&file, &out);
    let s = crate::procs::summary_of(&out, "small-dsmc-hcs/dsmc");
    eprintln!("small-dsmc-hcs summary: {s}");
    assert_eq!(s["complete"], true, "{s}");
    assert_eq!(s["particles"], 100_000);
    assert!(
        s["g_contact_hcs"].is_null() && s["tau_star"].is_null(),
        "{s}"
    );
    let num = |k: &str| s[k].as_f64().unwrap_or_else(|| panic!("{k}: {s}"));
    // 3 runs of 1e5: zeta SE ~2e-5, a2 SE ~0.0004 (per-run spread 0.0008). The bands
    // of the paper issue: zeta 1 %, a2 -0.0305 +- 0.0015.
    assert!(
        (num("zeta_star_measured") / 0.0943 - 1.0).abs() < 0.01,
        "{s}"
    );
    assert!((num("a2_hcs") + 0.0305).abs() < 0.0015, "{s}");
    // Boltzmann's rate (g0 = 1) in the warm-up, 5 tau of 1e5 particles: SE ~0.1 %.
    assert!(
        (num("collision_rate_elastic_over_theory") - 1.0).abs() < 0.005,
        "{s}"
    );
    assert!(
        (num("phi_mean_elastic_over_pi") - 0.5952).abs() < 0.002,
        "{s}"
    );
    // g(sigma+) of the elastic window (tau in [-5, 0)) in collisional.csv is relative to
    // the scene's density n, not to the 100 times denser simulated particles (it read
    // 0.01): Boltzmann's g = 1. 3 runs of about 2.5e5 collisions: relative SE per run
    // sqrt((ln K + 1.2)/(pi K)) = 0.4 % (theory.md §3), 0.23 % for the mean; 4 SE = 1 %.
    let csv =
        std::fs::read_to_string(out.join("small-dsmc-hcs/dsmc/collisional.csv")).expect("csv");
    let head: Vec<&str> = csv.lines().next().expect("header").split(',').collect();
    let col = head
        .iter()
        .position(|h| *h == "g_contact")
        .expect("g_contact column");
    let elastic = csv
        .lines()
        .skip(1)
        .find(|l| l.starts_with("-5,"))
        .expect("the elastic window");
    let g: f64 = elastic
        .split(',')
        .nth(col)
        .expect("g")
        .parse()
        .expect("number");
    assert!(
        (g - 1.0).abs() < 0.01,
        "DSMC g(sigma+) of the elastic window: {g}"
    );
}
