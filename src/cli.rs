//! The command line: clap-derive definitions and dispatch to the nodes.
//!
//! Owns: argument names, help texts and exit codes. Exit codes: 0 success, 1 runtime
//! failure (I/O, ...), 2 bad input (scene file, arguments), 3 a run ended in inelastic
//! collapse.

use crate::node;
use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// The version and the commit the binary was built from.
const VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (commit ",
    env!("GRAN_NODE_COMMIT"),
    ")"
);

/// gran-node: freely cooling granular gases by event-driven MD, testing kinetic theory.
#[derive(Debug, Parser)]
#[command(name = "gran-node", version = VERSION, about, long_about = None)]
pub struct Cli {
    /// What to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run event-driven MD of smooth inelastic hard disks on a scene (or suite) file.
    ///
    /// Every run of the scene runs in turn (or only `--run K`); each prints a one-line
    /// summary. With `--out DIR`, each run also writes DIR/<scene>/md/run-K.csv (one
    /// row per snapshot) and run-K.json (the run's report).
    Md(node::engines::md::MdArgs),
    /// Run a whole study on this machine: router, recorder, analyzer and engines.
    ///
    /// Starts every node as a child process over loopback, runs every run of every
    /// scene (with the engine its file names; MD --jobs at a time, DSMC one at a time),
    /// and leaves in --out the recording, the analysis (CSV, summary.json, figures),
    /// logs/ and index.html with this run's numbers beside the paper's and theory's.
    /// Ctrl-C stops every child; what was recorded is kept.
    Run(node::run::RunArgs),
    /// Run Bird's DSMC of the inelastic Boltzmann equation on a scene (or suite) file.
    ///
    /// Same scene format as md, plus a [dsmc] table (simulated particles, cell size in
    /// lambda_H, time step in mean free times, model auto|homogeneous|spatial). Prints
    /// the model it chose and why, a one-line summary per run and any guard warnings
    /// (time step or cells too large for the local mean free time or path, too few
    /// particles per cell). Output depends on the seed only, not on --threads.
    Dsmc(node::engines::dsmc::DsmcArgs),
    /// Benchmark the MD engine: collisions per CPU-second over whole runs.
    ///
    /// Runs run 0 of each scene (default: the paper scenes) with no observer attached
    /// and prints collisions per CPU-second (user+sys of this process), events per
    /// collision and memory per disk; `--csv F` appends the rows to a CSV file.
    Bench(node::bench::BenchArgs),
    /// Analyze recordings: energy vs Haff, a2, fields, collisional averages, summary.
    ///
    /// Reads recordings (--input), or subscribes live (default: gran/data/**) until
    /// --runs N runs have ended or the bus is idle; writes CSV tables, summary.json and
    /// the paper's nine figures (SVG and PNG) per scene and engine.
    Analyze(node::analyze::AnalyzeArgs),
    /// Run the Zenoh router that every node connects to (tcp/127.0.0.1:7447 by default).
    Router(node::router::RouterArgs),
    /// Record every message on the bus (or a key expression) into an MCAP file.
    ///
    /// Writes each message unchanged, flushes every second, and reports at the end
    /// whether every run arrived complete (exit 1 if not).
    Record(node::files::record::RecordArgs),
    /// Publish a recording back onto the bus (as fast as possible, or --rate X).
    Replay(node::files::replay::ReplayArgs),
    /// Show what a recording holds: runs, channels, counts, tau range, completeness.
    Info(node::files::InfoArgs),
    /// Save every readable message of a recording whose recorder was killed.
    Recover(node::files::RecoverArgs),
    /// Export a recording's particle data: GSD (OVITO, MDAnalysis, freud), H5MD (h5py),
    /// extended XYZ (ASE).
    ///
    /// Every full snapshot of the copy of each run the analysis uses becomes a frame
    /// (positions, real velocities, tau, T and a2, the pairs at contact); reduced
    /// snapshots (cell sums only) are skipped and counted. --out NAME.<ext>, or --scene
    /// with --run, is one file (one run must match); otherwise a folder with one file per
    /// run. Files appear only when whole. An output that is the input is refused (exit 2).
    Export(node::files::export::ExportArgs),
    /// Run a suite on a Slurm cluster: job arrays, with the bus spanning the nodes.
    ///
    /// On the submitting host, starts the router (on --listen, an address the compute
    /// nodes reach, and on loopback), the recorder and the live analyzer; writes one batch
    /// script per scene (DIR/slurm/<scene>.sbatch, an array over its runs), submits them,
    /// follows every task through scontrol, resubmits failed ones (--retries), and leaves
    /// the recording, analysis, logs and index.html as `run` does. --dry-run only writes
    /// the scripts and prints the commands.
    Submit(node::submit::SubmitArgs),
    /// Print shell completions for bash, zsh or fish on stdout.
    ///
    /// For example `gran-node completions bash > ~/.local/share/bash-completion/completions/gran-node`.
    Completions(CompletionsArgs),
    /// Print the man page (roff) on stdout: `gran-node man > gran-node.1; man ./gran-node.1`.
    Man,
}

/// Arguments of `gran-node completions`.
#[derive(Debug, clap::Args)]
pub struct CompletionsArgs {
    /// The shell.
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
}

/// Writes completions or the man page, generated from these definitions.
fn generated(command: &Command) -> anyhow::Result<ExitCode> {
    use clap::CommandFactory;
    use std::io::Write;
    let mut cmd = Cli::command();
    let mut out = std::io::stdout().lock();
    match command {
        Command::Completions(a) => {
            clap_complete::generate(a.shell, &mut cmd, "gran-node", &mut out)
        }
        _ => clap_mangen::Man::new(cmd).render(&mut out)?,
    }
    out.flush()?;
    Ok(ExitCode::SUCCESS)
}

/// Entry point of the binary.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    crate::bus::init_log();
    let result = match cli.command {
        Command::Run(a) => node::run::main(&a),
        Command::Md(a) => node::engines::md::main(&a),
        Command::Dsmc(a) => node::engines::dsmc::main(&a),
        Command::Bench(a) => node::bench::main(&a),
        Command::Router(a) => node::router::main(&a),
        Command::Analyze(a) => node::analyze::main(&a),
        Command::Record(a) => node::files::record::main(&a),
        Command::Replay(a) => node::files::replay::main(&a),
        Command::Info(a) => node::files::info(&a),
        Command::Recover(a) => node::files::recover(&a),
        Command::Export(a) => node::files::export::main(&a),
        Command::Submit(a) => node::submit::main(&a),
        c @ (Command::Completions(_) | Command::Man) => generated(&c),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("gran-node: {e:#}");
            ExitCode::from(node::exit_code(&e))
        }
    }
}
