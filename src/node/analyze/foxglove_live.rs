//! `analyze --foxglove [ADDR]`: the live analysis served to the Foxglove app.
//!
//! Owns: the Foxglove WebSocket server (the `foxglove` crate's; subprotocol
//! `foxglove.sdk.v1`) and its channels: each run's field maps on
//! `gran/analysis/<scene>/<engine>/<run>/map/<field>` (`foxglove.CompressedImage`, JSON),
//! and each run's newest scalars on `scalars/<scene>/<engine>/<run>` (the schema of the
//! recordings' scalar channels). Channels are created on first use.

use crate::analysis::run::RunAnalysis;
use crate::protocol::keys::RunKey;
use crate::protocol::ledger::Ledger;
use crate::record::json::JsonKind;
use anyhow::Context as _;
use foxglove::{Context, RawChannel, Schema, WebSocketServer, WebSocketServerHandle};
use std::collections::HashMap;
use std::sync::Arc;

/// The default address of `--foxglove` (Foxglove's own default port).
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";

/// A running server and its channels.
pub struct FoxgloveLive {
    ctx: Arc<Context>,
    server: Option<WebSocketServerHandle>,
    channels: HashMap<String, Arc<RawChannel>>,
    /// Newest snapshot index served per run.
    served: HashMap<RunKey, i64>,
}

impl FoxgloveLive {
    /// Starts serving on `addr` (`host:port`; port 0 picks a free one).
    pub fn start(addr: &str) -> anyhow::Result<Self> {
        let (host, port) = addr
            .rsplit_once(':')
            .and_then(|(h, p)| Some((h, p.parse::<u16>().ok()?)))
            .with_context(|| format!("--foxglove {addr:?}: expected HOST:PORT"))?;
        let ctx = Context::new();
        let server = WebSocketServer::new()
            .name("gran-node analyze")
            .bind(host, port)
            .context(&ctx)
            .start_blocking()
            .with_context(|| format!("starting the Foxglove server on {addr}"))?;
        eprintln!(
            "gran-node analyze: Foxglove WebSocket server on ws://{host}:{} (open it in the \
             Foxglove app: Open connection, Foxglove WebSocket)",
            server.port()
        );
        Ok(Self {
            ctx,
            server: Some(server),
            channels: HashMap::new(),
            served: HashMap::new(),
        })
    }

    fn log(&mut self, topic: &str, kind: JsonKind, json: &[u8]) {
        let ch = match self.channels.get(topic) {
            Some(c) => c.clone(),
            None => {
                let schema =
                    Schema::new(kind.schema_name(), "jsonschema", kind.schema().as_bytes());
                let built = self
                    .ctx
                    .channel_builder(topic)
                    .message_encoding("json")
                    .schema(schema)
                    .build_raw();
                match built {
                    Ok(c) => {
                        self.channels.insert(topic.to_string(), c.clone());
                        c
                    }
                    Err(e) => {
                        eprintln!("gran-node analyze: Foxglove channel {topic}: {e}");
                        return;
                    }
                }
            }
        };
        ch.log(json);
    }

    /// Serves one field-map message.
    pub fn map(&mut self, key: &str, json: &str) {
        self.log(key, JsonKind::Image, json.as_bytes());
    }

    /// Serves the newest scalars of every run that has a newer snapshot than last time.
    pub fn scalars(&mut self, ledger: &Ledger<RunAnalysis>) {
        for (rk, c) in ledger.chosen_all() {
            let Some((&index, row)) = c.tally.rows.iter().next_back() else {
                continue;
            };
            if self.served.insert(rk.clone(), index) == Some(index) {
                continue;
            }
            let json = serde_json::json!({
                "tau": row.tau,
                "time": row.time,
                "collisions": row.collisions,
                "temperature": row.stats.temperature,
                "a2": row.stats.a2,
                "elastic": row.tau <= 0.0,
            });
            let topic = crate::record::scalars::topic(rk);
            self.log(&topic, JsonKind::Scalars, json.to_string().as_bytes());
        }
    }
}

impl Drop for FoxgloveLive {
    fn drop(&mut self) {
        if let Some(s) = self.server.take() {
            // Closes the clients' connections; the server's runtime winds down by itself.
            drop(s.stop());
        }
    }
}
