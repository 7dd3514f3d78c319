//! Following a submission: the listeners, the array tasks, retries and the verdict.
//!
//! Owns: the live part of `gran-node submit` — the router (on `--listen` and loopback),
//! recorder and analyzer as children, one progress line per change of the task counts,
//! resubmission of failed tasks (`sbatch --array=K`, up to `--retries`), `scancel` on
//! Ctrl-C, stopping the listeners once every run has a final task, and the report.

use super::SubmitArgs;
use super::slurm::{self, Task};
use crate::config::Scene;
use crate::node::children::Children;
use crate::node::run::{RunFate, exit_code, failure_lines, incomplete_runs, wait_port};
use crate::node::signal::Stop;
use anyhow::Context;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// One run: its scene, the job ids of its attempts, and its newest task state.
struct Attempts {
    scene: usize,
    index: u32,
    jobs: Vec<u64>,
    last: Option<Task>,
}

fn text(p: &Path) -> anyhow::Result<&str> {
    p.to_str()
        .with_context(|| format!("{} is not UTF-8", p.display()))
}

/// Starts the router and the two listeners (with no `--runs`: a killed attempt's lost
/// engine must not count as its run's end; `submit` stops them itself); their child ids.
fn listeners(a: &SubmitArgs, kids: &mut Children, tls: Option<&Path>) -> anyhow::Result<[u32; 3]> {
    let logs = a.out.join("logs");
    std::fs::create_dir_all(&logs).with_context(|| format!("creating {}", logs.display()))?;
    let port = std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port();
    // With TLS the loopback listener is TLS too, dialled by a name in the certificate.
    let proto = if tls.is_some() { "tls" } else { "tcp" };
    let (bind, local) = (
        format!("{proto}/127.0.0.1:{port}"),
        format!("{proto}/localhost:{port}"),
    );
    let start = |kids: &mut Children, mut args: Vec<String>, role: &str, log: &str| {
        if let Some(d) = tls {
            args.push("--config".into());
            args.push(
                d.join(format!("{role}-tls.json5"))
                    .to_string_lossy()
                    .into_owned(),
            );
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        kids.start(&args, &logs.join(log), false)
    };
    let owned = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<String>>();
    let router = owned(&["router", "--listen", &a.listen, "--listen", &bind]);
    let router = start(kids, router, "router", "router.log")?;
    wait_port(port)?;
    let file = a.out.join("recording.mcap");
    let rec = owned(&["record", "-o", text(&file)?, "--connect", &local]);
    let rec = start(kids, rec, "recorder", "record.log")?;
    let analysis = a.out.join("analysis");
    let an = owned(&["analyze", "--out", text(&analysis)?, "--connect", &local]);
    let an = start(kids, an, "analyzer", "analyze.log")?;
    Ok([router, rec, an])
}

/// Runs the submission; see the module doc.
pub fn run(
    a: &SubmitArgs,
    scenes: &[Scene],
    scripts: &[PathBuf],
    tls: Option<&Path>,
) -> anyhow::Result<ExitCode> {
    let stop = Stop::install();
    let started = Instant::now();
    let mut kids = Children::default();
    let [router, rec, an] = listeners(a, &mut kids, tls)?;
    let mut runs = Vec::new();
    let followed = submit_all(scenes, scripts, &mut runs)
        .and_then(|()| follow(a, scenes, scripts, &mut runs, &stop));
    let all_jobs = |runs: &[Attempts]| runs.iter().flat_map(|r| r.jobs.clone()).collect::<Vec<_>>();
    let interrupted = match followed {
        Ok(i) => i,
        Err(e) => {
            // Nothing is left queued behind an error (the listeners stop as `kids` drops).
            slurm::scancel(&all_jobs(&runs));
            return Err(e.context("gran-node submit stopped; its Slurm jobs were cancelled"));
        }
    };
    if interrupted {
        slurm::scancel(&all_jobs(&runs));
    }
    // A task ends only after both listeners acknowledged its run's end (`--wait-for`):
    // everything is in; stop them (SIGINT: they write their files and exit). Their exit
    // codes speak of every copy, the killed attempts too; what counts is the copy used,
    // which the analyzer's verdicts.json tells.
    let mut helpers_ok = true;
    for (id, name) in [(rec, "recorder"), (an, "analyzer")] {
        if kids.wait(id, Instant::now())?.is_none() {
            helpers_ok = false;
            eprintln!("gran-node submit: the {name} had to be killed (see logs/)");
        }
    }
    kids.wait(router, Instant::now())?;
    drop(kids);
    report(
        a,
        scenes,
        &runs,
        helpers_ok,
        interrupted,
        started.elapsed().as_secs_f64(),
    )
}

/// Submits every scene's script; each run's first attempt into `runs`.
fn submit_all(
    scenes: &[Scene],
    scripts: &[PathBuf],
    runs: &mut Vec<Attempts>,
) -> anyhow::Result<()> {
    for (k, (s, p)) in scenes.iter().zip(scripts).enumerate() {
        let id = slurm::sbatch(p, None)?;
        eprintln!("gran-node submit: {} ({} runs): job {id}", s.name, s.runs);
        runs.extend((0..s.runs).map(|index| Attempts {
            scene: k,
            index,
            jobs: vec![id],
            last: None,
        }));
    }
    Ok(())
}

/// Polls Slurm until every run's newest attempt has finished and no retry is left to
/// make; true if interrupted.
fn follow(
    a: &SubmitArgs,
    scenes: &[Scene],
    scripts: &[PathBuf],
    runs: &mut [Attempts],
    stop: &Stop,
) -> anyhow::Result<bool> {
    let mut shown = String::new();
    loop {
        if stop.requested() {
            return Ok(true);
        }
        let mut states: BTreeMap<u64, Vec<Task>> = BTreeMap::new();
        for r in runs.iter_mut() {
            let Some(&job) = r.jobs.last() else { continue };
            let tasks = match states.entry(job) {
                std::collections::btree_map::Entry::Occupied(e) => e.into_mut(),
                std::collections::btree_map::Entry::Vacant(e) => e.insert(slurm::tasks(job)?),
            };
            if let Some(t) = tasks.iter().find(|t| t.index == r.index) {
                r.last = Some(t.clone());
            }
        }
        let mut open = false;
        for r in runs.iter_mut() {
            match &r.last {
                Some(t) if t.finished() && !t.succeeded() && r.jobs.len() <= a.retries as usize => {
                    let s = &scenes[r.scene];
                    eprintln!(
                        "gran-node submit: run {}/{}/{}: Slurm task {}_{} ended {} (exit {}); resubmitting (attempt {} of {})",
                        s.name,
                        s.engine,
                        r.index,
                        r.jobs[r.jobs.len() - 1],
                        r.index,
                        t.state,
                        t.exit,
                        r.jobs.len() + 1,
                        a.retries + 1
                    );
                    let id = slurm::sbatch(&scripts[r.scene], Some(&r.index.to_string()))?;
                    r.jobs.push(id);
                    r.last = None;
                    open = true;
                }
                Some(t) if t.finished() => {}
                _ => open = true,
            }
        }
        let line = progress(runs, scenes, &newest_tau(&a.out.join("logs/analyze.log")));
        if line != shown {
            eprintln!("gran-node submit: {line}");
            shown = line;
        }
        if !open {
            return Ok(false);
        }
        std::thread::sleep(Duration::from_secs(2));
    }
}

/// The newest tau of each run (`scene/engine/K`) in the live analyzer's status lines
/// (`analyze S/E/K: tau X, ...`), from the last 256 KiB of its log.
fn newest_tau(log: &Path) -> BTreeMap<String, f64> {
    use std::io::{Read, Seek, SeekFrom};
    let mut out = BTreeMap::new();
    let Ok(mut f) = std::fs::File::open(log) else {
        return out;
    };
    let len = f.metadata().map_or(0, |m| m.len());
    let _ = f.seek(SeekFrom::Start(len.saturating_sub(256 << 10)));
    let mut text = String::new();
    let _ = f.take(256 << 10).read_to_string(&mut text);
    for l in text.lines() {
        let Some((run, rest)) = l
            .strip_prefix("analyze ")
            .and_then(|r| r.split_once(": tau "))
        else {
            continue;
        };
        if let Some(t) = rest
            .split(',')
            .next()
            .and_then(|t| t.trim().parse::<f64>().ok())
        {
            out.insert(run.to_string(), t);
        }
    }
    out
}

/// Runs pending / running / done / failed, and the tau of the slowest running run.
fn progress(runs: &[Attempts], scenes: &[Scene], tau: &BTreeMap<String, f64>) -> String {
    let mut slowest = f64::INFINITY;
    let mut c = [0usize; 4];
    for r in runs {
        if r.last.as_ref().is_some_and(|t| t.state == "RUNNING") {
            let s = &scenes[r.scene];
            let key = format!("{}/{}/{}", s.name, s.engine, r.index);
            slowest = slowest.min(tau.get(&key).copied().unwrap_or(f64::NEG_INFINITY));
        }
        let k = match &r.last {
            None => 0,
            Some(t) if t.state == "PENDING" => 0,
            Some(t) if !t.finished() => 1,
            Some(t) if t.succeeded() => 2,
            Some(_) => 3,
        };
        c[k] += 1;
    }
    let mut line = format!(
        "runs: {} pending, {} running, {} done, {} failed",
        c[0], c[1], c[2], c[3]
    );
    if slowest.is_finite() {
        line += &format!("; slowest running run at tau {slowest:.0}");
    }
    line
}

fn report(
    a: &SubmitArgs,
    scenes: &[Scene],
    runs: &[Attempts],
    helpers_ok: bool,
    interrupted: bool,
    wall: f64,
) -> anyhow::Result<ExitCode> {
    let fates: Vec<(String, RunFate)> = runs
        .iter()
        .map(|r| {
            let s = &scenes[r.scene];
            let name = format!("{}/{}/{}", s.name, s.engine, r.index);
            let job = r.jobs.last().copied().unwrap_or(0);
            let fate = match &r.last {
                Some(t) if t.succeeded() && t.exit == "3:0" => RunFate::Collapsed,
                Some(t) if t.succeeded() => RunFate::Completed,
                Some(t) => RunFate::Failed(format!(
                    "Slurm task {job}_{} ended {} (exit {}) after {} attempt(s); log {}",
                    r.index,
                    t.state,
                    t.exit,
                    r.jobs.len(),
                    t.log
                )),
                None => RunFate::Failed(format!(
                    "Slurm task {job}_{} never reported a state",
                    r.index
                )),
            };
            (name, fate)
        })
        .collect();
    let incomplete = incomplete_runs(&a.out.join("analysis"));
    let failures = failure_lines(&fates, &incomplete, helpers_ok);
    crate::node::report::write(&a.out, scenes, wall, &failures)?;
    for f in &failures {
        eprintln!("gran-node submit: {f}");
    }
    println!(
        "gran-node submit: {} runs in {wall:.0} s, {} failed or incomplete -> {}",
        runs.len(),
        failures.len(),
        a.out.display()
    );
    Ok(ExitCode::from(exit_code(interrupted, &fates, &failures)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_slowest_running_run_is_read_from_the_analyzer_log() {
        let dir = std::env::temp_dir().join(format!("gn-follow-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let log = dir.join("analyze.log");
        std::fs::write(
            &log,
            "analyze s/md/1: tau -1.0, T/T_Haff 1.000, a2 0.0016, lag 0.01 s\n\
             analyze s/md/0: tau 19.0, T/T_Haff 1.062, a2 -0.0182, lag 0.03 s\n\
             analyze s/md/1: tau 24.0, T/T_Haff 1.090, a2 -0.0187, lag 0.00 s\n",
        )
        .expect("log");
        let tau = newest_tau(&log);
        assert_eq!(tau.get("s/md/0"), Some(&19.0));
        assert_eq!(tau.get("s/md/1"), Some(&24.0));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
