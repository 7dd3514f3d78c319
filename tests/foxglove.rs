//! The live analysis in Foxglove: a real `gran-node run --foxglove` and a Python client
//! speaking the Foxglove WebSocket protocol (subprotocol `foxglove.sdk.v1`), on loopback.

use crate::procs::{Proc, bin, finish, free_port, scene_file};
use std::time::Duration;

#[test]
fn a_foxglove_client_receives_a_map_and_a_scalar_during_a_live_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    // About 3 M collisions (several seconds): long enough to connect and subscribe.
    let scene = scene_file(dir.path(), "live", 200.0, 1.0);
    let port = free_port();
    let addr = format!("127.0.0.1:{port}");
    let log = std::fs::File::create(dir.path().join("run.log")).expect("log");
    let run = Proc(
        bin()
            .arg("run")
            .arg(&scene)
            .arg("--out")
            .arg(dir.path().join("out"))
            .args(["--foxglove", &addr])
            .stdout(log.try_clone().expect("log"))
            .stderr(log)
            .spawn()
            .expect("run"),
    );
    let client = std::process::Command::new("python3")
        .arg(crate::util::repo("tests/python/foxglove_client.py"))
        .arg(format!("ws://{addr}"))
        .arg("60")
        .output()
        .expect("python3 (.ci/run installs websockets and jsonschema)");
    let got = String::from_utf8_lossy(&client.stdout).to_string();
    assert!(
        client.status.success(),
        "client: {got}{}\nrun log:\n{}",
        String::from_utf8_lossy(&client.stderr),
        std::fs::read_to_string(dir.path().join("run.log")).unwrap_or_default()
    );
    assert!(
        got.contains("gran/analysis/live/md/0/map/") && got.contains("scalars/live/md/0"),
        "{got}"
    );
    let out = finish(run, Duration::from_secs(300));
    assert!(out.status.success(), "run: {:?}", out.status);
}
