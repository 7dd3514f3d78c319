//! The event calendar: one pending event per disk, O(1) amortised (Paul 2007 style).
//!
//! Owns: the order in which disks' events fire. Time is cut into buckets of fixed
//! width; a circular array of `2^k` buckets covers the horizon, each bucket an unsorted
//! doubly linked list of disks, and events beyond the horizon wait in an overflow list
//! that is redistributed once per turn of the array. The current bucket holds a few
//! events and is scanned linearly for its minimum. Removal is explicit (O(1)), so there
//! are no stale entries: every disk is in the calendar at most once.
//!
//! The calendar stores no times: each disk's event time lives with the disk (read
//! through [`Times`]), which the engine touches right after a pop anyway.

use super::cells::NONE;

/// Where the calendar reads the event time of a scheduled disk.
pub trait Times {
    /// The time disk `i` was scheduled at (unchanged while it is scheduled).
    fn time(&self, i: u32) -> f64;
}

impl Times for [f64] {
    fn time(&self, i: u32) -> f64 {
        self[i as usize]
    }
}

/// Marker of "in the overflow list" in `slot`.
const OVERFLOW: u32 = u32::MAX - 1;

/// One disk's place in the calendar: its bucket (or [`OVERFLOW`], or [`NONE`] when not
/// scheduled) and its bucket-list neighbours, in one record.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Link {
    slot: u32,
    next: u32,
    prev: u32,
}

/// The calendar. Times are the engine's epoch times (start at 0, never negative).
#[derive(Debug, Clone)]
pub struct Calendar {
    inv_width: f64,
    mask: u64,
    cur: u64,
    len: usize,
    overflow_len: usize,
    heads: Vec<u32>,
    overflow: u32,
    links: Vec<Link>,
}

impl Calendar {
    /// An empty calendar for `particles` disks, `buckets` (rounded up to a power of
    /// two) buckets of `width` time each.
    pub fn new(particles: usize, buckets: usize, width: f64) -> Self {
        let n = buckets.next_power_of_two().max(2);
        Self {
            inv_width: 1.0 / width,
            mask: n as u64 - 1,
            cur: 0,
            len: 0,
            overflow_len: 0,
            heads: vec![NONE; n],
            overflow: NONE,
            links: vec![
                Link {
                    slot: NONE,
                    next: NONE,
                    prev: NONE
                };
                particles
            ],
        }
    }

    /// Empties the calendar and restarts it at time 0 with a new bucket width.
    pub fn reset(&mut self, width: f64) {
        self.inv_width = 1.0 / width;
        self.cur = 0;
        self.len = 0;
        self.overflow_len = 0;
        self.heads.fill(NONE);
        self.overflow = NONE;
        self.links.iter_mut().for_each(|l| l.slot = NONE);
    }

    /// Number of pending events.
    #[cfg(test)]
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when no event is pending.
    #[cfg(test)]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Number of buckets.
    pub fn buckets(&self) -> usize {
        self.heads.len()
    }

    /// Bytes held (for the memory report).
    pub fn bytes(&self) -> usize {
        4 * self.heads.len() + size_of::<Link>() * self.links.len()
    }

    #[inline]
    fn bucket_of(&self, t: f64) -> u64 {
        // Saturating float-to-int cast: infinite times land far beyond the horizon.
        ((t * self.inv_width) as u64).max(self.cur)
    }

    /// Schedules disk `i` at time `t` (it must not be scheduled already).
    #[inline]
    pub fn insert(&mut self, i: u32, t: f64) {
        let b = self.bucket_of(t);
        if b - self.cur <= self.mask {
            let s = (b & self.mask) as u32;
            let h = self.heads[s as usize];
            self.link(i, s, h);
            self.heads[s as usize] = i;
        } else {
            let h = self.overflow;
            self.link(i, OVERFLOW, h);
            self.overflow = i;
            self.overflow_len += 1;
        }
        self.len += 1;
    }

    #[inline]
    fn link(&mut self, i: u32, s: u32, h: u32) {
        self.links[i as usize] = Link {
            slot: s,
            next: h,
            prev: NONE,
        };
        if h != NONE {
            self.links[h as usize].prev = i;
        }
    }

    /// Unschedules disk `i` if it is scheduled.
    #[inline]
    pub fn remove(&mut self, i: u32) {
        let Link {
            slot: s,
            next: n,
            prev: p,
        } = self.links[i as usize];
        if s == NONE {
            return;
        }
        if p != NONE {
            self.links[p as usize].next = n;
        } else if s == OVERFLOW {
            self.overflow = n;
        } else {
            self.heads[s as usize] = n;
        }
        if s == OVERFLOW {
            self.overflow_len -= 1;
        }
        if n != NONE {
            self.links[n as usize].prev = p;
        }
        self.links[i as usize].slot = NONE;
        self.len -= 1;
    }

    /// Removes and returns the disk with the earliest event and its time.
    #[inline]
    pub fn pop(&mut self, times: &(impl Times + ?Sized)) -> Option<(u32, f64)> {
        if self.len == 0 {
            return None;
        }
        if self.len == self.overflow_len && !self.jump_to_overflow(times) {
            return None;
        }
        loop {
            let s = (self.cur & self.mask) as usize;
            let mut k = self.heads[s];
            if k != NONE {
                let (mut best, mut bt) = (k, times.time(k));
                k = self.links[k as usize].next;
                while k != NONE {
                    let t = times.time(k);
                    if t < bt {
                        (best, bt) = (k, t);
                    }
                    k = self.links[k as usize].next;
                }
                self.unlink_bucket(best, s);
                return Some((best, bt));
            }
            self.advance(times);
        }
    }

    /// Unlinks disk `i` from bucket `s` (not the overflow list).
    #[inline]
    fn unlink_bucket(&mut self, i: u32, s: usize) {
        let Link {
            next: n, prev: p, ..
        } = self.links[i as usize];
        if p != NONE {
            self.links[p as usize].next = n;
        } else {
            self.heads[s] = n;
        }
        if n != NONE {
            self.links[n as usize].prev = p;
        }
        self.links[i as usize].slot = NONE;
        self.len -= 1;
    }

    /// With every event in the overflow list, jumps to the turn holding the earliest
    /// one. False when that event never happens (all times infinite).
    fn jump_to_overflow(&mut self, times: &(impl Times + ?Sized)) -> bool {
        let mut k = self.overflow;
        let mut tmin = f64::INFINITY;
        while k != NONE {
            tmin = tmin.min(times.time(k));
            k = self.links[k as usize].next;
        }
        if !tmin.is_finite() {
            return false;
        }
        // Every bucket is empty: land just before the turn boundary that holds the
        // earliest event (or the next boundary), so that `advance` redistributes.
        let turn = self.bucket_of(tmin) & !self.mask;
        self.cur = turn.max((self.cur | self.mask) + 1) - 1;
        self.advance(times);
        true
    }

    /// Moves to the next bucket; at each full turn, pulls the overflow events that now
    /// fall inside the horizon into their buckets.
    fn advance(&mut self, times: &(impl Times + ?Sized)) {
        self.cur += 1;
        if self.cur & self.mask != 0 {
            return;
        }
        let mut k = self.overflow;
        self.overflow = NONE;
        while k != NONE {
            let n = self.links[k as usize].next;
            self.links[k as usize].slot = NONE;
            self.len -= 1;
            self.overflow_len -= 1;
            let t = times.time(k);
            self.insert(k, t);
            k = n;
        }
    }
}

impl Calendar {
    /// Renumbers the disks as [`super::state::Disks::permute`] does, keeping every
    /// bucket's order (so that equal times still pop in the same order).
    pub fn permute(&mut self, order: &[u32], inv: &[u32]) {
        let map = |k: u32| if k == NONE { NONE } else { inv[k as usize] };
        for h in &mut self.heads {
            *h = map(*h);
        }
        self.overflow = map(self.overflow);
        super::state::gather(&mut self.links, order);
        for l in &mut self.links {
            (l.next, l.prev) = (map(l.next), map(l.prev));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn pops_in_time_order_with_removals_and_overflow() {
        let n = 2000;
        let mut cal = Calendar::new(n, 64, 0.01);
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        let mut pending = vec![None; n];
        let mut times = vec![f64::INFINITY; n];
        for (i, slot) in pending.iter_mut().enumerate() {
            // Times span 0..5, far beyond the 0.64 horizon: most start in overflow.
            let t = rng.random::<f64>() * 5.0;
            cal.insert(i as u32, t);
            (*slot, times[i]) = (Some(t), t);
        }
        for i in (0..n).step_by(7) {
            cal.remove(i as u32);
            pending[i] = None;
        }
        let mut last = 0.0;
        let mut popped = 0;
        while let Some((i, t)) = cal.pop(&times[..]) {
            assert!(t >= last, "out of order: {t} after {last}");
            assert_eq!(pending[i as usize], Some(t));
            pending[i as usize] = None;
            last = t;
            popped += 1;
            // Re-schedule some disks later, as the engine does.
            if popped % 3 == 0 && t < 4.0 {
                let t2 = t + rng.random::<f64>();
                cal.insert(i, t2);
                (pending[i as usize], times[i as usize]) = (Some(t2), t2);
            }
        }
        assert!(pending.iter().all(|p| p.is_none()));
        assert!(cal.is_empty());
    }

    #[test]
    fn infinite_times_wait_in_overflow() {
        let mut cal = Calendar::new(2, 4, 1.0);
        let times = [f64::INFINITY, 0.5];
        cal.insert(0, times[0]);
        cal.insert(1, times[1]);
        assert_eq!(cal.pop(&times[..]), Some((1, 0.5)));
        assert_eq!(cal.len(), 1);
        cal.remove(0);
        assert_eq!(cal.pop(&times[..]), None);
    }
}
