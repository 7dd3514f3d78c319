//! Codec tests: round trips, the pinned header layout, and every rejection path.

use super::blob::{self, Record, WireRecord};
use super::*;
use proptest::prelude::*;
use serde_bytes::ByteBuf;

fn header(kind: Kind) -> Header {
    Header {
        version: VERSION_2D,
        kind,
        run: 7,
        producer: 0x0102_0304_0506_0708,
        seq: 42,
        tau: -2.5,
        wall_ns: 99,
    }
}

fn snapshot() -> Body {
    let pos = vec![glam::DVec2::new(1.0, 2.0), glam::DVec2::new(3.5, 4.25)];
    let vel = vec![glam::DVec2::new(-0.1, 0.2), glam::DVec2::new(1e-300, -7.0)];
    Body::Snapshot(Snapshot {
        index: -3,
        time: 12.5,
        collisions: 1000,
        elastic: 1,
        velocity_scale: 0.5,
        energy_scale: 0.25,
        particles: 2,
        first: 0,
        part: 0,
        parts: 1,
        data: ByteBuf::from(blob::encode_snapshot(&pos, &vel)),
        dimension: 2,
    })
}

#[test]
fn header_layout_is_pinned() {
    let bytes = encode(
        &header(Kind::Status),
        &Body::Status(Status {
            collisions: 1,
            rate: 2.0,
            elapsed: 3.0,
        }),
    )
    .expect("encode");
    assert_eq!(&bytes[0..4], b"GRAN");
    assert_eq!(&bytes[4..6], &1u16.to_le_bytes());
    assert_eq!(&bytes[6..8], &4u16.to_le_bytes());
    assert_eq!(&bytes[8..12], &7u32.to_le_bytes());
    assert_eq!(&bytes[12..20], &0x0102_0304_0506_0708u64.to_le_bytes());
    assert_eq!(&bytes[20..28], &42u64.to_le_bytes());
    assert_eq!(&bytes[28..36], &(-2.5f64).to_le_bytes());
    assert_eq!(&bytes[36..44], &99u64.to_le_bytes());
    // Status body: three fixed-width numbers.
    assert_eq!(bytes.len(), HEADER_BYTES + 24);
}

/// A valid run start of run 1 (2D).
pub(super) fn run_start() -> RunStart {
    RunStart {
        scene: "s".into(),
        engine: "md".into(),
        run: 1,
        seed: 5,
        particles: 2,
        box_side: 10.0,
        restitution: 0.9,
        snapshot_every: 1.0,
        collision_window: 5.0,
        record_probability: 1.0,
        software: "0.1.0".into(),
        meta_json: "{}".into(),
        dimension: 2,
    }
}

/// A valid reduced snapshot (on the analysis grid).
pub(super) fn cells() -> Body {
    Body::Cells(Cells {
        index: 2,
        time: 1.5,
        collisions: 10,
        elastic: 0,
        velocity_scale: 1.0,
        particles: 2,
        grid: blob::CELL_GRID as u32,
        sums: ByteBuf::from(vec![
            0u8;
            blob::CELL_GRID * blob::CELL_GRID * blob::CELL_BYTES
        ]),
    })
}

/// A valid run end.
pub(super) fn run_end() -> Body {
    Body::RunEnd(RunEnd {
        outcome: 0,
        collisions: 9,
        snapshots: 2,
        batches: 1,
        checksum: 77,
        tc_fraction: 0.0,
        diagnostic: String::new(),
    })
}

/// One valid body of every kind (cells on the analysis grid).
pub(super) fn every_kind() -> Vec<Body> {
    vec![
        Body::RunStart(run_start()),
        snapshot(),
        Body::CollisionBatch(CollisionBatch {
            interval: 4,
            time0: 1.0,
            probability: 1.0,
            collisions: 1,
            part: 0,
            parts: 1,
            records: ByteBuf::from(vec![0u8; blob::RECORD_BYTES]),
            dimension: 2,
        }),
        Body::Status(Status {
            collisions: 9,
            rate: 1e6,
            elapsed: 0.5,
        }),
        run_end(),
        cells(),
    ]
}

#[test]
fn every_kind_round_trips() {
    for b in every_kind() {
        let h = Header {
            kind: b.kind(),
            ..header(b.kind())
        };
        let bytes = encode(&h, &b).expect("encode");
        assert_eq!(decode(&bytes).expect("decode"), (h, b));
    }
}

#[test]
fn snapshot_data_is_bit_identical_after_the_round_trip() {
    let Body::Snapshot(s) = snapshot() else {
        unreachable!()
    };
    let (pos, vel) = s.points::<glam::DVec2>().expect("2D");
    assert_eq!(pos[1].y.to_bits(), 4.25f64.to_bits());
    assert_eq!(vel[1].x.to_bits(), 1e-300f64.to_bits());
}

#[test]
fn collision_records_keep_f32_precision() {
    let c = crate::engine::CollisionRecord {
        i: 3,
        j: 70000,
        ci: glam::DVec2::new(0.3, -1.2),
        cj: glam::DVec2::new(-0.7, 0.1),
        v0: 1.5e-4,
        sigma_hat: glam::DVec2::new(0.6, 0.8),
        time: 1234.5,
        tau: 3.0,
        restitution: 0.9,
    };
    let w = WireRecord::from_engine(&c, 1200.0);
    let mut b = Vec::new();
    w.write(&mut b);
    assert_eq!(b.len(), blob::RECORD_BYTES);
    let r = WireRecord::read(&b);
    assert_eq!(r, w);
    assert_eq!((r.i, r.j), (3, 70000));
    assert!((r.sigma_hat() - c.sigma_hat).length() < 1e-6);
    assert!((f64::from(r.dt) - 34.5).abs() < 1e-5);
    assert!((f64::from(r.v0) / 1.5e-4 - 1.0).abs() < 1e-6);
}

#[test]
fn rejections_name_what_is_wrong() {
    let good = encode(&header(Kind::Snapshot), &snapshot()).expect("encode");
    assert_eq!(decode(&good[..10]), Err(ProtocolError::Short(10)));
    let mut m = good.clone();
    m[0] = b'X';
    assert!(matches!(decode(&m), Err(ProtocolError::Magic(_))));
    let mut v = good.clone();
    v[4..6].copy_from_slice(&9u16.to_le_bytes());
    assert_eq!(decode(&v), Err(ProtocolError::Version { found: 9 }));
    assert!(
        ProtocolError::Version { found: 9 }
            .to_string()
            .contains("v9")
    );
    let mut k = good.clone();
    k[6..8].copy_from_slice(&77u16.to_le_bytes());
    assert_eq!(decode(&k), Err(ProtocolError::Kind(77)));
    let mut t = good.clone();
    t.push(0);
    assert_eq!(decode(&t), Err(ProtocolError::Trailing(1, "snapshot")));
    let cut = &good[..good.len() - 3];
    assert!(matches!(
        decode(cut),
        Err(ProtocolError::Body {
            kind: "snapshot",
            ..
        })
    ));
    assert!(matches!(
        decode(&vec![0u8; MAX_MESSAGE + 1]),
        Err(ProtocolError::TooLarge(_))
    ));
}

#[test]
fn inconsistent_blobs_are_rejected() {
    let Body::Snapshot(mut s) = snapshot() else {
        unreachable!()
    };
    s.data.push(0);
    let bytes = encode(&header(Kind::Snapshot), &Body::Snapshot(s.clone())).expect("encode");
    assert!(matches!(decode(&bytes), Err(ProtocolError::Body { .. })));
    s.data.pop();
    s.particles = 1;
    let bytes = encode(&header(Kind::Snapshot), &Body::Snapshot(s)).expect("encode");
    assert!(matches!(decode(&bytes), Err(ProtocolError::Body { .. })));
}

#[test]
fn checksum_ignores_wall_clock_only() {
    let a = encode(&header(Kind::Snapshot), &snapshot()).expect("encode");
    let b = encode(
        &Header {
            wall_ns: 12345,
            ..header(Kind::Snapshot)
        },
        &snapshot(),
    )
    .expect("e");
    let c = encode(
        &Header {
            seq: 43,
            ..header(Kind::Snapshot)
        },
        &snapshot(),
    )
    .expect("e");
    assert_eq!(message_hash(&a), message_hash(&b));
    assert_ne!(message_hash(&a), message_hash(&c));
    let (ha, hc) = (message_hash(&a), message_hash(&c));
    assert_ne!(
        fold_checksum(fold_checksum(0, ha), hc),
        fold_checksum(fold_checksum(0, hc), ha)
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        let _ = decode(&bytes);
    }

    #[test]
    fn arbitrary_bodies_after_a_valid_header_never_panic(
        kind in 1u16..=6,
        tail in proptest::collection::vec(any::<u8>(), 0..256),
    ) {
        let mut bytes = encode(&header(Kind::Status), &Body::Status(Status {
            collisions: 0, rate: 0.0, elapsed: 0.0,
        })).expect("encode");
        bytes.truncate(HEADER_BYTES);
        bytes[6..8].copy_from_slice(&kind.to_le_bytes());
        bytes.extend(tail);
        let _ = decode(&bytes);
    }

    /// Valid messages of every kind with bytes of their bodies overwritten (sizes,
    /// counts, indices, floats are all in there), truncated or extended: decoding and
    /// admission by a ledger that has a run start never panic (the analysis of what
    /// is admitted is fuzzed the same way in tests/trust.rs).
    #[test]
    fn mutated_bodies_of_every_kind_never_panic(
        which in 0usize..6,
        edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..12),
        cut in proptest::option::of(any::<usize>()),
        extra in proptest::collection::vec(any::<u8>(), 0..16),
    ) {
        use super::ledger::Ledger;
        let start = &every_kind()[0];
        let mut ledger: Ledger<super::stream::Audit> = Ledger::default();
        let start_bytes = encode(&Header { seq: 0, ..header(Kind::RunStart) }, start).expect("encode");
        ledger.admit("gran/data/s/md/7/run_start", &start_bytes);
        let body = &every_kind()[which];
        let mut bytes = encode(&Header { seq: 1, ..header(body.kind()) }, body).expect("encode");
        let n = bytes.len() - HEADER_BYTES;
        for (at, v) in edits {
            bytes[HEADER_BYTES + at % n] = v;
        }
        if let Some(c) = cut {
            bytes.truncate(HEADER_BYTES + c % (n + 1));
        }
        bytes.extend(extra);
        let _ = decode(&bytes);
        let key = format!("gran/data/s/md/7/{}", body.kind().as_str());
        let _ = ledger.admit(&key, &bytes);
        let _ = ledger.verdicts();
    }
}
