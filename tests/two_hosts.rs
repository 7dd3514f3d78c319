//! Across machines: two network namespaces joined by a veth pair (this test's own test
//! hosts, created and removed here; root and iproute2 needed, as in CI). The router and
//! the engine run on host A, the recorder and the live analyzer on host B, over TCP
//! between their addresses. A second test restarts the router mid-run.

use crate::procs::ip;
use crate::util::repo;
use gran_node::protocol::keys::RunKey;
use gran_node::protocol::stream::Audit;
use gran_node::{protocol, record};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Two namespaces and a veth pair, removed on drop.
pub struct Hosts {
    /// Host A's namespace (10.77.0.1).
    pub a: String,
    /// Host B's namespace (10.77.0.2).
    pub b: String,
}

impl Hosts {
    /// Host A has 10.77.0.1, host B 10.77.0.2, on a /30 link of their own; `test`
    /// tells apart the pairs of tests running at once.
    pub fn new(test: u32) -> Self {
        let tag = std::process::id() % 100_000;
        let (a, b) = (format!("gn-a-{tag}-{test}"), format!("gn-b-{tag}-{test}"));
        let (va, vb) = (format!("gva{tag}x{test}"), format!("gvb{tag}x{test}"));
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

impl Hosts {
    /// The recorder (into `file`) and the live analyzer (into `analysis`) on host B,
    /// clients of the router at `ep`, each stopping after one run.
    fn listeners(&self, ep: &str, file: &Path, analysis: &Path) -> (Child, Child) {
        let (file, analysis) = (
            file.to_str().expect("utf-8"),
            analysis.to_str().expect("utf-8"),
        );
        let rec = self.spawn(
            &self.b,
            &["record", "--connect", ep, "-o", file, "--runs", "1"],
        );
        let an = self.spawn(
            &self.b,
            &["analyze", "--connect", ep, "--runs", "1", "--out", analysis],
        );
        (rec, an)
    }

    /// `md --scene SCENE --wait-for record,analyze EXTRA...` on host A.
    fn engine(&self, ep: &str, scene: &str, extra: &[&str]) -> Child {
        let mut args = vec![
            "md",
            "--connect",
            ep,
            "--scene",
            scene,
            "--wait-for",
            "record,analyze",
        ];
        args.extend_from_slice(extra);
        self.spawn(&self.a, &args)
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
    let hosts = Hosts::new(0);
    let ep = "tcp/10.77.0.1:7447";
    let mut router = hosts.spawn(&hosts.a, &["router", "--listen", ep]);
    std::thread::sleep(Duration::from_millis(700));
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("two-hosts.mcap");
    let analysis = dir.path().join("analysis");
    let (rec, an) = hosts.listeners(ep, &file, &analysis);
    let md = hosts.engine(ep, "nodes/demo.toml", &[]);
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

fn text(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The router on host A is killed mid-run and started again 2 s later. Every node is
/// a client: they reconnect by themselves. The engine pauses publishing while its
/// --wait-for nodes are unreachable and resumes when they are back; what was in flight
/// when the router died may be lost, and then the recorder and the analyzer must say
/// so, naming the missing sequence numbers, exactly as an audit of the file finds.
#[test]
fn a_router_restarted_mid_run_is_rejoined_and_any_loss_is_reported() {
    let hosts = Hosts::new(1);
    let ep = "tcp/10.77.0.1:7447";
    let router = || hosts.spawn(&hosts.a, &["router", "--listen", ep]);
    let mut first = router();
    std::thread::sleep(Duration::from_millis(700));
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = crate::procs::scene_file(dir.path(), "restart", 200.0, 1.0);
    let file = dir.path().join("restart.mcap");
    let analysis = dir.path().join("analysis");
    let (rec, an) = hosts.listeners(ep, &file, &analysis);
    // A 1 MiB queue: the engine stalls soon after publishing pauses.
    let md = hosts.engine(ep, scene.to_str().expect("utf-8"), &["--queue-mib", "1"]);
    // Kill the router once the run is flowing: the recording (flushed every second)
    // holds more than 1 MB, i.e. a few snapshots of 16000 disks.
    let end = Instant::now() + Duration::from_secs(30);
    while std::fs::metadata(&file).map_or(0, |m| m.len()) < 1 << 20 {
        assert!(Instant::now() < end, "the run never got going");
        std::thread::sleep(Duration::from_millis(50));
    }
    let _ = first.kill();
    let _ = first.wait();
    std::thread::sleep(Duration::from_secs(2));
    let mut second = router();
    let md_out = wait(md, Duration::from_secs(120));
    let rec_out = wait(rec, Duration::from_secs(60));
    let an_out = wait(an, Duration::from_secs(60));
    let _ = second.kill();
    let _ = second.wait();
    let (me, re, ae) = (text(&md_out), text(&rec_out), text(&an_out));
    assert!(md_out.status.success(), "{me}");
    assert!(
        me.contains("publishing paused") && me.contains("publishing resumed"),
        "the engine neither paused nor resumed: {me}"
    );
    // The run ended normally (its engine was never taken for dead) ...
    let msgs = crate::procs::read_all(&file);
    let audit = crate::procs::audit(&msgs);
    assert!(audit.end.is_some(), "no run end recorded: {re}");
    assert!(!re.contains("engine is gone"), "{re}");
    // ... and the recorder's verdict is the file's, loss or not.
    match audit.verdict() {
        Ok(()) => assert!(rec_out.status.success(), "{re}"),
        Err(e) => {
            eprintln!("the recorder lost in the restart: {e}");
            assert_eq!(rec_out.status.code(), Some(1), "{re}");
            assert!(
                re.contains(&format!("run restart/md/0: {e}")),
                "{re}\nfile: {e}"
            );
        }
    }
    // The analyzer is another session: the router forwards each its own copy, so what
    // one lost in the restart the other may have got. Its verdict must be its own:
    // exit 0 exactly when its summary says complete, and a loss named on stderr.
    let summary = crate::procs::summary_of(&analysis, "restart/md");
    let complete = summary["complete"] == true;
    assert_eq!(an_out.status.success(), complete, "{ae}\n{summary}");
    if !complete {
        eprintln!("the analyzer lost in the restart: {}", summary["missing"]);
        assert!(
            ae.contains("run restart/md/0: "),
            "the analyzer hid the loss: {ae}"
        );
    }
}
