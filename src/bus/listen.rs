//! The listening driver of the recorder and the live analyzer: one loop for both.
//!
//! Owns: the lossless subscription and the node's liveliness token ([`Listener`]), the
//! loop that hands every sample to the [`Ledger`] and what it admits to a [`Handler`],
//! the acknowledgements of run ends, fetching a missed run start from the engine's
//! queryable, noticing engines that went away ([`super::engines::EngineWatch`]) and
//! when to stop (`--runs`: run keys counted as ended by the ledger; `--idle`). Every
//! rejection or new copy the ledger names is one line on stderr; nothing stops the loop
//! but a signal, the stop rules, or an error of the handler (a full disk).

use super::engines::{EngineWatch, GRACE};
use crate::protocol::keys::{self, Id, RunKey};
use crate::protocol::ledger::{Ledger, Outcome, Tally};
use crate::protocol::{Body, Header, Kind};
use std::collections::{BTreeMap, BTreeSet};
use std::time::{Duration, Instant};
use zenoh::Wait;

/// A node's lossless subscription: a FIFO of at most 32 messages (each at most 8 MiB), so
/// a slow node back-pressures the publishers instead of growing; plus the node's
/// liveliness token `gran/alive/<role>/<role>-<pid>` (kept alive with the returned value).
/// It hears other sessions only: never its own acknowledgements.
pub struct Listener {
    /// The subscription.
    pub sub: zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
    _token: zenoh::liveliness::LivelinessToken,
}

/// Subscribes `role` to `key` and announces it.
pub fn listen(session: &zenoh::Session, key: &str, role: &str) -> anyhow::Result<Listener> {
    let sub = session
        .declare_subscriber(key)
        .allowed_origin(zenoh::sample::Locality::Remote)
        .with(zenoh::handlers::FifoChannel::new(32))
        .wait()
        .map_err(|e| anyhow::anyhow!("subscribing to {key}: {e}"))?;
    let me = Id::new("id", &format!("{role}-{}", std::process::id()))?;
    let token_key = keys::alive(&Id::new("role", role)?, &me);
    let token = session
        .liveliness()
        .declare_token(&token_key)
        .wait()
        .map_err(|e| anyhow::anyhow!("declaring {token_key} (engines wait for it): {e}"))?;
    Ok(Listener { sub, _token: token })
}

/// When a listening node stops: after `runs` run keys ended, or `idle` seconds without
/// a message once one has arrived (either may be unset).
pub fn listening_done(
    runs: Option<u32>,
    idle: Option<f64>,
    ended: u32,
    last: Option<Instant>,
) -> bool {
    runs.is_some_and(|n| ended >= n)
        || matches!((idle, last), (Some(i), Some(t)) if t.elapsed().as_secs_f64() >= i)
}

/// Acknowledges the end of run `rk` of `producer`, as node `role`. The payload is the
/// producer id (8 bytes LE): an engine takes only acknowledgements of its own copy.
pub fn acknowledge(session: &zenoh::Session, rk: &RunKey, role: &str, producer: u64) {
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
        .put(rk.ack(&r, &id), producer.to_le_bytes().to_vec())
        .allowed_destination(zenoh::sample::Locality::Remote)
        .congestion_control(zenoh::qos::CongestionControl::Block);
    if let Err(e) = put.wait() {
        eprintln!(
            "gran-node {role}: acknowledging the end of {}: {e}",
            rk.data(Kind::RunEnd)
        );
    }
}

/// How the ledger judged a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Judged {
    /// A data message it took (fresh, a duplicate, or a status).
    Admitted,
    /// A data message it rejected (counted and named by the ledger).
    Rejected,
    /// Not on the data plane: no business of the ledger.
    Other,
}

impl Judged {
    fn of(o: &Outcome) -> Self {
        match o {
            Outcome::Ignored => Self::Other,
            Outcome::Rejected => Self::Rejected,
            _ => Self::Admitted,
        }
    }
}

/// What a listening node does with what the driver hands it.
pub trait Handler {
    /// Per-copy state of this node.
    type Tally: Tally;
    /// Every sample, once judged, with the ledger as it is after it (a recorder writes
    /// it, on its key's channel or the rejected one: nothing is lost, and no key sizes
    /// the file).
    fn raw(
        &mut self,
        _key: &str,
        _bytes: &[u8],
        _judged: Judged,
        _ledger: &mut Ledger<Self::Tally>,
    ) -> anyhow::Result<()> {
        Ok(())
    }
    /// An admitted message.
    fn fresh(&mut self, run: &RunKey, h: &Header, b: &Body) -> anyhow::Result<()>;
    /// Before a run end is acknowledged: make everything received so far durable (an
    /// engine takes the acknowledgement as "stored", and may exit).
    fn durable(&mut self) -> anyhow::Result<()> {
        Ok(())
    }
    /// A run key counted as ended (its run end, or its engine gone).
    fn ended(&mut self, _ledger: &Ledger<Self::Tally>) -> anyhow::Result<()> {
        Ok(())
    }
    /// A run key whose engine went away before its run end.
    fn lost(&mut self, ledger: &Ledger<Self::Tally>, run: &RunKey) -> anyhow::Result<()>;
    /// Once per turn of the loop (at least every 100 ms).
    fn tick(&mut self, _ledger: &Ledger<Self::Tally>) -> anyhow::Result<()> {
        Ok(())
    }
}

/// Whether the data of run `rk` falls under the key expression `key`.
fn subscribed(key: &str, rk: &RunKey) -> bool {
    super::intersects(key, &rk.all_data())
}

/// The driver's settings.
pub struct Options<'a> {
    /// Key expression to subscribe to.
    pub key: &'a str,
    /// The node's role (`record`, `analyze`): its token and acknowledgements.
    pub role: &'a str,
    /// Stop after this many run keys ended.
    pub runs: Option<u32>,
    /// Stop after this many seconds without a message.
    pub idle: Option<f64>,
    /// Ask an engine's queryable for a run start that was missed.
    pub fetch_starts: bool,
}

/// Listens until the stop rules say so; returns the ledger of all it saw.
pub fn drive<H: Handler>(
    session: &zenoh::Session,
    o: &Options<'_>,
    h: &mut H,
    stop: &dyn Fn() -> bool,
) -> anyhow::Result<Ledger<H::Tally>> {
    let listener = listen(session, o.key, o.role)?;
    let mut engines = EngineWatch::new(session)?;
    let mut ledger = Ledger::default();
    let (mut ended, mut last) = (0u32, None::<Instant>);
    let mut received: BTreeMap<RunKey, Instant> = BTreeMap::new();
    let mut asked = BTreeSet::new();
    while !stop() {
        if let Some(s) = listener
            .sub
            .recv_timeout(Duration::from_millis(100))
            .ok()
            .flatten()
        {
            let key = s.key_expr().as_str().to_string();
            let bytes = s.payload().to_bytes();
            last = Some(Instant::now());
            let adm = ledger.admit(&key, &bytes);
            if let Some(line) = adm.line {
                eprintln!("gran-node {}: {line}", o.role);
            }
            h.raw(&key, &bytes, Judged::of(&adm.outcome), &mut ledger)?;
            let Outcome::Fresh {
                run,
                header,
                body,
                counted_end,
            } = adm.outcome
            else {
                continue;
            };
            received.insert(run.clone(), Instant::now());
            let mut counted = counted_end;
            if o.fetch_starts && ledger.lacks_start(&run) && asked.insert(run.clone()) {
                counted |= fetch_start(session, &mut ledger, &run, o.role);
            }
            h.fresh(&run, &header, &body)?;
            if header.kind == Kind::RunEnd {
                h.durable()?;
                acknowledge(session, &run, o.role, header.producer);
            }
            if counted {
                ended += 1;
                h.ended(&ledger)?;
            }
        }
        let quiet = |rk: &RunKey| received.get(rk).is_none_or(|t| t.elapsed() >= GRACE);
        // Only runs this node listens to: `record --key` of one scene must not declare
        // the engines of the others lost.
        let mine = |rk: &RunKey| subscribed(o.key, rk);
        for rk in engines.lost(|rk| ledger.has_end(rk) || !mine(rk), quiet) {
            if ledger.mark_lost(&rk) {
                ended += 1;
            }
            h.lost(&ledger, &rk)?;
        }
        h.tick(&ledger)?;
        if listening_done(o.runs, o.idle, ended, last) {
            break;
        }
    }
    Ok(ledger)
}

/// A run seen without its run start (this node joined late or restarted): asks the
/// engine's queryable `gran/meta/...` for it, once per run key. What was missed before
/// stays missing, and the verdict says so. True if the fetched start made a run end
/// that had already arrived count.
fn fetch_start<T: Tally>(
    session: &zenoh::Session,
    ledger: &mut Ledger<T>,
    rk: &RunKey,
    role: &str,
) -> bool {
    let meta = rk.meta();
    let replies = match session.get(&meta).timeout(Duration::from_secs(2)).wait() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("gran-node {role}: asking {meta} for a missed run start: {e}");
            return false;
        }
    };
    let (mut got, mut counted) = (false, false);
    while let Ok(reply) = replies.recv() {
        let Ok(sample) = reply.result() else { continue };
        let bytes = sample.payload().to_bytes();
        let adm = ledger.admit(&rk.data(Kind::RunStart), &bytes);
        if let Some(line) = adm.line {
            eprintln!("gran-node {role}: {line} (from {meta})");
        }
        if let Outcome::Fresh { counted_end, .. } = adm.outcome {
            got = true;
            counted |= counted_end;
        }
    }
    let name = format!("{}/{}/{}", rk.scene, rk.engine, rk.run);
    if got {
        eprintln!("gran-node {role}: run {name}: joined after its start; metadata from {meta}");
    } else {
        eprintln!("gran-node {role}: run {name}: no run start, and {meta} did not answer");
    }
    counted
}
