//! Test harness for the bus: child processes of the binary, a router per test on a free
//! loopback port, client sessions, reading recordings back, scene files on the fly.

use crate::util::repo;
use gran_node::protocol::keys::RunKey;
use gran_node::protocol::stream::Audit;
use gran_node::{protocol, record};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// A child process killed when dropped.
pub struct Proc(pub Child);

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

pub fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_gran-node"));
    c.current_dir(repo(""));
    c
}

pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .expect("bind")
        .local_addr()
        .expect("addr")
        .port()
}

/// A router on a fresh loopback port; returns it and its endpoint.
pub fn router() -> (Proc, String) {
    router_with(&format!("tcp/127.0.0.1:{}", free_port()))
}

/// A router listening on `ep` (which may carry link options after `#`).
pub fn router_with(ep: &str) -> (Proc, String) {
    let child = bin()
        .args(["router", "--listen", ep])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("router");
    std::thread::sleep(Duration::from_millis(500));
    (Proc(child), ep.to_string())
}

pub fn spawn(args: &[&str]) -> Proc {
    Proc(
        bin()
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn"),
    )
}

/// Waits for a child to exit (at most `limit`), then returns its output.
pub fn finish(mut p: Proc, limit: Duration) -> Output {
    let end = Instant::now() + limit;
    let mut timed_out = false;
    while p.0.try_wait().expect("wait").is_none() {
        if Instant::now() >= end {
            timed_out = true;
            let _ = p.0.kill();
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let child = std::mem::replace(&mut p.0, bin().arg("--version").spawn().expect("dummy"));
    let out = child.wait_with_output().expect("output");
    assert!(
        !timed_out,
        "process did not exit within {limit:?} (killed); its stderr:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Kills a child and returns what it printed.
pub fn kill(mut p: Proc) -> Output {
    let _ = p.0.kill();
    let child = std::mem::replace(&mut p.0, bin().arg("--version").spawn().expect("dummy"));
    child.wait_with_output().expect("output")
}

pub fn read_all(path: &std::path::Path) -> Vec<record::Recorded> {
    let f = std::fs::File::open(path).expect("recording");
    record::read(std::io::BufReader::new(f))
        .collect::<Result<_, _>>()
        .expect("readable")
}

pub fn audit(msgs: &[record::Recorded]) -> Audit {
    let mut a = Audit::default();
    for m in msgs {
        if RunKey::parse_data(&m.key).is_some() {
            let (h, b) = protocol::decode(&m.data).expect("decodes");
            a.add(&h, &b, &m.data);
        }
    }
    a
}

/// A client session of the router at `ep`.
pub fn client(ep: &str) -> zenoh::Session {
    use zenoh::Wait;
    let mut cfg = zenoh::Config::default();
    cfg.insert_json5("mode", "\"client\"").expect("mode");
    cfg.insert_json5("connect/endpoints", &format!("[\"{ep}\"]"))
        .expect("connect");
    cfg.insert_json5("scouting/multicast/enabled", "false")
        .expect("scouting");
    zenoh::open(cfg).wait().expect("open")
}

/// A one-run MD scene file `name` in `dir`: n = 0.05, L = 80 lambda_H (N = 16000).
pub fn scene_file(
    dir: &std::path::Path,
    name: &str,
    tau_max: f64,
    every: f64,
) -> std::path::PathBuf {
    let p = dir.join(format!("{name}.toml"));
    let text = format!(
        "[scene]\nname = \"{name}\"\nengine = \"md\"\ndensity = 0.05\nbox_mfp = 80.0\n\
         restitution = 0.9\nwarmup_tau = 1.0\ntau_max = {tau_max:.1}\nsnapshot_every = {every}\n\
         collision_window = 5.0\nruns = 1\nseed = 3\n"
    );
    std::fs::write(&p, text).expect("scene file");
    p
}

/// `gran-node record --connect EP -o FILE EXTRA...`.
pub fn recorder(ep: &str, file: &str, extra: &[&str]) -> Proc {
    let mut args = vec!["record", "--connect", ep, "-o", file];
    args.extend_from_slice(extra);
    spawn(&args)
}

/// `gran-node analyze --connect EP --runs 2 --out OUT`: a live analyzer of two runs.
pub fn live_analyzer(ep: &str, out: &std::path::Path) -> Proc {
    let out = out.to_str().expect("utf-8");
    spawn(&["analyze", "--connect", ep, "--runs", "2", "--out", out])
}

/// `gran-node md --connect EP --scene SCENE --wait-for ROLE --rejoin 3`: a waited-for
/// node that goes away stops the run after 3 s (30 s by default).
pub fn engine(ep: &str, scene: &str, role: &str) -> Proc {
    spawn(&[
        "md",
        "--connect",
        ep,
        "--scene",
        scene,
        "--wait-for",
        role,
        "--rejoin",
        "3",
    ])
}

/// Waits (at most `limit`) until `audit` says its run arrived complete; panics with
/// `what` and the audit's verdict otherwise.
pub fn wait_complete(audit: &std::sync::Mutex<Audit>, limit: Duration, what: &str) {
    let end = Instant::now() + limit;
    while audit.lock().expect("audit").verdict().is_err() && Instant::now() < end {
        std::thread::sleep(Duration::from_millis(100));
    }
    if let Err(e) = audit.lock().expect("audit").verdict() {
        panic!("{what}: {e}");
    }
}

/// `gran-node analyze --input FILE --out OUT`, which must succeed.
pub fn analyze_file(file: &std::path::Path, out: &std::path::Path) {
    let o = bin()
        .args([
            "analyze",
            "--input",
            file.to_str().expect("utf-8"),
            "--out",
            out.to_str().expect("utf-8"),
        ])
        .output()
        .expect("analyze");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The `summary.json` the analyzer wrote for `group` ("scene/engine") under `out`.
pub fn summary_of(out: &std::path::Path, group: &str) -> serde_json::Value {
    let p = out.join(group).join("summary.json");
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&text).expect("json")
}

/// Runs `ip ARGS` (iproute2), for the tests' own network namespaces; panics on failure.
pub fn ip(args: &[&str]) {
    let out = Command::new("ip")
        .args(args)
        .output()
        .expect("ip (iproute2) on PATH");
    assert!(
        out.status.success(),
        "ip {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}
