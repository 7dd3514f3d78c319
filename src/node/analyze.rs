//! `gran-node analyze`: the paper's observables from recordings (live input follows).
//!
//! Owns: the analysis process: reading inputs into an [`Analyzer`], writing per scene
//! and engine `timeseries.csv` (per snapshot, averaged over runs, with standard
//! errors), `collisional.csv` (per window) and `summary.json`.

use crate::analysis::Analyzer;
use crate::analysis::run::RunAnalysis;
use crate::analysis::summary::summary;
use crate::record;
use anyhow::Context;
use std::io::{BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `gran-node analyze`.
#[derive(Debug, clap::Args)]
pub struct AnalyzeArgs {
    /// Recordings to analyze (.mcap); without it, analyze live from the bus.
    #[arg(long, num_args = 1.., value_name = "FILE")]
    input: Vec<PathBuf>,
    /// Live: the data to subscribe to.
    #[arg(long, default_value = crate::protocol::keys::ALL_DATA, value_name = "EXPR")]
    key: String,
    /// Live: stop after this many runs have ended.
    #[arg(long, value_name = "N")]
    runs: Option<u32>,
    /// Live: stop after this many seconds without a message, once one has arrived.
    #[arg(long, value_name = "SECONDS")]
    idle: Option<f64>,
    #[command(flatten)]
    transport: crate::transport::TransportArgs,
    /// Output folder: DIR/<scene>/<engine>/{timeseries.csv, collisional.csv, summary.json}.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

/// Runs the analysis of recordings, or live.
pub fn main(a: &AnalyzeArgs) -> anyhow::Result<ExitCode> {
    let an = if a.input.is_empty() {
        live(a)?
    } else {
        recordings(&a.input)?
    };
    write_outputs(&an, &a.out)?;
    Ok(ExitCode::SUCCESS)
}

/// Subscribes and analyzes until enough runs ended, the bus went idle, or a signal.
fn live(a: &AnalyzeArgs) -> anyhow::Result<Analyzer> {
    use std::time::{Duration, Instant};
    use zenoh::Wait;
    let stop = super::signal::Stop::install();
    let session = a.transport.open(crate::transport::Mode::Client)?;
    let listener = super::listen(&session, &a.key, "analyze")?;
    let sub = &listener.sub;
    let mut an = Analyzer::default();
    let (mut ended, mut last, mut shown) = (0u32, None::<Instant>, Instant::now());
    while !stop.requested() {
        if let Some(s) = sub.recv_timeout(Duration::from_millis(100)).ok().flatten() {
            let key = s.key_expr().as_str().to_string();
            let bytes = s.payload().to_bytes();
            an.add(&key, &bytes);
            last = Some(Instant::now());
            if key.ends_with("/run_end") {
                ended += 1;
                super::acknowledge(&session, &key, "analyze");
                publish_summaries(&session, &an);
            } else if key.ends_with("/snapshot") && shown.elapsed() >= Duration::from_secs(1) {
                status_lines(&an);
                shown = Instant::now();
            }
        }
        if super::listening_done(a.runs, a.idle, ended, last) {
            break;
        }
    }
    session.close().wait().ok();
    Ok(an)
}

/// One line per run on stderr: tau, T over Haff's law, a2, and how far behind the
/// engine the analysis is (wall-clock age of the last snapshot).
fn status_lines(an: &Analyzer) {
    for (rk, r) in &an.runs {
        let (Some(start), Some(row)) = (&r.start, r.rows.values().next_back()) else {
            continue;
        };
        let haff = (-2.0 * crate::theory::zeta0(start.restitution) * row.tau.max(0.0)).exp();
        eprintln!(
            "analyze {}/{}/{}: tau {:.1}, T/T_Haff {:.3}, a2 {:.4}",
            rk.scene,
            rk.engine,
            rk.run,
            row.tau,
            row.stats.temperature / haff,
            row.stats.a2
        );
    }
}

/// Publishes each group's current summary on `gran/analysis/<scene>/<engine>/summary`.
fn publish_summaries(session: &zenoh::Session, an: &Analyzer) {
    use crate::protocol::keys::{self, Id};
    use zenoh::Wait;
    for ((scene, engine), runs) in an.groups() {
        let (Ok(s), Ok(e), Ok(w)) = (
            Id::new("scene", &scene),
            Id::new("engine", &engine),
            Id::new("what", "summary"),
        ) else {
            continue;
        };
        let json = summary(&scene, &engine, &runs).to_string();
        if let Err(err) = session.put(keys::analysis(&s, &e, &w), json).wait() {
            eprintln!("gran-node analyze: publishing the summary of {scene}/{engine}: {err}");
        }
    }
}

/// Reads recordings into an analyzer.
fn recordings(inputs: &[PathBuf]) -> anyhow::Result<Analyzer> {
    let mut an = Analyzer::default();
    for path in inputs {
        let f = super::open_recording(path)?;
        for m in record::read(BufReader::new(f)) {
            match m {
                Ok(m) => an.add(&m.key, &m.data),
                Err(e) => {
                    eprintln!(
                        "gran-node analyze: {}: stopped reading: {e}",
                        path.display()
                    );
                    break;
                }
            }
        }
    }
    Ok(an)
}

/// Writes the outputs of every scene and engine under `out`.
fn write_outputs(an: &Analyzer, out: &Path) -> anyhow::Result<()> {
    for ((scene, engine), runs) in an.groups() {
        let dir = out.join(&scene).join(&engine);
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        write_timeseries(&dir.join("timeseries.csv"), &runs)?;
        write_collisional(&dir.join("collisional.csv"), &runs)?;
        write_histograms(&dir, &runs)?;
        let s = summary(&scene, &engine, &runs);
        let p = dir.join("summary.json");
        std::fs::write(&p, serde_json::to_string_pretty(&s)? + "\n")
            .with_context(|| format!("writing {}", p.display()))?;
        println!("{scene}/{engine}: {} runs -> {}", runs.len(), dir.display());
    }
    Ok(())
}

fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (m, (var / n).sqrt())
}

/// A buffered output file, its creation error naming the path.
fn csv(path: &Path) -> anyhow::Result<std::io::BufWriter<std::fs::File>> {
    let f = std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    Ok(std::io::BufWriter::new(f))
}

fn write_timeseries(path: &Path, runs: &[&RunAnalysis]) -> anyhow::Result<()> {
    let mut f = csv(path)?;
    writeln!(
        f,
        "tau,temperature,temperature_err,a2,a2_err,delta_over_el,n_max,delta_u_over_el,runs"
    )?;
    let Some(first) = runs.first() else {
        return Ok(());
    };
    let refs: Vec<(f64, f64)> = runs
        .iter()
        .map(|r| {
            (
                r.elastic_mean(|s| s.delta).unwrap_or(f64::NAN),
                r.elastic_mean(|s| s.delta_u).unwrap_or(f64::NAN),
            )
        })
        .collect();
    for (k, row) in &first.rows {
        let rows: Vec<_> = runs
            .iter()
            .zip(&refs)
            .filter_map(|(r, rf)| r.rows.get(k).map(|x| (x, rf)))
            .collect();
        let col = |g: &dyn Fn(&crate::analysis::run::Row, &(f64, f64)) -> f64| {
            mean_se(&rows.iter().map(|(x, rf)| g(x, rf)).collect::<Vec<_>>())
        };
        let (t, te) = col(&|x, _| x.stats.temperature);
        let (a2, a2e) = col(&|x, _| x.stats.a2);
        let (d, _) = col(&|x, rf| x.stats.delta / rf.0);
        let (nm, _) = col(&|x, _| x.stats.n_max);
        let (du, _) = col(&|x, rf| x.stats.delta_u / rf.1);
        writeln!(
            f,
            "{},{t},{te},{a2},{a2e},{d},{nm},{du},{}",
            row.tau,
            rows.len()
        )?;
    }
    f.flush()
        .with_context(|| format!("writing {}", path.display()))
}

fn write_collisional(path: &Path, runs: &[&RunAnalysis]) -> anyhow::Result<()> {
    let mut f = csv(path)?;
    writeln!(
        f,
        "tau,g_contact,g_contact_err,gamma,gamma_err,phi_mean_over_pi,phi_mean_over_pi_err,b_chi2,runs"
    )?;
    let all: Vec<_> = runs.iter().map(|r| r.windows()).collect();
    let Some(first) = all.first() else {
        return Ok(());
    };
    for w in first {
        let same: Vec<_> = all
            .iter()
            .filter_map(|ws| ws.iter().find(|x| x.index == w.index))
            .collect();
        let col = |g: &dyn Fn(&crate::analysis::run::Window) -> f64| {
            mean_se(&same.iter().map(|x| g(x)).collect::<Vec<_>>())
        };
        let (g, ge) = col(&|x| x.stats.g_contact);
        let (gm, gme) = col(&|x| x.stats.gamma);
        let (p, pe) = col(&|x| x.stats.phi_mean_over_pi);
        let (c, _) = col(&|x| x.stats.b_chi2);
        writeln!(
            f,
            "{},{g},{ge},{gm},{gme},{p},{pe},{c},{}",
            w.tau,
            same.len()
        )?;
    }
    f.flush()
        .with_context(|| format!("writing {}", path.display()))
}

/// Which histogram of a window a table shows.
type Pick = fn(&crate::analysis::run::Window) -> &Vec<f64>;

/// `p_b.csv` and `p_phi.csv`: one row per window, the run-averaged density per bin
/// (bin centres in the header: |b| in sigma, phi in units of pi).
fn write_histograms(dir: &Path, runs: &[&RunAnalysis]) -> anyhow::Result<()> {
    use crate::analysis::collisions::{B_BINS, PHI_BINS};
    let all: Vec<_> = runs.iter().map(|r| r.windows()).collect();
    let Some(first) = all.first() else {
        return Ok(());
    };
    let tables: [(&str, usize, f64, Pick); 2] = [
        ("p_b.csv", B_BINS, 0.5, |w| &w.stats.p_b),
        ("p_phi.csv", PHI_BINS, 1.0, |w| &w.stats.p_phi),
    ];
    for (name, bins, top, pick) in tables {
        let path = dir.join(name);
        let mut f = csv(&path)?;
        let head: Vec<String> = (0..bins)
            .map(|k| format!("{}", (k as f64 + 0.5) * top / bins as f64))
            .collect();
        writeln!(f, "tau,{}", head.join(","))?;
        for w in first {
            let same: Vec<_> = all
                .iter()
                .filter_map(|ws| ws.iter().find(|x| x.index == w.index))
                .collect();
            let cols: Vec<String> = (0..bins)
                .map(|k| {
                    (same.iter().map(|x| pick(x)[k]).sum::<f64>() / same.len() as f64).to_string()
                })
                .collect();
            writeln!(f, "{},{}", w.tau, cols.join(","))?;
        }
        f.flush()
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}
