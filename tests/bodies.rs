//! Wire messages for tests: bodies with plain defaults, and the messages of a real run.

use gran_node::engine::Control;
use gran_node::engine::md::Md;
use gran_node::protocol::stream::{RunStream, Sink};
use gran_node::protocol::{Body, Kind, RunEnd, Snapshot};
use serde_bytes::ByteBuf;

/// A one-part snapshot of `particles` with this part's `data` (32 bytes a particle).
pub fn snapshot(index: i64, particles: u32, data: Vec<u8>) -> Body {
    Body::Snapshot(Snapshot {
        dimension: 2,
        index,
        time: 1.0,
        collisions: 0,
        elastic: 0,
        velocity_scale: 1.0,
        energy_scale: 1.0,
        particles,
        first: 0,
        part: 0,
        parts: 1,
        data: ByteBuf::from(data),
    })
}

/// A run end with zero totals.
pub fn run_end(outcome: u8) -> Body {
    Body::RunEnd(RunEnd {
        outcome,
        collisions: 0,
        snapshots: 0,
        batches: 0,
        checksum: 0,
        tc_fraction: 0.0,
        diagnostic: String::new(),
    })
}

struct Messages(Vec<Vec<u8>>);

impl Sink for &mut Messages {
    fn send(&mut self, _: Kind, m: Vec<u8>) -> Control {
        self.0.push(m);
        Control::Continue
    }
}

/// The messages of MD run 0 of the scene file `path` from `producer`, full dumps every
/// `full_every` snapshots (reduced snapshots at every one when above 1).
pub fn md_run(path: &str, producer: u64, full_every: u32) -> Vec<Vec<u8>> {
    let scene = gran_node::config::load_scenes(crate::util::repo(path))
        .expect("scene")
        .remove(0);
    let start = gran_node::bus::publish::run_start(&scene, gran_node::config::EngineKind::Md, 0);
    let mut msgs = Messages(vec![]);
    let mut stream = RunStream::new(&mut msgs, &start, producer)
        .expect("stream")
        .with_full_every(full_every);
    let r = Md::new(scene.md_params(0)).expect("md").run(&mut stream);
    stream
        .finish(0, r.events.collisions, 0.0, "")
        .expect("finish");
    msgs.0
}
