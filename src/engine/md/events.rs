//! The two kinds of event, and prediction.
//!
//! Owns: what happens to the state when a disk leaves its cell or collides, and how a
//! disk's next event is found (scan of neighbour cells for the earliest contact, and
//! the exit from its own cell).

use super::MdCore;
use super::cells::{Dir, NONE};
use super::collide::collide;
use super::predict::{contact_time, exit_time, min_image};
use super::report::Collapse;
use crate::engine::{CollisionRecord, Observer, Vector};

impl<V: Vector> MdCore<V> {
    /// Disk `i` leaves its cell.
    pub(super) fn cross(&mut self, i: usize) {
        self.counts.crossings += 1;
        let now = self.now;
        self.disks.advance(i, now);
        // The disk has not moved off its line since `schedule`: the same inputs give
        // the same side.
        let d = self.exit(i).1;
        if self.grid.shift(i as u32, d) {
            let l = self.p.box_side;
            let x = &mut self.disks.hot[i].k.r[d.axis as usize];
            if d.up {
                *x -= l;
            } else {
                *x += l;
            }
        }
        if self.disks.candidate_valid(i) {
            let face = self.grid.new_face(i as u32, d);
            self.scan(i, face.as_ref());
        } else {
            self.forget(i);
            let block = self.grid.block_of(i as u32);
            self.scan(i, block.as_ref());
        }
        self.schedule(i);
    }

    /// The earliest event of disk `i` is a collision; returns the partner, or `None`
    /// if the prediction went stale.
    pub(super) fn collide_event(
        &mut self,
        i: usize,
        obs: &mut impl Observer<V>,
        want: bool,
    ) -> Option<usize> {
        if !self.disks.candidate_valid(i) {
            self.counts.invalidated += 1;
            self.predict(i);
            return None;
        }
        let j = self.disks.hot[i].cand_partner as usize;
        let now = self.now;
        self.cal.remove(j as u32);
        self.disks.advance(i, now);
        self.disks.advance(j, now);
        let (ki, kj) = (self.disks.hot[i].k, self.disks.hot[j].k);
        let s = self.image(ki.r - kj.r).normalize();
        let number = self.collisions + 1;
        let alpha = self.restitution_for(i, j, number);
        if want {
            obs.on_collision(&self.record(i, j, s, alpha, number));
        }
        let o = collide(ki.v, kj.v, s, alpha);
        self.disks.hot[i].k.v = o.vi;
        self.disks.hot[j].k.v = o.vj;
        self.ke -= o.loss;
        self.collisions = number;
        for p in [i, j] {
            self.disks.count[p] = self.disks.count[p].wrapping_add(1);
            self.disks.last_coll[p] = now;
        }
        self.predict(i);
        self.predict(j);
        Some(j)
    }

    fn record(&self, i: usize, j: usize, s: V, alpha: f64, number: u64) -> CollisionRecord<V> {
        let n = self.disks.len() as f64;
        let v0s = (2.0 * self.temperature_scaled()).sqrt();
        CollisionRecord {
            i: self.disks.id[i],
            j: self.disks.id[j],
            ci: self.disks.hot[i].k.v / v0s,
            cj: self.disks.hot[j].k.v / v0s,
            v0: v0s * self.scale,
            sigma_hat: s,
            time: self.time(),
            tau: (number as f64 - self.warmup_collisions as f64) / n,
            restitution: alpha,
        }
    }

    /// Restitution for collision number `number` of the run between `i` and `j`:
    /// 1 in the warm-up, 1 when the TC model fires, alpha otherwise.
    fn restitution_for(&mut self, i: usize, j: usize, number: u64) -> f64 {
        if number <= self.warmup_collisions || self.p.restitution == 1.0 {
            return 1.0;
        }
        if let Some(tc) = self.p.knobs.tc {
            let window = tc * self.mft;
            let d = &self.disks;
            if self.now - d.last_coll[i] < window || self.now - d.last_coll[j] < window {
                self.tc_elastic += 1;
                return 1.0;
            }
        }
        self.p.restitution
    }

    /// Updates the collapse detector of both disks of the last collision.
    pub(super) fn collapse_check(&mut self, i: usize, j: usize) -> Option<Collapse> {
        let window = self.p.knobs.collapse_window * self.mft;
        let limit = self.p.knobs.collapse_collisions;
        for p in [i, j] {
            let d = &mut self.disks;
            if self.now - d.burst_start[p] > window {
                d.burst_start[p] = self.now;
                d.burst_count[p] = 0;
            }
            d.burst_count[p] += 1;
            if d.burst_count[p] >= limit {
                return Some(Collapse {
                    disk: d.id[p],
                    collisions: d.burst_count[p],
                    window_mft: self.p.knobs.collapse_window,
                    tau: self.tau(),
                    total_collisions: self.collisions,
                });
            }
        }
        None
    }

    /// Full re-prediction of disk `i` at `now`: forget its candidate, scan its 3x3
    /// block, find its cell exit, schedule it.
    pub(super) fn predict(&mut self, i: usize) {
        self.disks.advance(i, self.now);
        self.forget(i);
        let block = self.grid.block_of(i as u32);
        self.scan(i, block.as_ref());
        self.schedule(i);
    }

    fn forget(&mut self, i: usize) {
        let h = &mut self.disks.hot[i];
        (h.cand_time, h.cand_partner) = (f64::INFINITY, NONE);
    }

    /// Lowers disk `i`'s candidate to the earliest contact with any disk of `cells`.
    /// Disk `i` must be at `now`.
    #[inline]
    fn scan(&mut self, i: usize, cells: &[u32]) {
        let now = self.now;
        let (l, half) = (self.p.box_side, self.half);
        let hot = &self.disks.hot[..];
        let (heads, members) = self.grid.lists();
        let hi = hot[i];
        let ki = hi.k;
        let (mut best, mut partner) = (hi.cand_time, hi.cand_partner);
        for &c in cells {
            let mut k = heads[c as usize];
            while k != NONE {
                let kk = &hot[k as usize].k;
                let d = kk.r + kk.v * (now - kk.t) - ki.r;
                let dr = V::from_fn(|a| min_image(d[a], l, half));
                let t = now + contact_time(dr, kk.v - ki.v);
                if t < best && k as usize != i {
                    (best, partner) = (t, k);
                }
                k = members[k as usize].next;
            }
        }
        if partner != hi.cand_partner || best < hi.cand_time {
            let count = self.disks.count[partner as usize];
            let h = &mut self.disks.hot[i];
            (h.cand_time, h.cand_partner, h.cand_count) = (best, partner, count);
        }
    }

    /// Time to disk `i`'s exit from its cell (from its stored position) and the side.
    #[inline]
    fn exit(&self, i: usize) -> (f64, Dir) {
        let k = self.disks.kin(i);
        let p = self.grid.cell_of(i as u32);
        let l = self.grid.side;
        let axis = |a: usize| {
            let c = super::cells::Grid::<V>::coord(p, a);
            exit_time(k.r[a], k.v[a], c as f64 * l, (c + 1) as f64 * l)
        };
        let (mut t, up) = axis(0);
        let mut d = Dir { axis: 0, up };
        for a in 1..V::D {
            let (ta, up) = axis(a);
            if ta < t {
                (t, d) = (ta, Dir { axis: a as u8, up });
            }
        }
        (t, d)
    }

    /// Finds disk `i`'s cell exit and puts its next event into the calendar.
    fn schedule(&mut self, i: usize) {
        let dt = self.exit(i).0;
        self.disks.hot[i].cross_time = self.now + dt;
        let t = self.disks.next_event(i).0;
        self.cal.insert(i as u32, t);
    }

    /// Minimum image of a displacement.
    #[inline]
    pub(super) fn image(&self, d: V) -> V {
        let (l, h) = (self.p.box_side, self.half);
        V::from_fn(|a| min_image(d[a], l, h))
    }
}
