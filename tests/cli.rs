//! The `gran-node` binary as a user runs it: real child processes.

use crate::util::repo;
use std::process::{Command, Output};

fn gran(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gran-node"))
        .args(args)
        .current_dir(repo(""))
        .output()
        .expect("spawn gran-node")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn every_subcommand_has_help() {
    let subs = [
        "md",
        "dsmc",
        "bench",
        "analyze",
        "router",
        "record",
        "replay",
        "info",
        "recover",
        "run",
        "export",
        "submit",
        "completions",
        "man",
    ];
    for sub in subs
        .iter()
        .map(|s| vec![*s, "--help"])
        .chain([vec!["--help"]])
    {
        let o = gran(&sub);
        assert!(o.status.success(), "{sub:?}");
        assert!(
            text(&o.stdout).contains("Usage"),
            "{sub:?}: {}",
            text(&o.stdout)
        );
    }
}

#[test]
fn md_runs_a_scene_and_writes_its_outputs() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().to_str().expect("utf-8 path");
    let o = gran(&[
        "md",
        "--offline",
        "--scene",
        "nodes/small-elastic.toml",
        "--out",
        out,
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let stdout = text(&o.stdout);
    assert!(
        stdout.contains("small-elastic run 0") && stdout.contains("completed"),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(dir.path().join("small-elastic/md/run-0.csv")).expect("csv");
    let scene = gran_node::config::load_scenes(repo("nodes/small-elastic.toml")).expect("scene");
    let s = &scene[0];
    let expected = ((s.warmup_tau + s.tau_max) / s.snapshot_every).round() as usize + 1;
    assert_eq!(
        csv.lines().count(),
        expected + 1,
        "header plus one row per snapshot"
    );
    let json =
        std::fs::read_to_string(dir.path().join("small-elastic/md/run-0.json")).expect("json");
    let v: serde_json::Value = serde_json::from_str(&json).expect("valid json");
    assert_eq!(v["outcome"], "completed");
}

#[test]
fn the_same_scene_twice_gives_identical_files() {
    let (a, b) = (
        tempfile::tempdir().expect("tempdir"),
        tempfile::tempdir().expect("tempdir"),
    );
    for d in [&a, &b] {
        let out = d.path().to_str().expect("utf-8 path");
        let o = gran(&[
            "md",
            "--offline",
            "--scene",
            "nodes/collapse-tc.toml",
            "--out",
            out,
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));
    }
    let read = |d: &tempfile::TempDir| {
        std::fs::read(d.path().join("collapse-tc/md/run-0.csv")).expect("csv")
    };
    assert_eq!(
        read(&a),
        read(&b),
        "per-snapshot CSV differs between identical runs"
    );
}

#[test]
fn a_bad_scene_fails_with_one_line_naming_file_and_key() {
    let o = gran(&[
        "md",
        "--scene",
        "tests/config/bad/restitution-above-one.toml",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("restitution-above-one.toml") && err.contains("scene.restitution"),
        "{err}"
    );
    let o = gran(&["md", "--scene", "nodes/small-elastic.toml", "--run", "7"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("--run 7"));
    let o = gran(&["md", "--scene", "nodes/does-not-exist.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("does-not-exist.toml"));
}

#[test]
fn a_collapsing_run_exits_3_with_the_diagnostic() {
    let o = gran(&["md", "--offline", "--scene", "nodes/collapse.toml"]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("inelastic collapse"));
}

#[test]
fn version_names_the_commit_and_completions_and_the_man_page_are_generated() {
    let o = gran(&["--version"]);
    assert_eq!(o.status.code(), Some(0));
    let v = text(&o.stdout);
    let head = Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .current_dir(repo(""))
        .output()
        .map(|o| text(&o.stdout).trim().to_string())
        .unwrap_or_default();
    // Built in this checkout: the commit is its HEAD (or says it was built outside git).
    assert!(
        v.starts_with("gran-node 0.")
            && (v.contains(&format!("commit {head}")) || v.contains("outside git")),
        "{v} (HEAD {head})"
    );
    for (shell, marker) in [
        ("bash", "complete -F"),
        ("zsh", "#compdef gran-node"),
        ("fish", "complete -c gran-node"),
    ] {
        let o = gran(&["completions", shell]);
        assert_eq!(o.status.code(), Some(0), "{shell}");
        let s = text(&o.stdout);
        assert!(
            s.contains(marker) && s.contains("submit") && s.contains("--scene"),
            "{shell}: {s:.200}"
        );
    }
    if Command::new("bash").arg("--version").output().is_ok() {
        // bash itself loads the script and completes a subcommand from it.
        let script = text(&gran(&["completions", "bash"]).stdout);
        let function = script
            .lines()
            .find_map(|l| l.trim().strip_prefix("complete -F "))
            .and_then(|r| r.split_whitespace().next())
            .expect("complete -F FUNCTION");
        let probe = format!(
            "{script}\nCOMP_WORDS=(gran-node ana); COMP_CWORD=1; COMP_LINE='gran-node ana'; COMP_POINT=13; {function} gran-node ana gran-node; echo \"${{COMPREPLY[@]}}\""
        );
        let o = Command::new("bash")
            .arg("-c")
            .arg(probe)
            .output()
            .expect("bash");
        assert!(
            text(&o.stdout).contains("analyze"),
            "{}{}",
            text(&o.stdout),
            text(&o.stderr)
        );
    }
    let o = gran(&["man"]);
    assert_eq!(o.status.code(), Some(0));
    let m = text(&o.stdout);
    assert!(
        m.starts_with(".ie") || m.contains(".TH gran-node"),
        "{m:.200}"
    );
    assert!(
        m.contains("submit") && m.contains("analyze"),
        "man page lists the subcommands"
    );
    if Command::new("man").arg("--version").output().is_ok() {
        let dir = tempfile::tempdir().expect("tempdir");
        let page = dir.path().join("gran-node.1");
        std::fs::write(&page, &o.stdout).unwrap();
        let r = Command::new("man")
            .arg("-l")
            .arg(&page)
            .env("MANPAGER", "cat")
            .env("COLUMNS", "100")
            .output()
            .expect("man");
        assert!(
            r.status.success() && text(&r.stdout).contains("gran-node"),
            "{}",
            text(&r.stderr)
        );
    }
}
