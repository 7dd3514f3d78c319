//! Codec tests of wire format v2 (3D runs): the layout beside v1's, the refusals of
//! other versions and of bodies that do not belong to their run's version, and the
//! ledger's check that every message of a run has its run start's dimension.

use super::blob::{self, Record, WireRecord3};
use super::ledger::{Ledger, Outcome};
use super::stream::Audit;
use super::*;
use glam::{DVec2, DVec3};
use proptest::prelude::*;
use serde_bytes::ByteBuf;

fn header(version: u16, kind: Kind, seq: u64) -> Header {
    Header {
        version,
        kind,
        run: 1,
        producer: 5,
        seq,
        tau: 1.0,
        wall_ns: 0,
    }
}

/// A run start of run 1 in `dimension`.
fn start(dimension: u8) -> RunStart {
    RunStart {
        dimension,
        ..super::tests::run_start()
    }
}

/// A one-part snapshot of two particles in `V`'s dimension.
fn snapshot<V: blob::WireVector>() -> Snapshot {
    let pos = [
        V::from_fn(|k| 1.0 + k as f64),
        V::from_fn(|k| 4.0 - k as f64),
    ];
    let vel = [
        V::from_fn(|k| -0.5 * k as f64),
        V::from_fn(|k| 1e-300 * k as f64),
    ];
    Snapshot {
        index: 1,
        time: 2.0,
        collisions: 3,
        elastic: 0,
        velocity_scale: 1.0,
        energy_scale: 1.0,
        particles: 2,
        first: 0,
        part: 0,
        parts: 1,
        data: ByteBuf::from(blob::encode_snapshot(&pos, &vel)),
        dimension: V::DIMENSION,
    }
}

fn message(version: u16, seq: u64, body: Body) -> Vec<u8> {
    encode(&header(version, body.kind(), seq), &body).expect("encode")
}

#[test]
fn a_v2_run_start_is_the_dimension_then_the_v1_layout() {
    let v1 = message(VERSION_2D, 0, Body::RunStart(start(2)));
    let v2 = message(VERSION_3D, 0, Body::RunStart(start(3)));
    assert_eq!(&v2[4..6], &2u16.to_le_bytes());
    assert_eq!(v2[HEADER_BYTES], 3);
    assert_eq!(&v2[HEADER_BYTES + 1..], &v1[HEADER_BYTES..]);
    let (h, b) = decode(&v2).expect("decode");
    assert_eq!((h.version, b), (VERSION_3D, Body::RunStart(start(3))));
    assert_eq!(decode(&v1).expect("decode").1, Body::RunStart(start(2)));
}

#[test]
fn a_v2_snapshot_has_three_components_and_round_trips() {
    let s = snapshot::<DVec3>();
    assert_eq!((s.data.len(), s.count()), (2 * 48, 2));
    let bytes = message(VERSION_3D, 1, Body::Snapshot(s.clone()));
    let (h, b) = decode(&bytes).expect("decode");
    assert_eq!((h.version, &b), (VERSION_3D, &Body::Snapshot(s.clone())));
    let (pos, vel) = s.points::<DVec3>().expect("3D");
    assert_eq!((pos[1], vel[1].z), (DVec3::new(4.0, 3.0, 2.0), 2e-300));
    // z of particle 0 is the third of the six arrays.
    assert_eq!(&s.data[32..40], &3.0f64.to_le_bytes());
}

#[test]
fn a_2d_reader_of_a_3d_body_gets_one_line() {
    let e = snapshot::<DVec3>().points::<DVec2>().expect_err("3D");
    let line = e.to_string();
    assert!(
        line.contains("3D run (wire format v2)") && line.contains("2D only"),
        "{line}"
    );
    assert!(!line.contains('\n'));
    let Body::CollisionBatch(batch) = super::tests::every_kind().swap_remove(2) else {
        unreachable!()
    };
    let batch = CollisionBatch {
        dimension: 3,
        records: ByteBuf::new(),
        ..batch
    };
    assert!(batch.records::<DVec2>().is_err());
    assert!(snapshot::<DVec2>().points::<DVec3>().is_err());
}

#[test]
fn a_3d_record_keeps_its_three_components() {
    let c = crate::engine::CollisionRecord {
        i: 3,
        j: 9,
        ci: DVec3::new(0.3, -1.2, 0.5),
        cj: DVec3::new(-0.7, 0.1, 0.0),
        v0: 1.5e-4,
        sigma_hat: DVec3::new(0.6, 0.0, 0.8),
        time: 10.5,
        tau: 1.0,
        restitution: 0.9,
    };
    let w = WireRecord3::from_engine(&c, 10.0);
    let mut b = Vec::new();
    w.write(&mut b);
    assert_eq!(b.len(), blob::RECORD3_BYTES);
    assert_eq!(&b[32..36], &0.6f32.to_le_bytes());
    assert_eq!(WireRecord3::read(&b), w);
    assert!((w.sigma_hat() - c.sigma_hat).length() < 1e-6);
    assert_eq!((w.ci[2], w.dt), (0.5, 0.5));
}

#[test]
fn another_version_is_refused_in_one_line_naming_it() {
    let mut m = message(VERSION_3D, 1, Body::Snapshot(snapshot::<DVec3>()));
    m[4..6].copy_from_slice(&3u16.to_le_bytes());
    let e = decode(&m).expect_err("v3");
    assert_eq!(e, ProtocolError::Version { found: 3 });
    let line = e.to_string();
    assert!(line.contains("v3") && !line.contains('\n'), "{line}");
    assert!(encode(&header(3, Kind::Status, 0), &every_status()).is_err());
}

fn every_status() -> Body {
    Body::Status(Status {
        collisions: 0,
        rate: 0.0,
        elapsed: 0.0,
    })
}

#[test]
fn bodies_that_do_not_belong_to_their_version_are_refused() {
    // A 3D snapshot under a v1 header, a 2D one under v2, a 2D run start in v2.
    let e = encode(
        &header(1, Kind::Snapshot, 0),
        &Body::Snapshot(snapshot::<DVec3>()),
    );
    assert!(matches!(e, Err(ProtocolError::Encode(_))), "{e:?}");
    let e = encode(
        &header(2, Kind::Snapshot, 0),
        &Body::Snapshot(snapshot::<DVec2>()),
    );
    assert!(matches!(e, Err(ProtocolError::Encode(_))), "{e:?}");
    let mut m = message(VERSION_3D, 0, Body::RunStart(start(3)));
    m[HEADER_BYTES] = 2;
    let e = decode(&m).expect_err("2D in v2").to_string();
    assert!(e.contains("run_start") && e.contains("v2"), "{e}");
    // Cells are 2D: none in v2, either way.
    let mut c = message(VERSION_2D, 0, super::tests::cells());
    assert!(decode(&c).is_ok());
    c[4..6].copy_from_slice(&2u16.to_le_bytes());
    let e = decode(&c).expect_err("v2 cells").to_string();
    assert!(e.contains("2D only"), "{e}");
    assert!(encode(&header(2, Kind::Cells, 0), &super::tests::cells()).is_err());
}

/// What a ledger that took `first` makes of `then` (same key, same producer).
fn admitted(first: &[u8], then: &[u8], kind: Kind) -> (bool, Option<String>) {
    let mut ledger: Ledger<Audit> = Ledger::default();
    let fresh = |o: &Outcome| matches!(o, Outcome::Fresh { .. });
    assert!(fresh(
        &ledger.admit("gran/data/s/md/1/run_start", first).outcome
    ));
    let a = ledger.admit(&format!("gran/data/s/md/1/{}", kind.as_str()), then);
    (fresh(&a.outcome), a.line)
}

#[test]
fn a_message_of_the_other_version_than_its_run_start_is_rejected() {
    let v2_start = message(VERSION_3D, 0, Body::RunStart(start(3)));
    let v1_start = message(VERSION_2D, 0, Body::RunStart(start(2)));
    let v1_snap = message(VERSION_2D, 1, Body::Snapshot(snapshot::<DVec2>()));
    let v2_snap = message(VERSION_3D, 1, Body::Snapshot(snapshot::<DVec3>()));
    assert_eq!(admitted(&v2_start, &v2_snap, Kind::Snapshot), (true, None));
    assert_eq!(admitted(&v1_start, &v1_snap, Kind::Snapshot), (true, None));
    let (ok, line) = admitted(&v2_start, &v1_snap, Kind::Snapshot);
    let line = line.expect("a line");
    assert!(
        !ok && line.contains("a wire format v1 message in a 3D run"),
        "{line}"
    );
    assert!(!line.contains('\n'));
    let (ok, line) = admitted(&v1_start, &v2_snap, Kind::Snapshot);
    assert!(!ok && line.expect("a line").contains("v2 message in a 2D run"));
    // Bodies without a dimension too: a v1 run end in a 3D run.
    let end = message(VERSION_2D, 1, super::tests::run_end());
    assert!(!admitted(&v2_start, &end, Kind::RunEnd).0);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    /// Valid v2 messages with bytes of their bodies overwritten or cut: never a panic.
    #[test]
    fn mutated_v2_bodies_never_panic(
        which in 0usize..3,
        edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..12),
        cut in proptest::option::of(any::<usize>()),
    ) {
        let body = [
            Body::RunStart(start(3)),
            Body::Snapshot(snapshot::<DVec3>()),
            super::tests::cells(),
        ][which].clone();
        let version = if which == 2 { VERSION_2D } else { VERSION_3D };
        let mut bytes = message(version, 1, body);
        bytes[4..6].copy_from_slice(&VERSION_3D.to_le_bytes());
        let n = bytes.len() - HEADER_BYTES;
        for (at, v) in edits {
            bytes[HEADER_BYTES + at % n] = v;
        }
        if let Some(c) = cut {
            bytes.truncate(HEADER_BYTES + c % (n + 1));
        }
        let _ = decode(&bytes);
        let mut ledger: Ledger<Audit> = Ledger::default();
        ledger.admit("gran/data/s/md/1/run_start", &message(VERSION_3D, 0, Body::RunStart(start(3))));
        let _ = ledger.admit("gran/data/s/md/1/snapshot", &bytes);
    }
}
