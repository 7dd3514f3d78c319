//! Which runs ended on the bus: a checked run end that the recorder and the analyzer
//! both acknowledged. What `gran-node submit` judges a run by, whatever a scheduler
//! says of the task that ran it.
//!
//! Owns: [`Ends`], three subscriptions (run ends, the recorder's and the analyzer's
//! acknowledgements) of the runs a submission expects, and per run key which producers'
//! run ends arrived and were acknowledged. Nothing else is kept: keys of other runs are
//! ignored, and at most [`crate::protocol::ledger::MAX_COPIES`] producers per run.

use crate::protocol::keys::{ANALYZER_ROLE, RunKey};
use crate::protocol::ledger::MAX_COPIES;
use crate::protocol::{self, Body, Kind};
use std::collections::{BTreeMap, BTreeSet};
use std::sync::{Arc, Mutex};
use zenoh::Wait;

/// What is known of one run key.
#[derive(Debug, Default)]
struct Seen {
    /// Outcome code of each producer's run end.
    outcomes: BTreeMap<u64, u8>,
    /// Producers whose run end each listener acknowledged.
    record: BTreeSet<u64>,
    analyze: BTreeSet<u64>,
}

type State = Arc<Mutex<BTreeMap<RunKey, Seen>>>;

/// The watch; dropping it ends the subscriptions.
pub struct Ends {
    state: State,
    _subs: Vec<zenoh::pubsub::Subscriber<()>>,
}

impl Ends {
    /// Watches the run ends of `runs` on `session`.
    pub fn watch(session: &zenoh::Session, runs: &[RunKey]) -> anyhow::Result<Self> {
        let state: State = Arc::new(Mutex::new(
            runs.iter()
                .map(|rk| (rk.clone(), Seen::default()))
                .collect(),
        ));
        let mut subs = Vec::new();
        for key in [
            "gran/data/*/*/*/run_end",
            "gran/ack/*/*/*/record/*",
            "gran/analysis/*/*/*/ack/*",
        ] {
            let st = state.clone();
            let sub = session
                .declare_subscriber(key)
                .callback(move |s| {
                    let bytes = s.payload().to_bytes();
                    take(&st, s.key_expr().as_str(), &bytes);
                })
                .wait()
                .map_err(|e| anyhow::anyhow!("subscribing to {key}: {e}"))?;
            subs.push(sub);
        }
        Ok(Self { state, _subs: subs })
    }

    /// The outcome code ([`protocol::RunEnd::outcome`]) of the first producer of `rk`
    /// whose run end both listeners acknowledged, if any.
    pub fn outcome(&self, rk: &RunKey) -> Option<u8> {
        let st = self.state.lock().ok()?;
        let seen = st.get(rk)?;
        seen.outcomes
            .iter()
            .find(|(p, _)| seen.record.contains(p) && seen.analyze.contains(p))
            .map(|(_, &o)| o)
    }
}

/// Takes one sample on `key`.
fn take(state: &State, key: &str, bytes: &[u8]) {
    let Ok(mut st) = state.lock() else { return };
    if let Some((rk, Kind::RunEnd)) = RunKey::parse_data(key) {
        let Some(seen) = st.get_mut(&rk) else { return };
        if let Ok((h, Body::RunEnd(e))) = protocol::decode(bytes)
            && h.kind == Kind::RunEnd
            && h.run == rk.run
            && (seen.outcomes.len() < MAX_COPIES || seen.outcomes.contains_key(&h.producer))
        {
            seen.outcomes.insert(h.producer, e.outcome);
        }
        return;
    }
    let Some((rk, role)) = ack_of(key) else {
        return;
    };
    let (Some(seen), Ok(p)) = (st.get_mut(&rk), <[u8; 8]>::try_from(bytes)) else {
        return;
    };
    let acked = match role.as_str() {
        ANALYZER_ROLE => &mut seen.analyze,
        "record" => &mut seen.record,
        _ => return,
    };
    if acked.len() < MAX_COPIES {
        acked.insert(u64::from_le_bytes(p));
    }
}

/// The run and role of an acknowledgement key.
fn ack_of(key: &str) -> Option<(RunKey, String)> {
    let role = RunKey::ack_role(key)?.to_string();
    match crate::protocol::keys::Plane::of(key)? {
        crate::protocol::keys::Plane::Ack(rk) => Some((rk, role)),
        _ => None,
    }
}
