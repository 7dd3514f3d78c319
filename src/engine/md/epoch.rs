//! Snapshots and epochs: the engine's periodic maintenance.
//!
//! Owns: the snapshot schedule (`tau = k * snapshot_every`, exact in collision counts),
//! building a snapshot from the false positions, the overlap check at interval ends,
//! the measured mean free time, and epoch rebuilds: every disk advanced to `now`,
//! velocities multiplied by a common factor (exact for hard disks), the clock re-based
//! to 0, and every event re-predicted into a fresh calendar.

use super::predict::wrap_into;
use super::{MdCore, MdParams};
use crate::engine::{Control, Observer, Snapshot, Vector};

/// Which snapshot comes next and at what collision count.
#[derive(Debug, Clone, Copy)]
pub struct SnapshotPlan {
    /// Index k of the next snapshot.
    pub next: i64,
    /// Index of the last snapshot.
    pub last: i64,
    /// Collision count at which snapshot `next` falls.
    pub next_collisions: u64,
    every: f64,
    n: f64,
    warmup: u64,
    /// Collision count and epoch-free real time of the previous snapshot.
    prev: (u64, f64),
}

impl SnapshotPlan {
    /// The plan of a run: from the first `k` with `k * every >= -warmup_tau` to the last
    /// with `k * every <= tau_max`.
    pub fn new(p: &MdParams, n: usize) -> Self {
        let every = p.snapshot_every;
        let first = (-p.warmup_tau / every - 1e-9).ceil() as i64;
        let mut plan = Self {
            next: first,
            last: (p.tau_max / every + 1e-9).floor() as i64,
            next_collisions: 0,
            every,
            n: n as f64,
            warmup: (p.warmup_tau * n as f64).round() as u64,
            prev: (0, 0.0),
        };
        plan.next_collisions = plan.collisions_at(first);
        plan
    }

    fn collisions_at(&self, k: i64) -> u64 {
        let off = (k as f64 * self.every * self.n).round() as i64;
        (self.warmup as i64 + off).max(0) as u64
    }

    /// Tau of snapshot `k`.
    pub fn tau(&self, k: i64) -> f64 {
        k as f64 * self.every
    }

    /// Moves to the next snapshot; true when the one just taken was the last.
    pub fn advance(&mut self) -> bool {
        if self.next >= self.last {
            return true;
        }
        self.next += 1;
        self.next_collisions = self.collisions_at(self.next);
        false
    }
}

impl<V: Vector> MdCore<V> {
    /// Builds the snapshot due now and hands it to the observer.
    pub(super) fn snapshot(&mut self, obs: &mut impl Observer<V>) -> Control {
        let l = self.p.box_side;
        for (h, &id) in self.disks.hot.iter().zip(&self.disks.id) {
            let r = h.k.at(self.now);
            self.pos_out[id as usize] = V::from_fn(|a| wrap_into(r[a], l));
            self.vel_out[id as usize] = h.k.v;
        }
        // In stable-id order, as `Disks::kinetic_energy` sums.
        self.ke = 0.5 * self.vel_out.iter().map(|v| v.length_squared()).sum::<f64>();
        self.check_overlaps();
        let k = self.plan.next;
        let tau = self.plan.tau(k);
        let snap = Snapshot {
            tau,
            index: k,
            time: self.time(),
            collisions: self.collisions,
            elastic: tau <= 0.0 || self.p.restitution == 1.0,
            velocity_scale: self.scale,
            energy_scale: self.scale * self.scale,
            box_side: l,
            pos: &self.pos_out,
            vel: &self.vel_out,
        };
        obs.on_snapshot(&snap)
    }

    /// After a snapshot: measure the mean free time; rescale and re-base when due.
    pub(super) fn maintain(&mut self) {
        let n = self.disks.len() as f64;
        let (c0, t0) = self.plan.prev;
        let t = self.time();
        if self.collisions > c0 && t > t0 {
            // Per-disk collision rate 2 dK / (N dt), in epoch units.
            let rate_real = 2.0 * (self.collisions - c0) as f64 / (n * (t - t0));
            self.mft = 1.0 / (rate_real / self.scale);
        }
        self.plan.prev = (self.collisions, t);
        let t_scaled = self.temperature_scaled();
        if t_scaled < self.p.knobs.rescale_below || self.now > 1e4 * self.mft {
            self.rebuild(1.0 / t_scaled.sqrt());
        }
        self.renumber_if_due();
    }

    /// Epoch rebuild: advance all to `now`, multiply velocities by `k`, restart the
    /// clock at 0 and re-predict everything into an empty calendar.
    pub(super) fn rebuild(&mut self, k: f64) {
        let now = self.now;
        for i in 0..self.disks.len() {
            self.disks.advance(i, now);
            let d = &mut self.disks;
            d.hot[i].k.t = 0.0;
            d.hot[i].k.v *= k;
            d.last_coll[i] = (d.last_coll[i] - now) / k;
            d.burst_start[i] = (d.burst_start[i] - now) / k;
        }
        self.epoch_start += now / self.scale;
        self.scale /= k;
        self.ke = self.disks.kinetic_energy();
        self.mft /= k;
        self.now = 0.0;
        self.counts.rebuilds += 1;
        let (buckets, width) = self.calendar_shape();
        if buckets != self.cal.buckets() {
            self.cal = super::Calendar::new(self.disks.len(), buckets, width);
        } else {
            self.cal.reset(width);
        }
        for s in self.disks.slots_by_id() {
            self.predict(s as usize);
        }
    }

    /// Renumbers the disks' slots in cell order (see [`super::cells::Grid::cell_order`])
    /// when `renumber_every` tau have passed since the last time. Changes no event.
    pub(super) fn renumber_if_due(&mut self) {
        let n = self.disks.len() as u64;
        let every = (self.p.knobs.renumber_every * n as f64) as u64;
        if self.p.knobs.renumber_every > 0.0 && self.collisions >= self.renumbered_at + every {
            self.renumber();
        }
    }

    /// Renumbers the disks' slots in cell order now.
    pub(super) fn renumber(&mut self) {
        let order = self.grid.cell_order();
        let mut inv = vec![0; order.len()];
        for (s, &o) in order.iter().enumerate() {
            inv[o as usize] = s as u32;
        }
        self.disks.permute(&order, &inv);
        self.grid.permute(&order, &inv);
        self.cal.permute(&order, &inv);
        self.renumbered_at = self.collisions;
    }

    /// Bucket count and width for the current temperature: about one event per bucket,
    /// a horizon of a few per-disk event intervals.
    fn calendar_shape(&self) -> (usize, f64) {
        let n = self.disks.len() as f64;
        let t_s = self.temperature_scaled();
        // Mean |v_a| = sqrt(2T/pi) along each of the D axes.
        let d = V::D as f64;
        let crossings = d * (2.0 * t_s / std::f64::consts::PI).sqrt() / self.grid.side;
        let per_disk = crossings + 1.5 / self.mft;
        let width = 1.0 / (n * per_disk);
        (4 * self.disks.len(), width)
    }

    /// Looks for overlapping pairs at `now` and records the deepest.
    fn check_overlaps(&mut self) {
        let tol = self.p.knobs.overlap_tolerance;
        for i in 0..self.disks.len() {
            let ri = self.disks.kin(i).at(self.now);
            for &c in self.grid.block_of(i as u32).as_ref() {
                let mut k = self.grid.first(c);
                while k != super::cells::NONE {
                    if (k as usize) > i {
                        let d = self.image(self.disks.kin(k as usize).at(self.now) - ri);
                        let depth = 1.0 - d.length();
                        if depth > tol {
                            self.overlaps += 1;
                            self.max_overlap = self.max_overlap.max(depth);
                        }
                    }
                    k = self.grid.next(k);
                }
            }
        }
    }
}
