//! `gran-node analyze`: the paper's observables from recordings or live from the bus.
//!
//! Owns: the analysis process: reading inputs into an [`Analyzer`] (live through the
//! listening driver of [`crate::bus::listen`]), writing per scene and engine
//! `timeseries.csv` (per snapshot, averaged over runs, with standard errors),
//! `collisional.csv` (per window) and `summary.json`, and the verdict on every copy of
//! every run (`verdicts.json`, and on stderr).

pub(crate) mod foxglove_live;
pub(crate) mod live_maps;
pub(crate) mod map_files;
pub(crate) mod outputs;

use crate::analysis::run::RunAnalysis;
use crate::analysis::summary::summary;
use crate::analysis::{Analyzer, groups};
use crate::bus::listen::{Handler, Options, drive};
use crate::node::analyze::outputs::MapFiles;
use crate::protocol::keys::{self, RunKey};
use crate::protocol::ledger::Ledger;
use crate::protocol::{Body, Header, Kind};
use crate::record;
use std::io::BufReader;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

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
    transport: crate::bus::transport::TransportArgs,
    /// Live: also rewrite the outputs and figures every this many seconds (they are
    /// always rewritten at each run end and at exit).
    #[arg(long, value_name = "SECONDS", value_parser = positive_seconds)]
    every: Option<f64>,
    /// Output folder: DIR/<scene>/<engine>/{timeseries.csv, collisional.csv, summary.json,
    /// runs.csv, p_b.csv, p_phi.csv, fig*.svg, fig*.png, maps/}; overlays of all groups in
    /// DIR/figures/.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Write the animated field maps (maps/run-K-*.gif) of every run, not only run 0.
    #[arg(long)]
    all_animations: bool,
    /// Live: also serve the field maps and per-run scalars to the Foxglove app over the
    /// Foxglove WebSocket protocol on HOST:PORT (default 127.0.0.1:8765).
    #[arg(long, value_name = "ADDR", num_args = 0..=1,
          default_missing_value = crate::node::analyze::foxglove_live::DEFAULT_ADDR)]
    pub foxglove: Option<String>,
}

/// Runs the analysis of recordings, or live.
pub fn main(a: &AnalyzeArgs) -> anyhow::Result<ExitCode> {
    let (an, damage) = if a.input.is_empty() {
        (live(a)?, None)
    } else {
        recordings(&a.input)?
    };
    crate::node::analyze::outputs::write_all(&an.ledger, &a.out, true, map_files(a))?;
    let clean = verdict(&an);
    match damage {
        Some(d) => Err(anyhow::anyhow!(d)),
        // A live analysis fails on anything less than every run whole; a recording is
        // what it is (its damage is an error above, its verdicts are on stderr).
        None if clean || !a.input.is_empty() => Ok(ExitCode::SUCCESS),
        None => Ok(ExitCode::FAILURE),
    }
}

/// After an analysis: every run that did not arrive whole, every other copy of a run,
/// and what was rejected, on stderr; false if any run is incomplete, lost or without a
/// run start, or anything was rejected (the numbers of what did arrive were computed;
/// `summary.json` says `complete = false` for an incomplete run).
fn verdict(an: &Analyzer) -> bool {
    let note = "; analysed as received (summary.json: complete = false)";
    for line in an.ledger.lines(note) {
        eprintln!("gran-node analyze: {line}");
    }
    an.ledger.all_clean()
}

/// The field-map files of a final write.
fn map_files(a: &AnalyzeArgs) -> MapFiles {
    if a.all_animations {
        MapFiles::AllRuns
    } else {
        MapFiles::Run0
    }
}

/// The live analyzer's side of the listening driver.
struct Live<'a> {
    a: &'a AnalyzeArgs,
    session: crate::bus::Session,
    shown: Instant,
    written: Instant,
    /// A snapshot arrived since the last status lines, a second or more ago.
    pending_status: bool,
    maps: crate::node::analyze::live_maps::LiveMaps,
    foxglove: Option<crate::node::analyze::foxglove_live::FoxgloveLive>,
}

impl Live<'_> {
    /// Publishes the maps that are newer than those published.
    fn publish_maps(&mut self, ledger: &Ledger<RunAnalysis>) {
        for m in self.maps.fresh(ledger, now_ns()) {
            if let Some(f) = &mut self.foxglove {
                f.map(&m.key, &m.json);
            }
            if let Err(err) = crate::bus::put_result(&self.session, &m.key, m.json) {
                eprintln!("gran-node analyze: publishing {}: {err}", m.key);
            }
        }
        if let Some(f) = &mut self.foxglove {
            f.scalars(ledger);
        }
    }

    /// Rewrites the outputs; the field maps only when `maps` (the `--every` rewrites:
    /// at a run end the engines would wait while they are drawn).
    fn write(&mut self, ledger: &Ledger<RunAnalysis>, maps: bool) -> anyhow::Result<()> {
        let m = if maps {
            map_files(self.a)
        } else {
            MapFiles::Skip
        };
        crate::node::analyze::outputs::write_all(ledger, &self.a.out, false, m)?;
        self.written = Instant::now();
        Ok(())
    }
}

impl Handler for Live<'_> {
    type Tally = RunAnalysis;

    fn fresh(&mut self, rk: &RunKey, h: &Header, b: &Body) -> anyhow::Result<()> {
        if let (Some(f), Body::Snapshot(s)) = (&mut self.foxglove, b) {
            f.snapshot(rk, h, s);
        }
        if h.kind == Kind::Snapshot && self.shown.elapsed() >= Duration::from_secs(1) {
            self.shown = Instant::now();
            self.pending_status = true;
        }
        Ok(())
    }

    fn ended(&mut self, ledger: &Ledger<RunAnalysis>) -> anyhow::Result<()> {
        publish_summaries(&self.session, ledger);
        self.publish_maps(ledger);
        self.write(ledger, false)
    }

    fn lost(&mut self, ledger: &Ledger<RunAnalysis>, rk: &RunKey) -> anyhow::Result<()> {
        let tau = ledger
            .chosen(rk)
            .and_then(|c| c.tally.rows.values().next_back())
            .map_or(f64::NAN, |x| x.tau);
        eprintln!(
            "gran-node analyze: run {}/{}/{}: its engine is gone (liveliness token ended) \
             and no run end followed: incomplete at tau {tau:.2}; its summary says so",
            rk.scene, rk.engine, rk.run,
        );
        self.write(ledger, false)
    }

    fn tick(&mut self, ledger: &Ledger<RunAnalysis>) -> anyhow::Result<()> {
        if std::mem::take(&mut self.pending_status) {
            status_lines(ledger);
            self.publish_maps(ledger);
        }
        if self
            .a
            .every
            .is_some_and(|e| self.written.elapsed().as_secs_f64() >= e)
        {
            self.write(ledger, true)?;
        }
        Ok(())
    }
}

/// Subscribes and analyzes until enough runs ended, the bus went idle, or a signal.
fn live(a: &AnalyzeArgs) -> anyhow::Result<Analyzer> {
    let stop = crate::node::signal::Stop::install();
    let session = a.transport.open(crate::bus::transport::Mode::Client)?;
    let o = Options {
        key: &a.key,
        role: keys::ANALYZER_ROLE,
        runs: a.runs,
        idle: a.idle,
        fetch_starts: true,
    };
    let mut live = Live {
        a,
        session: session.clone(),
        shown: Instant::now(),
        written: Instant::now(),
        pending_status: false,
        maps: Default::default(),
        foxglove: a
            .foxglove
            .as_deref()
            .map(crate::node::analyze::foxglove_live::FoxgloveLive::start)
            .transpose()?,
    };
    let ledger = drive(&session, &o, &mut live, &|| stop.requested())?;
    crate::bus::close(&session);
    Ok(Analyzer { ledger })
}

fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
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
fn status_lines(ledger: &Ledger<RunAnalysis>) {
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64);
    for (rk, c) in ledger.chosen_all() {
        let r = &c.tally;
        let (Some(start), Some(row)) = (&r.start, r.rows.values().next_back()) else {
            continue;
        };
        if r.audit.end.is_some() {
            continue;
        }
        let haff = (-2.0 * r.dim().zeta0(start.restitution) * row.tau.max(0.0)).exp();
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
fn publish_summaries(session: &crate::bus::Session, ledger: &Ledger<RunAnalysis>) {
    use crate::protocol::keys::Id;
    for ((scene, engine), runs) in groups(ledger) {
        let (Ok(s), Ok(e), Ok(w)) = (
            Id::new("scene", &scene),
            Id::new("engine", &engine),
            Id::new("what", "summary"),
        ) else {
            continue;
        };
        let json = summary(&scene, &engine, &runs).to_json();
        if let Err(err) = crate::bus::put_result(session, &keys::analysis(&s, &e, &w), json) {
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
        let f = crate::node::open_recording(path)?;
        let mut n = 0u64;
        for m in record::read(BufReader::new(f)) {
            match m {
                Ok(m) => {
                    if let Some(line) = an.add(&m.key, &m.data).line {
                        eprintln!("gran-node analyze: {}: {line}", path.display());
                    }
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
    if damage.is_none()
        && let Some(r) = an.ledger.rejects.summary()
    {
        damage = Some(format!(
            "{}: {r}: damaged or foreign data; the rest was analysed",
            names(inputs)
        ));
    }
    if damage.is_none()
        && let Some((rk, r)) = an.runs().find(|(_, r)| r.audit.corrupted())
    {
        damage = Some(format!(
            "{}: run {}/{}/{} is damaged: {}; it was analysed as received",
            names(inputs),
            rk.scene,
            rk.engine,
            rk.run,
            r.audit.verdict().err().unwrap_or_default()
        ));
    }
    Ok((an, damage))
}

fn names(inputs: &[PathBuf]) -> String {
    let v: Vec<String> = inputs.iter().map(|p| p.display().to_string()).collect();
    v.join(", ")
}
