//! Engine to wire and back, in memory: every message decodes, the audit finds nothing
//! missing, and the decoded data equal the engine's own.

use crate::util::params;
use gran_node::engine::md::Md;
use gran_node::engine::{CollisionRecord, Control, Observer, Snapshot, Vector};
use gran_node::protocol::blob::WireVector;
use gran_node::protocol::stream::{Audit, RunStream, Sink};
use gran_node::protocol::{self, Body, Kind, RunStart};

/// The messages a stream sent, in order.
#[derive(Default)]
pub struct Messages(pub Vec<Vec<u8>>);

impl Sink for &mut Messages {
    fn send(&mut self, _kind: Kind, message: Vec<u8>) -> Control {
        self.0.push(message);
        Control::Continue
    }
}

/// Keeps the engine's own view next to the stream's (in the engine's dimension `V`).
pub struct Tee<'a, S: Sink, V: Vector> {
    pub stream: RunStream<S>,
    pub snaps: &'a mut Vec<(Vec<V>, Vec<V>)>,
    pub records: &'a mut Vec<CollisionRecord<V>>,
}

impl<S: Sink, V: WireVector> Observer<V> for Tee<'_, S, V> {
    fn on_collision(&mut self, c: &CollisionRecord<V>) {
        self.records.push(*c);
        self.stream.on_collision(c);
    }
    fn on_snapshot(&mut self, s: &Snapshot<'_, V>) -> Control {
        self.snaps.push((s.pos.to_vec(), s.vel.to_vec()));
        self.stream.on_snapshot(s)
    }
}

/// The run start of these tests' 400-disk run.
pub fn start() -> RunStart {
    RunStart {
        dimension: 2,
        scene: "wire-test".into(),
        engine: "md".into(),
        run: 0,
        seed: 3,
        particles: 400,
        box_side: (400.0f64 / 0.05).sqrt(),
        restitution: 0.9,
        snapshot_every: 1.0,
        collision_window: 5.0,
        record_probability: 1.0,
        software: env!("CARGO_PKG_VERSION").into(),
        meta_json: "{}".into(),
    }
}

#[test]
fn a_run_streams_completely_and_decodes_to_the_engines_data() {
    let mut messages = Messages::default();
    let (mut snaps, mut records) = (vec![], vec![]);
    let stream = RunStream::new(&mut messages, &start(), 1).expect("start");
    let mut tee = Tee {
        stream,
        snaps: &mut snaps,
        records: &mut records,
    };
    let report = Md::new(params(400, 0.05, 0.9, 2.0, 6.0, 1.0, 3))
        .expect("md")
        .run(&mut tee);
    tee.stream
        .finish(0, report.events.collisions, 0.0, "")
        .expect("finish");

    let mut audit = Audit::default();
    let (mut got_snaps, mut got_records) = (vec![], vec![]);
    for m in &messages.0 {
        let (h, b) = protocol::decode(m).expect("decodes");
        audit.add(&h, &b, m);
        match b {
            Body::Snapshot(s) => got_snaps.push(s.points().expect("2D")),
            Body::CollisionBatch(c) => got_records.extend(c.records::<glam::DVec2>().expect("2D")),
            _ => {}
        }
    }
    audit.verdict().expect("complete");
    assert_eq!(got_snaps.len(), snaps.len());
    for (a, b) in got_snaps.iter().zip(&snaps) {
        assert_eq!(a, b, "snapshot data must be bit-identical");
    }
    // Records after the last snapshot are not in any interval; the run ends on a
    // snapshot, so every record is in a batch.
    assert_eq!(got_records.len() as u64, report.events.collisions);
    for (w, c) in got_records.iter().zip(&records) {
        assert_eq!((w.i, w.j), (c.i, c.j));
        assert!((w.sigma_hat() - c.sigma_hat).length() < 1e-6);
        assert_eq!(w.restitution, c.restitution as f32);
    }
    // A lost message is found, and named.
    let mut partial = Audit::default();
    for m in &messages.0 {
        let (h, b) = protocol::decode(m).expect("decodes");
        if h.kind == Kind::Status || h.seq != 5 {
            partial.add(&h, &b, m);
        }
    }
    let err = partial.verdict().expect_err("gap");
    assert!(err.contains("1 messages missing (first seq 5)"), "{err}");
}
