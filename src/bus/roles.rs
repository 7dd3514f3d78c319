//! The roles an engine run waits for (`--wait-for record,analyze`): whether they are up,
//! and how long a run may wait for one that went away to come back.
//!
//! Owns: the liveliness subscription on `gran/alive/<role>/*` of each waited-for role.
//! A role can vanish for two reasons that look the same from here: the node ended, or
//! the link to the router broke (a router restart drops every token, which come back as
//! the clients reconnect). So a run pauses publishing while a role is away, for at most
//! the rejoin time (`--rejoin`), and stops with an error only if it stays away.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::Wait;

/// Liveliness of the roles a run waits for: how many tokens of each are up now.
#[derive(Clone)]
pub struct Watch {
    up: Arc<Mutex<BTreeMap<String, i64>>>,
    rejoin: Duration,
    _subs: Arc<Vec<zenoh::pubsub::Subscriber<()>>>,
}

impl Watch {
    /// The watched roles.
    pub fn roles(&self) -> Vec<String> {
        self.up
            .lock()
            .map(|m| m.keys().cloned().collect())
            .unwrap_or_default()
    }

    /// Whether `role` has a token up now.
    pub fn is_up(&self, role: &str) -> bool {
        self.up
            .lock()
            .is_ok_and(|m| m.get(role).is_some_and(|n| *n > 0))
    }

    /// The first watched role with no token left, if any.
    pub fn gone(&self) -> Option<String> {
        let up = self.up.lock().ok()?;
        up.iter().find(|(_, n)| **n <= 0).map(|(r, _)| r.clone())
    }

    /// Returns at once if every role is up; otherwise says so on stderr (as `who`) and
    /// waits up to the rejoin time for them. `Err(role)` names a role that stayed away.
    pub fn wait_back(&self, who: &str) -> Result<(), String> {
        let Some(role) = self.gone() else {
            return Ok(());
        };
        eprintln!(
            "gran-node: {who}: the {role} node is unreachable (it ended, or the link to the \
             router broke); publishing paused for up to {:.0} s",
            self.rejoin.as_secs_f64()
        );
        let since = Instant::now();
        if super::transport::wait_until(self.rejoin, || self.gone().is_none()) {
            eprintln!(
                "gran-node: {who}: every --wait-for node is back after {:.1} s; publishing resumed",
                since.elapsed().as_secs_f64()
            );
            Ok(())
        } else {
            Err(self.gone().unwrap_or(role))
        }
    }

    /// How long a run waits for a role that went away.
    pub fn rejoin(&self) -> Duration {
        self.rejoin
    }
}

/// Waits (at most 30 s) until a liveliness token of every role in `roles` is up, and
/// keeps watching them; `None` when no role is asked for. A role that goes away later
/// may come back within `rejoin`.
pub fn wait_for_roles(
    session: &zenoh::Session,
    roles: &[String],
    rejoin: Duration,
) -> anyhow::Result<Option<Watch>> {
    if roles.is_empty() {
        return Ok(None);
    }
    let up = Arc::new(Mutex::new(BTreeMap::new()));
    let mut subs = Vec::new();
    for role in roles {
        let id = crate::protocol::keys::Id::new("role", role)?;
        let key = crate::protocol::keys::alive_of(&id);
        up.lock()
            .map_err(|_| anyhow::anyhow!("poisoned"))?
            .insert(role.clone(), 0i64);
        let (u, r) = (up.clone(), role.clone());
        let sub = session
            .liveliness()
            .declare_subscriber(&key)
            .history(true)
            .callback(move |s| {
                if let Ok(mut m) = u.lock() {
                    let d = if s.kind() == zenoh::sample::SampleKind::Put {
                        1
                    } else {
                        -1
                    };
                    *m.entry(r.clone()).or_insert(0) += d;
                }
            })
            .wait()
            .map_err(|e| anyhow::anyhow!("watching {key}: {e}"))?;
        subs.push(sub);
    }
    let watch = Watch {
        up,
        rejoin,
        _subs: Arc::new(subs),
    };
    if !super::transport::wait_until(Duration::from_secs(30), || watch.gone().is_none()) {
        let role = watch.gone().unwrap_or_default();
        anyhow::bail!("--wait-for {role}: no {role} node came up within 30 s");
    }
    Ok(Some(watch))
}
