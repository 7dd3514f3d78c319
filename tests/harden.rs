//! Harden: what a user of the bus relies on without seeing it. Acknowledged means
//! durable (the listen-default and access-rule tests are in `security.rs`).

use crate::procs::{bin, finish, read_all, recorder, router, scene_file};
use std::time::Duration;

#[test]
fn a_run_the_recorder_acknowledged_survives_its_sigkill() {
    // The engine exits 0 only once the recorder acknowledged its run end; the recorder
    // acknowledges only after the run is in a closed chunk, synced. SIGKILL it at once:
    // `recover` finds the whole run (before, the last second of it was still in the open
    // chunk).
    let (_router, ep) = router();
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = scene_file(dir.path(), "durable", 10.0, 1.0);
    let file = dir.path().join("killed.mcap");
    let mut rec = recorder(&ep, file.to_str().expect("utf-8"), &[]);
    std::thread::sleep(Duration::from_millis(1000));
    let o = bin()
        .args([
            "md",
            "--connect",
            &ep,
            "--scene",
            scene.to_str().expect("utf-8"),
        ])
        .args(["--wait-for", "record"])
        .output()
        .expect("md");
    rec.0.kill().expect("SIGKILL the recorder");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let _ = rec.0.wait();
    let saved = dir.path().join("saved.mcap");
    let r = finish(
        crate::procs::spawn(&[
            "recover",
            file.to_str().expect("utf-8"),
            "-o",
            saved.to_str().expect("utf-8"),
        ]),
        Duration::from_secs(30),
    );
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let audit = crate::procs::audit(&read_all(&saved));
    audit
        .verdict()
        .expect("the acknowledged run is whole in the killed recorder's file");
}
