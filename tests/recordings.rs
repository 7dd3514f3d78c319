//! The shipped recording: complete, decodable, and readable by an independent reader
//! (Python `mcap` + `numpy`, using only the layout the README documents).

use crate::util::repo;
use gran_node::protocol::keys::RunKey;
use gran_node::protocol::stream::Audit;
use gran_node::protocol::{self, Body};
use gran_node::record;

fn shipped() -> Vec<record::Recorded> {
    let f = std::fs::File::open(repo("recordings/demo.mcap")).expect("recordings/demo.mcap");
    record::read(std::io::BufReader::new(f))
        .collect::<Result<_, _>>()
        .expect("readable")
}

#[test]
fn the_shipped_recording_is_complete() {
    let mut audit = Audit::default();
    for m in shipped() {
        if RunKey::parse_data(&m.key).is_some() {
            let (h, b) = protocol::decode(&m.data).expect("current wire format");
            audit.add(&h, &b, &m.data);
        }
    }
    audit.verdict().expect("complete");
}

#[test]
fn an_independent_python_reader_gets_the_same_numbers() {
    let out = std::process::Command::new("python3")
        .arg(repo("tests/python/read_recording.py"))
        .arg(repo("recordings/demo.mcap"))
        .output()
        .expect("python3 on PATH (.ci/run installs tests/python/requirements.txt)");
    assert!(
        out.status.success(),
        "python reader failed (pip install -r tests/python/requirements.txt): {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let py: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let msgs = shipped();
    let (snap, batch) = {
        let mut snap = None;
        let mut batch = None;
        for m in &msgs {
            match protocol::decode(&m.data) {
                Ok((h, Body::Snapshot(s))) if snap.is_none() => snap = Some((h, s)),
                Ok((h, Body::CollisionBatch(c))) if batch.is_none() => batch = Some((h, c)),
                _ => {}
            }
        }
        (snap.expect("a snapshot"), batch.expect("a batch"))
    };
    let (h, s) = snap;
    let (pos, vel) = s.points::<glam::DVec2>().expect("2D");
    let ps = &py["snapshot"];
    assert_eq!(ps["seq"].as_u64(), Some(h.seq));
    assert_eq!(ps["index"].as_i64(), Some(s.index));
    assert_eq!(ps["particles"].as_u64(), Some(u64::from(s.particles)));
    assert_eq!(ps["x0"].as_f64(), Some(pos[0].x));
    assert_eq!(ps["y_last"].as_f64(), Some(pos[pos.len() - 1].y));
    assert_eq!(ps["vx17"].as_f64(), Some(vel[17].x));
    assert_eq!(ps["vy_last"].as_f64(), Some(vel[vel.len() - 1].y));
    let (h, c) = batch;
    let recs: Vec<_> = c.records::<glam::DVec2>().expect("2D").collect();
    let pb = &py["batch"];
    assert_eq!(pb["seq"].as_u64(), Some(h.seq));
    assert_eq!(pb["interval"].as_i64(), Some(c.interval));
    assert_eq!(pb["count"].as_u64(), Some(recs.len() as u64));
    assert_eq!(pb["i5"].as_u64(), Some(u64::from(recs[5].i)));
    assert_eq!(pb["j5"].as_u64(), Some(u64::from(recs[5].j)));
    assert_eq!(pb["angle5"].as_f64(), Some(f64::from(recs[5].angle)));
    assert_eq!(pb["v0_0"].as_f64(), Some(f64::from(recs[0].v0)));
    assert_eq!(pb["ci5x"].as_f64(), Some(f64::from(recs[5].ci[0])));
    assert_eq!(
        pb["alpha_last"].as_f64(),
        Some(f64::from(recs[recs.len() - 1].restitution))
    );
}

/// Wire format v1 is what it always was, byte for byte: every message of the shipped
/// recording and of the engine-contract trajectory (both written before v2 existed)
/// decodes and encodes again to its exact bytes, and its blobs come out of the encoders
/// of today as they were written.
#[test]
fn v1_messages_written_before_v2_encode_again_to_the_same_bytes() {
    use glam::DVec2;
    use gran_node::protocol::blob::{self, Record};
    let traj = crate::procs::read_all(&repo("tests/data/engine/traj-n0.0125-N1000.mcap"));
    let mut kinds = std::collections::BTreeSet::new();
    for m in shipped().into_iter().chain(traj) {
        let (h, b) = protocol::decode(&m.data).expect("v1");
        assert_eq!((h.version, b.dimension().unwrap_or(2)), (1, 2));
        assert!(
            protocol::encode(&h, &b).expect("encode") == m.data,
            "{}",
            m.key
        );
        match &b {
            Body::Snapshot(s) => {
                let (pos, vel) = s.points::<DVec2>().expect("2D");
                assert!(blob::encode_snapshot(&pos, &vel) == s.data.as_slice());
            }
            Body::CollisionBatch(c) => {
                let mut again = Vec::new();
                c.records::<DVec2>()
                    .expect("2D")
                    .for_each(|r| r.write(&mut again));
                assert!(again == c.records.as_slice());
            }
            _ => {}
        }
        kinds.insert(h.kind.as_str());
    }
    assert!(kinds.len() >= 5, "{kinds:?}");
}

/// And the engine's stream of today makes those bytes: MD on `nodes/demo.toml` through
/// `RunStream` gives the shipped recording's data messages, byte for byte but for the
/// wall-clock field (status messages measure the machine and are left out).
#[test]
fn the_demo_run_streams_again_to_the_recorded_bytes() {
    let data =
        |m: &[u8]| protocol::decode(m).expect("d").0.kind != gran_node::protocol::Kind::Status;
    let demo: Vec<Vec<u8>> = shipped()
        .into_iter()
        .filter(|m| RunKey::parse_data(&m.key).is_some() && data(&m.data))
        .map(|m| m.data)
        .collect();
    let producer = protocol::decode_header(&demo[0]).expect("header").producer;
    let again: Vec<Vec<u8>> = crate::bodies::md_run("nodes/demo.toml", producer, 1)
        .into_iter()
        .filter(|m| data(m))
        .collect();
    assert_eq!(demo.len(), again.len());
    for (k, (a, b)) in demo.iter().zip(&again).enumerate() {
        assert!(
            a[..36] == b[..36] && a[44..] == b[44..],
            "message {k} differs from the recorded one"
        );
    }
}
