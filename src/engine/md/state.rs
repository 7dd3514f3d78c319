//! Per-disk state, indexed by the disk's slot (its place in memory).
//!
//! Owns: the kinematics (false positions: each disk's position is stored at its own
//! local time and advanced only when touched), collision counters (which invalidate
//! predictions lazily), the pending collision candidate and cell exit of each disk, the
//! bookkeeping of the TC model and the collapse detector, and the stable id of the disk
//! in each slot.
//!
//! Slots are renumbered in cell order from time to time ([`Disks::permute`]) so that
//! disks near in space are near in memory; records and snapshots use the stable id.
//! Everything one event reads or writes of its own disk is one 64-byte [`Hot`] record
//! (one cache line); the fields only collisions touch live apart.

use super::cells::NONE;
use crate::engine::Vector;
#[cfg(test)]
use glam::DVec2;

/// Position, velocity and local time of one disk (epoch time, scaled units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kin<V: Vector> {
    /// Position at local time `t`.
    pub r: V,
    /// Velocity (scaled units).
    pub v: V,
    /// Local time of `r`.
    pub t: f64,
}

impl<V: Vector> Kin<V> {
    /// Position at time `now` (not wrapped into the box).
    #[inline]
    pub fn at(&self, now: f64) -> V {
        self.r + self.v * (now - self.t)
    }
}

/// The state every event of a disk touches: one cache line for disks, two for spheres.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
pub struct Hot<V: Vector> {
    /// Kinematics.
    pub k: Kin<V>,
    /// Time of the earliest predicted collision (infinite if none).
    pub cand_time: f64,
    /// Time of the next cell exit.
    pub cross_time: f64,
    /// Slot of the partner of that collision, or [`NONE`].
    pub cand_partner: u32,
    /// The partner's `count` when the prediction was made.
    pub cand_count: u32,
}

/// All per-disk arrays.
#[derive(Debug, Clone)]
pub struct Disks<V: Vector> {
    /// Kinematics and the pending events.
    pub hot: Vec<Hot<V>>,
    /// Number of velocity changes (collisions) of each disk.
    pub count: Vec<u32>,
    /// Time of the last collision (TC model); `-inf` before the first.
    pub last_coll: Vec<f64>,
    /// Start of the current collapse-detector window.
    pub burst_start: Vec<f64>,
    /// Collisions in the current collapse-detector window.
    pub burst_count: Vec<u32>,
    /// Stable id of the disk in each slot.
    pub id: Vec<u32>,
}

impl<V: Vector> Disks<V> {
    /// Disks at time 0 with the given positions and velocities; slot = id.
    pub fn new(pos: &[V], vel: &[V]) -> Self {
        let n = pos.len();
        let hot = pos.iter().zip(vel).map(|(&r, &v)| Hot {
            k: Kin { r, v, t: 0.0 },
            cand_time: f64::INFINITY,
            cross_time: f64::INFINITY,
            cand_partner: NONE,
            cand_count: 0,
        });
        Self {
            hot: hot.collect(),
            count: vec![0; n],
            last_coll: vec![f64::NEG_INFINITY; n],
            burst_start: vec![f64::NEG_INFINITY; n],
            burst_count: vec![0; n],
            id: (0..n as u32).collect(),
        }
    }

    /// Number of disks.
    pub fn len(&self) -> usize {
        self.hot.len()
    }

    /// Kinematics of slot `i`.
    #[inline]
    pub fn kin(&self, i: usize) -> &Kin<V> {
        &self.hot[i].k
    }

    /// Moves disk `i` along its path to time `now`.
    #[inline]
    pub fn advance(&mut self, i: usize, now: f64) {
        let k = &mut self.hot[i].k;
        k.r += k.v * (now - k.t);
        k.t = now;
    }

    /// The time of disk `i`'s next event and whether it is a collision.
    #[inline]
    pub fn next_event(&self, i: usize) -> (f64, bool) {
        let h = &self.hot[i];
        if h.cand_time <= h.cross_time {
            (h.cand_time, true)
        } else {
            (h.cross_time, false)
        }
    }

    /// Whether disk `i`'s stored candidate is still valid (its partner has not changed
    /// velocity since the prediction). A disk with no candidate is valid.
    #[inline]
    pub fn candidate_valid(&self, i: usize) -> bool {
        let h = &self.hot[i];
        h.cand_partner == NONE || self.count[h.cand_partner as usize] == h.cand_count
    }

    /// Slots in stable-id order: element `k` is the slot of disk `k`.
    pub fn slots_by_id(&self) -> Vec<u32> {
        let mut s = vec![0; self.len()];
        for (slot, &id) in self.id.iter().enumerate() {
            s[id as usize] = slot as u32;
        }
        s
    }

    /// Total scaled kinetic energy, summed in stable-id order (so that renumbering
    /// leaves every bit unchanged).
    pub fn kinetic_energy(&self) -> f64 {
        let v2 = self
            .slots_by_id()
            .into_iter()
            .map(|s| self.kin(s as usize).v.length_squared());
        0.5 * v2.sum::<f64>()
    }

    /// Total momentum (scaled units), summed in stable-id order.
    pub fn momentum(&self) -> V {
        self.slots_by_id()
            .into_iter()
            .map(|s| self.kin(s as usize).v)
            .sum()
    }

    /// Renumbers the slots: new slot `s` holds the disk of old slot `order[s]`; `inv` is
    /// the inverse (`inv[order[s]] = s`). Partner slots are mapped through `inv`.
    pub fn permute(&mut self, order: &[u32], inv: &[u32]) {
        gather(&mut self.hot, order);
        for h in &mut self.hot {
            if h.cand_partner != NONE {
                h.cand_partner = inv[h.cand_partner as usize];
            }
        }
        gather(&mut self.count, order);
        gather(&mut self.last_coll, order);
        gather(&mut self.burst_start, order);
        gather(&mut self.burst_count, order);
        gather(&mut self.id, order);
    }

    /// Bytes held per disk by these arrays.
    pub const BYTES_PER_DISK: usize = size_of::<Hot<V>>() + 4 + 8 + 8 + 4 + 4;
}

impl<V: Vector> super::calendar::Times for Disks<V> {
    /// A scheduled disk's event time: the earlier of its two pending events.
    #[inline]
    fn time(&self, i: u32) -> f64 {
        self.next_event(i as usize).0
    }
}

/// `v[s] = old v[order[s]]` for every `s`, in place (cycle by cycle, so that a
/// renumbering allocates no copy of the array).
pub fn gather<T: Copy>(v: &mut [T], order: &[u32]) {
    let mut done = vec![false; v.len()];
    for start in 0..v.len() {
        if done[start] {
            continue;
        }
        let first = v[start];
        let mut j = start;
        loop {
            done[j] = true;
            let k = order[j] as usize;
            if k == start {
                v[j] = first;
                break;
            }
            v[j] = v[k];
            j = k;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hot_record_is_one_cache_line() {
        assert_eq!(size_of::<Hot<DVec2>>(), 64);
        assert_eq!(align_of::<Hot<DVec2>>(), 64);
    }

    #[test]
    fn permuting_keeps_ids_partners_and_sums() {
        let pos: Vec<DVec2> = (0..5).map(|i| DVec2::new(i as f64, 0.0)).collect();
        let vel: Vec<DVec2> = (0..5).map(|i| DVec2::new(0.1 * i as f64, -0.3)).collect();
        let mut d = Disks::new(&pos, &vel);
        d.hot[1].cand_partner = 3;
        let (e, p) = (d.kinetic_energy(), d.momentum());
        let order = [4, 1, 3, 0, 2];
        let mut inv = [0; 5];
        for (s, &o) in order.iter().enumerate() {
            inv[o as usize] = s as u32;
        }
        d.permute(&order, &inv);
        assert_eq!(d.id, vec![4, 1, 3, 0, 2]);
        assert_eq!(d.hot[1].cand_partner, 2);
        assert_eq!(d.id[2], 3);
        assert_eq!(d.kin(0).r.x, 4.0);
        assert_eq!((d.kinetic_energy(), d.momentum()), (e, p));
        assert_eq!(d.slots_by_id(), inv.to_vec());
    }

    #[test]
    fn gather_in_place_matches_a_copy() {
        let order: Vec<u32> = vec![3, 0, 4, 1, 2, 6, 5, 7];
        let old: Vec<u32> = (10..18).collect();
        let mut v = old.clone();
        gather(&mut v, &order);
        let copy: Vec<u32> = order.iter().map(|&o| old[o as usize]).collect();
        assert_eq!(v, copy);
    }
}
