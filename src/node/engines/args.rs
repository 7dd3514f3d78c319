//! What the engine nodes (`md`, `dsmc`) share: their flags, and turning them into a plan
//! (the runs of every scene) and a bus (a session and the roles to wait for).

use crate::bus::transport::{Mode, TransportArgs};
use crate::bus::{Watch, wait_for_roles};
use crate::config::{EngineKind, Scene};
use crate::node::{load, runs_of};
use std::path::PathBuf;

/// Arguments shared by the nodes that read a scene.
#[derive(Debug, clap::Args)]
pub struct SceneArgs {
    /// Scene or suite file (TOML).
    #[arg(long, short = 's', value_name = "FILE")]
    pub scene: PathBuf,
    /// Run only replica K (0-based; its seed is derived from the scene seed and K).
    #[arg(long, value_name = "K")]
    pub run: Option<u32>,
}

/// Flags of an engine node.
#[derive(Debug, clap::Args)]
pub struct EngineArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// Write DIR/<scene>/<engine>/run-K.csv and run-K.json for every run.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Do not publish: run without a router (summary and --out files only).
    #[arg(long)]
    offline: bool,
    /// Before the first run, wait for these roles to be up (e.g. record,analyze).
    #[arg(long, value_delimiter = ',', value_name = "ROLES")]
    wait_for: Vec<String>,
    /// Seconds a run waits, publishing paused, for a --wait-for node that went away (or
    /// for the router, after a restart) to come back before it stops with an error.
    #[arg(long, default_value_t = 30.0, value_name = "SECONDS")]
    rejoin: f64,
    /// Encoded messages that may wait for the publishing thread, in MiB: the engine runs
    /// at most this far ahead of a slow subscriber, then it is slowed.
    #[arg(long, default_value_t = 64, value_name = "MIB")]
    queue_mib: usize,
    #[command(flatten)]
    transport: TransportArgs,
}

impl EngineArgs {
    fn rejoin_time(&self) -> anyhow::Result<std::time::Duration> {
        if !(self.rejoin.is_finite() && self.rejoin >= 0.0) {
            return Err(crate::node::BadInput(format!(
                "--rejoin {}: must be a number of seconds >= 0",
                self.rejoin
            ))
            .into());
        }
        Ok(std::time::Duration::from_secs_f64(self.rejoin))
    }
}

/// The runs an engine node makes, and the bus it publishes them on.
pub struct Plan {
    /// Every scene with the replicas to run.
    pub runs: Vec<(Scene, Vec<u32>)>,
    session: Option<crate::bus::Session>,
    watch: Option<Watch>,
    queue: usize,
}

impl EngineArgs {
    /// Loads the scenes (run by `engine`), checks `--run`, opens the session unless
    /// `--offline` and waits for the `--wait-for` roles.
    pub fn plan(&self, engine: EngineKind) -> anyhow::Result<Plan> {
        let runs = load(&self.scene.scene, engine)?
            .into_iter()
            .map(|s| {
                let k = runs_of(&s, self.scene.run)?;
                Ok((s, k))
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        let session = if self.offline {
            None
        } else {
            Some(self.transport.open(Mode::Client)?)
        };
        let watch = match &session {
            Some(s) => wait_for_roles(s, &self.wait_for, self.rejoin_time()?)?,
            None => None,
        };
        Ok(Plan {
            runs,
            session,
            watch,
            queue: self.queue_mib << 20,
        })
    }
}

/// The bus of one run: session, the roles' watch, the queue size in bytes.
pub type Bus<'a> = Option<(&'a crate::bus::Session, Option<Watch>, usize)>;

impl Plan {
    /// The bus for one run (None offline).
    pub fn bus(&self) -> Bus<'_> {
        self.session
            .as_ref()
            .map(|s| (s, self.watch.clone(), self.queue))
    }

    /// Closes the session.
    pub fn close(self) {
        if let Some(s) = self.session {
            crate::bus::close(&s);
        }
    }
}
