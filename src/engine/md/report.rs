//! What a finished MD run reports about itself.
//!
//! Owns: [`RunReport`], the run's [`Outcome`] and the inelastic-collapse diagnostic.

use std::fmt;

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    /// Reached `tau_max`.
    Completed,
    /// The observer asked to stop at a snapshot.
    Stopped,
    /// The collapse detector fired; the run was stopped there.
    Collapsed(Collapse),
    /// No event is left to happen (every disk at rest).
    Stalled,
}

/// Inelastic collapse: one disk collided too often in too short a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Collapse {
    /// The disk that tripped the detector.
    pub disk: u32,
    /// Its collisions inside the window.
    pub collisions: u32,
    /// The window, in mean free times.
    pub window_mft: f64,
    /// Tau at which it fired.
    pub tau: f64,
    /// Binary collisions of the run so far.
    pub total_collisions: u64,
}

impl fmt::Display for Collapse {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "inelastic collapse at tau = {:.4}: disk {} collided {} times within {:e} \
             mean free times (after {} collisions); run stopped. Switch on the TC model \
             ([md] tc = 1e-5, a fraction of the mean free time) or raise the restitution",
            self.tau, self.disk, self.collisions, self.window_mft, self.total_collisions
        )
    }
}

/// Event counts of a run: they explain most of its speed.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EventCounts {
    /// Binary collisions.
    pub collisions: u64,
    /// Cell crossings.
    pub crossings: u64,
    /// Collision events whose partner had changed course (re-predicted, not executed).
    pub invalidated: u64,
    /// Epoch rebuilds (velocity rescale and time re-base).
    pub rebuilds: u64,
}

/// Summary of one MD run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunReport {
    /// How it ended.
    pub outcome: Outcome,
    /// Events processed.
    pub events: EventCounts,
    /// Tau of the last collision.
    pub tau: f64,
    /// Real time at the end.
    pub time: f64,
    /// Real temperature at the end (T(0) = 1).
    pub temperature: f64,
    /// Collisions after tau = 0 (those subject to alpha).
    pub inelastic_collisions: u64,
    /// Of those, how many the TC model made elastic.
    pub tc_elastic: u64,
    /// Deepest overlap seen at any snapshot (sigma; 0 if none).
    pub max_overlap: f64,
    /// Overlapping pairs (beyond the tolerance) summed over snapshots.
    pub overlaps: u64,
    /// Memory of the engine's per-disk state, calendar and grid, per disk.
    pub bytes_per_disk: f64,
}

impl RunReport {
    /// Fraction of the inelastic-phase collisions that the TC model made elastic.
    pub fn tc_fraction(&self) -> f64 {
        if self.inelastic_collisions == 0 {
            0.0
        } else {
            self.tc_elastic as f64 / self.inelastic_collisions as f64
        }
    }
}
