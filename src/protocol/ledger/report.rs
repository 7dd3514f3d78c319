//! The ledger's verdicts: one line per copy of every run, for stderr, and as JSON for
//! the report.

use super::{Ledger, Tally};
use crate::protocol::keys::RunKey;

/// The verdict on one copy of a run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CopyVerdict {
    /// `scene/engine/run`.
    pub run: String,
    /// Producer id (hex).
    pub producer: String,
    /// Whether this copy stands for the run (its numbers are the analysis').
    pub used: bool,
    /// Whether it ended and arrived whole.
    pub complete: bool,
    /// The audit's line ("complete", or why not; duplicates dropped).
    pub verdict: String,
}

fn name(rk: &RunKey) -> String {
    format!("{}/{}/{}", rk.scene, rk.engine, rk.run)
}

impl<T: Tally> Ledger<T> {
    /// The verdict on every copy, in run-key order, the used copy first.
    pub fn verdicts(&self) -> Vec<CopyVerdict> {
        let mut out = Vec::new();
        for (rk, copies) in &self.runs {
            let used = self.chosen(rk).map(|c| c.producer);
            let mut v: Vec<CopyVerdict> = copies
                .iter()
                .map(|c| {
                    let mut verdict = c.tally.audit().line();
                    if c.start.is_none() {
                        verdict = format!("no run start seen or fetched; {verdict}");
                    }
                    CopyVerdict {
                        run: name(rk),
                        producer: format!("{:016x}", c.producer),
                        used: Some(c.producer) == used,
                        complete: c.clean(),
                        verdict,
                    }
                })
                .collect();
            v.sort_by_key(|c| !c.used);
            out.extend(v);
        }
        for rk in self.lost_unseen() {
            out.push(CopyVerdict {
                run: name(rk),
                producer: String::new(),
                used: false,
                complete: false,
                verdict: "its engine went away before any message of it arrived".into(),
            });
        }
        out
    }

    /// One line per copy that is not simply the whole, used copy of its run: what a
    /// listener prints at its end (the clean, used copies are summed up in one line);
    /// `incomplete` is appended to the line of a used copy that is not whole.
    pub fn lines(&self, incomplete: &str) -> Vec<String> {
        let v = self.verdicts();
        let mut lines: Vec<String> = v
            .iter()
            .filter(|c| !(c.used && c.complete && c.verdict == "complete"))
            .map(|c| match (c.used, c.producer.is_empty()) {
                (_, true) => format!("run {}: {}", c.run, c.verdict),
                (true, _) if !c.complete => format!("run {}: {}{incomplete}", c.run, c.verdict),
                (true, _) => format!("run {}: {}", c.run, c.verdict),
                (false, _) => format!(
                    "run {}: another copy (producer {}): {}; recorded, not analysed",
                    c.run, c.producer, c.verdict
                ),
            })
            .collect();
        let whole = v.iter().filter(|c| c.used && c.complete).count();
        lines.insert(0, format!("{whole} runs complete"));
        if let Some(r) = self.rejects.summary() {
            lines.push(r);
        }
        if !self.evicted.is_empty() {
            lines.push(format!(
                "{} copies evicted to make room for new ones (each named when it happened)",
                self.evicted.len()
            ));
        }
        lines
    }

    /// Whether every run key seen has a whole copy, nothing was lost, and nothing was
    /// rejected.
    pub fn all_clean(&self) -> bool {
        self.lost_unseen.is_empty()
            && self.rejects.total() == 0
            && self
                .runs
                .keys()
                .all(|rk| self.chosen(rk).is_some_and(|c| c.clean()))
    }

    /// The verdicts and rejection counts as JSON (`verdicts.json` of an analysis).
    pub fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "copies": self.verdicts(),
            "rejected": self.rejects.by_kind,
            "rejected_total": self.rejects.total(),
        })
    }
}
