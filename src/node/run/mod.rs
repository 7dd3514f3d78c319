//! `gran-node run`: the embedded default. Every node of a study as a child process on
//! this machine, over loopback: router, recorder, live analyzer, and the engines.
//!
//! Owns: the plan (every run of every scene, each with the engine its file names), the
//! model statement per scene, starting and waiting for the children (MD runs `--jobs`
//! at a time, one DSMC run at a time on all threads), progress, Ctrl-C (SIGINT to every
//! child: the recorder closes its file, nothing recorded is lost), the verdict and the
//! exit code, and the report (`index.html`, by [`crate::node::run::report`]). Children's logs go
//! to `DIR/logs/`; no child outlives `run` ([`crate::node::run::children::Children`]).
//!
//! Exit codes: 130 if interrupted (SIGINT, SIGTERM, or SIGHUP: a hang-up, after which
//! what `run` prints goes to `DIR/logs/run.log`); 2 for bad input (nothing started); 1 if a run failed
//! (its engine could not start, or exited other than completed or collapsed), a run
//! arrived incomplete, or the recorder or analyzer failed; 3 if a run collapsed; else 0.
//! A run that fails does not stop the suite.

pub(crate) mod children;
pub(crate) mod report;
pub(crate) mod table;

use crate::config::{EngineKind, Scene};
use crate::node::run::children::Children;
use crate::node::signal::Stop;
use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::process::{ExitCode, ExitStatus};
use std::time::{Duration, Instant};

/// Arguments of `gran-node run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Scene or suite files (each scene runs with the engine its file names).
    #[arg(required = true, value_name = "SCENE|SUITE")]
    scenes: Vec<PathBuf>,
    /// Output folder: recording.mcap, analysis/, logs/ and index.html.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// MD runs at once (default: one per core).
    #[arg(long, value_name = "N")]
    jobs: Option<usize>,
    /// Serve the live analysis to the Foxglove app on HOST:PORT (the analyzer's
    /// `--foxglove`; default 127.0.0.1:8765).
    #[arg(long, value_name = "ADDR", num_args = 0..=1,
          default_missing_value = crate::node::analyze::foxglove_live::DEFAULT_ADDR)]
    foxglove: Option<String>,
}

/// One engine run to start.
struct Job {
    scene: Scene,
    run: u32,
}

/// Why each scene gets the model it gets.
pub fn model_statement(s: &Scene) -> String {
    let d = s.dimension;
    let lc = d.lc_over_lambda_h(s.restitution, d.a2_vne(s.restitution));
    let stable = if s.box_mfp < lc { "stable" } else { "unstable" };
    match s.engine {
        EngineKind::Md => format!(
            "{}: MD, n = {}: a finite density, so MD (the Boltzmann equation holds only as \
             n -> 0); L = {:.1} lambda_H against L_c = {lc:.1}: {stable} HCS",
            s.name, s.density, s.box_mfp
        ),
        EngineKind::Dsmc => format!(
            "{}: DSMC (the Boltzmann limit), {}",
            s.name,
            s.dsmc_params(0).model_in(d).1
        ),
    }
}

/// How one engine run ended, as `run` saw it.
#[derive(Debug, Clone, PartialEq)]
pub enum RunFate {
    /// Exit 0: completed, and acknowledged by the recorder and the analyzer.
    Completed,
    /// Exit 3: inelastic collapse (a result, not a failure).
    Collapsed,
    /// Could not start, or exited otherwise: why.
    Failed(String),
}

/// Each run's name (`scene/engine/K`) and fate, in plan order.
pub type Fates = Vec<(String, RunFate)>;

/// Runs `gran-node run`.
pub fn main(a: &RunArgs) -> anyhow::Result<ExitCode> {
    let scenes = crate::config::load_all(&a.scenes)?;
    let logs = a.out.join("logs");
    std::fs::create_dir_all(&logs).with_context(|| format!("creating {}", logs.display()))?;
    for s in &scenes {
        eprintln!("gran-node run: {}", model_statement(s));
    }
    let jobs: Vec<Job> = scenes
        .iter()
        .flat_map(|s| {
            (0..s.runs).map(|run| Job {
                scene: s.clone(),
                run,
            })
        })
        .collect();
    let stop = Stop::install();
    // After a hang-up the terminal is gone: what `run` still has to say goes here.
    stop.hangup_log(logs.join("run.log"));
    let mut kids = Children::default();
    let started = Instant::now();
    let (fates, helpers_ok) = suite(a, &jobs, &logs, &mut kids, &stop)?;
    drop(kids);
    let wall = started.elapsed().as_secs_f64();
    let incomplete = incomplete_runs(&a.out.join("analysis"));
    let failures = failure_lines(&fates, &incomplete, helpers_ok);
    crate::node::run::report::write(&a.out, &scenes, wall, &failures)?;
    for f in &failures {
        eprintln!("gran-node run: {f}");
    }
    let code = exit_code(stop.requested(), &fates, &failures);
    let listed = match failures.is_empty() {
        true => String::new(),
        false => format!(" ({})", failures.join("; ")),
    };
    println!(
        "gran-node run: {} runs in {wall:.0} s, {}{listed} -> {}",
        jobs.len(),
        verdict_words(&fates, &failures),
        a.out.join("index.html").display()
    );
    Ok(ExitCode::from(code))
}

/// Starts router, recorder and analyzer, runs every engine, waits for the listeners;
/// the fates of the runs and whether both listeners exited 0.
fn suite(
    a: &RunArgs,
    jobs: &[Job],
    logs: &Path,
    kids: &mut Children,
    stop: &Stop,
) -> anyhow::Result<(Fates, bool)> {
    let total = jobs.len().to_string();
    let port = std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port();
    let ep = format!("tcp/127.0.0.1:{port}");
    let router = kids.start(
        &["router", "--listen", &ep],
        &logs.join("router.log"),
        false,
    )?;
    wait_port(port)?;
    let file = a.out.join("recording.mcap");
    let analysis = a.out.join("analysis");
    let listen = ["--connect", &ep, "--runs", &total];
    let rec = kids.start(
        &[&["record", "-o", path(&file)?][..], &listen[..]].concat(),
        &logs.join("record.log"),
        false,
    )?;
    let fox: Vec<&str> = a
        .foxglove
        .iter()
        .flat_map(|f| ["--foxglove", f.as_str()])
        .collect();
    let an = kids.start(
        &[
            &["analyze", "--out", path(&analysis)?][..],
            &listen[..],
            &fox[..],
        ]
        .concat(),
        &logs.join("analyze.log"),
        false,
    )?;
    let jobs_at_once = a.jobs.unwrap_or_else(rayon::current_num_threads).max(1);
    let fates = run_engines(jobs, &ep, logs, jobs_at_once, stop, kids)?;
    // Every engine that exited 0 was acknowledged by both listeners; a run that never
    // started (or died before its token) will never end for them: give them a moment
    // for what is in flight, then stop them rather than wait for runs that cannot come.
    let all_done = fates.len() == jobs.len() && fates.iter().all(|(_, f)| *f == RunFate::Completed);
    let patience = if all_done && !stop.requested() {
        Duration::from_secs(600)
    } else {
        crate::bus::engines::GRACE + Duration::from_secs(3)
    };
    let deadline = Instant::now() + patience;
    let mut helpers_ok = true;
    for (id, name) in [(rec, "recorder"), (an, "analyzer")] {
        let status = kids.wait(id, deadline)?;
        if !status.is_some_and(|s| s.success()) {
            helpers_ok = false;
            let how = status.map_or("was killed".to_string(), |s| format!("exited with {s}"));
            eprintln!("gran-node run: the {name} {how} (see logs/)");
        }
    }
    kids.wait(router, Instant::now())?;
    Ok((fates, helpers_ok))
}

/// Runs whose used copy the analyzer found incomplete (`analysis/verdicts.json`).
pub(super) fn incomplete_runs(analysis: &Path) -> Vec<(String, String)> {
    let Ok(text) = std::fs::read_to_string(analysis.join("verdicts.json")) else {
        return vec![];
    };
    let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    v["copies"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|c| c["used"] == true && c["complete"] == false)
        .map(|c| {
            let s = |k: &str| c[k].as_str().unwrap_or("").to_string();
            (s("run"), s("verdict"))
        })
        .collect()
}

/// One line per failed or incomplete run, and for listeners that failed.
pub(super) fn failure_lines(
    fates: &Fates,
    incomplete: &[(String, String)],
    helpers_ok: bool,
) -> Vec<String> {
    let mut out: Vec<String> = fates
        .iter()
        .filter_map(|(run, f)| match f {
            RunFate::Failed(why) => Some(format!("run {run} failed: {why}")),
            _ => None,
        })
        .collect();
    for (run, why) in incomplete {
        if !fates
            .iter()
            .any(|(r, f)| r == run && matches!(f, RunFate::Failed(_)))
        {
            out.push(format!("run {run} is incomplete: {why}"));
        }
    }
    if !helpers_ok {
        out.push(
            "the recorder or the analyzer failed (see logs/record.log, logs/analyze.log)".into(),
        );
    }
    out
}

/// The exit code of the rules in the module doc.
pub(super) fn exit_code(interrupted: bool, fates: &Fates, failures: &[String]) -> u8 {
    if interrupted {
        130
    } else if !failures.is_empty() {
        1
    } else if fates.iter().any(|(_, f)| *f == RunFate::Collapsed) {
        crate::node::EXIT_COLLAPSE
    } else {
        0
    }
}

fn verdict_words(fates: &Fates, failures: &[String]) -> String {
    let count = |want: fn(&RunFate) -> bool| fates.iter().filter(|(_, f)| want(f)).count();
    format!(
        "{} completed, {} collapsed, {} failed or incomplete",
        count(|f| *f == RunFate::Completed),
        count(|f| *f == RunFate::Collapsed),
        failures.len()
    )
}

fn path(p: &Path) -> anyhow::Result<&str> {
    p.to_str()
        .with_context(|| format!("{} is not UTF-8", p.display()))
}

pub(super) fn wait_port(port: u16) -> anyhow::Result<()> {
    let end = Instant::now() + Duration::from_secs(10);
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        if Instant::now() > end {
            bail!("the router did not open port {port} within 10 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    Ok(())
}

/// The fate of an engine run from its exit status.
fn fate(status: ExitStatus, log: &str) -> RunFate {
    match status.code() {
        Some(0) => RunFate::Completed,
        Some(c) if c == i32::from(crate::node::EXIT_COLLAPSE) => RunFate::Collapsed,
        _ => RunFate::Failed(format!("its engine exited with {status} (see {log})")),
    }
}

/// The engine runs of a suite in progress: which are running, and each one's fate.
struct Engines<'a> {
    jobs: &'a [Job],
    fates: Vec<Option<RunFate>>,
    running: Vec<(u32, usize)>,
    next: usize,
    bar: ProgressBar,
}

impl Engines<'_> {
    /// Whether job `next` may start now: DSMC alone (it uses every core), MD `at_once`.
    fn room(&self, at_once: usize) -> bool {
        let dsmc = |j: &Job| j.scene.engine == EngineKind::Dsmc;
        match self.jobs.get(self.next) {
            Some(j) if dsmc(j) => self.running.is_empty(),
            Some(_) => {
                !self.running.iter().any(|(_, k)| dsmc(&self.jobs[*k]))
                    && self.running.len() < at_once
            }
            None => false,
        }
    }

    /// Starts job `next`; a run that cannot start is one failed run.
    fn start_next(&mut self, ep: &str, logs: &Path, kids: &mut Children) {
        let j = &self.jobs[self.next];
        match start_engine(j, ep, logs, kids) {
            Ok(id) => self.running.push((id, self.next)),
            Err(e) => {
                let why = format!("could not start: {e:#}");
                say(&self.bar, &format!("gran-node run: {} {why}", name(j)));
                self.fates[self.next] = Some(RunFate::Failed(why));
                self.bar.inc(1);
            }
        }
        self.next += 1;
    }

    /// Takes in every engine that has exited: its summary line and its fate.
    fn reap(&mut self, kids: &mut Children) -> anyhow::Result<()> {
        let mut k = 0;
        while k < self.running.len() {
            let (id, j) = self.running[k];
            let Some((status, line)) = kids.reap(id)? else {
                k += 1;
                continue;
            };
            self.running.swap_remove(k);
            say(&self.bar, line.trim_end());
            let f = fate(status, &log_name(&self.jobs[j]));
            if let RunFate::Failed(why) = &f {
                say(
                    &self.bar,
                    &format!("gran-node run: {}: {why}", name(&self.jobs[j])),
                );
            }
            self.fates[j] = Some(f);
            self.bar.inc(1);
        }
        Ok(())
    }
}

/// Runs the engines: MD `at_once` at a time, DSMC one at a time; each run's fate (the
/// runs not started when a stop was requested are left out).
fn run_engines(
    jobs: &[Job],
    ep: &str,
    logs: &Path,
    at_once: usize,
    stop: &Stop,
    kids: &mut Children,
) -> anyhow::Result<Fates> {
    let bar = ProgressBar::new(jobs.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("runs [{elapsed_precise}] {bar:30} {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut e = Engines {
        jobs,
        fates: vec![None; jobs.len()],
        running: Vec::new(),
        next: 0,
        bar,
    };
    let mut asked = false;
    while (e.next < jobs.len() && !stop.requested()) || !e.running.is_empty() {
        if stop.requested() {
            if !std::mem::replace(&mut asked, true) {
                for (id, _) in &e.running {
                    kids.get(*id)
                        .into_iter()
                        .for_each(crate::node::run::children::interrupt);
                }
            }
        } else if e.room(at_once) {
            e.start_next(ep, logs, kids);
            continue;
        }
        e.reap(kids)?;
        std::thread::sleep(Duration::from_millis(50));
    }
    if stop.requested() {
        e.bar.abandon_with_message("stopped");
    } else {
        e.bar.finish_and_clear();
    }
    Ok(jobs
        .iter()
        .zip(e.fates)
        .filter_map(|(j, f)| f.map(|f| (name(j), f)))
        .collect())
}

/// A line above the progress bar, or on stdout when there is no bar (not a terminal).
fn say(bar: &ProgressBar, line: &str) {
    if line.is_empty() {
        return;
    }
    if bar.is_hidden() {
        println!("{line}");
    } else {
        bar.println(line);
    }
}

fn name(j: &Job) -> String {
    format!("{}/{}/{}", j.scene.name, j.scene.engine.as_str(), j.run)
}

fn log_name(j: &Job) -> String {
    format!(
        "logs/{}-{}-{}.log",
        j.scene.name,
        j.scene.engine.as_str(),
        j.run
    )
}

fn start_engine(j: &Job, ep: &str, logs: &Path, kids: &mut Children) -> anyhow::Result<u32> {
    let engine = j.scene.engine.as_str();
    let run = j.run.to_string();
    let log = logs.join(format!("{}-{engine}-{}.log", j.scene.name, j.run));
    kids.start(
        &[
            engine,
            "--connect",
            ep,
            "--scene",
            path(&j.scene.path)?,
            "--run",
            &run,
            "--wait-for",
            "record,analyze",
        ],
        &log,
        true,
    )
}
