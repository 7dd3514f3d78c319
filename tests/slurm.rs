//! `gran-node submit` on a real Slurm: a one-node cluster of this test's own (munged,
//! slurmctld, slurmd from Debian's slurm-wlm and munge, started here and stopped at the
//! end), job arrays through `sbatch`, states read back through `scontrol`.

use crate::procs::{Proc, bin};
use crate::util::repo;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// A one-node Slurm cluster for one test; with `hosts`, slurmctld (and everything this
/// test runs) on host A and slurmd, so the tasks, on host B.
struct Cluster {
    conf: PathBuf,
    ns: Option<String>,
    _dir: tempfile::TempDir,
    _daemons: Vec<Proc>,
}

/// `cmd` in network namespace `ns` (or here). `nsenter --net`, not `ip netns exec`: the
/// latter remounts /sys, and slurmd then finds no cgroup filesystem and will not start.
fn in_ns(ns: Option<&str>, cmd: &str) -> Command {
    match ns {
        Some(ns) => {
            let mut c = Command::new("nsenter");
            c.arg(format!("--net=/run/netns/{ns}")).arg(cmd);
            c
        }
        None => Command::new(cmd),
    }
}

fn free_port() -> u16 {
    crate::procs::free_port()
}

fn ensure_munge() {
    let ok = || {
        Command::new("sh")
            .args(["-c", "munge -n | unmunge >/dev/null 2>&1"])
            .status()
            .is_ok_and(|s| s.success())
    };
    if ok() {
        return;
    }
    if !Path::new("/etc/munge/munge.key").exists() {
        let _ = Command::new("mungekey").arg("--create").status();
    }
    let _ = std::fs::create_dir_all("/run/munge");
    let _ = Command::new("chown")
        .args(["munge:munge", "/run/munge"])
        .status();
    let _ = Command::new("munged").arg("--force").status();
    let end = Instant::now() + Duration::from_secs(10);
    while !ok() {
        assert!(
            Instant::now() < end,
            "munged did not start (.ci/run installs munge)"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

impl Cluster {
    /// A cluster as Slurm is installed: every setting not named here at its default
    /// (`MinJobAge` 300 s among them).
    fn start() -> Self {
        Self::start_on(None, "")
    }

    /// With `extra` slurm.conf lines (e.g. `MinJobAge=5`).
    fn start_on(hosts: Option<&crate::two_hosts::Hosts>, extra: &str) -> Self {
        ensure_munge();
        let dir = tempfile::tempdir().expect("tempdir");
        let d = dir.path();
        for sub in ["state", "spool"] {
            std::fs::create_dir_all(d.join(sub)).expect("dir");
        }
        let host = String::from_utf8(Command::new("hostname").output().expect("hostname").stdout)
            .expect("utf-8")
            .trim()
            .to_string();
        let conf = d.join("slurm.conf");
        let (ctld, node) = match hosts {
            Some(_) => (
                format!("{host}(10.77.0.1)"),
                format!("{host} NodeAddr=10.77.0.2"),
            ),
            None => (host.clone(), host.clone()),
        };
        let text = format!(
            "ClusterName=gran-test\nSlurmctldHost={ctld}\nSlurmctldPort={}\nSlurmdPort={}\n\
             AuthType=auth/munge\nProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n\
             SelectType=select/cons_tres\nSelectTypeParameters=CR_Core\n\
             AccountingStorageType=accounting_storage/none\nJobAcctGatherType=jobacct_gather/none\n\
             {extra}SlurmUser=root\nSlurmdUser=root\nReturnToService=2\n\
             StateSaveLocation={d}/state\nSlurmdSpoolDir={d}/spool\n\
             SlurmctldPidFile={d}/slurmctld.pid\nSlurmdPidFile={d}/slurmd.pid\n\
             SlurmctldLogFile={d}/slurmctld.log\nSlurmdLogFile={d}/slurmd.log\n\
             NodeName={node} CPUs=2 RealMemory=4000 State=UNKNOWN\n\
             PartitionName=main Nodes=ALL Default=YES MaxTime=INFINITE State=UP\n",
            free_port(),
            free_port(),
            d = d.display()
        );
        std::fs::write(&conf, text).expect("slurm.conf");
        let (a, b) = (hosts.map(|h| h.a.as_str()), hosts.map(|h| h.b.as_str()));
        let daemon = |name: &str, ns: Option<&str>| {
            Proc(
                in_ns(ns, name)
                    .args(["-D", "-f"])
                    .arg(&conf)
                    .env("SLURM_CONF", &conf)
                    .stdout(std::process::Stdio::null())
                    .stderr(std::process::Stdio::null())
                    .spawn()
                    .unwrap_or_else(|e| panic!("{name}: {e} (.ci/run installs slurm-wlm)")),
            )
        };
        let daemons = vec![daemon("slurmctld", a), daemon("slurmd", b)];
        let c = Self {
            conf,
            ns: a.map(String::from),
            _dir: dir,
            _daemons: daemons,
        };
        let end = Instant::now() + Duration::from_secs(60);
        while !c.idle() {
            assert!(
                Instant::now() < end,
                "the test cluster did not come up within 60 s"
            );
            std::thread::sleep(Duration::from_millis(300));
        }
        c
    }

    fn idle(&self) -> bool {
        self.cmd("sinfo")
            .args(["-h", "-o", "%T"])
            .output()
            .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "idle")
    }

    /// `name` on the submitting side, pointed at this cluster.
    fn cmd(&self, name: &str) -> Command {
        let mut c = in_ns(self.ns.as_deref(), name);
        c.env("SLURM_CONF", &self.conf).current_dir(repo(""));
        c
    }
}

fn submit(c: &Cluster, args: &[&str]) -> std::process::Output {
    c.cmd(env!("CARGO_BIN_EXE_gran-node"))
        .arg("submit")
        .args(args)
        .output()
        .expect("submit")
}

/// `submit SCENE --out SUB --listen tcp/127.0.0.1:FREE EXTRA...`, waited for.
fn submit_scene(c: &Cluster, scene: &Path, sub: &Path, extra: &[&str]) -> std::process::Output {
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let mut args = vec![
        scene.to_str().expect("utf-8"),
        "--out",
        sub.to_str().expect("utf-8"),
        "--listen",
        &ep,
    ];
    args.extend_from_slice(extra);
    submit(c, &args)
}

#[test]
fn submit_refuses_wildcard_endpoints_and_dry_run_scripts_pass_sbatch_test_only() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("out");
    let out_s = out.to_str().expect("utf-8");
    // Every spelling of an unspecified address, however written, and malformed ones.
    for bad in [
        "tcp/0.0.0.0:7447",
        "tcp/[::]:7447",
        "tcp/[::0]:7447",
        "tcp/0:7447",
        "tcp/0.0:7447",
        "tcp/[0:0:0:0:0:0:0:0]:7447",
        "tcp/[::ffff:0.0.0.0]:7447",
        "tcp/127.0.0.1",
        "tcp/127.0.0.1:0",
        "tcp/[::1:7447",
        "udp/127.0.0.1:7447",
    ] {
        let o = bin()
            .args([
                "submit",
                "nodes/demo.toml",
                "--out",
                out_s,
                "--listen",
                bad,
                "--dry-run",
            ])
            .output()
            .expect("submit");
        assert_eq!(
            o.status.code(),
            Some(2),
            "{bad}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    // An sbatch option cannot hold a newline (it would become a line of shell).
    let o = bin()
        .args(["submit", "nodes/demo.toml", "--out", out_s])
        .args(["--listen", "tcp/127.0.0.1:17447", "--dry-run"])
        .arg("--sbatch-arg=--time=5\necho owned")
        .output()
        .expect("submit");
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!out.exists(), "a refused submission wrote its scripts");
    let c = Cluster::start();
    let o = submit(
        &c,
        &[
            "nodes/small-hcs.toml",
            "nodes/small-dsmc-hcs.toml",
            "--out",
            out_s,
            "--listen",
            "tcp/127.0.0.1:17447",
            "--dsmc-cpus",
            "2",
            "--sbatch-arg=--time=5",
            "--dry-run",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let printed = String::from_utf8_lossy(&o.stdout);
    for (scene, array, cpus, engine) in [
        ("small-hcs", "0-19", 1, "md"),
        ("small-dsmc-hcs", "0-2", 2, "dsmc"),
    ] {
        let p = out.join("slurm").join(format!("{scene}.sbatch"));
        let text = std::fs::read_to_string(&p).expect("script");
        // The directives are on sbatch's command line (quoted for the shell when
        // printed), never in #SBATCH lines.
        let line = printed
            .lines()
            .find(|l| l.ends_with(&format!("'{}'", p.display())))
            .unwrap_or_else(|| panic!("no sbatch line for {scene}: {printed}"));
        let directives: Vec<String> = [
            format!("--job-name=gran-{scene}"),
            format!("--array={array}"),
            "--ntasks=1".into(),
            format!("--cpus-per-task={cpus}"),
            format!(
                "--output={}",
                out.join("slurm/logs")
                    .canonicalize()
                    .expect("logs")
                    .join(format!("{scene}-%A_%a.out"))
                    .display()
            ),
            "--time=5".into(),
        ]
        .into();
        for d in &directives {
            assert!(
                line.contains(&format!("'{d}'")),
                "{scene}: lacks {d}: {line}"
            );
        }
        assert!(!text.contains("#SBATCH"), "{text}");
        for want in [
            format!(" {engine} --scene '{}'", repo(&format!("nodes/{scene}.toml")).canonicalize().expect("abs").display()),
            "--run \"$SLURM_ARRAY_TASK_ID\" --connect 'tcp/127.0.0.1:17447' --wait-for record,analyze".into(),
        ] {
            assert!(text.contains(&want), "{scene}: lacks {want}:\n{text}");
        }
        assert_eq!(
            text.contains("--threads \"$SLURM_CPUS_PER_TASK\""),
            engine == "dsmc"
        );
        let t = c
            .cmd("sbatch")
            .arg("--test-only")
            .args(&directives)
            .arg(&p)
            .output()
            .expect("sbatch");
        assert!(
            t.status.success(),
            "sbatch --test-only {scene}: {}",
            String::from_utf8_lossy(&t.stderr)
        );
    }
    // A dry run starts nothing: no recording.
    assert!(!out.join("recording.mcap").exists());
}

/// The submitting side (router, recorder, analyzer, slurmctld) on host A, the compute
/// side (slurmd, so every task's engine) on host B: the engines reach the router over the
/// veth link at 10.77.0.1.
#[test]
fn a_suite_through_slurm_across_two_hosts_gives_the_summaries_of_run() {
    let hosts = crate::two_hosts::Hosts::new(7);
    let c = Cluster::start_on(Some(&hosts), "");
    let dir = tempfile::tempdir().expect("tempdir");
    let (sub, local) = (dir.path().join("sub"), dir.path().join("local"));
    let ep = format!("tcp/10.77.0.1:{}", free_port());
    let started = Instant::now();
    let o = submit(
        &c,
        &[
            "nodes/demo.toml",
            "nodes/small-dsmc-hcs.toml",
            "--out",
            sub.to_str().expect("utf-8"),
            "--listen",
            &ep,
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("runs: 0 pending, 0 running, 4 done, 0 failed"),
        "{err}"
    );
    eprintln!("submit took {:.0} s", started.elapsed().as_secs_f64());
    let r = bin()
        .args([
            "run",
            "nodes/demo.toml",
            "nodes/small-dsmc-hcs.toml",
            "--out",
            local.to_str().expect("utf-8"),
        ])
        .output()
        .expect("run");
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    for scene in ["demo/md", "small-dsmc-hcs/dsmc"] {
        let f = |d: &Path| {
            std::fs::read(d.join("analysis").join(scene).join("summary.json")).expect("summary")
        };
        assert_eq!(
            f(&sub),
            f(&local),
            "{scene}: summary.json differs between submit and run"
        );
    }
    assert!(
        std::fs::read_to_string(sub.join("index.html"))
            .expect("report")
            .contains("demo (md)")
    );
}

/// `gran-node submit SCENES... --out SUB --listen EP EXTRA...` in the background, its
/// output into `log`.
fn spawn_submit(
    c: &Cluster,
    scenes: &[&Path],
    sub: &Path,
    ep: &str,
    extra: &[&str],
    log: &Path,
) -> Proc {
    let log = std::fs::File::create(log).expect("log");
    Proc(
        bin()
            .arg("submit")
            .args(scenes)
            .args(["--out", sub.to_str().expect("utf-8"), "--listen", ep])
            .args(extra)
            .env("SLURM_CONF", &c.conf)
            .stdout(log.try_clone().expect("log"))
            .stderr(log)
            .spawn()
            .expect("submit"),
    )
}

/// Two runs of an N = 16000 MD scene, long enough (a few seconds each) to be cancelled
/// while running.
fn slow_scene(dir: &Path) -> PathBuf {
    let p = dir.join("slow.toml");
    std::fs::write(
        &p,
        "[scene]\nname = \"slow\"\nengine = \"md\"\ndensity = 0.05\nbox_mfp = 80.0\n\
         restitution = 0.9\nwarmup_tau = 1.0\ntau_max = 60.0\nsnapshot_every = 1.0\n\
         collision_window = 5.0\nruns = 2\nseed = 5\n",
    )
    .expect("scene");
    p
}

#[test]
fn a_task_cancelled_mid_run_is_reported_and_retried_and_the_summary_is_the_clean_one() {
    let c = Cluster::start();
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = slow_scene(dir.path());
    let (sub, local) = (dir.path().join("sub"), dir.path().join("local"));
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let log = dir.path().join("submit.log");
    let child = spawn_submit(&c, &[&scene], &sub, &ep, &["--retries", "1"], &log);
    // Wait until task 0 has run for a second, then cancel it.
    let end = Instant::now() + Duration::from_secs(120);
    let task = loop {
        assert!(Instant::now() < end, "task 0 never ran");
        let q = c
            .cmd("squeue")
            .args(["-h", "-o", "%i %T %M"])
            .output()
            .expect("squeue");
        let q = String::from_utf8_lossy(&q.stdout).to_string();
        if let Some(l) = q
            .lines()
            .find(|l| l.contains("_0 RUNNING") && !l.ends_with(" 0:00"))
        {
            break l.split_whitespace().next().expect("id").to_string();
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    let s = c.cmd("scancel").arg(&task).status().expect("scancel");
    assert!(s.success());
    let out = crate::procs::finish(child, Duration::from_secs(300));
    let text = std::fs::read_to_string(dir.path().join("submit.log")).expect("log");
    assert!(out.status.success(), "{text}");
    assert!(
        text.contains(&format!("Slurm task {task} ended CANCELLED"))
            && text.contains("resubmitting (attempt 2 of 2)"),
        "{text}"
    );
    assert!(
        text.contains("runs: 0 pending, 0 running, 2 done, 0 failed"),
        "{text}"
    );
    // While running, the progress line follows the slowest run's tau from the bus.
    assert!(text.contains("running run at tau "), "{text}");
    let r = bin()
        .arg("run")
        .arg(&scene)
        .args(["--out", local.to_str().expect("utf-8")])
        .output()
        .expect("run");
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let f = |d: &Path| std::fs::read(d.join("analysis/slow/md/summary.json")).expect("summary");
    assert_eq!(
        f(&sub),
        f(&local),
        "the retried suite's summary differs from the clean one"
    );
    // And the recording of the retried suite, analysed afterwards, gives it too.
    let again = dir.path().join("again");
    crate::procs::analyze_file(&sub.join("recording.mcap"), &again.join("analysis"));
    assert_eq!(
        f(&again),
        f(&local),
        "analyze --input of the retried suite's recording"
    );
    // The cancelled attempt is kept in the recording (two copies of run 0) and reported.
    let v = std::fs::read_to_string(sub.join("analysis/verdicts.json")).expect("verdicts");
    assert!(v.matches("slow/md/0").count() >= 2, "{v}");
}

#[test]
fn a_task_over_its_time_limit_shows_timeout_and_fails_the_submission() {
    let c = Cluster::start();
    let dir = tempfile::tempdir().expect("tempdir");
    // About 50 M collisions: well over the one-minute limit.
    let p = dir.path().join("long.toml");
    std::fs::write(
        &p,
        "[scene]\nname = \"long\"\nengine = \"md\"\ndensity = 0.05\nbox_mfp = 80.0\n\
         restitution = 1.0\nwarmup_tau = 1.0\ntau_max = 3000.0\nsnapshot_every = 10.0\n\
         collision_window = 10.0\nruns = 1\nseed = 5\n",
    )
    .expect("scene");
    let out = dir.path().join("sub");
    let o = submit_scene(&c, &p, &out, &["--retries", "0", "--sbatch-arg=--time=1"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("ended TIMEOUT") && err.contains("after 1 attempt(s); log "),
        "{err}"
    );
    assert!(
        err.contains("runs: 0 pending, 0 running, 0 done, 1 failed"),
        "{err}"
    );
    let html = std::fs::read_to_string(out.join("index.html")).expect("report");
    assert!(html.contains("TIMEOUT"), "the report names the failure");
}

#[test]
fn ctrl_c_cancels_the_jobs_and_keeps_the_recording() {
    let c = Cluster::start();
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = slow_scene(dir.path());
    let sub = dir.path().join("sub");
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let log = dir.path().join("submit.log");
    let child = spawn_submit(&c, &[&scene], &sub, &ep, &[], &log);
    let end = Instant::now() + Duration::from_secs(120);
    let running = || {
        let q = c
            .cmd("squeue")
            .args(["-h", "-o", "%T"])
            .output()
            .expect("squeue");
        String::from_utf8_lossy(&q.stdout)
            .lines()
            .filter(|l| *l == "RUNNING")
            .count()
    };
    while running() == 0 {
        assert!(Instant::now() < end, "no task ever ran");
        std::thread::sleep(Duration::from_millis(200));
    }
    // SAFETY: kill(2) on our child's pid.
    unsafe { libc::kill(child.0.id() as libc::pid_t, libc::SIGINT) };
    let out = crate::procs::finish(child, Duration::from_secs(120));
    let text = std::fs::read_to_string(dir.path().join("submit.log")).expect("log");
    assert_eq!(out.status.code(), Some(130), "{text}");
    // Every job is cancelled: nothing pending or running is left.
    let end = Instant::now() + Duration::from_secs(30);
    loop {
        let q = c.cmd("squeue").args(["-h"]).output().expect("squeue");
        if String::from_utf8_lossy(&q.stdout).trim().is_empty() {
            break;
        }
        assert!(Instant::now() < end, "jobs left after Ctrl-C");
        std::thread::sleep(Duration::from_millis(300));
    }
    assert!(
        sub.join("recording.mcap")
            .metadata()
            .is_ok_and(|m| m.len() > 0)
    );
}

/// TLS: the certificates and configs `nodes/zenoh/make-certs.sh` makes; the router's
/// access rules let each role in with its own login. The summary is `run`'s.
#[test]
fn a_suite_through_slurm_over_tls_gives_the_summary_of_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let made = crate::security::Certs::new();
    let certs = made.path().join("certs");
    let c = Cluster::start();
    let (sub, local) = (dir.path().join("sub"), dir.path().join("local"));
    let ep = format!("tls/localhost:{}", free_port());
    let o = submit(
        &c,
        &[
            "nodes/demo.toml",
            "--out",
            sub.to_str().expect("utf-8"),
            "--listen",
            &ep,
            "--tls",
            certs.to_str().expect("utf-8"),
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let script = std::fs::read_to_string(sub.join("slurm/demo.sbatch")).expect("script");
    assert!(script.contains("engine-tls.json5"), "{script}");
    // Plain TCP with --tls, or TLS without it, is refused before anything starts.
    for (listen, tls) in [("tcp/127.0.0.1:1", true), ("tls/localhost:1", false)] {
        let mut args = vec![
            "submit",
            "nodes/demo.toml",
            "--out",
            "x",
            "--listen",
            listen,
            "--dry-run",
        ];
        if tls {
            args.extend(["--tls", certs.to_str().expect("utf-8")]);
        }
        assert_eq!(
            bin().args(&args).output().expect("submit").status.code(),
            Some(2),
            "{listen}"
        );
    }
    demo_summary_is_runs(&sub, &local);
}

/// `gran-node run nodes/demo.toml --out LOCAL` gives the demo's summary.json of `sub`.
fn demo_summary_is_runs(sub: &Path, local: &Path) {
    let r = bin()
        .args([
            "run",
            "nodes/demo.toml",
            "--out",
            local.to_str().expect("utf-8"),
        ])
        .output()
        .expect("run");
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let f = |d: &Path| std::fs::read(d.join("analysis/demo/md/summary.json")).expect("summary");
    assert_eq!(f(sub), f(local), "demo's summary.json differs from run's");
}

/// A scene file `name` of N = 16000 elastic disks at n = 0.05 running for about `tau`
/// tau (tau 100 is about 1.6 M collisions, a few seconds).
fn scene_of(dir: &Path, name: &str, tau: f64, restitution: f64) -> PathBuf {
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(
        &p,
        format!(
            "[scene]\nname = \"{name}\"\nengine = \"md\"\ndensity = 0.05\nbox_mfp = 80.0\n\
             restitution = {restitution}\nwarmup_tau = 1.0\ntau_max = {tau:.1}\n\
             snapshot_every = 10.0\ncollision_window = 10.0\nruns = 1\nseed = 5\n"
        ),
    )
    .expect("scene");
    p
}

/// Slurm's controller forgets a finished job `MinJobAge` after its end (300 s by
/// default; 5 s here: the record was gone 9 s after the job's end when measured): a
/// suite whose arrays end 30 s and more apart outlives the record of its first job.
/// `submit` judges that run by what the bus saw and goes on; the summaries are `run`'s.
#[test]
fn a_suite_outliving_slurms_record_of_its_first_job_completes() {
    let c = Cluster::start_on(None, "MinJobAge=5\n");
    let dir = tempfile::tempdir().expect("tempdir");
    let slow = scene_of(dir.path(), "slow", 800.0, 1.0);
    let (sub, local) = (dir.path().join("sub"), dir.path().join("local"));
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let log = dir.path().join("submit.log");
    let child = spawn_submit(&c, &[&repo("nodes/demo.toml"), &slow], &sub, &ep, &[], &log);
    let out = crate::procs::finish(child, Duration::from_secs(400));
    let text = std::fs::read_to_string(&log).expect("log");
    assert!(out.status.success(), "{text}");
    assert!(
        text.contains("runs: 0 pending, 0 running, 2 done, 0 failed"),
        "{text}"
    );
    // The demo's job was purged before the end (else this test shows nothing).
    let first = text
        .lines()
        .find_map(|l| l.strip_prefix("gran-node submit: demo (1 runs): job "))
        .expect("demo's job id");
    let q = c
        .cmd("scontrol")
        .args(["show", "job", first])
        .output()
        .expect("scontrol");
    assert!(
        String::from_utf8_lossy(&q.stderr).contains("Invalid job id"),
        "job {first} still known to Slurm: the suite was too short to test the purge"
    );
    demo_summary_is_runs(&sub, &local);
    let s = crate::procs::summary_of(&sub.join("analysis"), "slow/md");
    assert!(s["complete"] == true, "{s}");
}

/// A collapse is a result, through Slurm as in `run` (exit 3), though Slurm records
/// the task as FAILED with exit code 3: nothing is resubmitted.
#[test]
fn a_collapse_through_slurm_is_exit_3_and_never_resubmitted() {
    let c = Cluster::start();
    let dir = tempfile::tempdir().expect("tempdir");
    let sub = dir.path().join("sub");
    let o = submit_scene(&c, &repo("nodes/collapse.toml"), &sub, &["--retries", "2"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(!err.contains("resubmitting"), "{err}");
    assert!(
        err.contains("runs: 0 pending, 0 running, 1 done, 0 failed"),
        "{err}"
    );
}

/// A log folder with a space and a scene name with a quote reach Slurm as given
/// (directives are sbatch arguments, never `#SBATCH` words).
#[test]
fn a_path_with_a_space_and_a_name_with_a_quote_reach_slurm_as_given() {
    let c = Cluster::start();
    let dir = tempfile::tempdir().expect("tempdir");
    let text = std::fs::read_to_string(repo("nodes/demo.toml")).expect("demo");
    let scene = dir.path().join("quoted.toml");
    std::fs::write(&scene, text.replace("name = \"demo\"", "name = \"o'neil\"")).expect("scene");
    let sub = dir.path().join("my runs");
    let o = submit_scene(&c, &scene, &sub, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let logs: Vec<String> = std::fs::read_dir(sub.join("slurm/logs"))
        .expect("the task's log folder")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        logs.iter()
            .any(|l| l.starts_with("o'neil-") && l.ends_with("_0.out")),
        "{logs:?}"
    );
    let s = crate::procs::summary_of(&sub.join("analysis"), "o'neil/md");
    assert!(s["complete"] == true, "{s}");
}

/// A 3D suite (an MD and a DSMC scene of `nodes/3d-small-hcs.toml`, tau_max 3, one run
/// each) goes through `submit` unchanged: both runs arrive whole in the recording as
/// 3D runs and `submit` exits as for a 2D suite.
#[test]
fn a_3d_suite_through_slurm_arrives_whole_as_3d_runs() {
    let c = Cluster::start();
    let dir = tempfile::tempdir().expect("tempdir");
    let [md_p, dsmc_p] = crate::md3d::small_hcs_pair(dir.path(), "s3", 3.0, 1);
    let sub = dir.path().join("sub");
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let o = submit(
        &c,
        &[
            md_p.to_str().expect("utf-8"),
            dsmc_p.to_str().expect("utf-8"),
            "--out",
            sub.to_str().expect("utf-8"),
            "--listen",
            &ep,
            "--dsmc-cpus",
            "1",
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("runs: 0 pending, 0 running, 2 done, 0 failed"),
        "{err}"
    );
    assert!(!err.contains("resubmitting"), "{err}");
    let info = bin()
        .arg("info")
        .arg(sub.join("recording.mcap"))
        .output()
        .expect("info");
    let text = String::from_utf8_lossy(&info.stdout);
    assert!(info.status.success(), "{text}");
    for run in ["s3-md/md/0", "s3-dsmc/dsmc/0"] {
        assert!(
            text.lines()
                .any(|l| l.contains(run) && l.contains("; 3D; complete")),
            "{run}: {text}"
        );
    }
    assert_eq!(text.matches("; 3D; complete").count(), 2, "{text}");
}
