//! Plottable companions: per snapshot, a small JSON message of scalars (tau, time,
//! collisions, temperature, a2) on its own channel, so that MCAP viewers such as
//! Foxglove can plot a run without knowing the wire format.
//!
//! Owns: the topic and content of those channels. Snapshots split into parts are
//! summed part by part; the scalars are written once all parts have arrived.

use crate::protocol::keys::RunKey;
use crate::protocol::{Header, Snapshot, blob};
use std::collections::HashMap;

/// Message encoding of the scalar channels.
pub const JSON: &str = "json";

/// Topic of a run's scalar channel.
pub fn topic(rk: &RunKey) -> String {
    format!("scalars/{}/{}/{}", rk.scene, rk.engine, rk.run)
}

#[derive(Default)]
struct Partial {
    index: i64,
    seen: u64,
    s2: f64,
    s4: f64,
}

/// Accumulates snapshot parts per run and yields finished scalar records.
#[derive(Default)]
pub struct Scalars {
    /// Per copy of a run (run key and producer): two copies never mix their parts.
    open: HashMap<(RunKey, u64), Partial>,
}

impl Scalars {
    /// Adds one snapshot message; returns the JSON text once the snapshot is whole.
    pub fn add(&mut self, rk: &RunKey, h: &Header, s: &Snapshot) -> Option<String> {
        let copy = (rk.clone(), h.producer);
        let p = self.open.entry(copy.clone()).or_default();
        if p.index != s.index || p.seen == 0 {
            *p = Partial {
                index: s.index,
                ..Partial::default()
            };
        }
        let (_, vel) = blob::decode_snapshot(&s.data);
        for v in &vel {
            let v2 = v.length_squared();
            p.s2 += v2;
            p.s4 += v2 * v2;
        }
        p.seen += vel.len() as u64;
        if p.seen < u64::from(s.particles) {
            return None;
        }
        let n = p.seen as f64;
        let (m2, m4) = (p.s2 / n, p.s4 / n);
        let v = serde_json::json!({
            "tau": h.tau, "time": s.time, "collisions": s.collisions,
            "temperature": 0.5 * m2 * s.energy_scale, "a2": m4 / (2.0 * m2 * m2) - 1.0,
            "elastic": s.elastic == 1,
        });
        self.open.remove(&copy);
        Some(v.to_string())
    }
}
