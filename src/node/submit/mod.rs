//! `gran-node submit`: a suite as Slurm job arrays, with the bus spanning the nodes.
//!
//! Owns: the submitting side. It checks `--listen` (a concrete address the compute nodes
//! can reach), writes one batch script per scene ([`script`]), and (unless `--dry-run`)
//! starts the router (on `--listen` and on loopback), the recorder and the live analyzer
//! as `gran-node run` does, submits the scripts with `sbatch --parsable`, follows every
//! array task through `scontrol` ([`slurm`]), resubmits a failed task up to `--retries`
//! times (the seed fixes the run, so a retry sends the same bodies; the analysis uses the
//! complete copy), and at the end writes the report and one line per task that failed for
//! good, with Slurm's state, exit code and log. Ctrl-C cancels the jobs and keeps the
//! recording.

mod follow;
pub mod script;
pub mod slurm;

use super::BadInput;
use crate::config::Scene;
use anyhow::Context;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `gran-node submit`.
#[derive(Debug, clap::Args)]
pub struct SubmitArgs {
    /// Scene or suite files (each scene runs with the engine its file names).
    #[arg(required = true, value_name = "SCENE|SUITE")]
    scenes: Vec<PathBuf>,
    /// Output folder: recording.mcap, analysis/, logs/, slurm/ and index.html.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// The router's endpoint for the compute nodes, a concrete address they can reach
    /// (e.g. tcp/10.1.2.3:7447; 0.0.0.0 and [::] are refused).
    #[arg(long, value_name = "ENDPOINT")]
    listen: String,
    /// CPUs per DSMC task (its --threads).
    #[arg(long, value_name = "N", default_value_t = 2)]
    dsmc_cpus: u32,
    /// One more `#SBATCH ARG` line in every script (repeatable), e.g. --sbatch-arg=--time=10.
    #[arg(long = "sbatch-arg", value_name = "ARG", allow_hyphen_values = true)]
    sbatch_args: Vec<String>,
    /// Resubmissions of a failed task.
    #[arg(long, value_name = "N", default_value_t = 1)]
    retries: u32,
    /// TLS: the folder `nodes/zenoh/make-certs.sh DIR HOST...` wrote (its router,
    /// recorder, analyzer and engine configs are used; --listen must then be tls/).
    #[arg(long, value_name = "DIR")]
    tls: Option<PathBuf>,
    /// Write the scripts and print the commands; start and submit nothing.
    #[arg(long)]
    dry_run: bool,
}

/// Refuses an endpoint the compute nodes cannot be told to reach.
pub fn check_listen(ep: &str) -> Result<(), BadInput> {
    let bad = |why: &str| BadInput(format!("--listen {ep:?}: {why}"));
    let (proto, addr) = ep
        .split_once('/')
        .ok_or_else(|| bad("expected tcp/HOST:PORT or tls/HOST:PORT"))?;
    if !matches!(proto, "tcp" | "tls") {
        return Err(bad("the protocol must be tcp or tls"));
    }
    let (host, port) = addr.rsplit_once(':').ok_or_else(|| bad("no port"))?;
    if port.parse::<u16>().map_or(true, |p| p == 0) {
        return Err(bad("the port must be a number from 1 to 65535"));
    }
    let host = host.trim_start_matches('[').trim_end_matches(']');
    if host.is_empty() || host == "0.0.0.0" || host == "::" {
        return Err(bad(
            "a wildcard address cannot be handed to compute nodes: name the address they reach",
        ));
    }
    Ok(())
}

/// A scene with its file made absolute (the tasks run elsewhere).
fn absolute(mut s: Scene) -> anyhow::Result<Scene> {
    s.path = std::fs::canonicalize(&s.path)
        .with_context(|| format!("resolving {}", s.path.display()))?;
    Ok(s)
}

/// Runs `gran-node submit`.
pub fn main(a: &SubmitArgs) -> anyhow::Result<ExitCode> {
    check_listen(&a.listen)?;
    let mut scenes = Vec::new();
    for p in &a.scenes {
        for s in crate::config::load_scenes(p)? {
            scenes.push(absolute(s)?);
        }
    }
    let slurm_dir = a.out.join("slurm");
    std::fs::create_dir_all(slurm_dir.join("logs"))
        .with_context(|| format!("creating {}", slurm_dir.display()))?;
    let slurm_dir = std::fs::canonicalize(&slurm_dir)?;
    let binary = std::env::current_exe().context("locating the gran-node binary")?;
    let tls = tls_dir(a)?;
    let engine_config = tls.as_ref().map(|d| d.join("engine-tls.json5"));
    let config = engine_config.as_deref();
    let common = script::Common {
        binary: &binary,
        endpoint: &a.listen,
        slurm_dir: &slurm_dir,
        dsmc_cpus: a.dsmc_cpus,
        sbatch_args: &a.sbatch_args,
        config,
    };
    let mut scripts = Vec::new();
    for s in &scenes {
        let p = slurm_dir.join(format!("{}.sbatch", s.name));
        std::fs::write(&p, script::sbatch(s, &common))
            .with_context(|| format!("writing {}", p.display()))?;
        scripts.push(p);
    }
    if a.dry_run {
        println!(
            "# gran-node submit --dry-run: the router, recorder and analyzer would start here, then:"
        );
        for p in &scripts {
            println!("sbatch --parsable {}", p.display());
        }
        return Ok(ExitCode::SUCCESS);
    }
    follow::run(a, &scenes, &scripts, tls.as_deref())
}

/// The TLS folder, absolute and holding the four configs; it and `--listen` agree.
fn tls_dir(a: &SubmitArgs) -> anyhow::Result<Option<PathBuf>> {
    let Some(d) = &a.tls else {
        if a.listen.starts_with("tls/") {
            return Err(BadInput(
                "--listen tls/... needs --tls DIR (the certificates and configs)".into(),
            )
            .into());
        }
        return Ok(None);
    };
    if !a.listen.starts_with("tls/") {
        return Err(BadInput(format!(
            "--tls {}: --listen must be tls/HOST:PORT",
            d.display()
        ))
        .into());
    }
    let d =
        std::fs::canonicalize(d).map_err(|e| BadInput(format!("--tls {}: {e}", d.display())))?;
    for role in ["router", "recorder", "analyzer", "engine"] {
        let f = d.join(format!("{role}-tls.json5"));
        if !f.is_file() {
            return Err(BadInput(format!(
                "--tls: {} is missing (run nodes/zenoh/make-certs.sh)",
                f.display()
            ))
            .into());
        }
    }
    Ok(Some(d))
}
