//! `gran-node submit`: a suite as Slurm job arrays, with the bus spanning the nodes.
//!
//! Owns: the submitting side. It checks its input before anything is queued (`--listen`
//! parsed as an address the compute nodes can reach, never an unspecified one; no
//! `--sbatch-arg` with a newline), writes one batch script per scene ([`script`]), and
//! (unless `--dry-run`) starts the router (on `--listen` and on loopback), the recorder
//! and the live analyzer as `gran-node run` does, submits the scripts with `sbatch
//! --parsable` (every directive on its command line), judges every run by what the bus
//! saw and asks Slurm only about the rest ([`attempts`]), resubmits a failed task up to
//! `--retries` times (the seed fixes the run, so a retry sends the same bodies; the
//! analysis uses the complete copy), and at the end writes the report and one line per
//! task that failed for good, with Slurm's state, exit code and log. Ctrl-C cancels the
//! jobs and keeps the recording.

mod attempts;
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
    /// Resubmissions of a failed task (at most 6: with the first attempt, below the
    /// listeners' bound of 8 copies of one run).
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = retries)]
    retries: u32,
    /// TLS: the folder `nodes/zenoh/make-certs.sh DIR HOST...` wrote (its router,
    /// recorder, analyzer and engine configs are used; --listen must then be tls/).
    #[arg(long, value_name = "DIR")]
    tls: Option<PathBuf>,
    /// Write the scripts and print the commands; start and submit nothing.
    #[arg(long)]
    dry_run: bool,
}

/// Most resubmissions of one task: every attempt is a copy of its run, and the
/// listeners keep at most [`crate::protocol::ledger::MAX_COPIES`] copies, one of them
/// left for a stray producer.
pub const MAX_RETRIES: u32 = crate::protocol::ledger::MAX_COPIES as u32 - 2;

fn retries(s: &str) -> Result<u32, String> {
    match s.parse::<u32>() {
        Ok(n) if n <= MAX_RETRIES => Ok(n),
        Ok(n) => Err(format!(
            "{n} is more than {MAX_RETRIES}: every attempt is a copy of its run, and the \
             listeners keep at most {} copies of one run",
            crate::protocol::ledger::MAX_COPIES
        )),
        Err(e) => Err(format!("{s:?}: {e}")),
    }
}

/// Refuses an endpoint the compute nodes cannot be told to reach: the host is parsed
/// as an address (or resolved, as the router will), and any unspecified address —
/// `0.0.0.0`, `::`, `0`, `[0:0:0:0:0:0:0:0]` and the like — is refused.
pub fn check_listen(ep: &str) -> Result<(), BadInput> {
    use std::net::ToSocketAddrs;
    let bad = |why: &str| BadInput(format!("--listen {ep:?}: {why}"));
    let (proto, addr) = ep
        .split_once('/')
        .ok_or_else(|| bad("expected tcp/HOST:PORT or tls/HOST:PORT"))?;
    if !matches!(proto, "tcp" | "tls") {
        return Err(bad("the protocol must be tcp or tls"));
    }
    let (host, port) = addr.rsplit_once(':').ok_or_else(|| bad("no port"))?;
    let port = match port.parse::<u16>() {
        Ok(p) if p > 0 => p,
        _ => return Err(bad("the port must be a number from 1 to 65535")),
    };
    let host = match host.strip_prefix('[') {
        Some(h) => h
            .strip_suffix(']')
            .ok_or_else(|| bad("an IPv6 address in [ ] lacks its ]"))?,
        None => host,
    };
    if host.is_empty() || host.contains('#') {
        return Err(bad("no host"));
    }
    let addrs: Vec<_> = match host.parse::<std::net::IpAddr>() {
        Ok(ip) => vec![ip],
        Err(_) => (host, port)
            .to_socket_addrs()
            .map_err(|e| bad(&format!("{host} does not resolve here: {e}")))?
            .map(|a| a.ip())
            .collect(),
    };
    if addrs.iter().any(|ip| ip.to_canonical().is_unspecified()) {
        return Err(bad(
            "an unspecified (wildcard) address cannot be handed to compute nodes: name the \
             address they reach",
        ));
    }
    Ok(())
}

/// Refuses an `--sbatch-arg` that could not be one argument of `sbatch`.
fn check_sbatch_args(args: &[String]) -> Result<(), BadInput> {
    match args.iter().find(|a| a.contains(['\n', '\r', '\0'])) {
        Some(a) => Err(BadInput(format!(
            "--sbatch-arg {a:?}: a newline (or NUL) cannot be part of one sbatch option"
        ))),
        None => Ok(()),
    }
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
    check_sbatch_args(&a.sbatch_args)?;
    let scenes = crate::config::load_all(&a.scenes)?
        .into_iter()
        .map(absolute)
        .collect::<anyhow::Result<Vec<_>>>()?;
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
        std::fs::write(&p, script::sbatch(s, &common, &p))
            .with_context(|| format!("writing {}", p.display()))?;
        scripts.push(p);
    }
    if a.dry_run {
        println!(
            "# gran-node submit --dry-run: the router, recorder and analyzer would start here, then:"
        );
        for (s, p) in scenes.iter().zip(&scripts) {
            let args: Vec<String> = script::directives(s, &common, None)
                .iter()
                .map(|d| script::quote(d))
                .collect();
            println!(
                "sbatch --parsable {} {}",
                args.join(" "),
                script::quote(&p.to_string_lossy())
            );
        }
        return Ok(ExitCode::SUCCESS);
    }
    follow::run(a, &scenes, &scripts, &common, tls.as_deref())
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
