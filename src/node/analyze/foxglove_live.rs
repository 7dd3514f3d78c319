//! `analyze --foxglove [ADDR]`: the live analysis served to the Foxglove app.
//!
//! Owns: the Foxglove WebSocket server (the `foxglove` crate's; subprotocol
//! `foxglove.sdk.v1`) and its channels: each run's field maps on
//! `gran/analysis/<scene>/<engine>/<run>/map/<field>` (`foxglove.CompressedImage`, JSON),
//! each run's newest scalars on `scalars/<scene>/<engine>/<run>` (the schema of the
//! recordings' scalar channels), and each full snapshot of a 3D run as its particles'
//! positions on `particles/<scene>/<engine>/<run>` (`foxglove.PointCloud`, JSON; live
//! only: nothing of it goes to the bus or the recording). Channels are created on
//! first use.

use crate::analysis::run::RunAnalysis;
use crate::protocol::keys::RunKey;
use crate::protocol::ledger::Ledger;
use crate::protocol::{Header, Snapshot, foxglove as fox};
use crate::record::json::JsonKind;
use anyhow::Context as _;
use foxglove::{Context, RawChannel, Schema, WebSocketServer, WebSocketServerHandle};
use std::collections::{BTreeSet, HashMap};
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
    /// The 3D snapshot being gathered, per run and producer (a retried run's copies
    /// are never mixed).
    clouds: HashMap<(RunKey, u64), Cloud>,
}

/// The parts of one 3D snapshot received so far.
struct Cloud {
    index: i64,
    parts: BTreeSet<u32>,
    /// x, y, z of every particle (f32, sigma).
    xyz: Vec<f32>,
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
            clouds: HashMap::new(),
        })
    }

    fn log(&mut self, topic: &str, kind: JsonKind, json: &[u8]) {
        if let Some(ch) = self.channel(topic, kind.schema_name(), kind.schema()) {
            ch.log(json);
        }
    }

    /// The channel of `topic`, made on first use with schema `name` (JSON schema `schema`).
    fn channel(
        &mut self,
        topic: &str,
        name: &'static str,
        schema: &'static str,
    ) -> Option<Arc<RawChannel>> {
        Some(match self.channels.get(topic) {
            Some(c) => c.clone(),
            None => {
                let schema = Schema::new(name, "jsonschema", schema.as_bytes());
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
                        return None;
                    }
                }
            }
        })
    }

    /// Gathers a snapshot part of a 3D run; once its snapshot is whole, serves the
    /// positions as one `foxglove.PointCloud` (at most one per snapshot; encoded only
    /// while a client is subscribed). 2D snapshots are left alone.
    pub fn snapshot(&mut self, rk: &RunKey, h: &Header, s: &Snapshot) {
        if s.dimension != 3 {
            return;
        }
        let key = (rk.clone(), h.producer);
        let topic = format!("particles/{}/{}/{}", rk.scene, rk.engine, rk.run);
        let Some(ch) = self.channel(
            &topic,
            fox::POINT_CLOUD_SCHEMA_NAME,
            fox::POINT_CLOUD_SCHEMA,
        ) else {
            return;
        };
        // Nobody watching: no copy of the particles is made (a client that subscribes
        // gets the next whole snapshot).
        if !ch.has_sinks() {
            self.clouds.remove(&key);
            return;
        }
        let Ok((pos, _)) = s.points::<glam::DVec3>() else {
            return;
        };
        let n = s.particles as usize;
        let c = self.clouds.entry(key.clone()).or_insert_with(|| Cloud {
            index: s.index,
            parts: BTreeSet::new(),
            xyz: Vec::new(),
        });
        if c.index != s.index || c.xyz.len() != 3 * n {
            // A newer snapshot (an older one's missing part will not come now).
            *c = Cloud {
                index: s.index,
                parts: BTreeSet::new(),
                xyz: vec![0.0; 3 * n],
            };
        }
        let first = s.first as usize;
        if first + pos.len() > n || !c.parts.insert(s.part) {
            return;
        }
        for (i, p) in pos.iter().enumerate() {
            let at = 3 * (first + i);
            c.xyz[at..at + 3].copy_from_slice(&[p.x as f32, p.y as f32, p.z as f32]);
        }
        if c.parts.len() < s.parts as usize {
            return;
        }
        let Some(c) = self.clouds.remove(&key) else {
            return;
        };
        let frame = format!("{}/{}/{}", rk.scene, rk.engine, rk.run);
        ch.log(fox::point_cloud(h.wall_ns, &frame, &c.xyz).as_bytes());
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
