//! `gran-node analyze`: the paper's observables from recordings (live input follows).
//!
//! Owns: the analysis process: reading inputs into an [`Analyzer`], writing per scene
//! and engine `timeseries.csv` (per snapshot, averaged over runs, with standard
//! errors), `collisional.csv` (per window) and `summary.json`.

use crate::analysis::Analyzer;
use crate::analysis::summary::summary;
use crate::record;
use std::io::BufReader;
use std::path::PathBuf;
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
    /// Live: also rewrite the outputs and figures every this many seconds (they are
    /// always rewritten at each run end and at exit).
    #[arg(long, value_name = "SECONDS", value_parser = positive_seconds)]
    every: Option<f64>,
    /// Output folder: DIR/<scene>/<engine>/{timeseries.csv, collisional.csv, summary.json,
    /// runs.csv, p_b.csv, p_phi.csv, fig*.svg, fig*.png}; overlays of all groups in
    /// DIR/figures/.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

/// Runs the analysis of recordings, or live.
pub fn main(a: &AnalyzeArgs) -> anyhow::Result<ExitCode> {
    let (an, damage) = if a.input.is_empty() {
        (live(a)?, None)
    } else {
        recordings(&a.input)?
    };
    super::outputs::write_all(&an, &a.out, true)?;
    match damage {
        Some(d) => Err(anyhow::anyhow!(d)),
        None if a.input.is_empty() => Ok(live_verdict(&an)),
        None => Ok(ExitCode::SUCCESS),
    }
}

/// After a live analysis: every run that did not arrive whole, on stderr, and failure
/// if there is one (its numbers were computed from what arrived; its summary says so).
fn live_verdict(an: &Analyzer) -> ExitCode {
    let mut ok = true;
    for (rk, r) in &an.runs {
        if let Err(e) = r.audit.verdict() {
            ok = false;
            eprintln!(
                "gran-node analyze: run {}/{}/{}: {e}; analysed as received (summary.json: \
                 complete = false)",
                rk.scene, rk.engine, rk.run
            );
        }
    }
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

/// Subscribes and analyzes until enough runs ended, the bus went idle, or a signal.
fn live(a: &AnalyzeArgs) -> anyhow::Result<Analyzer> {
    use std::time::{Duration, Instant};
    use zenoh::Wait;
    let stop = super::signal::Stop::install();
    let session = a.transport.open(crate::transport::Mode::Client)?;
    let listener = super::listen(&session, &a.key, crate::protocol::keys::ANALYZER_ROLE)?;
    let sub = &listener.sub;
    let mut an = Analyzer::default();
    let (mut ended, mut last, mut shown) = (0u32, None::<Instant>, Instant::now());
    let mut written = Instant::now();
    let mut engines = super::engines::EngineWatch::new(&session)?;
    let mut asked = std::collections::BTreeSet::new();
    let mut received = std::collections::BTreeMap::new();
    while !stop.requested() {
        if let Some(s) = sub.recv_timeout(Duration::from_millis(100)).ok().flatten() {
            let key = s.key_expr().as_str().to_string();
            let bytes = s.payload().to_bytes();
            an.add(&key, &bytes);
            fetch_missed_start(&session, &mut an, &key, &mut asked);
            if let Some((rk, _)) = crate::protocol::keys::RunKey::parse_data(&key) {
                received.insert(rk, Instant::now());
            }
            last = Some(Instant::now());
            let lost_before = crate::protocol::keys::RunKey::parse_data(&key)
                .and_then(|(rk, _)| an.runs.get(&rk))
                .is_some_and(|r| r.lost);
            if key.ends_with("/run_end") {
                // A run declared lost whose end arrives after all was counted once.
                if !lost_before {
                    ended += 1;
                }
                super::acknowledge(&session, &key, crate::protocol::keys::ANALYZER_ROLE);
                publish_summaries(&session, &an);
                super::outputs::write_all(&an, &a.out, false)?;
                written = Instant::now();
            } else if key.ends_with("/snapshot") && shown.elapsed() >= Duration::from_secs(1) {
                status_lines(&an);
                shown = Instant::now();
            }
        }
        let quiet = |rk: &crate::protocol::keys::RunKey| {
            received
                .get(rk)
                .is_none_or(|t: &Instant| t.elapsed() >= super::engines::GRACE)
        };
        let lost = engines.lost(
            |rk| an.runs.get(rk).is_some_and(|r| r.audit.end.is_some()),
            quiet,
        );
        for rk in &lost {
            ended += 1;
            let r = an.runs.entry(rk.clone()).or_default();
            r.lost = true;
            eprintln!(
                "gran-node analyze: run {}/{}/{}: its engine is gone (liveliness token ended) \
                 and no run end followed: incomplete at tau {:.2}; its summary says so",
                rk.scene,
                rk.engine,
                rk.run,
                r.rows.values().next_back().map_or(f64::NAN, |x| x.tau)
            );
        }
        if !lost.is_empty() {
            super::outputs::write_all(&an, &a.out, false)?;
            written = Instant::now();
        }
        if a.every
            .is_some_and(|e| written.elapsed().as_secs_f64() >= e)
        {
            super::outputs::write_all(&an, &a.out, false)?;
            written = Instant::now();
        }
        if super::listening_done(a.runs, a.idle, ended, last) {
            break;
        }
    }
    session.close().wait().ok();
    Ok(an)
}

/// A run seen without its run start (this analyzer joined late or restarted): asks the
/// engine's queryable `gran/meta/...` for it, once per run. What was missed before
/// stays missing, and the summary lists it.
fn fetch_missed_start(
    session: &zenoh::Session,
    an: &mut Analyzer,
    key: &str,
    asked: &mut std::collections::BTreeSet<crate::protocol::keys::RunKey>,
) {
    use zenoh::Wait;
    let Some((rk, _)) = crate::protocol::keys::RunKey::parse_data(key) else {
        return;
    };
    if an.runs.get(&rk).is_none_or(|r| r.start.is_some()) || !asked.insert(rk.clone()) {
        return;
    }
    let meta = rk.meta();
    let replies = match session
        .get(&meta)
        .timeout(std::time::Duration::from_secs(2))
        .wait()
    {
        Ok(r) => r,
        Err(e) => {
            eprintln!("gran-node analyze: asking {meta} for a missed run start: {e}");
            return;
        }
    };
    while let Ok(reply) = replies.recv() {
        let Ok(sample) = reply.result() else { continue };
        let bytes = sample.payload().to_bytes();
        if let Ok((h, b)) = crate::protocol::decode(&bytes) {
            if let Some(r) = an.runs.get_mut(&rk) {
                r.add(&h, &b, &bytes);
                eprintln!(
                    "gran-node analyze: run {}/{}/{}: joined after its start; metadata from {meta}",
                    rk.scene, rk.engine, rk.run
                );
            }
            return;
        }
    }
    eprintln!(
        "gran-node analyze: run {}/{}/{}: no run start, and {meta} did not answer",
        rk.scene, rk.engine, rk.run
    );
}

fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
        _ => Err(format!("{s:?} is not a positive number of seconds")),
    }
}

/// One line per running run on stderr: tau, T over Haff's law, a2, and how far behind the
/// engine the analysis is (now minus the sender's clock on the run's newest message;
/// across machines this includes their clock offset).
fn status_lines(an: &Analyzer) {
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64);
    for (rk, r) in &an.runs {
        let (Some(start), Some(row)) = (&r.start, r.rows.values().next_back()) else {
            continue;
        };
        if r.audit.end.is_some() {
            continue;
        }
        let haff = (-2.0 * crate::theory::zeta0(start.restitution) * row.tau.max(0.0)).exp();
        eprintln!(
            "analyze {}/{}/{}: tau {:.1}, T/T_Haff {:.3}, a2 {:.4}, lag {:.2} s",
            rk.scene,
            rk.engine,
            rk.run,
            row.tau,
            row.stats.temperature / haff,
            row.stats.a2,
            now.saturating_sub(r.last_sent_ns) as f64 * 1e-9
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

/// Reads recordings into an analyzer; the first damage found (the readable part
/// before it is analysed) is returned as a one-line message.
fn recordings(inputs: &[PathBuf]) -> anyhow::Result<(Analyzer, Option<String>)> {
    let mut an = Analyzer::default();
    let mut damage = None;
    for path in inputs {
        let f = super::open_recording(path)?;
        let mut n = 0u64;
        for m in record::read(BufReader::new(f)) {
            match m {
                Ok(m) => {
                    an.add(&m.key, &m.data);
                    n += 1;
                }
                Err(e) => {
                    damage.get_or_insert(format!(
                        "{}: damaged after {n} readable messages: {e}; the readable part was \
                         analysed (`gran-node recover` saves it)",
                        path.display()
                    ));
                    break;
                }
            }
        }
    }
    if damage.is_none() {
        if let Some((rk, r)) = an.runs.iter().find(|(_, r)| r.audit.corrupted()) {
            damage = Some(format!(
                "{}: run {}/{}/{} is damaged: {}; it was analysed as received",
                inputs
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
                rk.scene,
                rk.engine,
                rk.run,
                r.audit.verdict().err().unwrap_or_default()
            ));
        }
    }
    Ok((an, damage))
}
