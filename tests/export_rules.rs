//! `gran-node export`'s rules on real recordings written here: the copy the analysis uses
//! is the one exported, a run too large for the memory budget is refused before anything
//! is allocated for it, overlapping parts are refused (never zero-filled), `--out
//! NAME.ext` is one file for one run and refuses several without leaving anything
//! behind, and files appear only when whole.

use crate::procs::bin;
use crate::util::repo;
use gran_node::protocol::keys::{Id, RunKey};
use gran_node::protocol::{Body, Header, Kind, RunStart, decode, encode};
use gran_node::record::Recorder;
use std::path::Path;

/// `gran-node export FILE --format FORMAT --out OUT EXTRA...`.
fn export(file: &Path, format: &str, out: &Path, extra: &[&str]) -> std::process::Output {
    bin()
        .arg("export")
        .arg(file)
        .args(["--format", format, "--out"])
        .arg(out)
        .args(extra)
        .output()
        .expect("export")
}

fn key(scene: &str) -> RunKey {
    RunKey {
        scene: Id::new("scene", scene).expect("id"),
        engine: Id::new("engine", "md").expect("id"),
        run: 0,
    }
}

/// Writes `messages` (encoded, in order) into a recording at `path` under run key `rk`.
fn record(path: &Path, rk: &RunKey, messages: &[Vec<u8>]) {
    let f = std::io::BufWriter::new(std::fs::File::create(path).expect("file"));
    let mut rec = Recorder::new(f, &Default::default()).expect("recorder");
    for (k, m) in messages.iter().enumerate() {
        let (h, _) = decode(m).expect("decode");
        rec.write(&rk.data(h.kind), m, k as u64 + 1, k as u64 + 1)
            .expect("write");
    }
    rec.finish().expect("finish");
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn the_clean_copy_is_exported_not_the_killed_one_that_came_first() {
    let dir = tempfile::tempdir().expect("tempdir");
    // Copy 1 was killed after half its messages (no run end); copy 2 ran to the end.
    let killed = crate::bodies::md_run("nodes/small-elastic.toml", 1, 1);
    let clean = crate::bodies::md_run("nodes/small-elastic.toml", 2, 1);
    let whole = clean
        .iter()
        .filter(|m| decode(m).expect("d").0.kind == Kind::Snapshot)
        .count();
    let mut all: Vec<Vec<u8>> = killed[..killed.len() / 2].to_vec();
    all.extend(clean);
    let file = dir.path().join("two.mcap");
    record(&file, &key("small-elastic"), &all);
    let out = dir.path().join("run.xyz");
    let o = export(&file, "extxyz", &out, &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let frames = std::fs::read_to_string(&out)
        .expect("xyz")
        .matches("Lattice=")
        .count();
    // Every snapshot of this scene is one part (N = 1000), so frames = snapshots.
    assert_eq!(frames, whole, "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("messages of other copies"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn a_run_over_the_memory_budget_is_refused_with_one_line_and_nothing_allocated() {
    let dir = tempfile::tempdir().expect("tempdir");
    // A run start declaring 5 * 10^7 particles (the most a run start may declare: 3.2 GB
    // to join two frames) against a budget of 1 GiB.
    let start = RunStart {
        scene: "huge".into(),
        particles: 50_000_000,
        box_side: (5e7f64 / 0.05).sqrt(),
        ..crate::wire::start()
    };
    let h = |kind, seq| Header {
        version: 1,
        kind,
        run: 0,
        producer: 9,
        seq,
        tau: 0.0,
        wall_ns: 0,
    };
    let msgs = vec![encode(&h(Kind::RunStart, 0), &Body::RunStart(start)).expect("encode")];
    let file = dir.path().join("huge.mcap");
    record(&file, &key("huge"), &msgs);
    let out = dir.path().join("out");
    let o = export(&file, "gsd", &out, &["--max-memory", "1"]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let lines: Vec<_> = err.lines().filter(|l| l.contains("--max-memory")).collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(
        lines[0].contains("huge/md/0") && lines[0].contains("50000000 particles"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_dir(&out).expect("out").count(),
        0,
        "nothing written"
    );
    // The child never allocated the frames: its peak memory stayed far below 3.2 GB.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: getrusage fills the struct it is given.
    assert_eq!(unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut u) }, 0);
    assert!(
        u.ru_maxrss < 1_000_000,
        "children's peak RSS {} KiB",
        u.ru_maxrss
    );
}

#[test]
fn overlapping_parts_are_refused_never_zero_filled() {
    let dir = tempfile::tempdir().expect("tempdir");
    let start = RunStart {
        scene: "ov".into(),
        particles: 4,
        box_side: 20.0,
        ..crate::wire::start()
    };
    let h = |kind, seq| Header {
        version: 1,
        kind,
        run: 0,
        producer: 5,
        seq,
        tau: 0.0,
        wall_ns: 0,
    };
    // Two parts of 2 particles each, the second starting at particle 1: together they
    // "fill" 4 slots but particle 3 never came.
    let part = |first: u32, part: u32| {
        let Body::Snapshot(mut s) = crate::bodies::snapshot(0, 4, {
            let v: Vec<f64> = vec![1.0, 3.0, 5.0, 5.0, 0.1, 0.2, 0.3, 0.4];
            v.iter().flat_map(|x| x.to_le_bytes()).collect()
        }) else {
            unreachable!()
        };
        (s.first, s.part, s.parts) = (first, part, 2);
        Body::Snapshot(s)
    };
    let msgs = vec![
        encode(&h(Kind::RunStart, 0), &Body::RunStart(start)).expect("encode"),
        encode(&h(Kind::Snapshot, 1), &part(0, 0)).expect("encode"),
        encode(&h(Kind::Snapshot, 2), &part(1, 1)).expect("encode"),
    ];
    let file = dir.path().join("ov.mcap");
    record(&file, &key("ov"), &msgs);
    let out = dir.path().join("ov.xyz");
    let o = export(&file, "extxyz", &out, &[]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("0 frames") && err.contains("1 refused"),
        "{err}"
    );
    assert!(!out.exists(), "no file for no frame");
}

#[test]
fn an_out_name_with_the_extension_is_one_file_and_refuses_two_runs_leaving_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let demo = repo("recordings/demo.mcap");
    // One run matches: NAME.gsd is that file (no folder of that name).
    let one = dir.path().join("demo.gsd");
    let o = export(&demo, "gsd", &one, &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(one.is_file(), "demo.gsd is a file");
    // Two runs (two scenes) match: refused with one line, exit 2, nothing left behind.
    let file = dir.path().join("two.mcap");
    {
        let f = std::io::BufWriter::new(std::fs::File::create(&file).expect("file"));
        let mut rec = Recorder::new(f, &Default::default()).expect("recorder");
        let mut seq = 0;
        for scene in ["small-elastic", "small-hcs"] {
            for m in crate::bodies::md_run(&format!("nodes/{scene}.toml"), 1, 1) {
                let (h, _) = decode(&m).expect("decode");
                seq += 1;
                rec.write(&key(scene).data(h.kind), &m, seq, seq)
                    .expect("write");
            }
        }
        rec.finish().expect("finish");
    }
    let out = dir.path().join("sub");
    std::fs::create_dir(&out).expect("dir");
    let target = out.join("both.gsd");
    let o = export(&file, "gsd", &target, &[]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("2 runs match"), "{err}");
    let left: Vec<_> = std::fs::read_dir(&out)
        .expect("dir")
        .map(|e| e.expect("e").file_name())
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}
