//! Which engine runs are alive: what lets a listening node (recorder, live analyzer)
//! tell a run whose engine died from a run that is merely slow.
//!
//! Owns: the liveliness subscription on `gran/alive/md/*` and `gran/alive/dsmc/*`. Each
//! engine run holds the token `gran/alive/<engine>/<scene>-<run>-<pid>` from its first
//! message to its last; when the token goes away (the process ended or was killed, or
//! its link to the router broke), the run is reported as lost once a grace period has
//! passed without its run end arriving (tokens and data travel separately, so a normal
//! run end may arrive shortly after the token's end).

use crate::protocol::keys::RunKey;
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::Wait;

/// How long after its token ended a run without a run end counts as lost.
pub const GRACE: Duration = Duration::from_secs(3);

/// How long after this node itself reconnected (a router restart drops every token) an
/// engine has to reappear before its run counts as lost: clients retry every 1-4 s.
pub const REJOIN: Duration = Duration::from_secs(10);

/// (scene, engine, run) of an engine token's key, `gran/alive/<engine>/<scene>-<run>-<pid>`.
pub fn parse_token(key: &str) -> Option<(String, String, u32)> {
    let rest = key.strip_prefix("gran/alive/")?;
    let (engine, id) = rest.split_once('/')?;
    let mut it = id.rsplitn(3, '-');
    let (_pid, run, scene) = (it.next()?, it.next()?, it.next()?);
    Some((scene.to_string(), engine.to_string(), run.parse().ok()?))
}

/// (scene, engine, run) of a run whose token ended, and when.
type Ended = Arc<Mutex<BTreeMap<(String, String, u32), Instant>>>;

/// Watches the engines' tokens.
pub struct EngineWatch {
    ended: Ended,
    session: zenoh::Session,
    /// When this node was last seen without a router or peer.
    last_away: Option<Instant>,
    _subs: Vec<zenoh::pubsub::Subscriber<()>>,
}

impl EngineWatch {
    /// Subscribes to the tokens of both engines (with history: runs already going).
    pub fn new(session: &zenoh::Session) -> anyhow::Result<Self> {
        let ended: Ended = Arc::default();
        let mut subs = Vec::new();
        for engine in crate::config::EngineKind::ALL.map(|e| e.as_str()) {
            let key =
                crate::protocol::keys::alive_of(&crate::protocol::keys::Id::new("engine", engine)?);
            let e = ended.clone();
            let sub = session
                .liveliness()
                .declare_subscriber(&key)
                .history(true)
                .callback(move |s| {
                    let Some(run) = parse_token(s.key_expr().as_str()) else {
                        return;
                    };
                    if let Ok(mut m) = e.lock() {
                        if s.kind() == zenoh::sample::SampleKind::Delete {
                            m.insert(run, Instant::now());
                        } else {
                            m.remove(&run);
                        }
                    }
                })
                .wait()
                .map_err(|e| anyhow::anyhow!("watching {key}: {e}"))?;
            subs.push(sub);
        }
        Ok(Self {
            ended,
            session: session.clone(),
            last_away: None,
            _subs: subs,
        })
    }

    /// Whether this node reaches a router or a peer now.
    fn connected(&self) -> bool {
        let info = self.session.info();
        info.routers_zid().wait().next().is_some() || info.peers_zid().wait().next().is_some()
    }

    /// Runs whose token ended at least [`GRACE`] ago, that are not `finished` and whose
    /// last message arrived at least [`GRACE`] ago (`quiet`: a listener still working
    /// through a backlog of the run is not told it is lost); each is returned once.
    /// Nothing is lost while this node is cut off, nor until [`REJOIN`] after it is back:
    /// its own broken link ended every token, not the engines.
    pub fn lost(
        &mut self,
        finished: impl Fn(&RunKey) -> bool,
        quiet: impl Fn(&RunKey) -> bool,
    ) -> Vec<RunKey> {
        if !self.connected() {
            self.last_away = Some(Instant::now());
        }
        if self.last_away.is_some_and(|t| t.elapsed() < REJOIN) {
            return vec![];
        }
        let Ok(mut m) = self.ended.lock() else {
            return vec![];
        };
        let due: Vec<_> = m
            .iter()
            .filter(|(_, t)| t.elapsed() >= GRACE)
            .map(|(k, _)| k.clone())
            .collect();
        let mut lost = Vec::new();
        for k in due {
            let Some(rk) = run_key(&k) else {
                m.remove(&k);
                continue;
            };
            if finished(&rk) {
                m.remove(&k);
            } else if quiet(&rk) {
                m.remove(&k);
                lost.push(rk);
            }
        }
        lost
    }
}

fn run_key((scene, engine, run): &(String, String, u32)) -> Option<RunKey> {
    use crate::protocol::keys::Id;
    Some(RunKey {
        scene: Id::new("scene", scene).ok()?,
        engine: Id::new("engine", engine).ok()?,
        run: *run,
    })
}

#[cfg(test)]
mod tests {
    use super::parse_token;

    #[test]
    fn tokens_name_scene_engine_and_run() {
        assert_eq!(
            parse_token("gran/alive/md/paper-md-n0.05-3-4242"),
            Some(("paper-md-n0.05".into(), "md".into(), 3))
        );
        assert_eq!(parse_token("gran/alive/md/x"), None);
        assert_eq!(parse_token("gran/alive/record/record-12"), None);
    }
}
