//! `gran-node export`: a recording's particle data as H5MD or extended XYZ.
//!
//! Owns: the command's rules — which runs, where their files go (`--out` is the file
//! when `--scene` and `--run` pick one run, else a folder of
//! `<scene>-<engine>-run-K.h5|.xyz`), refusing an output that is the input, the
//! progress bar over the bytes read, and the closing line (frames, throughput, what was
//! skipped). The frames and the formats are [`crate::export`]'s.

#[cfg(feature = "h5md")]
use crate::export::h5md::H5md;
use crate::export::{Filter, Frame, extxyz::ExtXyz, frames};
use crate::node::BadInput;
use crate::protocol::RunStart;
use crate::protocol::keys::RunKey;
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use std::collections::HashMap;
use std::io::{BufReader, Read};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// The output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// H5MD (HDF5): for h5py, MDAnalysis, OVITO.
    H5md,
    /// Extended XYZ: for OVITO and ASE.
    Extxyz,
}

impl Format {
    fn extension(self) -> &'static str {
        match self {
            Self::H5md => "h5",
            Self::Extxyz => "xyz",
        }
    }
}

/// Arguments of `gran-node export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// Recording (.mcap).
    input: PathBuf,
    /// Output format.
    #[arg(long, value_enum)]
    format: Format,
    /// Output: the file, when --scene and --run pick one run; else a folder with one file
    /// per run, <scene>-<engine>-run-K.h5 (or .xyz).
    #[arg(long, value_name = "PATH")]
    out: PathBuf,
    /// Only this scene.
    #[arg(long, value_name = "S")]
    scene: Option<String>,
    /// Only this run.
    #[arg(long, value_name = "K")]
    run: Option<u32>,
    /// Only snapshots with tau in [A, B].
    #[arg(long, value_name = "A:B", value_parser = tau_range)]
    tau: Option<(f64, f64)>,
}

fn tau_range(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s.split_once(':').ok_or("expected A:B, e.g. 0:50")?;
    let (a, b) = (a.trim().parse::<f64>(), b.trim().parse::<f64>());
    match (a, b) {
        (Ok(a), Ok(b)) if a <= b => Ok((a, b)),
        _ => Err("expected A:B with numbers A <= B, e.g. 0:50".into()),
    }
}

/// A run's open output file.
enum Writer {
    #[cfg(feature = "h5md")]
    H5(H5md),
    Xyz(ExtXyz),
}

impl Writer {
    fn push(&mut self, f: &Frame) -> anyhow::Result<()> {
        match self {
            #[cfg(feature = "h5md")]
            Self::H5(w) => w.push(f),
            Self::Xyz(w) => w.push(f),
        }
    }

    fn finish(self) -> anyhow::Result<()> {
        match self {
            #[cfg(feature = "h5md")]
            Self::H5(w) => w.finish(),
            Self::Xyz(w) => w.finish(),
        }
    }
}

/// Counts the bytes read through it into a progress bar.
struct Counted<R> {
    inner: R,
    bar: ProgressBar,
}

impl<R: Read> Read for Counted<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.bar.inc(n as u64);
        Ok(n)
    }
}

/// Runs `gran-node export`.
pub fn main(a: &ExportArgs) -> anyhow::Result<ExitCode> {
    if a.format == Format::H5md && !cfg!(feature = "h5md") {
        return Err(BadInput(
            "this gran-node was built without H5MD: rebuild with `cargo build --features h5md` \
             (needs Debian's libhdf5-dev and pkg-config)"
                .into(),
        )
        .into());
    }
    let f = crate::node::open_recording(&a.input)?;
    let one = a.scene.is_some() && a.run.is_some();
    let target = |rk: &RunKey| -> PathBuf {
        if one {
            a.out.clone()
        } else {
            let name = format!(
                "{}-{}-run-{}.{}",
                rk.scene,
                rk.engine,
                rk.run,
                a.format.extension()
            );
            a.out.join(name)
        }
    };
    crate::node::files::refuse_same_file(&a.input, &a.out)?;
    if !one {
        if a.out.is_file() {
            return Err(BadInput(format!(
                "--out {} is a file: without --scene and --run it must be a folder (one file per run)",
                a.out.display()
            ))
            .into());
        }
        std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    }
    let len = f.metadata().map_or(0, |m| m.len());
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template(
            "export [{elapsed_precise}] {bar:30} {bytes}/{total_bytes} {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let reader = BufReader::new(Counted {
        inner: f,
        bar: bar.clone(),
    });
    let filter = Filter {
        scene: a.scene.clone(),
        run: a.run,
        tau: a.tau,
    };
    let mut writers: HashMap<RunKey, Writer> = HashMap::new();
    let mut written = 0u64;
    let clock = Instant::now();
    let tally = frames(
        reader,
        &filter,
        |rk: &RunKey, start: &RunStart, frame: Frame| {
            let w = match writers.get_mut(rk) {
                Some(w) => w,
                None => {
                    let path = target(rk);
                    crate::node::files::refuse_same_file(&a.input, &path)?;
                    let w = match a.format {
                        #[cfg(feature = "h5md")]
                        Format::H5md => Writer::H5(H5md::create(&path, start, rk.engine.as_str())?),
                        #[cfg(not(feature = "h5md"))]
                        Format::H5md => unreachable!("refused before reading"),
                        Format::Extxyz => Writer::Xyz(ExtXyz::create(&path, start.box_side)?),
                    };
                    writers.entry(rk.clone()).or_insert(w)
                }
            };
            w.push(&frame)?;
            written += 1;
            bar.set_message(format!("{written} frames"));
            Ok(())
        },
    )?;
    let runs = writers.len();
    for (_, w) in writers {
        w.finish()?;
    }
    bar.finish_and_clear();
    let secs = clock.elapsed().as_secs_f64().max(1e-9);
    eprintln!(
        "gran-node export: {} frames of {runs} runs to {} in {secs:.1} s ({:.1} frames/s, {:.1} MB/s \
         of recording); skipped {} reduced snapshots (cell sums only), {} refused messages, \
         {} unfinished snapshots, {} messages of second copies of a run",
        tally.frames,
        a.out.display(),
        tally.frames as f64 / secs,
        len as f64 / 1e6 / secs,
        tally.reduced,
        tally.refused,
        tally.unfinished,
        tally.other_copies
    );
    if tally.frames == 0 {
        anyhow::bail!(
            "{}: no full snapshot matched (nothing written)",
            a.input.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}
