//! Analysis: the paper's observables from wire messages (live or recorded alike).
//!
//! Owns: the estimators ([`fields`] per snapshot, [`collisions`] per Delta tau
//! interval), per-run accumulation ([`run`]), grouping by scene and engine
//! ([`Analyzer`]), run-averaged tables ([`table`]) and the derived numbers ([`derived`],
//! [`summary`]). Must not touch: transport or files; it sees decoded messages only, so
//! that the live path and the recording path run the same code.

pub mod collisions;
pub mod derived;
pub mod fields;
pub mod run;
pub mod summary;
pub mod table;

use crate::protocol::keys::RunKey;
use crate::protocol::{self, Kind};
use std::collections::BTreeMap;

/// Every run seen, grouped by scene and engine.
#[derive(Debug, Default)]
pub struct Analyzer {
    /// Per run.
    pub runs: BTreeMap<RunKey, run::RunAnalysis>,
    /// Messages on data keys that did not decode.
    pub rejected: u64,
}

impl Analyzer {
    /// Takes one message received on `key` (analysis keys are never ingested as data).
    pub fn add(&mut self, key: &str, bytes: &[u8]) {
        if RunKey::parse_data(key).is_none() {
            return;
        }
        match protocol::decode(bytes) {
            Ok((h, b)) => self.add_decoded(key, &h, &b, bytes),
            Err(_) => self.rejected += 1,
        }
    }

    /// Takes one message already decoded (`bytes` is its encoded form, for the audit).
    pub fn add_decoded(
        &mut self,
        key: &str,
        h: &protocol::Header,
        b: &protocol::Body,
        bytes: &[u8],
    ) {
        let Some((rk, _)) = RunKey::parse_data(key) else {
            return;
        };
        if h.kind != Kind::Status {
            self.runs.entry(rk).or_default().add(h, b, bytes);
        }
    }

    /// The (scene, engine) groups and their runs.
    pub fn groups(&self) -> BTreeMap<(String, String), Vec<&run::RunAnalysis>> {
        let mut g: BTreeMap<(String, String), Vec<&run::RunAnalysis>> = BTreeMap::new();
        for (rk, r) in &self.runs {
            g.entry((rk.scene.to_string(), rk.engine.to_string()))
                .or_default()
                .push(r);
        }
        g
    }
}
