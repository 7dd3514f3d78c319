//! `gran-node info` and `gran-node recover`: looking into recordings.

mod dump;

pub mod export;
pub mod record;
pub mod replay;

use crate::record::recover;
use anyhow::Context;
use std::io::{BufReader, BufWriter};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `gran-node info`.
#[derive(Debug, clap::Args)]
pub struct InfoArgs {
    /// Recording (.mcap).
    input: PathBuf,
    /// Instead: every wire message as one JSON line (header, body counts, an xxh3-64 of
    /// each decoded array), for other readers to check themselves against.
    #[arg(long)]
    messages: bool,
}

/// Arguments of `gran-node recover`.
#[derive(Debug, clap::Args)]
pub struct RecoverArgs {
    /// A recording whose recorder was killed (no summary, maybe a cut chunk).
    input: PathBuf,
    /// Where to write the complete recording.
    #[arg(long, short = 'o', value_name = "FILE")]
    output: PathBuf,
}

/// Prints what a recording holds.
pub fn info(a: &InfoArgs) -> anyhow::Result<ExitCode> {
    if a.messages {
        let file = crate::node::open_recording(&a.input)?;
        let out = std::io::stdout().lock();
        dump::dump(BufReader::new(file), BufWriter::new(out))
            .with_context(|| a.input.display().to_string())?;
        return Ok(ExitCode::SUCCESS);
    }
    let size = std::fs::metadata(&a.input)
        .with_context(|| format!("cannot open {}", a.input.display()))?
        .len();
    let file = crate::node::open_recording(&a.input)?;
    let i = recover::info(BufReader::new(file)).with_context(|| a.input.display().to_string())?;
    println!(
        "{}: {size} bytes, wire format {}",
        a.input.display(),
        versions(&i.ledger)
    );
    println!(
        "{} messages, {} payload bytes, {} channels",
        i.messages,
        i.bytes,
        i.channels.len()
    );
    for (rk, c) in i.ledger.copies() {
        let r = &c.tally;
        let (t0, t1) = r.tau.unwrap_or((0.0, 0.0));
        let kinds: Vec<String> = r.kinds.iter().map(|(k, n)| format!("{k} {n}")).collect();
        let mut verdict = r.audit.line();
        match &c.start {
            None => verdict = format!("no run start; {verdict}"),
            Some(s) if s.dimension != 2 => verdict = format!("{}D; {verdict}", s.dimension),
            Some(_) => {}
        }
        println!(
            "run {}/{}/{} (producer {:016x}): tau {t0} to {t1}, {}; {verdict}",
            rk.scene,
            rk.engine,
            rk.run,
            c.producer,
            kinds.join(", ")
        );
    }
    let rejected = i.ledger.rejects.summary();
    if let Some(r) = &rejected {
        println!("{r}: not valid wire messages");
    }
    if i.rejected.0 > 0 {
        println!(
            "{} messages the recorder refused, kept apart on {} (keys such as {}): never \
             replayed or analysed",
            i.rejected.0,
            crate::record::rejected::TOPIC,
            i.rejected.1.join(", ")
        );
    }
    if let Some(d) = &i.damage {
        println!("damaged or unfinished: {d} (use `gran-node recover`)");
        anyhow::bail!(
            "{}: damaged or unfinished after {} readable messages: {d} (`gran-node recover` saves them)",
            a.input.display(),
            i.messages
        );
    }
    if let Some((rk, c)) = i.ledger.copies().find(|(_, c)| c.tally.audit.corrupted()) {
        anyhow::bail!(
            "{}: run {}/{}/{} is damaged: {}",
            a.input.display(),
            rk.scene,
            rk.engine,
            rk.run,
            c.tally.audit.verdict().err().unwrap_or_default()
        );
    }
    if let Some(r) = rejected {
        anyhow::bail!("{}: {r}: not valid wire messages", a.input.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// The wire format versions of the runs of a recording: "v1" (2D runs only, or none),
/// "v2" (3D only) or "v1 and v2".
fn versions(ledger: &crate::protocol::ledger::Ledger<recover::RunInfo>) -> String {
    let found: std::collections::BTreeSet<u16> = ledger
        .copies()
        .filter_map(|(_, c)| c.start.as_ref())
        .filter_map(|s| crate::protocol::version_for(s.dimension))
        .collect();
    let v: Vec<String> = found.iter().map(|v| format!("v{v}")).collect();
    match v.is_empty() {
        true => format!("v{}", crate::protocol::VERSION_2D),
        false => v.join(" and "),
    }
}

/// Rewrites the readable part of a damaged recording into a complete one.
pub fn recover(a: &RecoverArgs) -> anyhow::Result<ExitCode> {
    refuse_same_file(&a.input, &a.output)?;
    let input = crate::node::open_recording(&a.input)?;
    let output = std::fs::File::create(&a.output)
        .with_context(|| format!("cannot create {}", a.output.display()))?;
    let (saved, damage) = recover::recover(BufReader::new(input), BufWriter::new(output))
        .with_context(|| a.input.display().to_string())?;
    println!("recovered {saved} messages into {}", a.output.display());
    if let Some(d) = damage {
        println!("{} ended early: {d}", a.input.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// Refuses to write `output` when it is the file `input` (the same device and inode,
/// whatever the path): creating it would truncate the only copy before it is read.
pub fn refuse_same_file(input: &std::path::Path, output: &std::path::Path) -> anyhow::Result<()> {
    use std::os::unix::fs::MetadataExt;
    let (Ok(i), Ok(o)) = (std::fs::metadata(input), std::fs::metadata(output)) else {
        return Ok(());
    };
    if (i.dev(), i.ino()) == (o.dev(), o.ino()) {
        return Err(crate::node::BadInput(format!(
            "{} is the input {}: refusing to overwrite the recording being read \
             (write to another file)",
            output.display(),
            input.display()
        ))
        .into());
    }
    Ok(())
}
