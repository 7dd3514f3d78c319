//! Admission: from the bytes on a key to a checked message of one copy, or a rejection.

use super::{
    Admission, Bounds, Copy, HELD_BUDGET, Ledger, MAX_AUDITED, MAX_COPIES, MAX_RUN_KEYS, MAX_SEQ,
    Outcome, Tally,
};
use crate::protocol::keys::RunKey;
use crate::protocol::{self, Body, Header, Kind, RunStart};

/// Why a message is refused, before it touches any copy.
type Refusal = (u64, String, String);

impl<T: Tally> Ledger<T> {
    /// Takes one message received on `key`.
    pub fn admit(&mut self, key: &str, bytes: &[u8]) -> Admission {
        let Some((rk, key_kind)) = RunKey::parse_data(key) else {
            if key.starts_with("gran/data/") {
                let why = "not a key of the form gran/data/<scene>/<engine>/<run>/<kind>";
                return self.reject(key, (0, "bad key".into(), why.into()));
            }
            return Admission::quiet(Outcome::Ignored);
        };
        let (h, b) = match decode(bytes, &rk, key_kind) {
            Ok(m) => m,
            Err(r) => return self.reject(key, r),
        };
        if h.kind == Kind::Status {
            return Admission::quiet(Outcome::Status);
        }
        self.admit_decoded(key, rk, (h, b), bytes)
    }

    /// Takes a message already decoded from `raw` and matched to its key (a fetched
    /// run start).
    pub fn admit_decoded(
        &mut self,
        key: &str,
        rk: RunKey,
        (h, b): (Header, Body),
        raw: &[u8],
    ) -> Admission {
        let refuse = |why: String| (h.producer, h.kind.as_str().to_string(), why);
        let known = self.runs.get(&rk);
        let at = known.and_then(|cs| cs.iter().position(|c| c.producer == h.producer));
        if known.is_none() && self.runs.len() >= MAX_RUN_KEYS {
            let why = format!("more than {MAX_RUN_KEYS} run keys");
            return self.reject(key, refuse(why));
        }
        let evict = match (at, known) {
            (None, Some(cs)) if cs.len() >= MAX_COPIES => match room(cs) {
                Some(e) => Some(e),
                None => {
                    let why = format!(
                        "more than {MAX_COPIES} producers of this run, none of them evictable \
                         (each has a run start and is running or whole)"
                    );
                    return self.reject(key, refuse(why));
                }
            },
            _ => None,
        };
        // Checked before anything is kept: a rejected message makes no copy, and no
        // entry for a run key never seen.
        let fresh = Copy::new(h.producer);
        let check = match (at, known) {
            (Some(i), Some(cs)) => &cs[i],
            _ => &fresh,
        };
        if check.tally.audit().has(h.seq) {
            // Only a known copy has seen sequence numbers.
            if let (Some(i), Some(copies)) = (at, self.runs.get_mut(&rk)) {
                copies[i].tally.audit_mut().add(&h, &b, raw);
            }
            return Admission::quiet(Outcome::Duplicate);
        }
        if let Err(why) = fits(check, (&h, &b), self.held) {
            return self.reject(key, refuse(why));
        }
        if self.audited >= MAX_AUDITED {
            let why = format!("the listener audits {MAX_AUDITED} messages already");
            return self.reject(key, refuse(why));
        }
        let mut line = evict.map(|(i, why)| self.evict(&rk, i, why, h.producer));
        let copies = self.runs.entry(rk.clone()).or_default();
        let at = match at {
            Some(at) => at,
            None => {
                if let (None, Some(first)) = (&line, copies.first()) {
                    line = Some(another_copy(&rk, first.producer, h.producer));
                }
                copies.push(fresh);
                copies.len() - 1
            }
        };
        let held_before = self.held;
        let copy = &mut copies[at];
        copy.tally.audit_mut().add(&h, &b, raw);
        self.audited += 1;
        if let Body::RunStart(s) = &b {
            copy.bounds = Some(Bounds::of(s));
            copy.start = Some(s.clone());
        }
        copy.tally.take(&h, &b);
        if line.is_none() {
            line = copy.tally.remark();
        }
        let held = copy.tally.held();
        self.held = held_before - copy.held + held;
        copy.held = held;
        let counted_end = copy.start.is_some()
            && copy.tally.audit().end.is_some()
            && matches!(b, Body::RunEnd(_) | Body::RunStart(_))
            && self.ended.insert(rk.clone());
        Admission {
            outcome: Outcome::Fresh {
                run: rk,
                header: h,
                body: b,
                counted_end,
            },
            line,
        }
    }

    /// Drops copy `i` of `rk` (evictable for `why`) to make room for `producer`; the
    /// line that says so.
    fn evict(&mut self, rk: &RunKey, i: usize, why: &str, producer: u64) -> String {
        let Some(copies) = self.runs.get_mut(rk) else {
            return String::new();
        };
        let gone = copies.remove(i);
        self.held -= gone.held;
        self.audited -= gone.tally.audit().seen();
        let line = format!(
            "run {}/{}/{}: {MAX_COPIES} producers already; evicted the copy of producer \
             {:016x} ({why}) for producer {producer:016x}",
            rk.scene, rk.engine, rk.run, gone.producer
        );
        self.evicted.push(line.clone());
        line
    }

    fn reject(&mut self, key: &str, (producer, kind, why): Refusal) -> Admission {
        Admission {
            line: self.rejects.note(key, producer, &kind, &why),
            outcome: Outcome::Rejected,
        }
    }

    /// The engine of `rk` went away without a run end: its copies without an end are
    /// marked lost; true if this is the first time the run key counts as ended.
    pub fn mark_lost(&mut self, rk: &RunKey) -> bool {
        match self.runs.get_mut(rk) {
            Some(copies) => copies
                .iter_mut()
                .filter(|c| c.tally.audit().end.is_none())
                .for_each(|c| {
                    c.lost = true;
                    c.tally.set_lost();
                }),
            None => {
                self.lost_unseen.insert(rk.clone());
            }
        }
        self.ended.insert(rk.clone())
    }

    /// Counts and maybe names a message on `key` that no plane takes (a foreign key,
    /// or a result of a run never seen): the line to print, if it is to be named.
    pub fn refuse(&mut self, key: &str, what: &str, why: &str) -> Option<String> {
        self.rejects.note(key, 0, what, why)
    }

    /// Whether any copy of `rk` was admitted.
    pub fn knows(&self, rk: &RunKey) -> bool {
        self.runs.contains_key(rk)
    }

    /// Whether any run of `scene`/`engine` was admitted.
    pub fn knows_group(&self, scene: &str, engine: &str) -> bool {
        self.runs
            .keys()
            .any(|rk| rk.scene.as_str() == scene && rk.engine.as_str() == engine)
    }

    /// Whether any copy of `rk` has its run end.
    pub fn has_end(&self, rk: &RunKey) -> bool {
        self.runs
            .get(rk)
            .is_some_and(|c| c.iter().any(|c| c.tally.audit().end.is_some()))
    }

    /// Whether `rk` has a copy still waiting for its run start.
    pub fn lacks_start(&self, rk: &RunKey) -> bool {
        self.runs
            .get(rk)
            .is_some_and(|c| c.iter().any(|c| c.start.is_none()))
    }

    /// The copy whose numbers stand for `rk`: the first that ended whole, else the
    /// first whose run start was seen; none if no run start was ever seen.
    pub fn chosen(&self, rk: &RunKey) -> Option<&Copy<T>> {
        let copies = self.runs.get(rk)?;
        copies
            .iter()
            .find(|c| c.clean())
            .or_else(|| copies.iter().find(|c| c.start.is_some()))
    }

    /// Every run key with its chosen copy (run keys without a run start left out).
    pub fn chosen_all(&self) -> impl Iterator<Item = (&RunKey, &Copy<T>)> {
        self.runs
            .keys()
            .filter_map(|rk| self.chosen(rk).map(|c| (rk, c)))
    }

    /// Every copy of every run key, in run-key order then first-seen order.
    pub fn copies(&self) -> impl Iterator<Item = (&RunKey, &Copy<T>)> {
        self.runs
            .iter()
            .flat_map(|(rk, cs)| cs.iter().map(move |c| (rk, c)))
    }

    /// Run keys whose engine went away before anything of them arrived.
    pub fn lost_unseen(&self) -> impl Iterator<Item = &RunKey> {
        self.lost_unseen.iter()
    }
}

/// The copy to evict from a full run key: the oldest without a run start, else the
/// oldest that ended unclean; never one running or whole.
fn room<T: Tally>(copies: &[Copy<T>]) -> Option<(usize, &'static str)> {
    let first = |no_start: bool| {
        copies.iter().enumerate().find_map(|(i, c)| {
            c.evictable()
                .filter(|_| c.start.is_none() == no_start)
                .map(|why| (i, why))
        })
    };
    first(true).or_else(|| first(false))
}

fn another_copy(rk: &RunKey, first: u64, new: u64) -> String {
    format!(
        "run {}/{}/{}: a second producer {new:016x} publishes this run key (first: \
         {first:016x}); its copy is kept apart and recorded, and only one copy is analysed",
        rk.scene, rk.engine, rk.run
    )
}

/// Decodes `bytes` and matches the header to the key it came on.
fn decode(
    bytes: &[u8],
    rk: &RunKey,
    key_kind: Kind,
) -> Result<(Header, Body), (u64, String, String)> {
    let producer = protocol::decode_header(bytes).map_or(0, |h| h.producer);
    let kind = |k: Kind| k.as_str().to_string();
    let (h, b) = protocol::decode(bytes).map_err(|e| {
        let k = match protocol::decode_header(bytes) {
            Ok(h) => kind(h.kind),
            Err(e) => undecodable(&e).into(),
        };
        (producer, k, e.to_string())
    })?;
    let refuse = |why: String| (producer, kind(h.kind), why);
    if h.kind != key_kind {
        return Err(refuse(format!(
            "a {} message on a {} key",
            h.kind.as_str(),
            key_kind.as_str()
        )));
    }
    if h.run != rk.run {
        return Err(refuse(format!(
            "header says run {}, the key run {}",
            h.run, rk.run
        )));
    }
    if !h.tau.is_finite() || h.seq > MAX_SEQ {
        return Err(refuse(format!(
            "header tau {} or sequence number {} out of range",
            h.tau, h.seq
        )));
    }
    if let Body::RunStart(s) = &b {
        names_its_key(s, rk).map_err(refuse)?;
    }
    Ok((h, b))
}

/// A run start must name the run key it was published on.
fn names_its_key(s: &RunStart, rk: &RunKey) -> Result<(), String> {
    if s.scene != rk.scene.as_str() || s.engine != rk.engine.as_str() || s.run != rk.run {
        return Err(format!(
            "run start names {}/{}/{} on the key of {}/{}/{}",
            s.scene, s.engine, s.run, rk.scene, rk.engine, rk.run
        ));
    }
    Ok(())
}

/// Whether a decoded message fits its copy: its run start's bounds, and the budget of
/// held snapshot bytes for a snapshot that has to wait or be joined.
fn fits<T: Tally>(copy: &Copy<T>, (h, b): (&Header, &Body), held: usize) -> Result<(), String> {
    if let Some(bounds) = &copy.bounds {
        bounds.check(h, b)?;
    }
    if let Body::Snapshot(s) = b {
        let waits = copy.start.is_none() || s.parts > 1;
        if waits && held.saturating_add(s.data.len()) > HELD_BUDGET {
            return Err(format!(
                "snapshot {} would hold more than {} MiB of snapshot data waiting for parts \
                 or a run start",
                s.index,
                HELD_BUDGET >> 20
            ));
        }
    }
    Ok(())
}

/// The name under which a message whose header does not decode is counted.
fn undecodable(e: &protocol::ProtocolError) -> &'static str {
    use protocol::ProtocolError as E;
    match e {
        E::Short(_) => "short message",
        E::Magic(_) => "foreign message",
        E::Version { .. } => "other wire version",
        E::Kind(_) => "unknown kind",
        E::TooLarge(_) => "oversized message",
        _ => "undecodable header",
    }
}
