//! Per-disk state, structure of arrays indexed by the dense disk id.
//!
//! Owns: the kinematics (false positions: each disk's position is stored at its own
//! local time and advanced only when touched), collision counters (which invalidate
//! predictions lazily), the pending collision candidate and cell exit of each disk, and
//! the bookkeeping of the TC model and the collapse detector.
//!
//! `Kin` groups position, velocity and local time because a neighbour scan reads all
//! three of the same disk together (one cache line instead of three).

use super::cells::{Dir, NONE};
use glam::DVec2;

/// Position, velocity and local time of one disk (epoch time, scaled units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kin {
    /// Position at local time `t`.
    pub r: DVec2,
    /// Velocity (scaled units).
    pub v: DVec2,
    /// Local time of `r`.
    pub t: f64,
}

impl Kin {
    /// Position at time `now` (not wrapped into the box).
    #[inline]
    pub fn at(&self, now: f64) -> DVec2 {
        self.r + self.v * (now - self.t)
    }
}

/// All per-disk arrays.
#[derive(Debug, Clone)]
pub struct Disks {
    /// Kinematics.
    pub kin: Vec<Kin>,
    /// Number of velocity changes (collisions) of each disk.
    pub count: Vec<u32>,
    /// Time of the earliest predicted collision (infinite if none).
    pub cand_time: Vec<f64>,
    /// Partner of that collision, or [`NONE`].
    pub cand_partner: Vec<u32>,
    /// The partner's `count` when the prediction was made.
    pub cand_count: Vec<u32>,
    /// Time of the next cell exit.
    pub cross_time: Vec<f64>,
    /// Side of the next cell exit.
    pub cross_dir: Vec<Dir>,
    /// Time of the last collision (TC model); `-inf` before the first.
    pub last_coll: Vec<f64>,
    /// Start of the current collapse-detector window.
    pub burst_start: Vec<f64>,
    /// Collisions in the current collapse-detector window.
    pub burst_count: Vec<u32>,
}

impl Disks {
    /// Disks at rest at time 0 with the given positions and velocities.
    pub fn new(pos: &[DVec2], vel: &[DVec2]) -> Self {
        let n = pos.len();
        Self {
            kin: pos
                .iter()
                .zip(vel)
                .map(|(&r, &v)| Kin { r, v, t: 0.0 })
                .collect(),
            count: vec![0; n],
            cand_time: vec![f64::INFINITY; n],
            cand_partner: vec![NONE; n],
            cand_count: vec![0; n],
            cross_time: vec![f64::INFINITY; n],
            cross_dir: vec![Dir::East; n],
            last_coll: vec![f64::NEG_INFINITY; n],
            burst_start: vec![f64::NEG_INFINITY; n],
            burst_count: vec![0; n],
        }
    }

    /// Number of disks.
    pub fn len(&self) -> usize {
        self.kin.len()
    }

    /// Moves disk `i` along its path to time `now`.
    #[inline]
    pub fn advance(&mut self, i: usize, now: f64) {
        let k = &mut self.kin[i];
        k.r += k.v * (now - k.t);
        k.t = now;
    }

    /// The time of disk `i`'s next event and whether it is a collision.
    #[inline]
    pub fn next_event(&self, i: usize) -> (f64, bool) {
        let (tc, tx) = (self.cand_time[i], self.cross_time[i]);
        if tc <= tx { (tc, true) } else { (tx, false) }
    }

    /// Whether disk `i`'s stored candidate is still valid (its partner has not changed
    /// velocity since the prediction). A disk with no candidate is valid.
    #[inline]
    pub fn candidate_valid(&self, i: usize) -> bool {
        let p = self.cand_partner[i];
        p == NONE || self.count[p as usize] == self.cand_count[i]
    }

    /// Total scaled kinetic energy.
    pub fn kinetic_energy(&self) -> f64 {
        0.5 * self.kin.iter().map(|k| k.v.length_squared()).sum::<f64>()
    }

    /// Total momentum (scaled units).
    pub fn momentum(&self) -> DVec2 {
        self.kin.iter().map(|k| k.v).sum()
    }

    /// Bytes held per disk by these arrays.
    pub const BYTES_PER_DISK: usize = 40 + 4 + 8 + 4 + 4 + 8 + 1 + 8 + 8 + 4;
}
