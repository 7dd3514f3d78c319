//! Security across machines: nodes listen on loopback unless told otherwise; the TLS
//! router of `nodes/zenoh/router-tls.json5` (certificates made by the shipped
//! `make-certs.sh`, in a folder of the test's own) carries a whole run for engine,
//! recorder and analyzer logged in with the shipped client configs; its access rules
//! let an analyzer read data but publish only analysis results; a wrong password, a
//! foreign certificate authority or plain TCP are refused at once, in one clear line.

use crate::procs::{Proc, finish, free_port, ip, read_all, summary_of};
use crate::util::repo;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};
use zenoh::Wait;

/// Certificates and users of a TLS router, made by `nodes/zenoh/make-certs.sh`.
pub(crate) struct Certs {
    dir: tempfile::TempDir,
}

impl Certs {
    /// Runs `make-certs.sh certs` in a folder of its own.
    pub(crate) fn new() -> Self {
        let dir = tempfile::tempdir().expect("tempdir");
        let out = Command::new("sh")
            .arg(repo("nodes/zenoh/make-certs.sh"))
            .arg("certs")
            .current_dir(dir.path())
            .output()
            .expect("sh");
        assert!(
            out.status.success(),
            "make-certs.sh (needs openssl): {}",
            String::from_utf8_lossy(&out.stderr)
        );
        Self { dir }
    }

    /// The folder holding `certs/`.
    pub fn path(&self) -> &Path {
        self.dir.path()
    }

    /// The node `args` run from the certificates' folder (the configs name `certs/...`).
    fn spawn(&self, args: &[&str]) -> Proc {
        let child = Command::new(env!("CARGO_BIN_EXE_gran-node"))
            .args(args)
            .current_dir(self.path())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn");
        Proc(child)
    }

    /// A TLS router on a free loopback port; returns it and the endpoint clients use
    /// (`localhost`, a name in its certificate).
    fn router(&self) -> (Proc, String) {
        let port = free_port();
        let mut r = self.spawn(&[
            "router",
            "--config",
            &certs_config(self, "router"),
            "--listen",
            &format!("tls/127.0.0.1:{port}"),
        ]);
        let line = first_line(&mut r);
        assert!(line.contains("listening on tls/"), "router: {line}");
        (r, format!("tls/localhost:{port}"))
    }

    /// A session logged in as `role` (engine, analyzer, recorder) with its shipped config.
    fn session(&self, role: &str, ep: &str) -> zenoh::Session {
        let mut c = zenoh::Config::from_file(certs_config(self, role)).expect("config");
        c.insert_json5("connect/endpoints", &format!("[\"{ep}\"]"))
            .expect("connect");
        zenoh::open(c).wait().expect("log in")
    }
}

/// The config `make-certs.sh` wrote for `role` (its random password filled in).
fn certs_config(certs: &Certs, role: &str) -> String {
    let p = certs.path().join(format!("certs/{role}-tls.json5"));
    p.to_str().expect("utf-8").to_string()
}

/// The password `make-certs.sh` gave `role` (from its users.txt).
fn password(certs: &Certs, role: &str) -> String {
    let users = std::fs::read_to_string(certs.path().join("certs/users.txt")).expect("users");
    let line = users
        .lines()
        .find(|l| l.starts_with(&format!("{role}:")))
        .expect("role in users.txt");
    line[role.len() + 1..].to_string()
}

/// The first line a node prints on stdout (a router prints where it listens once up).
fn first_line(node: &mut Proc) -> String {
    let mut line = String::new();
    let stdout = node.0.stdout.take().expect("stdout");
    std::io::BufRead::read_line(&mut std::io::BufReader::new(stdout), &mut line).expect("read");
    line
}

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn a_tls_router_with_logins_and_access_rules_carries_a_whole_run() {
    let certs = Certs::new();
    let (_router, ep) = certs.router();
    let file = certs.path().join("secure.mcap");
    let out = certs.path().join("analysis");
    let (file_s, out_s) = (file.to_str().expect("utf-8"), out.to_str().expect("utf-8"));
    let (rc, ac, ec) = (
        certs_config(&certs, "recorder"),
        certs_config(&certs, "analyzer"),
        certs_config(&certs, "engine"),
    );
    let rec = certs.spawn(&[
        "record",
        "--config",
        &rc,
        "--connect",
        &ep,
        "-o",
        file_s,
        "--runs",
        "1",
    ]);
    let an = certs.spawn(&[
        "analyze",
        "--config",
        &ac,
        "--connect",
        &ep,
        "--runs",
        "1",
        "--out",
        out_s,
    ]);
    let scene = repo("nodes/demo.toml");
    let md = certs.spawn(&[
        "md",
        "--config",
        &ec,
        "--connect",
        &ep,
        "--scene",
        scene.to_str().expect("utf-8"),
        "--wait-for",
        "record,analyze",
        "--rejoin",
        "3",
    ]);
    // The engine ends only once both listeners acknowledged: the analyzer's
    // acknowledgement is on gran/analysis/**, the only plane it may publish on.
    let m = finish(md, Duration::from_secs(60));
    assert!(m.status.success(), "{}", err(&m));
    let r = finish(rec, Duration::from_secs(30));
    assert!(r.status.success(), "{}", err(&r));
    let a = finish(an, Duration::from_secs(30));
    assert!(a.status.success(), "{}", err(&a));
    crate::procs::audit(&read_all(&file))
        .verdict()
        .expect("the whole run recorded over TLS");
    assert_eq!(summary_of(&out, "demo/md")["complete"], true);
}

/// Waits for the next sample on `sub` (at most 5 s).
fn next(
    sub: &zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
) -> String {
    sub.recv_timeout(Duration::from_secs(5))
        .expect("channel")
        .map(|s| s.key_expr().as_str().to_string())
        .unwrap_or_else(|| "nothing".into())
}

#[test]
fn the_access_rules_let_an_analyzer_read_data_and_publish_only_analysis() {
    let certs = Certs::new();
    let (_router, ep) = certs.router();
    let (engine, analyzer, recorder) = (
        certs.session("engine", &ep),
        certs.session("analyzer", &ep),
        certs.session("recorder", &ep),
    );
    let everything = recorder.declare_subscriber("gran/**").wait().expect("sub");
    let data = analyzer
        .declare_subscriber("gran/data/**")
        .wait()
        .expect("sub");
    // Not on the analyzer's list: its subscription to acknowledgements gets nothing.
    let acks = analyzer
        .declare_subscriber("gran/ack/**")
        .wait()
        .expect("sub");
    std::thread::sleep(Duration::from_millis(500));
    // Through the router only (a session also delivers to its own subscribers).
    let put = |s: &zenoh::Session, k: &str| {
        s.put(k, vec![1u8])
            .allowed_destination(zenoh::sample::Locality::Remote)
            .wait()
            .expect("put")
    };
    // One publisher's puts arrive in order: a denied put, then an allowed one; if the
    // denied one got through, it would be the first to arrive.
    put(&engine, "gran/data/acl/md/0/status");
    assert_eq!(
        next(&data),
        "gran/data/acl/md/0/status",
        "the analyzer reads data"
    );
    assert_eq!(next(&everything), "gran/data/acl/md/0/status");
    for denied in [
        "gran/data/acl/md/0/snapshot",
        "gran/meta/acl/md/0",
        "gran/ack/acl/md/0/record/x",
    ] {
        put(&analyzer, denied);
        put(&analyzer, "gran/analysis/acl/md/summary");
        assert_eq!(
            next(&everything),
            "gran/analysis/acl/md/summary",
            "the analyzer's put on {denied} was let through"
        );
    }
    // Engines may not publish analysis results either.
    put(&engine, "gran/analysis/acl/md/summary");
    put(&engine, "gran/data/acl/md/0/run_end");
    assert_eq!(next(&everything), "gran/data/acl/md/0/run_end");
    put(&recorder, "gran/ack/acl/md/0/record/r-1");
    put(&engine, "gran/data/acl/md/0/collisions");
    assert_eq!(next(&data), "gran/data/acl/md/0/run_end");
    assert_eq!(next(&data), "gran/data/acl/md/0/collisions");
    assert!(
        matches!(acks.try_recv(), Ok(None)),
        "the analyzer heard an acknowledgement"
    );
    // Metadata for late joiners: the engine answers the analyzer, not the recorder.
    let _meta = engine
        .declare_queryable("gran/meta/acl/md/0")
        .callback(|q| {
            let _ = q.reply(q.key_expr().clone(), vec![7u8]).wait();
        })
        .wait()
        .expect("queryable");
    std::thread::sleep(Duration::from_millis(300));
    let answers = |s: &zenoh::Session| {
        s.get("gran/meta/acl/md/0")
            .timeout(Duration::from_secs(2))
            .wait()
            .expect("get")
            .iter()
            .filter(|r| r.result().is_ok())
            .count()
    };
    assert_eq!(
        answers(&analyzer),
        1,
        "the analyzer gets the run's metadata"
    );
    assert_eq!(answers(&recorder), 0, "the recorder may not query");
}

#[test]
fn wrong_credentials_a_foreign_authority_and_plain_tcp_are_refused_in_one_line() {
    let certs = Certs::new();
    let (_router, ep) = certs.router();
    let write = |name: &str, from: &str, to: &str| -> PathBuf {
        let text = std::fs::read_to_string(certs_config(&certs, "analyzer")).expect("config");
        assert!(text.contains(from), "{from}");
        let p = certs.path().join(name);
        std::fs::write(&p, text.replace(from, to)).expect("write");
        p
    };
    let wrong_password = write("wrong.json5", &password(&certs, "analyzer"), "guess");
    let other = certs.path().join("other");
    std::fs::create_dir(&other).expect("mkdir");
    let made = Command::new("sh")
        .arg(repo("nodes/zenoh/make-certs.sh"))
        .arg("certs")
        .current_dir(&other)
        .output()
        .expect("sh");
    assert!(made.status.success());
    let ca = certs.path().join("certs/ca.pem");
    let other_ca = certs.path().join("other/certs/ca.pem");
    let (ca, other_ca) = (
        ca.to_str().expect("utf-8"),
        other_ca.to_str().expect("utf-8"),
    );
    let foreign_ca = write("foreign.json5", ca, other_ca);
    let port = ep.rsplit(':').next().expect("port");
    let plain = format!("tcp/127.0.0.1:{port}");
    for (cfg, endpoint) in [
        (wrong_password.clone(), ep.as_str()),
        (foreign_ca.clone(), ep.as_str()),
        (
            PathBuf::from(certs_config(&certs, "analyzer")),
            plain.as_str(),
        ),
    ] {
        let start = Instant::now();
        let out_dir = certs.path().join("never");
        let o = finish(
            certs.spawn(&[
                "analyze",
                "--config",
                cfg.to_str().expect("utf-8"),
                "--connect",
                endpoint,
                "--runs",
                "1",
                "--out",
                out_dir.to_str().expect("utf-8"),
            ]),
            Duration::from_secs(20),
        );
        let e = err(&o);
        assert_eq!(o.status.code(), Some(1), "{e}");
        assert_eq!(e.trim().lines().count(), 1, "one line: {e}");
        assert!(
            e.contains(&format!(
                "router at {endpoint} answered but refused this node"
            )) && e.contains(cfg.file_name().expect("name").to_str().expect("utf-8")),
            "{e}"
        );
        assert!(!e.contains("panicked"), "{e}");
        // Refused at once, not retried in silence (the bound is the test's patience).
        assert!(start.elapsed() < Duration::from_secs(20));
    }
}

/// A network namespace of its own, deleted on drop: the default port 7447 is free
/// there, and it has an interface besides loopback (10.78.0.1) that a router must not use.
struct Netns(String);

impl Drop for Netns {
    fn drop(&mut self) {
        let _ = Command::new("ip").args(["netns", "del", &self.0]).output();
    }
}

impl Netns {
    fn new(tag: &str) -> Self {
        let ns = format!("gn-{tag}-{}", std::process::id() % 100_000);
        ip(&["netns", "add", &ns]);
        let me = Self(ns.clone());
        let (a, b) = (format!("{tag}0"), format!("{tag}1"));
        ip(&["-n", &ns, "link", "set", "lo", "up"]);
        ip(&[
            "-n", &ns, "link", "add", &a, "type", "veth", "peer", "name", &b,
        ]);
        ip(&["-n", &ns, "addr", "add", "10.78.0.1/24", "dev", &a]);
        ip(&["-n", &ns, "link", "set", &a, "up"]);
        ip(&["-n", &ns, "link", "set", &b, "up"]);
        me
    }

    /// `gran-node ARGS` inside the namespace.
    fn spawn(&self, args: &[&str]) -> Proc {
        let child = Command::new("ip")
            .args(["netns", "exec", &self.0, env!("CARGO_BIN_EXE_gran-node")])
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn in the namespace");
        Proc(child)
    }
}

#[test]
fn by_default_a_router_listens_on_loopback_only() {
    let ns = Netns::new("lo");
    let mut child = ns.spawn(&["router"]);
    let line = first_line(&mut child);
    assert!(
        line.contains("listening on tcp/127.0.0.1:7447") && !line.contains("10.78.0.1"),
        "{line}"
    );
    assert_eq!(line.matches("tcp/").count(), 1, "{line}");
}

#[test]
fn a_router_whose_config_names_no_listen_endpoint_is_not_reachable_on_another_interface() {
    // Zenoh's own default for a router is tcp/[::]:7447, every interface: a config
    // without `listen` must not get it.
    let ns = Netns::new("cf");
    let dir = tempfile::tempdir().expect("tempdir");
    let cfg = dir.path().join("router-no-listen.json5");
    std::fs::write(&cfg, "{ mode: \"router\" }\n").expect("config");
    let mut router = ns.spawn(&["router", "--config", cfg.to_str().expect("utf-8")]);
    let line = first_line(&mut router);
    assert!(line.contains("listening on tcp/127.0.0.1:7447"), "{line}");
    assert_eq!(line.matches("tcp/").count(), 1, "{line}");
    // From the namespace itself, through the second interface's address: refused.
    let demo = repo("recordings/demo.mcap");
    let replay = |ep: &str| {
        let demo = demo.to_str().expect("utf-8");
        finish(
            ns.spawn(&["replay", demo, "--connect", ep]),
            Duration::from_secs(30),
        )
    };
    let o = replay("tcp/10.78.0.1:7447");
    let e = err(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("tcp/10.78.0.1:7447"), "{e}");
    // Through loopback, the same router answers.
    let o = replay("tcp/127.0.0.1:7447");
    assert!(o.status.success(), "{}", err(&o));
    drop(dir);
}

#[test]
fn each_login_may_declare_presence_only_as_its_own_role() {
    // Engines on gran/alive/md|dsmc/**, the analyzer on gran/alive/analyze/**, the
    // recorder on gran/alive/record/**; everyone may watch gran/alive/**. An analyzer
    // must not pose as a recorder (an engine waiting for `record` would take it for one).
    let certs = Certs::new();
    let (_router, ep) = certs.router();
    let watcher = certs.session("engine", &ep);
    let seen = watcher
        .liveliness()
        .declare_subscriber("gran/alive/**")
        .wait()
        .expect("watch");
    std::thread::sleep(Duration::from_millis(300));
    let cases = [
        ("analyzer", "gran/alive/record/pose", false),
        ("analyzer", "gran/alive/md/pose", false),
        ("recorder", "gran/alive/analyze/pose", false),
        ("engine", "gran/alive/record/pose2", false),
        ("analyzer", "gran/alive/analyze/a-1", true),
        ("recorder", "gran/alive/record/r-1", true),
        ("engine", "gran/alive/dsmc/s-0-1", true),
    ];
    for (role, key, allowed) in cases {
        let s = certs.session(role, &ep);
        let _t = s.liveliness().declare_token(key).wait().expect("token");
        // A denied token is never seen; an allowed one is, within a second.
        let got = seen
            .recv_timeout(Duration::from_millis(1500))
            .expect("channel");
        let got = got.map(|x| x.key_expr().as_str().to_string());
        if allowed {
            assert_eq!(got.as_deref(), Some(key), "{role} on {key}");
        } else {
            assert!(got.is_none(), "{role} declared {key}: {got:?}");
        }
        s.close().wait().ok();
        // Drain the token's end.
        while let Ok(Some(_)) = seen.recv_timeout(Duration::from_millis(300)) {}
    }
}

#[test]
fn make_certs_writes_random_passwords_readable_by_the_owner_only() {
    use std::os::unix::fs::PermissionsExt;
    let (a, b) = (Certs::new(), Certs::new());
    for role in ["engine", "analyzer", "recorder"] {
        let (pa, pb) = (password(&a, role), password(&b, role));
        assert_eq!(pa.len(), 32, "{pa}");
        assert_ne!(pa, pb, "{role}: the same password twice");
        assert!(!pa.contains("change-me"));
        let cfg = std::fs::read_to_string(certs_config(&a, role)).expect("config");
        assert!(cfg.contains(&pa), "{role}'s config lacks its password");
    }
    for f in [
        "certs-ca/ca.key",
        "certs/router.key",
        "certs/users.txt",
        "certs/engine-tls.json5",
        "certs/router-tls.json5",
    ] {
        let mode = std::fs::metadata(a.path().join(f))
            .expect("file")
            .permissions()
            .mode();
        assert_eq!(mode & 0o077, 0, "{f} is readable by others: {mode:o}");
    }
    // The authority's key is never in the folder that goes to the cluster.
    assert!(!a.path().join("certs/ca.key").exists());
}

/// `make-certs.sh ARGS` in `dir`: its output.
fn make_certs(dir: &Path, args: &[&str]) -> Output {
    Command::new("sh")
        .arg(repo("nodes/zenoh/make-certs.sh"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("sh")
}

#[test]
fn make_certs_refuses_to_replace_an_authority_and_names_a_bad_host() {
    let a = Certs::new();
    let ca = || std::fs::read(a.path().join("certs/ca.pem")).expect("ca.pem");
    let (before, users) = (ca(), password(&a, "engine"));
    let again = make_certs(a.path(), &["certs"]);
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(!again.status.success(), "a rerun replaced the authority");
    assert!(
        err.contains("certs exists") && err.contains("--force"),
        "{err}"
    );
    assert_eq!(
        (ca(), password(&a, "engine")),
        (before.clone(), users.clone())
    );
    let forced = make_certs(a.path(), &["--force", "certs", "router.example.org"]);
    assert!(
        forced.status.success(),
        "{}",
        String::from_utf8_lossy(&forced.stderr)
    );
    assert_ne!(ca(), before, "--force made no new authority");
    assert_ne!(password(&a, "engine"), users);
    // A host that is no name: refused with a word, nothing written.
    let fresh = tempfile::tempdir().expect("tmp");
    for bad in ["bad host", "a,b", "ex@mple.org", "::zz"] {
        let o = make_certs(fresh.path(), &["certs", bad]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{bad}: accepted");
        assert!(err.contains(&format!("host '{bad}'")), "{bad}: {err}");
        assert!(!fresh.path().join("certs").exists(), "{bad}: wrote certs/");
    }
    // What openssl itself refuses is shown in its own words; nothing is left behind.
    let o = make_certs(fresh.path(), &["certs", "999.999.1.1"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("bad ip address"),
        "{err}"
    );
    let left: Vec<_> = std::fs::read_dir(fresh.path()).expect("dir").collect();
    assert!(left.is_empty(), "{left:?}");
}
