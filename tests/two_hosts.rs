//! Across machines: two network namespaces joined by a veth pair (this test's own test
//! hosts, created and removed here; root and iproute2 needed, as in CI). The router and
//! the engine run on host A, the recorder and the live analyzer on host B, over TCP
//! between their addresses.

use crate::util::repo;
use gran_node::protocol::keys::RunKey;
use gran_node::protocol::stream::Audit;
use gran_node::{protocol, record};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Two namespaces and a veth pair, removed on drop.
struct Hosts {
    a: String,
    b: String,
}

fn ip(args: &[&str]) {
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

impl Hosts {
    /// Host A has 10.77.0.1, host B 10.77.0.2, on a /30 link of their own.
    fn new() -> Self {
        let tag = std::process::id() % 100_000;
        let (a, b) = (format!("gn-a-{tag}"), format!("gn-b-{tag}"));
        let (va, vb) = (format!("gva{tag}"), format!("gvb{tag}"));
        ip(&["netns", "add", &a]);
        ip(&["netns", "add", &b]);
        let hosts = Self {
            a: a.clone(),
            b: b.clone(),
        };
        ip(&["link", "add", &va, "type", "veth", "peer", "name", &vb]);
        ip(&["link", "set", &va, "netns", &a]);
        ip(&["link", "set", &vb, "netns", &b]);
        for (ns, dev, addr) in [(&a, &va, "10.77.0.1/30"), (&b, &vb, "10.77.0.2/30")] {
            ip(&["-n", ns, "addr", "add", addr, "dev", dev]);
            ip(&["-n", ns, "link", "set", dev, "up"]);
            ip(&["-n", ns, "link", "set", "lo", "up"]);
        }
        hosts
    }

    fn spawn(&self, ns: &str, args: &[&str]) -> Child {
        Command::new("ip")
            .args(["netns", "exec", ns, env!("CARGO_BIN_EXE_gran-node")])
            .args(args)
            .current_dir(repo(""))
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn in namespace")
    }
}

impl Drop for Hosts {
    fn drop(&mut self) {
        for ns in [&self.a, &self.b] {
            let _ = Command::new("ip").args(["netns", "del", ns]).output();
        }
    }
}

fn wait(mut c: Child, limit: Duration) -> std::process::Output {
    let end = Instant::now() + limit;
    while c.try_wait().expect("wait").is_none() {
        if Instant::now() > end {
            let _ = c.kill();
            panic!("process did not exit within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    c.wait_with_output().expect("output")
}

#[test]
fn engine_on_one_host_recorder_and_analyzer_on_another_lose_nothing() {
    let hosts = Hosts::new();
    let ep = "tcp/10.77.0.1:7447";
    let mut router = hosts.spawn(&hosts.a, &["router", "--listen", ep]);
    std::thread::sleep(Duration::from_millis(700));
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("two-hosts.mcap");
    let rec = hosts.spawn(
        &hosts.b,
        &[
            "record",
            "--connect",
            ep,
            "-o",
            file.to_str().expect("utf-8"),
            "--runs",
            "1",
        ],
    );
    let analysis = dir.path().join("analysis");
    let an = hosts.spawn(
        &hosts.b,
        &[
            "analyze",
            "--connect",
            ep,
            "--runs",
            "1",
            "--out",
            analysis.to_str().expect("utf-8"),
        ],
    );
    let md = hosts.spawn(
        &hosts.a,
        &[
            "md",
            "--connect",
            ep,
            "--scene",
            "nodes/demo.toml",
            "--wait-for",
            "record,analyze",
        ],
    );
    let md_out = wait(md, Duration::from_secs(60));
    let rec_out = wait(rec, Duration::from_secs(30));
    let an_out = wait(an, Duration::from_secs(30));
    let _ = router.kill();
    let _ = router.wait();
    assert!(
        md_out.status.success(),
        "{}",
        String::from_utf8_lossy(&md_out.stderr)
    );
    assert!(
        rec_out.status.success(),
        "{}",
        String::from_utf8_lossy(&rec_out.stderr)
    );
    assert!(
        an_out.status.success(),
        "{}",
        String::from_utf8_lossy(&an_out.stderr)
    );
    // The analyzer on host B saw the whole run.
    let summary = crate::procs::summary_of(&analysis, "demo/md");
    assert_eq!(summary["complete"], true, "{summary}");
    assert_eq!(summary["runs"], 1, "{summary}");
    let f = std::fs::File::open(&file).expect("recording");
    let mut audit = Audit::default();
    for m in record::read(std::io::BufReader::new(f)) {
        let m = m.expect("readable");
        if RunKey::parse_data(&m.key).is_some() {
            let (h, b) = protocol::decode(&m.data).expect("decodes");
            audit.add(&h, &b, &m.data);
        }
    }
    audit.verdict().expect("nothing lost between the hosts");
}
