//! `gran-node bench --bus`: what the bus costs an engine, and how fast recording and
//! replay go.
//!
//! Owns: the bus benchmark. Each repetition runs, as child processes, the engine alone
//! (`md --offline`, pinned to core 0), the engine alone with core 1 kept busy by a
//! spinning shell (a control: what merely sharing the machine costs), and the engine
//! with a router and recorder over loopback (engine on core 0, the others on core 1);
//! with `--baseline BIN` the same three with that build, alternating, in the same
//! sitting. Times are the engine's own wall seconds of its run (its `--out` report,
//! start-up excluded) and its CPU seconds (user + system of the engine process, from
//! `wait4`); figures are medians over the repetitions. At the end, a replay of the last
//! recording into a second recorder.

use anyhow::{Context, bail};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Instant;

/// The bus costs the engine at most this factor of its time alone (wall seconds).
pub const TARGET: f64 = 1.15;

fn which_taskset() -> bool {
    Command::new("taskset")
        .arg("-V")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// `exe ARGS` on core `core` (when taskset exists), output into `log`.
fn pinned(core: u32, exe: &Path, args: &[&str], log: &Path) -> anyhow::Result<Child> {
    let mut c = if which_taskset() {
        let mut c = Command::new("taskset");
        c.arg("-c").arg(core.to_string()).arg(exe);
        c
    } else {
        Command::new(exe)
    };
    let f = std::fs::File::create(log).with_context(|| format!("creating {}", log.display()))?;
    c.args(args)
        .stdout(Stdio::from(f.try_clone()?))
        .stderr(Stdio::from(f));
    c.spawn().with_context(|| format!("starting {args:?}"))
}

/// Waits for `c`; its CPU seconds (user + system). Fails with its log if it failed.
fn reap(c: Child, what: &str, log: &Path) -> anyhow::Result<f64> {
    let mut status = 0;
    // SAFETY: wait4 on our own child's pid, writing one status int and one rusage.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = c.id() as libc::pid_t;
    // SAFETY: as above; the child is not waited for elsewhere (its `Child` is dropped).
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut u) };
    drop(c);
    if r != pid || !libc::WIFEXITED(status) || libc::WEXITSTATUS(status) != 0 {
        let text = std::fs::read_to_string(log).unwrap_or_default();
        bail!("{what} failed (status {status}): {}", text.trim());
    }
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
    Ok(t(u.ru_utime) + t(u.ru_stime))
}

/// (collisions, wall seconds) of run 0 from an `--out` directory.
fn report(out: &Path, scene: &str) -> anyhow::Result<(f64, f64)> {
    let p = out.join(scene).join("md").join("run-0.json");
    let v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?,
    )?;
    Ok((
        v["collisions"].as_f64().unwrap_or(0.0),
        v["wall_seconds"].as_f64().unwrap_or(1.0),
    ))
}

/// One timed engine run: wall seconds of the run, CPU seconds of the process.
#[derive(Debug, Clone, Copy)]
struct Timed {
    wall: f64,
    cpu: f64,
}

/// The engine of `bin` alone; with core 1 spinning if `busy`.
fn alone(bin: &Path, s: &Bench, tag: &str, busy: bool) -> anyhow::Result<Timed> {
    let out = s.dir.join(format!("alone-{tag}"));
    let spin = match busy {
        true => Some(pinned(
            1,
            Path::new("sh"),
            &["-c", "while :; do :; done"],
            &s.dir.join("spin.log"),
        )?),
        false => None,
    };
    let log = s.dir.join("alone.log");
    let out_s = out.to_string_lossy().into_owned();
    let md = engine(bin, s, &["--offline", "--out", &out_s], &log)?;
    let cpu = reap(md, "md alone", &log);
    if let Some(mut sp) = spin {
        let _ = sp.kill();
        let _ = sp.wait();
    }
    let (_, wall) = report(&out, &s.name)?;
    Ok(Timed { wall, cpu: cpu? })
}

/// What the benchmark runs on.
struct Bench {
    scene_file: String,
    name: String,
    dir: PathBuf,
}

/// `bin md --scene S --run 0 ARGS` on core 0.
fn engine(bin: &Path, s: &Bench, args: &[&str], log: &Path) -> anyhow::Result<Child> {
    let mut all = vec!["md", "--scene", &s.scene_file, "--run", "0"];
    all.extend_from_slice(args);
    pinned(0, bin, &all, log)
}

/// A router on a free loopback port and a recorder of one run into `file` (both of
/// `bin`, on core 1): the router, the recorder, and the endpoint.
fn listening(
    bin: &Path,
    s: &Bench,
    file: &Path,
    log: &str,
) -> anyhow::Result<(Child, Child, String)> {
    let port = std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port();
    let ep = format!("tcp/127.0.0.1:{port}");
    let router = pinned(
        1,
        bin,
        &["router", "--listen", &ep],
        &s.dir.join("router.log"),
    )?;
    crate::node::run::wait_port(port)?;
    let file = file.to_string_lossy().into_owned();
    let args = ["record", "--connect", &ep, "-o", &file, "--runs", "1"];
    let rec = pinned(1, bin, &args, &s.dir.join(log))?;
    Ok((router, rec, ep))
}

/// The engine of `bin` with a router and recorder of `bin`; the timing and the bytes
/// recorded.
fn with_bus(bin: &Path, s: &Bench, tag: &str) -> anyhow::Result<(Timed, f64)> {
    let d = |sub: &str| s.dir.join(sub);
    let (mut router, rec, ep) = listening(bin, s, &d(&format!("bus-{tag}.mcap")), "record.log")?;
    let out = d(&format!("bus-{tag}"));
    let out_s = out.to_string_lossy().into_owned();
    let args = ["--connect", &ep, "--out", &out_s, "--wait-for", "record"];
    let md = engine(bin, s, &args, &d("md.log"))?;
    let cpu = reap(md, "md with recorder", &d("md.log"));
    let rec_cpu = reap(rec, "recorder", &d("record.log"));
    let _ = router.kill();
    let _ = router.wait();
    let (cpu, _) = (cpu?, rec_cpu?);
    let bytes = recorded_bytes(&std::fs::read_to_string(d("record.log")).unwrap_or_default());
    let (_, wall) = report(&out, &s.name)?;
    Ok((Timed { wall, cpu }, bytes))
}

fn recorded_bytes(stdout: &str) -> f64 {
    stdout
        .split_whitespace()
        .find_map(|w| w.strip_prefix('(').and_then(|n| n.parse::<f64>().ok()))
        .unwrap_or(0.0)
}

/// The three timings of one build, one entry per repetition.
#[derive(Default)]
struct Series {
    alone: Vec<Timed>,
    busy: Vec<Timed>,
    bus: Vec<Timed>,
    bytes: f64,
}

impl Series {
    fn add(&mut self, bin: &Path, s: &Bench, tag: &str) -> anyhow::Result<()> {
        self.alone.push(alone(bin, s, tag, false)?);
        self.busy.push(alone(bin, s, tag, true)?);
        let (t, bytes) = with_bus(bin, s, tag)?;
        self.bus.push(t);
        self.bytes = bytes;
        Ok(())
    }

    fn print(&self, what: &str, collisions: f64) {
        let med = |v: &[Timed], f: fn(&Timed) -> f64| {
            let mut x: Vec<f64> = v.iter().map(f).collect();
            x.sort_by(f64::total_cmp);
            x[x.len() / 2]
        };
        let (wall, cpu) = (|t: &Timed| t.wall, |t: &Timed| t.cpu);
        let a = med(&self.alone, wall);
        println!(
            "{what}: medians of {} repetitions (engine on core 0)",
            self.alone.len()
        );
        println!(
            "  alone:              {:.3} M collisions/s ({a:.2} s wall, {:.2} s CPU)",
            collisions / a / 1e6,
            med(&self.alone, cpu)
        );
        let b = med(&self.busy, wall);
        println!(
            "  alone, core 1 busy: {:.3} M collisions/s ({b:.2} s wall): {:.3}x (the control)",
            collisions / b / 1e6,
            b / a
        );
        let w = med(&self.bus, wall);
        println!(
            "  with recorder:      {:.3} M collisions/s ({w:.2} s wall, {:.2} s CPU): {:.3}x \
             slower (target <= {TARGET})",
            collisions / w / 1e6,
            med(&self.bus, cpu),
            w / a
        );
        let every: Vec<String> = self
            .alone
            .iter()
            .zip(&self.bus)
            .map(|(a, b)| format!("{:.3}", b.wall / a.wall))
            .collect();
        println!(
            "  per repetition: {}; recorder kept pace at {:.0} MB/s ({:.0} MB)",
            every.join(", "),
            self.bytes / w / 1e6,
            self.bytes / 1e6
        );
    }
}

/// Runs the bus benchmark on run 0 of `scene_file`, `reps` times, beside `baseline`.
pub fn run(scene_file: &Path, reps: u32, baseline: Option<&Path>) -> anyhow::Result<()> {
    let exe = std::env::current_exe()?;
    let name = crate::config::load_scenes(scene_file)?.remove(0).name;
    let dir = std::env::temp_dir().join(format!("gran-bench-bus-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let s = Bench {
        scene_file: scene_file
            .to_str()
            .context("scene path is not UTF-8")?
            .to_string(),
        name,
        dir,
    };
    let (mut this, mut base) = (Series::default(), Series::default());
    for _ in 0..reps.max(1) {
        this.add(&exe, &s, "this")?;
        if let Some(b) = baseline {
            base.add(b, &s, "base")?;
        }
    }
    let (coll, _) = report(&s.dir.join("alone-this"), &s.name)?;
    println!(
        "{} run 0 ({coll:.0} collisions), {}",
        s.name,
        crate::node::bench::scaling::machine()
    );
    this.print("this build", coll);
    if let Some(b) = baseline {
        base.print(&format!("baseline {}", b.display()), coll);
    }
    replay(&exe, &s, this.bytes)?;
    let _ = std::fs::remove_dir_all(&s.dir);
    Ok(())
}

/// Replays the last recording into a second recorder; prints the rate.
fn replay(exe: &Path, s: &Bench, bytes: f64) -> anyhow::Result<()> {
    let d = |sub: &str| s.dir.join(sub);
    let (mut router, rec, ep) = listening(exe, s, &d("again.mcap"), "again.log")?;
    std::thread::sleep(std::time::Duration::from_millis(800));
    let t = Instant::now();
    let file = d("bus-this.mcap").to_string_lossy().into_owned();
    let rp = pinned(
        0,
        exe,
        &["replay", "--connect", &ep, &file],
        &d("replay.log"),
    )?;
    reap(rp, "replay", &d("replay.log"))?;
    let took = t.elapsed().as_secs_f64();
    reap(rec, "second recorder", &d("again.log"))?;
    let _ = router.kill();
    let _ = router.wait();
    println!(
        "  replay: {:.0} MB/s ({took:.2} s, into a second recorder)",
        bytes / took / 1e6
    );
    Ok(())
}
