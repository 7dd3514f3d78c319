//! `gran-node run`: the embedded default. Every node of a study as a child process on
//! this machine, over loopback: router, recorder, live analyzer, and the engines.
//!
//! Owns: the plan (every run of every scene, each with the engine its file names), the
//! model statement per scene, starting and waiting for the children (MD runs `--jobs`
//! at a time, one DSMC run at a time on all threads), progress, Ctrl-C (SIGINT to every
//! child: the recorder closes its file, nothing recorded is lost), and the report
//! (`index.html`, by [`super::report`]). Children's logs go to `DIR/logs/`.

use super::signal::Stop;
use crate::config::{EngineKind, Scene};
use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressStyle};
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitCode, Stdio};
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
}

/// One engine run to start.
struct Job {
    scene: Scene,
    run: u32,
}

/// Why each scene gets the model it gets.
pub fn model_statement(s: &Scene) -> String {
    let lc = crate::theory::lc_over_lambda_h(s.restitution, crate::theory::a2_vne(s.restitution));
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
            s.dsmc_params(0).model().1
        ),
    }
}

fn child(args: &[&str], log: &Path, capture_stdout: bool) -> anyhow::Result<Child> {
    let exe = std::env::current_exe().context("locating the gran-node binary")?;
    let err = File::create(log).with_context(|| format!("creating {}", log.display()))?;
    let out = if capture_stdout {
        Stdio::piped()
    } else {
        Stdio::from(err.try_clone()?)
    };
    Command::new(exe)
        .args(args)
        .stdin(Stdio::null())
        .stdout(out)
        .stderr(Stdio::from(err))
        .spawn()
        .with_context(|| format!("starting gran-node {}", args.join(" ")))
}

fn interrupt(c: &Child) {
    // SAFETY: kill(2) on a child's pid with a valid signal number has no memory effects.
    unsafe {
        libc::kill(c.id() as libc::pid_t, libc::SIGINT);
    }
}

/// Runs `gran-node run`.
pub fn main(a: &RunArgs) -> anyhow::Result<ExitCode> {
    let mut scenes = Vec::new();
    for p in &a.scenes {
        scenes.extend(crate::config::load_scenes(p)?);
    }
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
    let total = jobs.len().to_string();
    let stop = Stop::install();
    let port = std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port();
    let ep = format!("tcp/127.0.0.1:{port}");
    let mut router = child(
        &["router", "--listen", &ep],
        &logs.join("router.log"),
        false,
    )?;
    wait_port(port)?;
    let file = a.out.join("recording.mcap");
    let analysis = a.out.join("analysis");
    let mut helpers = vec![
        child(
            &[
                "record",
                "--connect",
                &ep,
                "-o",
                path(&file)?,
                "--runs",
                &total,
            ],
            &logs.join("record.log"),
            false,
        )?,
        child(
            &[
                "analyze",
                "--connect",
                &ep,
                "--runs",
                &total,
                "--out",
                path(&analysis)?,
            ],
            &logs.join("analyze.log"),
            false,
        )?,
    ];
    let started = Instant::now();
    let jobs_at_once = a.jobs.unwrap_or_else(rayon::current_num_threads).max(1);
    let finished = run_engines(&jobs, &ep, &logs, jobs_at_once, &stop)?;
    if !finished {
        helpers.iter().for_each(interrupt);
    }
    for h in &mut helpers {
        wait_child(h, Duration::from_secs(600), &stop)?;
    }
    interrupt(&router);
    let _ = wait_child(&mut router, Duration::from_secs(10), &stop);
    let _ = router.kill();
    let wall = started.elapsed().as_secs_f64();
    super::report::write(&a.out, &scenes, wall)?;
    println!(
        "gran-node run: {} runs in {wall:.0} s -> {}",
        jobs.len(),
        a.out.join("index.html").display()
    );
    Ok(if finished {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(130)
    })
}

fn path(p: &Path) -> anyhow::Result<&str> {
    p.to_str()
        .with_context(|| format!("{} is not UTF-8", p.display()))
}

fn wait_port(port: u16) -> anyhow::Result<()> {
    let end = Instant::now() + Duration::from_secs(10);
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        if Instant::now() > end {
            bail!("the router did not open port {port} within 10 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    Ok(())
}

/// Waits for a child (or a stop request, then it is interrupted and awaited).
fn wait_child(c: &mut Child, limit: Duration, stop: &Stop) -> anyhow::Result<()> {
    let end = Instant::now() + limit;
    let mut asked = false;
    loop {
        if let Some(status) = c.try_wait()? {
            if !status.success() && !asked {
                eprintln!("gran-node run: a child exited with {status} (see logs/)");
            }
            return Ok(());
        }
        if (stop.requested() || Instant::now() > end) && !asked {
            interrupt(c);
            asked = true;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Runs the engines: MD `at_once` at a time, DSMC one at a time; false if stopped.
fn run_engines(
    jobs: &[Job],
    ep: &str,
    logs: &Path,
    at_once: usize,
    stop: &Stop,
) -> anyhow::Result<bool> {
    let bar = ProgressBar::new(jobs.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("runs [{elapsed_precise}] {bar:30} {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut running: Vec<(Child, bool)> = Vec::new();
    let mut next = 0;
    while next < jobs.len() || !running.is_empty() {
        if stop.requested() {
            running.iter().for_each(|(c, _)| interrupt(c));
            for (c, _) in &mut running {
                let _ = c.wait();
            }
            bar.abandon_with_message("stopped");
            return Ok(false);
        }
        let dsmc_running = running.iter().any(|(_, d)| *d);
        if let Some(j) = jobs.get(next) {
            let dsmc = j.scene.engine == EngineKind::Dsmc;
            let room = if dsmc {
                running.is_empty()
            } else {
                !dsmc_running && running.len() < at_once
            };
            if room {
                running.push((start_engine(j, ep, logs)?, dsmc));
                next += 1;
                continue;
            }
        }
        let mut k = 0;
        while k < running.len() {
            if let Some(status) = running[k].0.try_wait()? {
                let (mut c, _) = running.swap_remove(k);
                let mut line = String::new();
                if let Some(mut out) = c.stdout.take() {
                    use std::io::Read;
                    out.read_to_string(&mut line).ok();
                }
                say(&bar, line.trim_end());
                if !status.success() {
                    say(
                        &bar,
                        &format!("gran-node run: an engine exited with {status}"),
                    );
                }
                bar.inc(1);
            } else {
                k += 1;
            }
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    bar.finish_and_clear();
    Ok(true)
}

/// A line above the progress bar, or on stdout when there is no bar (not a terminal).
fn say(bar: &ProgressBar, line: &str) {
    if bar.is_hidden() {
        println!("{line}");
    } else {
        bar.println(line);
    }
}

fn start_engine(j: &Job, ep: &str, logs: &Path) -> anyhow::Result<Child> {
    let engine = j.scene.engine.as_str();
    let run = j.run.to_string();
    let log = logs.join(format!("{}-{engine}-{}.log", j.scene.name, j.run));
    child(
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
