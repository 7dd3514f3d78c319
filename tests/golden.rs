//! The MD engine's output, byte for byte, against golden files: the guard every speed
//! change to the engine must pass (renumbering disks or reordering state must not change
//! one event).
//!
//! `tests/data/golden/<scene>/md/` holds what `gran-node md --offline --out` wrote for
//! `small-hcs` (20 runs), `collapse` (it collapses at tau 5.5) and `small-elastic` at the
//! commit that added them; the MD engine, its parameters and its writer are unchanged since
//! bc80919 (`git diff bc80919 -- src/engine/md src/node/md.rs src/config` shows only moves of
//! code), so these are bc80919's outputs too. CSVs must match exactly; JSON reports too, except their
//! wall-time and rate fields.

use crate::procs::bin;
use crate::util::repo;

/// A run report without the fields that measure the machine.
fn without_timing(text: &str) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(text).expect("json");
    let o = v.as_object_mut().expect("object");
    for k in ["wall_seconds", "collisions_per_second"] {
        assert!(o.remove(k).is_some(), "no {k} in {text}");
    }
    v
}

#[test]
fn md_offline_output_matches_the_golden_files() {
    let dir = tempfile::tempdir().expect("tempdir");
    for (scene, code) in [("small-hcs", 0), ("collapse", 3), ("small-elastic", 0)] {
        let o = bin()
            .args(["md", "--offline", "--scene"])
            .arg(repo(&format!("nodes/{scene}.toml")))
            .arg("--out")
            .arg(dir.path())
            .output()
            .expect("md");
        assert_eq!(
            o.status.code(),
            Some(code),
            "{scene}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let want = repo(&format!("tests/data/golden/{scene}/md"));
        let got = dir.path().join(scene).join("md");
        let mut names: Vec<_> = std::fs::read_dir(&want)
            .expect("golden dir")
            .map(|e| e.expect("entry").file_name())
            .collect();
        names.sort();
        assert!(!names.is_empty(), "{}", want.display());
        let written = std::fs::read_dir(&got).expect("output dir").count();
        assert_eq!(written, names.len(), "{scene}: files written");
        for n in names {
            let (a, b) = (want.join(&n), got.join(&n));
            let (a, b) = (
                std::fs::read_to_string(&a).expect("golden"),
                std::fs::read_to_string(&b).unwrap_or_else(|_| panic!("{} missing", b.display())),
            );
            if n.to_string_lossy().ends_with(".json") {
                assert_eq!(without_timing(&a), without_timing(&b), "{scene}/{n:?}");
            } else {
                assert!(a == b, "{scene}/{n:?} differs from the golden file");
            }
        }
    }
}
