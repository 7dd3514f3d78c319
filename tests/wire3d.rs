//! Wire format v2 end to end: a synthetic 3D run through `RunStream` and back, and a
//! recording of a 3D and a 2D run read by every reader — `info`, `info --messages`,
//! `analyze` (from the file and live from a replay), `export`, `recover`, the recorder,
//! and the Python package (which must agree with the Rust decoder message by message).

use crate::procs::{bin, finish, router, spawn};
use crate::util::repo;
use crate::wire::{Messages, Tee};
use glam::{DVec2, DVec3};
use gran_node::engine::{CollisionRecord, Control, Observer, Snapshot};
use gran_node::protocol::blob::WireRecord3;
use gran_node::protocol::keys::{Id, RunKey};
use gran_node::protocol::stream::{Audit, RunStream};
use gran_node::protocol::{self, Body, Kind, RunStart, VERSION_3D};
use gran_node::record::Recorder;
use rand::{RngExt, SeedableRng};
use std::path::Path;
use std::time::Duration;

/// The run start of a synthetic 3D run of `particles` spheres.
fn start_3d(scene: &str, particles: u32) -> RunStart {
    RunStart {
        scene: scene.into(),
        particles,
        box_side: 20.0,
        dimension: 3,
        meta_json: r#"{"warmup_tau": 1.0, "tau_max": 10.0}"#.into(),
        ..crate::wire::start()
    }
}

/// A synthetic 3D run: `n` spheres at random places and velocities in a box of side 20,
/// `per` collisions of random pairs between snapshots, snapshots at tau = -1 ..= `last`.
/// Returns the collisions.
fn spheres(o: &mut impl Observer<DVec3>, n: usize, per: usize, last: i64) -> u64 {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
    let mut v = |a: f64, b: f64| {
        DVec3::new(
            rng.random_range(a..b),
            rng.random_range(a..b),
            rng.random_range(a..b),
        )
    };
    let mut collisions = 0;
    for k in -1..=last {
        if k > -1 {
            for c in 0..per {
                collisions += 1;
                let r = CollisionRecord {
                    i: c as u32,
                    j: (c + 1) as u32,
                    ci: v(-2.0, 2.0),
                    cj: v(-2.0, 2.0),
                    v0: 1.25,
                    sigma_hat: v(-1.0, 1.0).normalize(),
                    time: k as f64 + c as f64 / per as f64,
                    tau: k as f64,
                    restitution: if k > 0 { 0.9 } else { 1.0 },
                };
                o.on_collision(&r);
            }
        }
        let (pos, vel): (Vec<DVec3>, Vec<DVec3>) =
            (0..n).map(|_| (v(0.0, 20.0), v(-1.0, 1.0))).unzip();
        let s = Snapshot {
            tau: k as f64,
            index: k,
            time: k as f64 + 1.0,
            collisions,
            elastic: k <= 0,
            velocity_scale: 0.5,
            energy_scale: 0.25,
            box_side: 20.0,
            pos: &pos,
            vel: &vel,
        };
        if o.on_snapshot(&s) == Control::Stop {
            break;
        }
    }
    collisions
}

#[test]
fn a_3d_run_streams_as_v2_in_parts_and_decodes_to_the_engines_data() {
    // 180 000 spheres: 8.6 MB of snapshot data, two parts each.
    let n = 180_000;
    let mut messages = Messages::default();
    let (mut snaps, mut records) = (vec![], vec![]);
    let stream = RunStream::new(&mut messages, &start_3d("balls", n as u32), 1).expect("start");
    let mut tee = Tee {
        stream,
        snaps: &mut snaps,
        records: &mut records,
    };
    let collisions = spheres(&mut tee, n, 30, 1);
    tee.stream.finish(0, collisions, 0.0, "").expect("finish");

    let mut audit = Audit::default();
    let (mut got, mut got_records, mut parts) = (vec![], vec![], 0);
    for m in &messages.0 {
        assert_eq!(&m[4..6], &VERSION_3D.to_le_bytes(), "every message is v2");
        let (h, b) = protocol::decode(m).expect("decodes");
        audit.add(&h, &b, m);
        match b {
            Body::RunStart(s) => assert_eq!(s, start_3d("balls", n as u32)),
            Body::Snapshot(s) => {
                let line = s
                    .points::<DVec2>()
                    .expect_err("a 2D reader is refused")
                    .to_string();
                assert!(line.contains("3D run (wire format v2)"), "{line}");
                let (pos, vel) = s.points::<DVec3>().expect("3D");
                if s.part == 0 {
                    got.push((vec![], vec![]));
                }
                let last = got.last_mut().expect("part 0 first");
                last.0.extend(pos);
                last.1.extend(vel);
                parts = parts.max(s.parts);
            }
            Body::CollisionBatch(c) => {
                assert!(c.records::<DVec2>().is_err());
                got_records.extend(c.records::<DVec3>().expect("3D"));
            }
            Body::Cells(_) => panic!("no cells in v2"),
            _ => {}
        }
    }
    audit.verdict().expect("complete");
    assert_eq!(parts, 2);
    assert!(got == snaps, "snapshot data must be bit-identical");
    assert_eq!(got_records.len(), records.len());
    let time0 = |c: &CollisionRecord<DVec3>| c.tau;
    for (w, c) in got_records.iter().zip(&records) {
        assert_eq!(*w, WireRecord3::from_engine(c, time0(c)));
        assert!((w.sigma_hat() - c.sigma_hat).length() < 1e-6);
    }
}

#[test]
fn a_2d_engine_on_a_3d_run_start_stops_with_an_error() {
    let mut messages = Messages::default();
    let mut stream = RunStream::new(&mut messages, &start_3d("balls", 2), 1).expect("start");
    let pos = [DVec2::new(1.0, 1.0), DVec2::new(3.0, 3.0)];
    let s = Snapshot {
        tau: 0.0,
        index: 0,
        time: 0.0,
        collisions: 0,
        elastic: true,
        velocity_scale: 1.0,
        energy_scale: 1.0,
        box_side: 20.0,
        pos: &pos,
        vel: &pos,
    };
    assert_eq!(stream.on_snapshot(&s), Control::Stop);
    let e = stream.finish(0, 0, 0.0, "").err().expect("an error");
    assert!(
        e.to_string()
            .contains("2D engine reports to a run whose run start says dimension 3"),
        "{e}"
    );
}

/// A recording of the 2D MD run `flat` and the synthetic 3D run `balls` (64 spheres, 20
/// collisions an interval, tau -1 to 6, full dumps every 2 snapshots: no cells in 3D),
/// `mixed.mcap` in a new temporary folder.
fn mixed() -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("mixed.mcap");
    let f = std::io::BufWriter::new(std::fs::File::create(&path).expect("file"));
    let mut rec = Recorder::new(f, &Default::default()).expect("recorder");
    crate::export::md_into(&mut rec, "flat", 1);
    let rk = RunKey {
        scene: Id::new("scene", "balls").expect("id"),
        engine: Id::new("engine", "md").expect("id"),
        run: 0,
    };
    let mut stream = RunStream::new(
        crate::export::ToFile(&mut rec, rk),
        &start_3d("balls", 64),
        9,
    )
    .expect("start")
    .with_full_every(2);
    let collisions = spheres(&mut stream, 64, 20, 6);
    stream.finish(0, collisions, 0.0, "").expect("finish");
    rec.finish().expect("finish");
    (dir, path)
}

/// The lines of `text` that contain `what`.
fn lines_with<'a>(text: &'a str, what: &str) -> Vec<&'a str> {
    text.lines().filter(|l| l.contains(what)).collect()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// The schema names of the wire channels of a recording, by topic.
fn schemas(path: &Path) -> std::collections::BTreeMap<String, String> {
    let bytes = std::fs::read(path).expect("recording");
    let summary = mcap::Summary::read(&bytes)
        .expect("mcap")
        .expect("a summary");
    summary
        .channels
        .values()
        .filter(|c| c.topic.starts_with("gran/data/"))
        .map(|c| {
            (
                c.topic.clone(),
                c.schema.as_ref().map_or(String::new(), |s| s.name.clone()),
            )
        })
        .collect()
}

#[test]
fn info_recover_and_the_python_reader_take_a_recording_with_a_3d_run() {
    let (dir, file) = mixed();
    for (topic, schema) in schemas(&file) {
        let v = if topic.contains("/balls/") {
            "v2"
        } else {
            "v1"
        };
        assert_eq!(schema, format!("gran-node.wire.{v}"), "{topic}");
    }
    let o = bin().arg("info").arg(&file).output().expect("info");
    let out = text(&o.stdout);
    assert!(o.status.success(), "{out}{}", text(&o.stderr));
    assert!(
        out.lines()
            .next()
            .is_some_and(|l| l.ends_with("wire format v1 and v2")),
        "{out}"
    );
    let balls = lines_with(&out, "run balls/md/0");
    assert_eq!(balls.len(), 1, "{out}");
    assert!(
        balls[0].contains("snapshot 4;") && balls[0].ends_with("3D; complete"),
        "{out}"
    );
    assert!(!balls[0].contains("cells"), "{out}");

    // Recovered: the same messages, the same schemas.
    let again = dir.path().join("again.mcap");
    let o = bin()
        .arg("recover")
        .arg(&file)
        .arg("-o")
        .arg(&again)
        .output()
        .expect("recover");
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(schemas(&again), schemas(&file));
    let data = |p: &Path| {
        crate::procs::read_all(p)
            .into_iter()
            .map(|m| (m.key, m.data))
            .collect::<Vec<_>>()
    };
    assert!(data(&again) == data(&file));

    let o = bin()
        .args(["info", "--messages"])
        .arg(&file)
        .output()
        .expect("info --messages");
    assert!(o.status.success(), "{}", text(&o.stderr));
    let rust: Vec<serde_json::Value> = text(&o.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("json"))
        .collect();
    let py = python(&file);
    assert_eq!(
        py["dump"].as_array().expect("dump"),
        &rust,
        "python dump == info --messages"
    );
    let v2: Vec<_> = rust.iter().filter(|l| l["version"] == 2).collect();
    let status = v2.iter().filter(|l| l["kind"] == "status").count();
    assert_eq!(
        (v2.len() - status, status),
        (13, 8),
        "run start, 4 snapshots, 7 batches, run end"
    );
    assert!(
        v2.iter()
            .all(|l| l["topic"].as_str().is_some_and(|t| t.contains("/balls/")))
    );

    // The Python package's arrays are the Rust decoder's.
    let (first, last, record) = rust_view(&file);
    let b = &py["runs"]["balls"];
    assert_eq!(
        (b["dimension"].as_u64(), b["clean"].as_bool()),
        (Some(3), Some(true))
    );
    assert_eq!(
        (b["snapshots"].as_u64(), b["shape"].clone()),
        (Some(4), serde_json::json!([64, 3]))
    );
    assert_eq!(b["pos0"], serde_json::json!(first.to_array()));
    assert_eq!(b["vel_last"], serde_json::json!(last.to_array()));
    assert_eq!(b["records"].as_u64(), Some(7 * 20));
    let r = &b["first"];
    assert_eq!(
        (r["i"].as_u64(), r["j"].as_u64()),
        (Some(u64::from(record.i)), Some(u64::from(record.j)))
    );
    assert_eq!(r["sigma"], serde_json::json!(record.sigma.map(f64::from)));
    assert_eq!(r["ci"], serde_json::json!(record.ci.map(f64::from)));
    assert_eq!(r["alpha"].as_f64(), Some(f64::from(record.restitution)));
    let f = &py["runs"]["flat"];
    assert_eq!(
        (f["dimension"].as_u64(), f["shape"].clone()),
        (Some(2), serde_json::json!([400, 2]))
    );
    assert!(
        py["v3"]
            .as_str()
            .is_some_and(|e| e.contains("version 3") && !e.contains('\n')),
        "{}",
        py["v3"]
    );
}

/// The 3D run's first position, last real velocity and first record, by the Rust decoder.
fn rust_view(file: &Path) -> (DVec3, DVec3, WireRecord3) {
    let (mut snaps, mut record) = (vec![], None);
    for m in crate::procs::read_all(file)
        .iter()
        .filter(|m| m.key.contains("/balls/"))
    {
        match protocol::decode(&m.data).expect("decodes").1 {
            Body::Snapshot(s) => snaps.push((s.points::<DVec3>().expect("3D"), s.velocity_scale)),
            Body::CollisionBatch(c) if record.is_none() => {
                record = c.records::<DVec3>().expect("3D").next()
            }
            _ => {}
        }
    }
    let ((pos, _), _) = &snaps[0];
    let ((_, vel), scale) = &snaps[snaps.len() - 1];
    (
        pos[0],
        vel[vel.len() - 1] * *scale,
        record.expect("a record"),
    )
}

/// What `tests/python/read_3d.py` says of `file`, with this checkout's Python package.
fn python(file: &Path) -> serde_json::Value {
    let o = std::process::Command::new("python3")
        .arg(repo("tests/python/read_3d.py"))
        .arg(file)
        .env("PYTHONPATH", repo("python"))
        .output()
        .expect("python3 on PATH (.ci/run installs tests/python/requirements.txt)");
    assert!(
        o.status.success(),
        "python reader failed: {}",
        text(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).expect("json")
}

/// The analyzer's verdict on an analysis of `out`: both groups were written, the 2D one
/// and the 3D one (measured by the same code since the 3D analysis), and no line says a
/// run was left out.
fn analysed(out: &Path, stderr: &str) {
    assert!(lines_with(stderr, "not supported").is_empty(), "{stderr}");
    let summary = |p: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(out.join(p)).expect(p)).expect("json")
    };
    assert_eq!(summary("flat/md/summary.json")["runs"], 1);
    assert_eq!(summary("balls/md/summary.json")["runs"], 1);
    let ts = std::fs::read_to_string(out.join("balls/md/timeseries.csv")).expect("3D rows");
    assert!(ts.lines().count() > 1, "{ts}");
    let v = std::fs::read_to_string(out.join("verdicts.json")).expect("verdicts");
    assert!(v.contains("balls/md/0") && !v.contains("rejected a"), "{v}");
}

#[test]
fn the_analyzer_takes_the_2d_and_the_3d_run_and_export_takes_both() {
    let (dir, file) = mixed();
    let out = dir.path().join("analysis");
    let o = bin()
        .args(["analyze", "--input"])
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .output()
        .expect("analyze");
    let err = text(&o.stderr);
    assert!(o.status.success(), "{err}");
    analysed(&out, &err);

    let xyz = dir.path().join("xyz");
    let o = bin()
        .arg("export")
        .arg(&file)
        .args(["--format", "extxyz", "--out"])
        .arg(&xyz)
        .output()
        .expect("export");
    let err = text(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("of 2 runs") && err.contains(" 0 refused messages"),
        "{err}"
    );
    let mut written: Vec<_> = std::fs::read_dir(&xyz)
        .expect("xyz")
        .map(|e| e.expect("e").file_name().to_string_lossy().into_owned())
        .collect();
    written.sort();
    assert_eq!(written, ["balls-md-run-0.xyz", "flat-md-run-0.xyz"]);
    // The 3D run's frames are spheres in the cube, the 2D one's disks in the square.
    let balls = std::fs::read_to_string(xyz.join(&written[0])).expect("3D file");
    let flat = std::fs::read_to_string(xyz.join(&written[1])).expect("2D file");
    assert!(
        balls.contains("Lattice=\"20.0 0 0 0 20.0 0 0 0 20.0\"")
            && balls.contains("pbc=\"T T T\"")
            && !balls.contains("pbc=\"T T F\""),
        "{}",
        &balls[..300]
    );
    assert!(flat.contains("pbc=\"T T F\"") && !flat.contains("pbc=\"T T T\""));
}

#[test]
fn a_3d_run_on_the_bus_is_recorded_and_the_live_analyzer_goes_on() {
    let (dir, file) = mixed();
    let (_router, ep) = router();
    let out = dir.path().join("live");
    let live = dir.path().join("live.mcap");
    let an = crate::procs::live_analyzer(&ep, &out);
    let rec = crate::procs::recorder(&ep, live.to_str().expect("utf-8"), &["--runs", "2"]);
    std::thread::sleep(Duration::from_millis(800));
    let rep = finish(
        spawn(&["replay", "--connect", &ep, file.to_str().expect("utf-8")]),
        Duration::from_secs(30),
    );
    assert!(rep.status.success(), "{}", text(&rep.stderr));
    let a = finish(an, Duration::from_secs(60));
    let err = text(&a.stderr);
    assert!(a.status.success(), "{err}");
    analysed(&out, &err);
    assert!(finish(rec, Duration::from_secs(30)).status.success());
    let msgs = crate::procs::read_all(&live);
    let v2 = msgs.iter().filter(|m| {
        protocol::decode_header(&m.data)
            .is_ok_and(|h| h.version == VERSION_3D && h.kind != Kind::Status)
    });
    assert_eq!(v2.count(), 13, "every data message of the 3D run");
    assert_eq!(schemas(&live), schemas(&file));
    let kinds = msgs
        .iter()
        .filter(|m| m.key.ends_with(Kind::Cells.as_str()))
        .count();
    assert_eq!(kinds, 0);
    // The recorder's run metadata: the 3D run says its dimension, the 2D one as before.
    let bytes = std::fs::read(&live).expect("recording");
    let summary = mcap::Summary::read(&bytes).expect("mcap").expect("summary");
    let runs: std::collections::BTreeMap<String, Option<String>> = summary
        .metadata_indexes
        .iter()
        .filter(|i| i.name.starts_with("run "))
        .map(|i| {
            let m = mcap::read::metadata(&bytes, i).expect("metadata");
            (m.name, m.metadata.get("dimension").cloned())
        })
        .collect();
    let want = [("run balls/md/0", Some("3")), ("run flat/md/0", None)]
        .map(|(k, v)| (k.to_string(), v.map(String::from)));
    assert_eq!(runs, want.into_iter().collect());
}
