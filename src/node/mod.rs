//! Process plumbing shared by the subcommands: loading scenes, exit codes, progress.
//!
//! Owns: everything between the command line and the engines (files, terminals).

pub mod analyze;
pub mod bench;
mod bench_bus;
mod bench_dsmc;
mod bench_sweep;
pub mod dsmc;
pub mod engine_args;
mod engines;
pub mod files;
pub mod md;
mod outputs;
mod progress;
pub mod publish;
mod queue;
pub mod record;
pub mod replay;
mod report;
pub mod roles;
pub mod router;
pub mod run;
mod signal;
pub mod sweep;

use crate::config::{self, ConfigError, EngineKind, Scene};
pub use roles::{Watch, wait_for_roles};
use std::path::Path;

/// Exit code for bad input (scene files, arguments).
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code of a run that ended in inelastic collapse.
pub const EXIT_COLLAPSE: u8 = 3;

/// Maps an error to the process exit code: 2 for bad input, 1 otherwise.
pub fn exit_code(e: &anyhow::Error) -> u8 {
    if e.downcast_ref::<ConfigError>().is_some()
        || e.downcast_ref::<BadInput>().is_some()
        || e.downcast_ref::<crate::transport::BadConfig>().is_some()
    {
        EXIT_BAD_INPUT
    } else {
        1
    }
}

/// An input problem found after the scene file was read (e.g. `--run` out of range).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BadInput(pub String);

/// Loads the scenes of a scene or suite file, forcing `engine`.
pub fn load(path: &Path, engine: EngineKind) -> anyhow::Result<Vec<Scene>> {
    Ok(config::load(path)?.with_engine(engine).into_scenes())
}

/// The replica indices to run: `only` if given (checked against `runs`), else all.
pub fn runs_of(scene: &Scene, only: Option<u32>) -> anyhow::Result<Vec<u32>> {
    match only {
        Some(k) if k >= scene.runs => Err(BadInput(format!(
            "{}: --run {k} is out of range: scene.runs = {}, so K must be in 0..={}",
            scene.path.display(),
            scene.runs,
            scene.runs - 1
        ))
        .into()),
        Some(k) => Ok(vec![k]),
        None => Ok((0..scene.runs).collect()),
    }
}

/// Opens a recording, refusing files that are not MCAP with a one-line error.
pub fn open_recording(path: &Path) -> anyhow::Result<std::fs::File> {
    use anyhow::Context;
    let f = std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    crate::record::check_magic(&f).map_err(|e| BadInput(format!("{}: {e}", path.display())))?;
    std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))
}

/// A node's lossless subscription: a FIFO of at most 32 messages (each at most 8 MiB), so
/// a slow node back-pressures the publishers instead of growing; plus the node's
/// liveliness token `gran/alive/<role>/<role>-<pid>` (kept alive with the returned value).
/// It hears other sessions only: never its own acknowledgements.
pub struct Listener {
    /// The subscription.
    pub sub: zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
    _token: Option<zenoh::liveliness::LivelinessToken>,
}

/// Subscribes `role` to `key` and announces it.
pub fn listen(session: &zenoh::Session, key: &str, role: &str) -> anyhow::Result<Listener> {
    use crate::protocol::keys::{self, Id};
    use zenoh::Wait;
    let sub = session
        .declare_subscriber(key)
        .allowed_origin(zenoh::sample::Locality::Remote)
        .with(zenoh::handlers::FifoChannel::new(32))
        .wait()
        .map_err(|e| anyhow::anyhow!("subscribing to {key}: {e}"))?;
    let me = Id::new("id", &format!("{role}-{}", std::process::id()))?;
    let token = session
        .liveliness()
        .declare_token(keys::alive(&Id::new("role", role)?, &me))
        .wait()
        .ok();
    Ok(Listener { sub, _token: token })
}

/// When a listening node (recorder, live analyzer) stops: after `runs` run ends, or
/// `idle` seconds without a message once one has arrived (either may be unset).
pub fn listening_done(
    runs: Option<u32>,
    idle: Option<f64>,
    ended: u32,
    last: Option<std::time::Instant>,
) -> bool {
    runs.is_some_and(|n| ended >= n)
        || matches!((idle, last), (Some(i), Some(t)) if t.elapsed().as_secs_f64() >= i)
}

/// Acknowledges the end of the run whose `run_end` arrived on `key`, as node `role`.
pub fn acknowledge(session: &zenoh::Session, key: &str, role: &str) {
    use crate::protocol::keys::{Id, RunKey};
    use zenoh::Wait;
    let Some((rk, _)) = RunKey::parse_data(key) else {
        return;
    };
    let (Ok(r), Ok(id)) = (
        Id::new("role", role),
        Id::new("id", &format!("{role}-{}", std::process::id())),
    ) else {
        return;
    };
    // Never to this node's own subscriber (a recorder hears `gran/**`: its full receive
    // queue, drained only by the thread making this put, would deadlock it), and never
    // dropped under congestion (the engine waits for it).
    let put = session
        .put(rk.ack(&r, &id), Vec::<u8>::new())
        .allowed_destination(zenoh::sample::Locality::Remote)
        .congestion_control(zenoh::qos::CongestionControl::Block);
    if let Err(e) = put.wait() {
        eprintln!("gran-node {role}: acknowledging {key}: {e}");
    }
}
