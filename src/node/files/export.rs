//! `gran-node export`: a recording's particle data as GSD, H5MD or extended XYZ.
//!
//! Owns: the command's rules — which runs (the copy the analysis uses), where their
//! files go (`--out` is the file when it ends in the format's extension or when
//! `--scene` and `--run` pick one run, and then one run only may match; else a folder
//! of `<scene>-<engine>-run-K.gsd|.h5|.xyz`), each file under a temporary name until it
//! is whole (closed at its run's end, renamed; removed on an error), the memory budget,
//! refusing an output that is the input, the progress bar over the bytes read, and the
//! closing line (frames, throughput, what was skipped). The frames and the formats are
//! [`crate::export`]'s.

use crate::engine::Vector;
#[cfg(feature = "h5md")]
use crate::export::h5md::H5md;
use crate::export::{AnyFrame, Event, Filter, Frame, Tally, extxyz::ExtXyz, frames, gsd::Gsd};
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
    /// GSD (HOOMD-blue's format, 2D or 3D natively): for OVITO, MDAnalysis, freud, gsd.
    Gsd,
    /// H5MD (HDF5): for h5py.
    H5md,
    /// Extended XYZ: for ASE and OVITO.
    Extxyz,
}

impl Format {
    fn extension(self) -> &'static str {
        match self {
            Self::Gsd => "gsd",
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
    /// Output: a file when it ends in the format's extension (.gsd, .h5, .xyz) or when
    /// --scene and --run pick one run (then exactly one run may match); else a folder
    /// with one file per run, <scene>-<engine>-run-K.gsd (or .h5, .xyz). Each file is
    /// written under a temporary name and renamed when whole.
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
    /// Memory budget for joining a run's frames, in GiB: a run that needs more (2
    /// snapshots of positions and velocities, 64 bytes a disk, 96 a sphere) is refused
    /// with one line, before anything is allocated for it.
    #[arg(long, value_name = "GIB", default_value_t = 4.0)]
    max_memory: f64,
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
    Gsd(Gsd),
}

impl Writer {
    fn push(&mut self, f: &AnyFrame) -> anyhow::Result<()> {
        match f {
            AnyFrame::Two(f) => self.push_in(f),
            AnyFrame::Three(f) => self.push_in(f),
        }
    }

    fn push_in<V: Vector>(&mut self, f: &Frame<V>) -> anyhow::Result<()> {
        match self {
            #[cfg(feature = "h5md")]
            Self::H5(w) => w.push(f),
            Self::Xyz(w) => w.push(f),
            Self::Gsd(w) => w.push(f),
        }
    }

    fn finish(self) -> anyhow::Result<()> {
        match self {
            #[cfg(feature = "h5md")]
            Self::H5(w) => w.finish(),
            Self::Xyz(w) => w.finish(),
            Self::Gsd(w) => w.finish(),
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
    if !(a.max_memory.is_finite() && a.max_memory > 0.0) {
        let m = a.max_memory;
        return Err(BadInput(format!(
            "--max-memory {m}: must be a positive number of GiB"
        ))
        .into());
    }
    let one = (a.scene.is_some() && a.run.is_some())
        || a.out.extension().is_some_and(|e| e == a.format.extension());
    crate::node::files::refuse_same_file(&a.input, &a.out)?;
    prepare_out(a, one)?;
    let chosen =
        crate::export::chosen_copies(BufReader::new(crate::node::open_recording(&a.input)?))?;
    let filter = Filter {
        scene: a.scene.clone(),
        run: a.run,
        tau: a.tau,
    };
    let mut matching: Vec<&RunKey> = chosen.keys().filter(|rk| filter.run(rk)).collect();
    matching.sort();
    if one && matching.len() > 1 {
        return Err(BadInput(format!(
            "--out {} names one file, but {} runs match ({}/{}/{}, {}/{}/{}, ...): pick one \
             with --scene and --run, or give a folder",
            a.out.display(),
            matching.len(),
            matching[0].scene,
            matching[0].engine,
            matching[0].run,
            matching[1].scene,
            matching[1].engine,
            matching[1].run
        ))
        .into());
    }
    let f = crate::node::open_recording(&a.input)?;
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
    let mut files = Files {
        a,
        one,
        open: HashMap::new(),
        partial: Vec::new(),
        done: 0,
    };
    let clock = Instant::now();
    let budget = (a.max_memory * (1u64 << 30) as f64) as u64;
    let mut written = 0u64;
    let read = frames(reader, &filter, &chosen, budget, |rk, start, e| {
        files.take(rk, start, e)?;
        written += 1;
        bar.set_message(format!("{written} frames"));
        Ok(())
    });
    bar.finish_and_clear();
    let tally = match read.and_then(|t| files.close_all().map(|()| t)) {
        Ok(t) => t,
        Err(e) => {
            files.remove_partial();
            return Err(e);
        }
    };
    report(a, &tally, files.done, clock.elapsed().as_secs_f64(), len);
    for line in &tally.too_big {
        eprintln!("gran-node export: {line}");
    }
    if tally.frames == 0 {
        anyhow::bail!(
            "{}: no full snapshot matched (nothing written)",
            a.input.display()
        );
    }
    Ok(if tally.too_big.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// Checks `--out` (a folder is made when it names one).
fn prepare_out(a: &ExportArgs, one: bool) -> anyhow::Result<()> {
    if one {
        return Ok(());
    }
    if a.out.is_file() {
        return Err(BadInput(format!(
            "--out {} is a file: without --scene and --run (or a .{} name) it must be a folder \
             (one file per run)",
            a.out.display(),
            a.format.extension()
        ))
        .into());
    }
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))
}

/// The files of an export: open writers (by run), and what is still under its
/// temporary name.
struct Files<'a> {
    a: &'a ExportArgs,
    one: bool,
    open: HashMap<RunKey, (Writer, PathBuf, PathBuf)>,
    partial: Vec<PathBuf>,
    done: usize,
}

impl Files<'_> {
    fn target(&self, rk: &RunKey) -> PathBuf {
        if self.one {
            return self.a.out.clone();
        }
        let ext = self.a.format.extension();
        self.a
            .out
            .join(format!("{}-{}-run-{}.{ext}", rk.scene, rk.engine, rk.run))
    }

    /// Takes one event of run `rk`.
    fn take(&mut self, rk: &RunKey, start: &RunStart, e: Event) -> anyhow::Result<()> {
        match e {
            Event::End => self.close(rk),
            Event::Frame(f) => {
                if !self.open.contains_key(rk) {
                    self.create(rk, start)?;
                }
                let (w, _, _) = self.open.get_mut(rk).expect("just opened");
                w.push(&f)
            }
        }
    }

    fn create(&mut self, rk: &RunKey, start: &RunStart) -> anyhow::Result<()> {
        let path = self.target(rk);
        if self.one && (self.done > 0 || !self.open.is_empty()) {
            return Err(BadInput(format!(
                "--out {} names one file, but more than one run matches (the second is \
                 {}/{}/{}): pick one with --scene and --run, or give a folder",
                path.display(),
                rk.scene,
                rk.engine,
                rk.run
            ))
            .into());
        }
        crate::node::files::refuse_same_file(&self.a.input, &path)?;
        let name = path
            .file_name()
            .map_or("export".into(), |n| n.to_string_lossy().into_owned());
        let tmp = path.with_file_name(format!(".{name}.partial"));
        self.partial.push(tmp.clone());
        let w = match self.a.format {
            #[cfg(feature = "h5md")]
            Format::H5md => Writer::H5(H5md::create(&tmp, start, rk.engine.as_str())?),
            #[cfg(not(feature = "h5md"))]
            Format::H5md => unreachable!("refused before reading"),
            Format::Extxyz => Writer::Xyz(ExtXyz::create(&tmp, start.box_side)?),
            Format::Gsd => Writer::Gsd(Gsd::create(&tmp, start.box_side)?),
        };
        self.open.insert(rk.clone(), (w, tmp, path));
        Ok(())
    }

    /// Finishes run `rk`'s file and gives it its name.
    fn close(&mut self, rk: &RunKey) -> anyhow::Result<()> {
        let Some((w, tmp, path)) = self.open.remove(rk) else {
            return Ok(());
        };
        w.finish()?;
        std::fs::rename(&tmp, &path)
            .with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))?;
        self.partial.retain(|p| *p != tmp);
        self.done += 1;
        Ok(())
    }

    fn close_all(&mut self) -> anyhow::Result<()> {
        let keys: Vec<RunKey> = self.open.keys().cloned().collect();
        keys.iter().try_for_each(|rk| self.close(rk))
    }

    /// After an error: removes every file still under its temporary name.
    fn remove_partial(&mut self) {
        self.open.clear();
        for p in self.partial.drain(..) {
            let _ = std::fs::remove_file(p);
        }
    }
}

fn report(a: &ExportArgs, tally: &Tally, runs: usize, secs: f64, len: u64) {
    let secs = secs.max(1e-9);
    eprintln!(
        "gran-node export: {} frames of {runs} runs to {} in {secs:.1} s ({:.1} frames/s, {:.1} MB/s \
         of recording); skipped {} reduced snapshots (cell sums only), {} refused messages, \
         {} unfinished snapshots, {} messages of other copies of a run",
        tally.frames,
        a.out.display(),
        tally.frames as f64 / secs,
        len as f64 / 1e6 / secs,
        tally.reduced,
        tally.refused,
        tally.unfinished,
        tally.other_copies
    );
}
