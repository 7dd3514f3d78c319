//! `gran-node info --messages`: every wire message of a recording as one JSON line, for
//! readers in other languages to check themselves against (the Python package's tests
//! reproduce it message by message).
//!
//! Owns: the dump's fields — the channel, the header (producer and hashes as 16 hex
//! digits), the body's counts, and an xxh3-64 of each decoded array: positions and stored
//! velocities as f64 little-endian (x, y (, z) interleaved, particle order), collision
//! records and cell sums as their bytes. A message of wire format v2 (a 3D run) has
//! `"version": 2` and its run start `"dimension": 3`; v1 lines are as they always were.
//! At most [`MAX_LINES`] lines; a message that does not decode is a line with its error.

use crate::engine::Vector;
use crate::protocol::blob::WireVector;
use crate::protocol::keys::RunKey;
use crate::protocol::{Body, Snapshot, VERSION_2D, decode};
use crate::record::read;
use glam::{DVec2, DVec3};
use serde_json::{Value, json};
use std::io::{Read, Write};
use xxhash_rust::xxh3::xxh3_64;

/// Most lines a dump writes (then one line saying it stopped).
pub const MAX_LINES: usize = 1_000_000;

fn hex(x: u64) -> String {
    format!("{x:016x}")
}

/// xxh3-64 of points as f64 little-endian, their components in order, point by point.
fn points_hash<V: Vector>(p: &[V]) -> String {
    let b: Vec<u8> = p
        .iter()
        .flat_map(|v| v.as_slice().to_vec())
        .flat_map(f64::to_le_bytes)
        .collect();
    hex(xxh3_64(&b))
}

/// A snapshot's count and hashes, in `V`'s dimension (the snapshot's).
fn snapshot_fields<V: WireVector>(s: &Snapshot) -> Value {
    let (pos, vel) = s.points::<V>().unwrap_or_default();
    json!({"index": s.index, "particles": s.particles, "first": s.first, "part": s.part,
           "parts": s.parts, "n": pos.len(), "pos": points_hash(&pos), "vel": points_hash(&vel)})
}

fn body_fields(b: &Body) -> Value {
    match b {
        Body::RunStart(s) if s.dimension != 2 => json!({"scene": s.scene, "engine": s.engine,
            "particles": s.particles, "dimension": s.dimension}),
        Body::RunStart(s) => {
            json!({"scene": s.scene, "engine": s.engine, "particles": s.particles})
        }
        Body::Snapshot(s) if s.dimension == 3 => snapshot_fields::<DVec3>(s),
        Body::Snapshot(s) => snapshot_fields::<DVec2>(s),
        Body::CollisionBatch(c) => json!({"interval": c.interval, "part": c.part, "parts": c.parts,
            "records": c.count(), "records_hash": hex(xxh3_64(&c.records))}),
        Body::Cells(c) => json!({"index": c.index, "grid": c.grid, "sums": hex(xxh3_64(&c.sums))}),
        Body::Status(s) => json!({"collisions": s.collisions}),
        Body::RunEnd(e) => json!({"outcome": e.outcome, "collisions": e.collisions,
            "snapshots": e.snapshots, "batches": e.batches, "checksum": hex(e.checksum)}),
    }
}

/// Writes the dump of recording `r` to `out`.
pub fn dump(r: impl Read, mut out: impl Write) -> anyhow::Result<()> {
    for (k, m) in read(r).enumerate() {
        let m = m?;
        if RunKey::parse_data(&m.key).is_none() {
            continue;
        }
        if k >= MAX_LINES {
            writeln!(
                out,
                "{}",
                json!({"stopped": format!("after {MAX_LINES} messages")})
            )?;
            break;
        }
        let line = match decode(&m.data) {
            Err(e) => json!({"topic": m.key, "error": e.to_string()}),
            Ok((h, b)) => {
                let mut line = json!({"topic": m.key, "kind": h.kind.as_str(), "run": h.run,
                    "producer": hex(h.producer), "seq": h.seq, "tau": h.tau, "body": body_fields(&b)});
                if h.version != VERSION_2D {
                    line["version"] = h.version.into();
                }
                line
            }
        };
        writeln!(out, "{line}")?;
    }
    Ok(())
}
