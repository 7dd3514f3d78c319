//! The live analysis in Foxglove: a real `gran-node run --foxglove` and a Python client
//! speaking the Foxglove WebSocket protocol (subprotocol `foxglove.sdk.v1`), on loopback.

use crate::procs::{Proc, bin, finish, free_port, scene_file};
use std::path::Path;
use std::time::Duration;

/// `gran-node run SCENE --out DIR/out --foxglove ADDR` (log in DIR/run.log) and the Python
/// client against it with `client_args`; the run (to be finished) and the client's stdout,
/// once the client succeeded.
fn live_run_and_client(dir: &Path, scene: &Path, client_args: &[&str]) -> (Proc, String) {
    let addr = format!("127.0.0.1:{}", free_port());
    let log = std::fs::File::create(dir.join("run.log")).expect("log");
    let run = Proc(
        bin()
            .arg("run")
            .arg(scene)
            .arg("--out")
            .arg(dir.join("out"))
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
        .args(client_args)
        .output()
        .expect("python3 (.ci/run installs websockets and jsonschema)");
    let got = String::from_utf8_lossy(&client.stdout).to_string();
    assert!(
        client.status.success(),
        "client: {got}{}\nrun log:\n{}",
        String::from_utf8_lossy(&client.stderr),
        std::fs::read_to_string(dir.join("run.log")).unwrap_or_default()
    );
    (run, got)
}

#[test]
fn a_foxglove_client_receives_a_map_and_a_scalar_during_a_live_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    // About 3 M collisions (several seconds): long enough to connect and subscribe.
    let scene = scene_file(dir.path(), "live", 200.0, 1.0);
    let (run, got) = live_run_and_client(dir.path(), &scene, &[]);
    assert!(
        got.contains("gran/analysis/live/md/0/map/") && got.contains("scalars/live/md/0"),
        "{got}"
    );
    let out = finish(run, Duration::from_secs(300));
    assert!(out.status.success(), "run: {:?}", out.status);
}

/// A 3D run's full snapshots reach a live Foxglove client as `foxglove.PointCloud`: N
/// points of x, y, z (float32), all inside the box [0, L)^3; the recording has none of it.
#[test]
fn a_foxglove_client_receives_a_3d_runs_particles_as_a_point_cloud() {
    let dir = tempfile::tempdir().expect("tempdir");
    // 4000 elastic spheres for tau 250 (1 M collisions, a few seconds), a snapshot
    // every tau 10; L = (N/n)^(1/3) = 43.09.
    let (n, density) = (4000u32, 0.05);
    let side = (f64::from(n) / density).cbrt();
    let scene = dir.path().join("live3.toml");
    std::fs::write(
        &scene,
        format!(
            "[scene]\nname = \"live3\"\nengine = \"md\"\ndimension = 3\ndensity = {density}\n\
             particles = {n}\nrestitution = 1.0\nwarmup_tau = 1.0\ntau_max = 250.0\n\
             snapshot_every = 10.0\ncollision_window = 10.0\nruns = 1\nseed = 7\n"
        ),
    )
    .expect("scene");
    let (run, got) = live_run_and_client(
        dir.path(),
        &scene,
        &["--points", &n.to_string(), &format!("{side:.6}")],
    );
    let out = dir.path().join("out");
    assert!(got.contains("particles/live3/md/0"), "{got}");
    let done = finish(run, Duration::from_secs(300));
    assert!(done.status.success(), "run: {:?}", done.status);
    // Live only: the recording holds no point cloud.
    let msgs = crate::procs::read_all(&out.join("recording.mcap"));
    assert!(
        msgs.iter().all(|m| !m.key.contains("particles")),
        "a particles key was recorded"
    );
    let mcap = std::fs::read(out.join("recording.mcap")).expect("recording");
    assert!(
        !mcap.windows(19).any(|w| w == b"foxglove.PointCloud"),
        "the recording names foxglove.PointCloud"
    );
}
