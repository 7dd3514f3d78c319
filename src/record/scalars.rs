//! Plottable companions: per snapshot, a small JSON message of scalars (tau, time,
//! collisions, temperature, a2) on its own channel, so that MCAP viewers such as
//! Foxglove can plot a run without knowing the wire format.
//!
//! Owns: the topic and content of those channels. Snapshots split into parts are
//! summed part by part; the scalars are written once all parts have arrived. 2D and 3D
//! runs alike: T = <v^2>/d and a2 = d <v^4> / ((d + 2) <v^2>^2) - 1.

use crate::protocol::blob::WireVector;
use crate::protocol::keys::RunKey;
use crate::protocol::{Header, Snapshot};
use glam::{DVec2, DVec3};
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

impl Partial {
    /// Adds the velocities of part `s` (of `V`'s dimension); the dimension.
    fn add<V: WireVector>(&mut self, s: &Snapshot) -> f64 {
        let vel = s.points::<V>().map(|(_, v)| v).unwrap_or_default();
        for v in &vel {
            let v2 = v.length_squared();
            self.s2 += v2;
            self.s4 += v2 * v2;
        }
        self.seen += vel.len() as u64;
        V::D as f64
    }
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
        let d = match s.dimension {
            3 => p.add::<DVec3>(s),
            _ => p.add::<DVec2>(s),
        };
        if p.seen < u64::from(s.particles) {
            return None;
        }
        let n = p.seen as f64;
        let (m2, m4) = (p.s2 / n, p.s4 / n);
        let v = serde_json::json!({
            "tau": h.tau, "time": s.time, "collisions": s.collisions,
            "temperature": m2 * s.energy_scale / d, "a2": d * m4 / ((d + 2.0) * m2 * m2) - 1.0,
            "elastic": s.elastic == 1,
        });
        self.open.remove(&copy);
        Some(v.to_string())
    }
}
