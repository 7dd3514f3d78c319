//! An engine run on the bus: its messages on data keys, its metadata on a queryable,
//! its presence as a liveliness token.
//!
//! Owns: [`BusSink`], the [`Sink`] an engine's [`RunStream`] writes to.

use super::queue::ByteQueue;
use crate::bus::transport;
use crate::config::{EngineKind, Scene};
use crate::engine::Control;
use crate::protocol::keys::{self, Id, RunKey};
use crate::protocol::stream::{RunStream, Sink};
use crate::protocol::{Kind, RunStart};
use anyhow::Context;
use std::sync::{Arc, Mutex};
use zenoh::Wait;

type Outgoing = (String, Kind, Vec<u8>);

/// Publishes a run's messages from its own thread (the engine only waits when more
/// than the queue budget is queued); keeps the run's queryable and token alive.
pub struct BusSink {
    queue: Arc<ByteQueue<Outgoing>>,
    worker: Option<std::thread::JoinHandle<()>>,
    failed: Arc<Mutex<Option<anyhow::Error>>>,
    run: RunKey,
    _meta: zenoh::query::Queryable<()>,
    _token: zenoh::liveliness::LivelinessToken,
    watch: Option<super::Watch>,
    /// Roles that acknowledged this run's end (filled by the ack subscriber).
    acked: Arc<Mutex<std::collections::BTreeSet<String>>>,
    _acks: Vec<zenoh::pubsub::Subscriber<()>>,
    /// First publishing error, if any (the run stops on it).
    pub error: Option<anyhow::Error>,
}

impl Sink for BusSink {
    fn send(&mut self, kind: Kind, message: Vec<u8>) -> Control {
        if let Some(e) = self.failed.lock().ok().and_then(|mut f| f.take()) {
            self.error.get_or_insert(e);
            return Control::Stop;
        }
        let len = message.len();
        self.queue.push((self.run.data(kind), kind, message), len);
        Control::Continue
    }
}

impl BusSink {
    /// The run as messages name it: `<scene> run <k>`.
    fn name(&self) -> String {
        format!("{} run {}", self.run.scene, self.run.run)
    }

    /// Publishes what is still queued, stops the thread, and returns the first error.
    pub fn close(mut self) -> anyhow::Result<()> {
        self.queue.close();
        if let Some(w) = self.worker.take()
            && w.join().is_err()
        {
            self.error.get_or_insert(anyhow::anyhow!(
                "{}: the publishing thread panicked",
                self.name()
            ));
        }
        if let Some(e) = self.failed.lock().ok().and_then(|mut f| f.take()) {
            self.error.get_or_insert(e);
        }
        if self.error.is_none()
            && let Err(e) = self.wait_for_acks()
        {
            self.error = Some(e);
        }
        self.error.map_or(Ok(()), Err)
    }

    /// A put returns once Zenoh has queued the message, not once it arrived: before the
    /// session may close, every `--wait-for` role must acknowledge the run's end.
    /// A waited-for node that acknowledges and then ends at once (a listener whose
    /// `--runs` this was the last of) may vanish before its acknowledgement is seen
    /// here: the acknowledgements are looked at all the while, and a role fails the run
    /// only if it stays away the rejoin time without having acknowledged.
    fn wait_for_acks(&self) -> anyhow::Result<()> {
        let Some(watch) = &self.watch else {
            return Ok(());
        };
        let started = std::time::Instant::now();
        let mut away: Option<(String, std::time::Instant)> = None;
        loop {
            let acked = self.acked.lock().map(|a| a.clone()).unwrap_or_default();
            let waiting: Vec<String> = watch
                .roles()
                .into_iter()
                .filter(|r| !acked.contains(r))
                .collect();
            if waiting.is_empty() {
                return Ok(());
            }
            match waiting.iter().find(|r| !watch.is_up(r)) {
                Some(role) => {
                    let (gone, since) = away.get_or_insert_with(|| {
                        eprintln!(
                            "gran-node: {}: the {role} node is unreachable before acknowledging \
                             the end of the run; waiting up to {:.0} s for it",
                            self.name(),
                            watch.rejoin().as_secs_f64()
                        );
                        (role.clone(), std::time::Instant::now())
                    });
                    if since.elapsed() >= watch.rejoin() {
                        anyhow::bail!(
                            "the {gone} node went away before acknowledging the end of the run \
                             and did not come back within {:.0} s",
                            watch.rejoin().as_secs_f64()
                        );
                    }
                }
                None => away = None,
            }
            if started.elapsed() > std::time::Duration::from_secs(120) {
                anyhow::bail!(
                    "no acknowledgement of the run's end from {} within 120 s",
                    waiting.join(", ")
                );
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
    }
}

/// The publishing thread: puts queued messages until the queue closes or a put fails.
/// Before each put, every `--wait-for` role must be up: while one is away (a router
/// restart drops them all), publishing pauses, so that little is put into the void;
/// if it stays away past the rejoin time, the run fails.
fn publisher(
    session: zenoh::Session,
    queue: Arc<ByteQueue<Outgoing>>,
    failed: Arc<Mutex<Option<anyhow::Error>>>,
    watch: Option<(super::Watch, String)>,
) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let fail = |e: anyhow::Error| {
            if let Ok(mut f) = failed.lock() {
                f.get_or_insert(e);
            }
        };
        let mut dead = false;
        while let Some((key, kind, bytes)) = queue.pop() {
            if dead {
                continue; // Keep draining so that the engine never blocks on a dead queue.
            }
            if let Some((w, who)) = &watch
                && let Err(gone) = w.wait_back(who)
            {
                fail(anyhow::anyhow!(
                    "the {gone} node went away mid-run (--wait-for {gone}) and did not \
                         come back within {:.0} s; stopping rather than publishing into the void",
                    w.rejoin().as_secs_f64()
                ));
                dead = true;
                continue;
            }
            if let Err(e) = transport::put(&session, &key, kind, bytes) {
                fail(e);
                dead = true;
            }
        }
    })
}

/// The `[md]` knobs as a JSON object (the scene file's keys; null for an unset option).
fn md_json(k: &crate::engine::md::MdKnobs) -> serde_json::Value {
    serde_json::json!({
        "cell_size": k.cell_size,
        "tc": k.tc,
        "collapse_collisions": k.collapse_collisions,
        "collapse_window": k.collapse_window,
        "rescale_below": k.rescale_below,
        "overlap_tolerance": k.overlap_tolerance,
        "renumber_every": k.renumber_every,
    })
}

/// The `[dsmc]` knobs as a JSON object (the scene file's keys).
fn dsmc_json(k: &crate::engine::dsmc::DsmcKnobs) -> serde_json::Value {
    let model = match k.model {
        crate::engine::dsmc::Model::Auto => "auto",
        crate::engine::dsmc::Model::Homogeneous => "homogeneous",
        crate::engine::dsmc::Model::Spatial => "spatial",
    };
    serde_json::json!({
        "particles": k.particles,
        "cell_size": k.cell_size,
        "dt": k.dt,
        "model": model,
    })
}

/// The metadata of run `k` of `scene` as the first message carries it.
pub fn run_start(scene: &Scene, engine: EngineKind, k: u32) -> RunStart {
    let meta = crate::protocol::meta::SceneMeta {
        box_mfp: Some(scene.box_mfp),
        box_side: Some(scene.box_side),
        collision_window: Some(scene.collision_window),
        density: Some(scene.density),
        dsmc: Some(dsmc_json(&scene.dsmc)),
        engine: Some(engine.as_str().into()),
        full_snapshot_every: Some(scene.snapshot_every * f64::from(scene.full_every)),
        md: Some(md_json(&scene.md)),
        particles: Some(scene.particles as u64),
        record_probability: Some(scene.record_probability),
        restitution: Some(scene.restitution),
        run: Some(k),
        run_seed: Some(scene.run_seed(k)),
        runs: Some(scene.runs),
        scene: Some(scene.name.clone()),
        seed: Some(scene.seed),
        snapshot_every: Some(scene.snapshot_every),
        tau_max: Some(scene.tau_max),
        warmup_tau: Some(scene.warmup_tau),
    };
    RunStart {
        scene: scene.name.clone(),
        engine: engine.as_str().into(),
        run: k,
        seed: scene.run_seed(k),
        // DSMC publishes its simulated particles.
        particles: if engine == EngineKind::Dsmc {
            scene.dsmc.particles as u32
        } else {
            scene.particles as u32
        },
        box_side: scene.box_side,
        restitution: scene.restitution,
        snapshot_every: scene.snapshot_every,
        collision_window: scene.collision_window,
        record_probability: scene.record_probability,
        software: env!("CARGO_PKG_VERSION").into(),
        meta_json: meta.to_json(),
        // Scenes are 2D; a 3D run's start says 3 (wire format v2).
        dimension: scene.dimension.d() as u8,
    }
}

/// The publisher of one run on the bus.
pub type Stream = RunStream<BusSink>;

/// Opens the publisher of run `k` of `scene`.
pub fn stream(
    session: &zenoh::Session,
    scene: &Scene,
    engine: EngineKind,
    k: u32,
    watch: Option<super::Watch>,
    queue_bytes: usize,
) -> anyhow::Result<RunStream<BusSink>> {
    let run = RunKey {
        scene: Id::new("scene", &scene.name)?,
        engine: Id::new("engine", engine.as_str())?,
        run: k,
    };
    let start = run_start(scene, engine, k);
    let producer = producer_id();
    // The run start exactly as the stream sends it: a late joiner's copy audits the same.
    let start_bytes = crate::protocol::stream::start_message(&start, producer)?;
    let meta_key = run.meta();
    let name = format!("{} run {k}", scene.name);
    let meta = session
        .declare_queryable(&meta_key)
        .callback(move |q| {
            if let Err(e) = q.reply(q.key_expr().clone(), start_bytes.clone()).wait() {
                eprintln!("gran-node: {name}: answering a request for its run start: {e}");
            }
        })
        .wait()
        .map_err(|e| anyhow::anyhow!("declaring {meta_key}: {e}"))?;
    let token_key = keys::alive(
        &Id::new("role", engine.as_str())?,
        &Id::new("id", &format!("{}-{k}-{}", scene.name, std::process::id()))?,
    );
    let token = session
        .liveliness()
        .declare_token(&token_key)
        .wait()
        .map_err(|e| anyhow::anyhow!("declaring {token_key}: {e}"))?;
    let acked = Arc::new(Mutex::new(std::collections::BTreeSet::new()));
    let acks = match &watch {
        None => Vec::new(),
        Some(_) => ack_subscribers(session, &run, producer, &acked)?,
    };
    let queue = Arc::new(ByteQueue::new(queue_bytes));
    let failed = Arc::new(Mutex::new(None));
    let who = format!("{} run {k}", scene.name);
    let worker = Some(publisher(
        session.clone(),
        queue.clone(),
        failed.clone(),
        watch.clone().map(|w| (w, who)),
    ));
    let sink = BusSink {
        queue,
        worker,
        failed,
        run,
        _meta: meta,
        _token: token,
        watch,
        acked,
        _acks: acks,
        error: None,
    };
    Ok(RunStream::new(sink, &start, producer)
        .context("encoding the run start")?
        .with_full_every(scene.full_every))
}

/// A random producer id per engine run (never 0, which marks "unknown"): the same run
/// key published by two processes or hosts is two copies, told apart by it.
fn producer_id() -> u64 {
    loop {
        let p: u64 = rand::random();
        if p != 0 {
            return p;
        }
    }
}

/// Subscribes to the acknowledgements of `run`'s end by `producer` (the payload names
/// the producer whose run end was received), noting each role that sent one.
fn ack_subscribers(
    session: &zenoh::Session,
    run: &RunKey,
    producer: u64,
    acked: &Arc<Mutex<std::collections::BTreeSet<String>>>,
) -> anyhow::Result<Vec<zenoh::pubsub::Subscriber<()>>> {
    let mut subs = Vec::new();
    for key in run.acks() {
        let a = acked.clone();
        let sub = session
            .declare_subscriber(&key)
            .callback(move |s| {
                if s.payload().to_bytes().as_ref() != producer.to_le_bytes() {
                    return; // Another copy's end (or a stray): not this run's.
                }
                if let Some(role) = RunKey::ack_role(s.key_expr().as_str())
                    && let Ok(mut set) = a.lock()
                {
                    set.insert(role.to_string());
                }
            })
            .wait()
            .map_err(|e| anyhow::anyhow!("subscribing to {key}: {e}"))?;
        subs.push(sub);
    }
    Ok(subs)
}
