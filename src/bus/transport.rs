//! Zenoh, and only here: transport flags, the session, publishers and subscribers.
//!
//! Owns: turning [`TransportArgs`] into a `zenoh::Config` (in one place), opening and
//! checking the session, and the QoS of each plane: data keys use congestion control
//! Block (nothing is dropped; a slow subscriber slows the publisher), status uses Drop.
//! Discovery never depends on multicast scouting (always off): by default every node
//! is a client of the router at [`DEFAULT_ROUTER`], and nodes listen on loopback only
//! unless told otherwise, with or without a `--config` (one that names no listen
//! endpoints gets loopback, never Zenoh's every-interface default).

use crate::protocol::Kind;
use anyhow::bail;
use std::path::PathBuf;
use std::time::Duration;
use zenoh::Wait;
use zenoh::qos::CongestionControl;

/// Where the router listens, and where nodes connect, when no flag says otherwise.
pub const DEFAULT_ROUTER: &str = "tcp/127.0.0.1:7447";

/// Zenoh role of a node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Mode {
    /// Talks to other peers directly (needs --connect or --listen).
    Peer,
    /// Talks through one router (the default).
    Client,
    /// Routes for others.
    Router,
}

/// Transport flags shared by every node that talks over Zenoh.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct TransportArgs {
    /// Endpoint to listen on (repeatable), e.g. tcp/127.0.0.1:7447. Listening on a
    /// non-loopback address is explicit: nothing listens there by default.
    #[arg(long, value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// Endpoint to connect to (repeatable); default tcp/127.0.0.1:7447 for clients.
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// Zenoh mode (default: client; `gran-node router` is a router).
    #[arg(long, value_enum)]
    pub mode: Option<Mode>,
    /// A Zenoh JSON5 configuration file; the flags above override its endpoints.
    #[arg(long, value_name = "ZENOH_JSON5")]
    pub config: Option<PathBuf>,
}

impl TransportArgs {
    /// The effective mode of a node whose default is `default`.
    pub fn mode_or(&self, default: Mode) -> Mode {
        self.mode.unwrap_or(default)
    }

    /// The Zenoh configuration of a node whose default mode is `default`.
    pub fn zenoh_config(&self, default: Mode) -> anyhow::Result<zenoh::Config> {
        let mut c = match &self.config {
            Some(p) => zenoh::Config::from_file(p)
                .map_err(|e| BadConfig(one_line(&format!("{}: {e}", p.display()))))?,
            None => zenoh::Config::default(),
        };
        let mode = self.mode_or(default);
        let name = match mode {
            Mode::Peer => "peer",
            Mode::Client => "client",
            Mode::Router => "router",
        };
        set(&mut c, "mode", &format!("{name:?}"))?;
        set(&mut c, "scouting/multicast/enabled", "false")?;
        let (mut listen, connect) = self.endpoints(mode);
        // Secure by default: a config that names no listen endpoints must not get
        // Zenoh's own default (a router on tcp/[::]:7447, every interface).
        if listen.is_empty() && self.config.is_some() && lists_no_listen(&c) {
            listen = self.default_listen(mode);
            set(&mut c, "listen/endpoints", &json_list(&listen))?;
        }
        if !listen.is_empty() || self.config.is_none() {
            set(&mut c, "listen/endpoints", &json_list(&listen))?;
        }
        if !connect.is_empty() || self.config.is_none() {
            set(&mut c, "connect/endpoints", &json_list(&connect))?;
        }
        // Fail fast rather than hang on a missing peer; a lease short enough that a
        // crashed node is seen as gone within seconds.
        set(&mut c, "transport/unicast/open_timeout", "3000")?;
        // A listener busy with a backlog (its receive queue full, so Zenoh's receiving
        // task waits) must not be declared dead after the 10 s default lease; a crashed
        // process is still seen at once, since its TCP connection closes.
        set(&mut c, "transport/link/tx/lease", "60000")?;
        // A stalled subscriber must not make Block give up after the 5 s default.
        set(
            &mut c,
            "transport/link/tx/queue/congestion_control/block/wait_before_close",
            "60000000",
        )?;
        Ok(c)
    }

    /// Where a node listens when nothing names an endpoint: a router on loopback at the
    /// default router address, every other node nowhere.
    fn default_listen(&self, mode: Mode) -> Vec<String> {
        match mode {
            Mode::Router => vec![DEFAULT_ROUTER.into()],
            Mode::Peer | Mode::Client => vec![],
        }
    }

    /// Listen and connect endpoints after defaults: a router listens on the default
    /// router address, a client connects to it.
    fn endpoints(&self, mode: Mode) -> (Vec<String>, Vec<String>) {
        let mut listen = self.listen.clone();
        let mut connect = self.connect.clone();
        if self.config.is_none() {
            match mode {
                Mode::Router if listen.is_empty() => listen.push(DEFAULT_ROUTER.into()),
                Mode::Client if connect.is_empty() => connect.push(DEFAULT_ROUTER.into()),
                _ => {}
            }
        }
        (listen, connect)
    }

    /// Opens the session; a client that reaches no router is a one-line error naming
    /// the endpoint and how to start a router.
    pub fn open(&self, default: Mode) -> anyhow::Result<zenoh::Session> {
        let mode = self.mode_or(default);
        let (_, connect) = self.endpoints(mode);
        let cfg = self.zenoh_config(default)?;
        let session = zenoh::open(cfg).wait().map_err(|e| {
            let why = e.to_string();
            let why = why
                .split("  at ")
                .next()
                .unwrap_or("")
                .trim_end_matches(['!', '.']);
            if let Some(ep) = connect.iter().find(|ep| answers(ep)) {
                return anyhow::anyhow!(
                    "the zenoh router at {ep} answered but refused this node: the TLS handshake \
                     or the login failed. Check, in {}, transport/link/tls/root_ca_certificate \
                     (it must have signed the router's certificate, which must name the host) \
                     and transport/auth/usrpwd user and password; RUST_LOG=zenoh=warn shows \
                     zenoh's reason",
                    self.config
                        .as_ref()
                        .map_or("the zenoh config".into(), |p| p.display().to_string())
                );
            }
            anyhow::anyhow!(
                "cannot reach a zenoh router at {} ({why}); start one with `gran-node router` \
                 (or pass --connect ENDPOINT)",
                connect.join(", ")
            )
        })?;
        if mode == Mode::Client && session.info().routers_zid().wait().next().is_none() {
            bail!(
                "no zenoh router answers at {}; start one with `gran-node router` \
                 (or pass --connect ENDPOINT)",
                connect.join(", ")
            );
        }
        Ok(session)
    }
}

/// Whether something accepts TCP connections at a `tcp/` or `tls/` endpoint (within 1 s):
/// tells a router that refused this node from one that is not there.
fn answers(endpoint: &str) -> bool {
    use std::net::{TcpStream, ToSocketAddrs};
    let Some(addr) = endpoint
        .strip_prefix("tcp/")
        .or_else(|| endpoint.strip_prefix("tls/"))
    else {
        return false;
    };
    let addr = addr.split(['#', '?']).next().unwrap_or(addr);
    let Ok(addrs) = addr.to_socket_addrs() else {
        return false;
    };
    addrs
        .into_iter()
        .any(|a| TcpStream::connect_timeout(&a, Duration::from_secs(1)).is_ok())
}

/// Whether a loaded config leaves `listen/endpoints` at Zenoh's default.
fn lists_no_listen(c: &zenoh::Config) -> bool {
    let key = "listen/endpoints";
    c.get_json(key).ok() == zenoh::Config::default().get_json(key).ok()
}

fn set(c: &mut zenoh::Config, key: &str, value: &str) -> anyhow::Result<()> {
    c.insert_json5(key, value)
        .map_err(|e| BadConfig(one_line(&format!("zenoh config {key} = {value}: {e}"))).into())
}

fn json_list(v: &[String]) -> String {
    let items: Vec<String> = v.iter().map(|s| format!("{s:?}")).collect();
    format!("[{}]", items.join(","))
}

/// Congestion control of a message kind: status may drop, data never.
pub fn congestion(kind: Kind) -> CongestionControl {
    if kind == Kind::Status {
        CongestionControl::Drop
    } else {
        CongestionControl::Block
    }
}

/// Puts `payload` on `key` with the QoS of `kind` (status: Drop; all else: Block).
pub fn put(
    session: &zenoh::Session,
    key: &str,
    kind: Kind,
    payload: Vec<u8>,
) -> anyhow::Result<()> {
    session
        .put(key, payload)
        .congestion_control(congestion(kind))
        .wait()
        .map_err(|e| anyhow::anyhow!("publishing on {key}: {e}"))
}

/// Waits until `ok` holds, polling every 20 ms, for at most `timeout`.
pub fn wait_until(timeout: Duration, mut ok: impl FnMut() -> bool) -> bool {
    let end = std::time::Instant::now() + timeout;
    while std::time::Instant::now() < end {
        if ok() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    ok()
}

/// A Zenoh configuration that cannot be used: a missing or malformed file, or a bad
/// value (exit code 2, like other bad input).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BadConfig(pub String);

/// `s` on one line (Zenoh's parse errors span several).
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}
