//! Bad input to every reader: damaged recordings (truncated, bit-flipped, another
//! schema) and Zenoh configs (missing, malformed). Each gives one line naming the input,
//! a non-zero exit and no panic.

use crate::procs::bin;
use crate::util::repo;

/// Runs the binary; returns (exit code, stderr).
fn run(args: &[&str]) -> (Option<i32>, String) {
    let o = bin().args(args).output().expect("spawn");
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn assert_one_line(code: Option<i32>, err: &str, names: &str) {
    assert!(matches!(code, Some(c) if c != 0), "exit {code:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("gran-node:"))
        .collect();
    assert_eq!(lines.len(), 1, "one error line: {err}");
    assert!(lines[0].contains(names), "the line names {names}: {err}");
}

/// The damaged variants of the demo recording.
fn damaged(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let good = std::fs::read(repo("recordings/demo.mcap")).expect("demo recording");
    let cut = dir.join("truncated.mcap");
    std::fs::write(&cut, &good[..good.len() / 2]).expect("write");
    let mut flipped = good.clone();
    for k in (good.len() / 3..good.len() / 3 + 64).step_by(7) {
        flipped[k] ^= 0x5a;
    }
    let flip = dir.join("bit-flipped.mcap");
    std::fs::write(&flip, &flipped).expect("write");
    // A valid MCAP file whose channel carries another schema.
    let other = dir.join("other-schema.mcap");
    let mut w = mcap::Writer::new(std::io::BufWriter::new(
        std::fs::File::create(&other).expect("create"),
    ))
    .expect("writer");
    let schema = w.add_schema("foo.Bar", "protobuf", b"").expect("schema");
    let ch = w
        .add_channel(
            schema,
            "gran/data/x/md/0/snapshot",
            "protobuf",
            &Default::default(),
        )
        .expect("channel");
    w.write_to_known_channel(
        &mcap::records::MessageHeader {
            channel_id: ch,
            sequence: 0,
            log_time: 0,
            publish_time: 0,
        },
        b"not a gran-node message",
    )
    .expect("message");
    w.finish().expect("finish");
    vec![cut, flip, other]
}

#[test]
fn damaged_recordings_are_one_line_errors_naming_the_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    for f in damaged(dir.path()) {
        let name = f.to_str().expect("utf-8");
        let out = dir.path().join("out");
        for args in [
            vec!["info", name],
            vec![
                "analyze",
                "--input",
                name,
                "--out",
                out.to_str().expect("utf-8"),
            ],
        ] {
            let (code, err) = run(&args);
            assert_one_line(code, &err, name);
        }
    }
}

#[test]
fn bad_zenoh_configs_are_one_line_errors_naming_the_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let broken = dir.path().join("broken.json5");
    std::fs::write(&broken, "{ mode: \"client\", connect: { endpoints: [ }").expect("write");
    let wrong = dir.path().join("wrong.json5");
    std::fs::write(&wrong, "{ mode: \"sideways\" }").expect("write");
    let missing = dir.path().join("missing.json5");
    for f in [&broken, &wrong, &missing] {
        let name = f.to_str().expect("utf-8");
        for node in ["router", "record"] {
            let rec = dir.path().join("x.mcap");
            let mut args = vec![node, "--config", name];
            if node == "record" {
                args.extend(["-o", rec.to_str().expect("utf-8")]);
            }
            let (code, err) = run(&args);
            assert_eq!(code, Some(2), "{node} {name}: {err}");
            assert_one_line(code, &err, name);
        }
    }
}
