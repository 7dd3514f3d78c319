//! `gran-node replay`: a recording back onto the bus, message by message.

use crate::bus::transport::{self, Mode, TransportArgs};
use crate::node::signal::Stop;
use crate::protocol::{self, Kind};
use crate::record;
use anyhow::Context;
use std::io::BufReader;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Arguments of `gran-node replay`.
#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    /// Recording to play (.mcap).
    input: PathBuf,
    #[command(flatten)]
    transport: TransportArgs,
    /// Play at X times the recorded pace (default: as fast as possible).
    #[arg(long, value_name = "X", value_parser = positive_rate)]
    rate: Option<f64>,
    /// Skip messages before this tau.
    #[arg(long, value_name = "TAU")]
    from: Option<f64>,
    /// Skip messages after this tau.
    #[arg(long, value_name = "TAU")]
    to: Option<f64>,
    /// Play only keys that start with this prefix.
    #[arg(long, value_name = "PREFIX")]
    key: Option<String>,
}

/// Replays the recording.
pub fn main(a: &ReplayArgs) -> anyhow::Result<ExitCode> {
    let stop = Stop::install();
    let file = crate::node::open_recording(&a.input)?;
    let session = a.transport.open(Mode::Client)?;
    let start = Instant::now();
    let (mut first, mut sent, mut refused) = (None::<u64>, 0u64, 0u64);
    for m in record::read_any(BufReader::new(file)) {
        if stop.requested() {
            break;
        }
        let (m, channel) = m.with_context(|| format!("reading {}", a.input.display()))?;
        match channel {
            record::Channel::Wire => {}
            // What the recorder refused was never an engine's: not published again.
            record::Channel::Rejected => {
                refused += 1;
                continue;
            }
            // Analysis results are made anew by whoever listens.
            record::Channel::Json(_) => continue,
        }
        if !wanted(a, &m) {
            continue;
        }
        if let Some(rate) = a.rate.filter(|r| *r > 0.0) {
            let t0 = *first.get_or_insert(m.log_time);
            // Log times are wall clocks: one that steps back must not panic.
            let due = Duration::from_nanos((m.log_time.saturating_sub(t0) as f64 / rate) as u64);
            if let Some(wait) = due.checked_sub(start.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        // A replay is a faithful copy: every message, status included, with Block.
        transport::put(&session, &m.key, Kind::Snapshot, m.data)?;
        sent += 1;
    }
    crate::bus::close(&session);
    println!("replayed {sent} messages from {}", a.input.display());
    if refused > 0 {
        println!(
            "left out {refused} messages the recorder had refused ({}): never replayed",
            record::rejected::TOPIC
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn wanted(a: &ReplayArgs, m: &record::Recorded) -> bool {
    if a.key
        .as_ref()
        .is_some_and(|p| !m.key.starts_with(p.as_str()))
    {
        return false;
    }
    if a.from.is_none() && a.to.is_none() {
        return true;
    }
    let Ok(h) = protocol::decode_header(&m.data) else {
        return true;
    };
    a.from.is_none_or(|f| h.tau >= f) && a.to.is_none_or(|t| h.tau <= t)
}

fn positive_rate(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
        _ => Err(format!("{s:?} is not a positive, finite rate")),
    }
}
