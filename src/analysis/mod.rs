//! Analysis: the paper's observables from wire messages (live or recorded alike).
//!
//! Owns: the estimators ([`fields`] per snapshot, [`collisions`] per Delta tau
//! interval), per-run accumulation ([`run`]), grouping by scene and engine
//! ([`Analyzer`]), run-averaged tables ([`table`]), the derived numbers ([`derived`],
//! [`summary`]) and the field maps of each snapshot ([`maps`]; of a 3D one, [`maps3`]). Must not touch: transport or files; it sees decoded messages only, so
//! that the live path and the recording path run the same code. Which messages count,
//! and which copy of a run stands for it, is the [`crate::protocol::ledger`]'s.

pub mod collisions;
pub mod derived;
pub mod fields;
pub mod maps;
pub mod maps3;
pub mod run;
pub mod stats;
pub mod summary;
pub mod table;

use crate::protocol::keys::RunKey;
use crate::protocol::ledger::{Admission, Ledger};
use std::collections::BTreeMap;

/// Every run seen, grouped by scene and engine.
#[derive(Debug, Default)]
pub struct Analyzer {
    /// Every copy of every run, and what was rejected.
    pub ledger: Ledger<run::RunAnalysis>,
}

impl Analyzer {
    /// Takes one message received on `key` (analysis keys are never ingested as data).
    pub fn add(&mut self, key: &str, bytes: &[u8]) -> Admission {
        self.ledger.admit(key, bytes)
    }

    /// Each run key with the copy that stands for it (run keys whose run start was never
    /// seen are left out: they enter no summary).
    pub fn runs(&self) -> impl Iterator<Item = (&RunKey, &run::RunAnalysis)> {
        self.ledger.chosen_all().map(|(rk, c)| (rk, &c.tally))
    }

    /// The (scene, engine) groups and their runs.
    pub fn groups(&self) -> BTreeMap<(String, String), Vec<&run::RunAnalysis>> {
        groups(&self.ledger)
    }
}

/// The (scene, engine) groups of a ledger and the copies that stand for their runs
/// (2D and 3D alike).
pub fn groups(
    ledger: &Ledger<run::RunAnalysis>,
) -> BTreeMap<(String, String), Vec<&run::RunAnalysis>> {
    let mut g: BTreeMap<(String, String), Vec<&run::RunAnalysis>> = BTreeMap::new();
    for (rk, c) in ledger.chosen_all() {
        g.entry((rk.scene.to_string(), rk.engine.to_string()))
            .or_default()
            .push(&c.tally);
    }
    g
}
