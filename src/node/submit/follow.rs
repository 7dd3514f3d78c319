//! Following a submission: the listeners, the array tasks, retries and the verdict.
//!
//! Owns: the live part of `gran-node submit` — the router (on `--listen` and loopback),
//! recorder and analyzer as children, the watch of acknowledged run ends on the bus
//! ([`crate::bus::ends`]), one poll every 2 s judging each run ([`super::attempts`]),
//! resubmission of failed tasks (`sbatch --array=K`, up to `--retries`, the superseded
//! attempt cancelled), one progress line per change of the counts, `scancel` on Ctrl-C,
//! stopping the listeners once every run has its fate, and the report.
//!
//! `kill -9` of `submit` (or the OOM killer): its router, recorder and analyzer get
//! SIGINT from the kernel (a parent-death signal), so the recording is closed whole;
//! the Slurm jobs stay queued, and each of their engines fails within its `--rejoin`
//! time (30 s) of finding no router: nothing hangs, and `scancel -n gran-SCENE` clears
//! what is left.

use super::SubmitArgs;
use super::attempts::{Attempts, Next, Slurm};
use super::script::{self, Common};
use super::slurm::{self, Task};
use crate::bus::ends::Ends;
use crate::bus::transport::{Mode, TransportArgs};
use crate::config::Scene;
use crate::node::run::children::Children;
use crate::node::run::{RunFate, exit_code, failure_lines, incomplete_runs, wait_port};
use crate::node::signal::Stop;
use anyhow::Context;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

fn text(p: &Path) -> anyhow::Result<&str> {
    p.to_str()
        .with_context(|| format!("{} is not UTF-8", p.display()))
}

/// Starts the router and the two listeners (with no `--runs`: a killed attempt's lost
/// engine must not count as its run's end; `submit` stops them itself); their child ids
/// and the router's loopback endpoint.
fn listeners(
    a: &SubmitArgs,
    kids: &mut Children,
    tls: Option<&Path>,
) -> anyhow::Result<([u32; 3], String)> {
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
    Ok(([router, rec, an], local))
}

/// This process's own session on the router at `local` (with TLS, the recorder's
/// login, which may hear every key) and its watch of the suite's run ends.
fn watch_ends(
    local: &str,
    tls: Option<&Path>,
    scenes: &[Scene],
) -> anyhow::Result<(crate::bus::Session, Ends)> {
    let t = TransportArgs {
        connect: vec![local.to_string()],
        config: tls.map(|d| d.join("recorder-tls.json5")),
        ..Default::default()
    };
    let session = t.open(Mode::Client)?;
    let keys: Vec<_> = scenes
        .iter()
        .enumerate()
        .flat_map(|(k, s)| (0..s.runs).filter_map(move |i| Attempts::new(k, i, 0).key(scenes)))
        .collect();
    let ends = Ends::watch(&session, &keys)?;
    Ok((session, ends))
}

/// Runs the submission; see the module doc.
pub fn run(
    a: &SubmitArgs,
    scenes: &[Scene],
    scripts: &[PathBuf],
    common: &Common<'_>,
    tls: Option<&Path>,
) -> anyhow::Result<ExitCode> {
    let stop = Stop::install();
    stop.hangup_log(a.out.join("logs").join("submit.log"));
    let started = Instant::now();
    let mut kids = Children::default();
    let ([router, rec, an], local) = listeners(a, &mut kids, tls)?;
    let (session, ends) = watch_ends(&local, tls, scenes)?;
    let mut runs = Vec::new();
    let job = Jobs {
        scenes,
        scripts,
        common,
    };
    let followed =
        submit_all(&job, &mut runs).and_then(|()| follow(a, &job, &ends, &mut runs, &stop));
    let open = |runs: &[Attempts]| -> Vec<String> {
        runs.iter()
            .filter(|r| r.fate.is_none())
            .map(Attempts::task_id)
            .collect()
    };
    let interrupted = match followed {
        Ok(i) => i,
        Err(e) => {
            // Nothing is left queued behind an error (the listeners stop as `kids` drops).
            cancel(&open(&runs));
            return Err(e.context("gran-node submit stopped; its Slurm jobs were cancelled"));
        }
    };
    if interrupted {
        cancel(&open(&runs));
    }
    drop(ends);
    crate::bus::close(&session);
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

/// Cancels tasks; a failure is named (the tasks may still be queued).
fn cancel(ids: &[String]) {
    if let Err(e) = slurm::scancel(ids) {
        eprintln!(
            "gran-node submit: could not cancel {}: {e:#}",
            ids.join(" ")
        );
    }
}

/// What a (re)submission needs: the scenes, their scripts, the shared directives.
struct Jobs<'a> {
    scenes: &'a [Scene],
    scripts: &'a [PathBuf],
    common: &'a Common<'a>,
}

impl Jobs<'_> {
    /// Submits scene `k`'s script, all of its array or only index `only`.
    fn submit(&self, k: usize, only: Option<u32>) -> anyhow::Result<u64> {
        let only = only.map(|i| i.to_string());
        let d = script::directives(&self.scenes[k], self.common, only.as_deref());
        slurm::sbatch(&self.scripts[k], &d)
    }
}

/// Submits every scene's script; each run's first attempt into `runs`.
fn submit_all(job: &Jobs<'_>, runs: &mut Vec<Attempts>) -> anyhow::Result<()> {
    for (k, s) in job.scenes.iter().enumerate() {
        let id = job.submit(k, None)?;
        eprintln!("gran-node submit: {} ({} runs): job {id}", s.name, s.runs);
        runs.extend((0..s.runs).map(|index| Attempts::new(k, index, id)));
    }
    Ok(())
}

/// Polls until every run has its fate; true if interrupted.
fn follow(
    a: &SubmitArgs,
    job: &Jobs<'_>,
    ends: &Ends,
    runs: &mut [Attempts],
    stop: &Stop,
) -> anyhow::Result<bool> {
    let mut shown = String::new();
    loop {
        if stop.requested() {
            return Ok(true);
        }
        let mut asked: BTreeMap<u64, Option<Vec<Task>>> = BTreeMap::new();
        for r in runs.iter_mut().filter(|r| r.fate.is_none()) {
            let newest = r.jobs.last().copied().unwrap_or(0);
            let known = match asked.entry(newest) {
                std::collections::btree_map::Entry::Occupied(e) => e.into_mut(),
                std::collections::btree_map::Entry::Vacant(e) => e.insert(slurm::tasks(newest)?),
            };
            let said = match known.as_deref() {
                Some(tasks) => Slurm::Tasks(tasks),
                None => Slurm::Forgotten(slurm::accounted(newest, r.index)),
            };
            let bus = r.key(job.scenes).and_then(|rk| ends.outcome(&rk));
            if let Next::Resubmit = r.judge(bus, said, Instant::now()) {
                retry(a, job, r)?;
            }
        }
        let line = progress(
            runs,
            job.scenes,
            &newest_tau(&a.out.join("logs/analyze.log")),
        );
        if line != shown {
            eprintln!("gran-node submit: {line}");
            shown = line;
        }
        if runs.iter().all(|r| r.fate.is_some()) {
            return Ok(false);
        }
        std::thread::sleep(Duration::from_secs(2));
    }
}

/// Resubmits run `r` while retries last (cancelling the attempt it supersedes, which
/// Slurm might still requeue), else seals its failure.
fn retry(a: &SubmitArgs, job: &Jobs<'_>, r: &mut Attempts) -> anyhow::Result<()> {
    if r.jobs.len() > a.retries as usize {
        r.failed();
        return Ok(());
    }
    let (state, exit) = r.last.as_ref().map_or((String::new(), String::new()), |t| {
        (t.state.clone(), t.exit.clone())
    });
    eprintln!(
        "gran-node submit: run {}: Slurm task {} ended {state} (exit {exit}); resubmitting \
         (attempt {} of {})",
        r.name(job.scenes),
        r.task_id(),
        r.jobs.len() + 1,
        a.retries + 1
    );
    if r.last.as_ref().map(Task::phase) == Some(slurm::Phase::MayRequeue) {
        cancel(&[r.task_id()]);
    }
    let id = job.submit(r.scene, Some(r.index))?;
    r.resubmitted(id);
    Ok(())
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
        let running = r.last.as_ref().is_some_and(|t| t.state == "RUNNING");
        if running && r.fate.is_none() {
            let key = r.name(scenes);
            slowest = slowest.min(tau.get(&key).copied().unwrap_or(f64::NEG_INFINITY));
        }
        let k = match (&r.fate, &r.last) {
            (Some(RunFate::Failed(_)), _) => 3,
            (Some(_), _) => 2,
            (None, None) => 0,
            (None, Some(t)) if t.state == "PENDING" => 0,
            (None, Some(_)) => 1,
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
            let fate = r.fate.clone().unwrap_or_else(|| {
                RunFate::Failed(format!("Slurm task {} was still open", r.task_id()))
            });
            (r.name(scenes), fate)
        })
        .collect();
    let incomplete = incomplete_runs(&a.out.join("analysis"));
    let failures = failure_lines(&fates, &incomplete, helpers_ok);
    crate::node::run::report::write(&a.out, scenes, wall, &failures)?;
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
