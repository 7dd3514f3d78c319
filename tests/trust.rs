//! Trust, in-process: hostile bytes never panic or allocate what they declare, a run
//! has one identity (scene, engine, run, producer) and is counted once, duplicates are
//! dropped and said, and only a checked run end of a started run counts.

use gran_node::analysis::Analyzer;
use gran_node::analysis::summary::summary;
use gran_node::protocol::ledger::{HELD_BUDGET, Ledger, Outcome};
use gran_node::protocol::stream::Audit;
use gran_node::protocol::{self, Body, Cells, Header, Kind, encode};
use serde_bytes::ByteBuf;

/// The messages of run 0 of `nodes/demo.toml` (N = 1000, tau 20) from producer `p`.
pub fn demo_run(producer: u64) -> Vec<Vec<u8>> {
    demo_run_with(producer, 1)
}

/// The same, with full dumps every `full_every` snapshots (cells messages between).
pub fn demo_run_with(producer: u64, full_every: u32) -> Vec<Vec<u8>> {
    crate::bodies::md_run("nodes/demo.toml", producer, full_every)
}

/// The data key of a message of the demo run.
pub fn key(m: &[u8]) -> String {
    let h = protocol::decode_header(m).expect("header");
    format!("gran/data/demo/md/0/{}", h.kind.as_str())
}

fn header(kind: Kind, producer: u64, seq: u64) -> Header {
    Header {
        version: 1,
        kind,
        run: 0,
        producer,
        seq,
        tau: 0.0,
        wall_ns: 0,
    }
}

fn analyzed(streams: &[&[Vec<u8>]]) -> Analyzer {
    let mut an = Analyzer::default();
    let longest = streams.iter().map(|s| s.len()).max().unwrap_or(0);
    // Interleaved, as two publishers on one bus would be.
    for k in 0..longest {
        for s in streams {
            if let Some(m) = s.get(k) {
                an.add(&key(m), m);
            }
        }
    }
    an
}

fn summary_text(an: &Analyzer) -> String {
    let g = an.groups();
    let runs = g.get(&("demo".into(), "md".into())).expect("demo group");
    summary("demo", "md", runs).to_json()
}

#[test]
fn a_cells_body_declaring_a_huge_grid_is_an_error_not_a_panic() {
    // The 93-byte reproduction: a cells header and a body declaring grid = 0xFFFFFFFF
    // with zero-length sums; (grid as usize).pow(2) * 40 overflowed.
    let body = Body::Cells(Cells {
        index: 0,
        time: 0.0,
        collisions: 0,
        elastic: 0,
        velocity_scale: 1.0,
        particles: 1000,
        grid: u32::MAX,
        sums: ByteBuf::new(),
    });
    let bytes = encode(&header(Kind::Cells, 1, 1), &body).expect("encode");
    assert_eq!(bytes.len(), 93);
    let e = protocol::decode(&bytes).expect_err("must not decode");
    assert!(e.to_string().contains("grid = 4294967295"), "{e}");
    let mut l: Ledger<Audit> = Ledger::default();
    let adm = l.admit("gran/data/evil/md/0/cells", &bytes);
    assert!(matches!(adm.outcome, Outcome::Rejected));
    let line = adm.line.expect("named");
    assert!(
        line.contains("gran/data/evil/md/0/cells") && line.contains("grid"),
        "{line}"
    );
}

#[test]
fn a_stray_run_end_counts_for_nothing_and_is_reported() {
    // seq 2^40, no run start: it must not count as a finished run, and no audit may
    // walk 0..2^40 (this test would not finish).
    let end = crate::bodies::run_end(0);
    let bytes = encode(&header(Kind::RunEnd, 9, 1 << 40), &end).expect("encode");
    let mut an = Analyzer::default();
    match an.add("gran/data/demo/md/0/run_end", &bytes).outcome {
        Outcome::Fresh { counted_end, .. } => assert!(!counted_end, "a stray end counted"),
        o => panic!("{o:?}"),
    }
    assert!(
        an.groups().is_empty(),
        "a run without a start entered the analysis"
    );
    let v = an.ledger.verdicts();
    assert_eq!(v.len(), 1);
    assert!(v[0].verdict.contains("no run start"), "{:?}", v[0]);
    assert!(
        v[0].verdict
            .contains(&format!("{} messages missing", 1u64 << 40)),
        "{:?}",
        v[0]
    );
    // The real run, arriving after it, is the one analysed, and it counts.
    let real = demo_run(1);
    let mut counted = 0;
    for m in &real {
        if let Outcome::Fresh {
            counted_end: true, ..
        } = an.add(&key(m), m).outcome
        {
            counted += 1;
        }
    }
    assert_eq!(counted, 1);
    assert_eq!(summary_text(&an), summary_text(&analyzed(&[&real])));
}

#[test]
fn two_copies_of_one_run_are_kept_apart_and_counted_once() {
    // The same replica from two producers (a retried job, a second `md --scene S`):
    // today's bug counted every collision twice (g_contact_elastic 2.074 against 1.037).
    let (a, b) = (demo_run(1), demo_run(2));
    let alone = analyzed(&[&a]);
    let both = analyzed(&[&a, &b]);
    assert_eq!(summary_text(&both), summary_text(&alone));
    let g = |an: &Analyzer| {
        let v: serde_json::Value = serde_json::from_str(&summary_text(an)).expect("json");
        v["g_contact_hcs"].as_f64().expect("g")
    };
    assert!(
        (g(&both) / g(&alone) - 1.0).abs() < 1e-12,
        "{} vs {}",
        g(&both),
        g(&alone)
    );
    let v = both.ledger.verdicts();
    assert_eq!(v.len(), 2, "{v:?}");
    assert!(v[0].used && v[0].complete && v[0].producer == format!("{:016x}", 1));
    assert!(!v[1].used && v[1].complete, "{v:?}");
    assert!(
        both.ledger
            .lines("")
            .iter()
            .any(|l| l.contains("another copy (producer 0000000000000002)")),
        "{:?}",
        both.ledger.lines("")
    );
}

#[test]
fn the_first_whole_copy_stands_for_the_run() {
    // An incomplete copy seen first (a killed attempt) gives way to the whole retry.
    let (a, b) = (demo_run(1), demo_run(2));
    let cut = &a[..a.len() / 2];
    let an = analyzed(&[cut, &b]);
    let v = an.ledger.verdicts();
    assert!(v[0].used && v[0].producer == format!("{:016x}", 2), "{v:?}");
    assert_eq!(summary_text(&an), summary_text(&analyzed(&[&b])));
}

#[test]
fn a_rejected_message_makes_no_copy_and_no_run() {
    // Snapshots waiting for their run starts, each on a run key of its own, until the
    // budget of held bytes is spent: every one past it is rejected and leaves nothing
    // behind (no copy, no run key in the verdicts), only its count.
    let n = 250_000u32;
    let data = vec![0u8; n as usize * 32];
    let mut an = Analyzer::default();
    let mut admitted = 0;
    for k in 0..40u64 {
        let body = crate::bodies::snapshot(0, n, data.clone());
        let bytes = encode(&header(Kind::Snapshot, k + 1, 1), &body).expect("encode");
        let adm = an.add(&format!("gran/data/big{k}/md/0/snapshot"), &bytes);
        if let Outcome::Fresh { .. } = adm.outcome {
            admitted += 1;
        }
    }
    assert!(admitted < 40, "the budget never bit");
    assert_eq!(
        an.ledger.verdicts().len(),
        admitted,
        "rejected messages made copies"
    );
    assert_eq!(an.ledger.rejects.total(), 40 - admitted as u64);
}

#[test]
fn duplicates_of_a_sequence_number_are_dropped_and_said() {
    let a = demo_run(1);
    let twice: Vec<Vec<u8>> = a.iter().flat_map(|m| [m.clone(), m.clone()]).collect();
    let an = analyzed(&[&twice]);
    assert_eq!(summary_text(&an), summary_text(&analyzed(&[&a])));
    let data = a.iter().filter(|m| !key(m).ends_with("/status")).count();
    let v = an.ledger.verdicts();
    assert_eq!(v.len(), 1);
    assert!(v[0].complete, "{v:?}");
    assert_eq!(v[0].verdict, format!("complete; {data} duplicates dropped"));
}

#[test]
fn run_starts_are_checked() {
    let a = demo_run(1);
    let (h, b) = protocol::decode(&a[0]).expect("start");
    let Body::RunStart(good) = b else {
        panic!("first message is the run start")
    };
    type Edit = fn(&mut protocol::RunStart);
    let cases: [(&str, Edit); 6] = [
        ("collision_window", |s| s.collision_window = 0.0),
        ("snapshot_every", |s| s.snapshot_every = 0.0),
        ("box_side", |s| s.box_side = f64::NAN),
        ("particles", |s| s.particles = u32::MAX),
        ("record_probability", |s| s.record_probability = 1.5),
        ("run start names", |s| s.scene = "other".into()),
    ];
    for (what, edit) in cases {
        let mut s = good.clone();
        edit(&mut s);
        let bytes = encode(&h, &Body::RunStart(s)).expect("encode");
        let mut l: Ledger<Audit> = Ledger::default();
        let adm = l.admit("gran/data/demo/md/0/run_start", &bytes);
        assert!(matches!(adm.outcome, Outcome::Rejected), "{what}");
        let line = adm.line.expect("named");
        assert!(
            line.contains(what) || line.contains("float"),
            "{what}: {line}"
        );
    }
}

#[test]
fn indices_off_the_wire_are_checked_against_the_run_start() {
    let a = demo_run(1);
    let mut l: Ledger<Audit> = Ledger::default();
    l.admit(&key(&a[0]), &a[0]);
    let snap = |index: i64, particles: u32| crate::bodies::snapshot(index, particles, vec![0; 32]);
    for (seq, body, why) in [
        (1000, snap(i64::MAX, 1000), "outside the run's"),
        (1001, snap(-1 << 40, 1000), "outside the run's"),
        (1002, snap(3, 7), "particles, the run start says 1000"),
    ] {
        let bytes = encode(&header(Kind::Snapshot, 1, seq), &body).expect("encode");
        let adm = l.admit("gran/data/demo/md/0/snapshot", &bytes);
        assert!(matches!(adm.outcome, Outcome::Rejected), "{why}");
        assert_eq!(l.rejects.total(), seq - 999);
        // Named once per producer and kind: only the first of them has a line.
        assert_eq!(adm.line.is_some(), seq == 1000);
    }
    assert!(
        l.rejects
            .summary()
            .expect("summary")
            .contains("3 messages rejected (snapshot 3)")
    );
}

#[test]
fn snapshots_waiting_for_a_run_start_are_bounded_in_bytes() {
    // 40 snapshots of 8 MB each, all before any run start (a replay from tau > 0):
    // at most HELD_BUDGET of them are held, the rest rejected.
    let n = 250_000u32;
    let data = ByteBuf::from(vec![0u8; n as usize * 32]);
    let mut an = Analyzer::default();
    let mut held = 0;
    for k in 0..40u64 {
        let body = crate::bodies::snapshot(k as i64, n, data.to_vec());
        let bytes = encode(&header(Kind::Snapshot, 5, k + 1), &body).expect("encode");
        if let Outcome::Fresh { .. } = an.add("gran/data/big/md/0/snapshot", &bytes).outcome {
            held += data.len();
        }
    }
    assert!(held <= HELD_BUDGET, "{held} bytes held");
    assert!(
        held + data.len() > HELD_BUDGET,
        "rejected too early: {held}"
    );
    assert_eq!(an.ledger.rejects.total(), 40 - (held / data.len()) as u64);
}

#[test]
fn a_recording_with_a_huge_record_length_is_an_error_not_an_allocation() {
    // MCAP magic, then a header record declaring 2^40 bytes.
    let mut bytes = gran_node::record::MCAP_MAGIC.to_vec();
    bytes.push(0x01);
    bytes.extend_from_slice(&(1u64 << 40).to_le_bytes());
    bytes.extend_from_slice(&[0u8; 64]);
    let first = gran_node::record::read(std::io::Cursor::new(bytes)).next();
    let e = match first {
        Some(Err(e)) => e.to_string(),
        other => panic!("{other:?}"),
    };
    assert!(
        e.to_lowercase().contains("length") || e.contains("limit"),
        "{e}"
    );
}

/// Two copies of the demo run with reduced snapshots, made once.
type Messages2 = (Vec<Vec<u8>>, Vec<Vec<u8>>);
static RUNS: std::sync::LazyLock<Messages2> =
    std::sync::LazyLock::new(|| (demo_run_with(1, 5), demo_run_with(2, 5)));

proptest::proptest! {
    #![proptest_config(proptest::test_runner::Config { cases: 300, ..Default::default() })]

    /// A real run (every kind: run start, full and reduced snapshots, collision batches,
    /// status, run end) with bytes of some messages' bodies overwritten, cut or
    /// extended: the analysis and its summary never panic, and an untouched copy of
    /// the run from another producer beside it keeps its numbers.
    #[test]
    fn a_real_run_with_mutated_bodies_never_panics_the_analysis(
        edits in proptest::collection::vec((proptest::prelude::any::<usize>(), proptest::prelude::any::<usize>(), proptest::prelude::any::<u8>()), 1..20),
        cut in proptest::option::of((proptest::prelude::any::<usize>(), proptest::prelude::any::<usize>())),
    ) {
        let (clean, mut bad) = RUNS.clone();
        for (which, at, v) in edits {
            let m = &mut bad[which % clean.len()];
            let n = m.len() - protocol::HEADER_BYTES;
            if n > 0 {
                m[protocol::HEADER_BYTES + at % n] = v;
            }
        }
        if let Some((which, at)) = cut {
            let m = &mut bad[which % clean.len()];
            let keep = protocol::HEADER_BYTES + at % (m.len() - protocol::HEADER_BYTES + 1);
            m.truncate(keep);
        }
        let an = analyzed(&[&clean, &bad]);
        let _ = an.ledger.verdicts();
        proptest::prop_assert_eq!(summary_text(&an), summary_text(&analyzed(&[&clean])));
    }
}
