//! The particles of a DSMC run, kept ordered by cell, in 2 or 3 dimensions.
//!
//! Owns: the particle records, free streaming with periodic wrap, and the counting sort
//! that keeps the particles ordered by cell every step (so that a cell's particles are
//! one contiguous range: random access is what makes DSMC slow). The grid is `side`^d
//! square (2D) or cubic (3D) cells, numbered with axis 0 fastest.
//!
//! Unlike the MD engine's structure of arrays, a DSMC particle is one record (position in
//! 32-bit fixed point, which only picks cells and wraps by overflow; scaled velocity as
//! f64; id; last partner): 32 bytes for a disk, 48 for a sphere. The sort moves every
//! particle every step, and one record per particle is one write stream instead of six
//! (measured in 2D: the sort took about 30 ns per particle with six arrays). With the
//! sort's second buffer that is 64 (2D) or 96 (3D) bytes per particle.

use crate::engine::Vector;
use rayon::prelude::*;
use std::marker::PhantomData;

/// No partner yet.
pub const NO_PARTNER: u32 = u32::MAX;

/// One simulated particle.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct P<V: Vector> {
    /// Scaled velocity.
    pub v: V,
    /// Position in units of L / 2^32, one u32 per axis (fixed point: the periodic wrap
    /// is integer overflow, exact and branch-free).
    pub x: V::Fixed,
    /// Stable id.
    pub id: u32,
    /// Id of the last collision partner (NO_PARTNER before the first).
    pub last: u32,
}

/// The cell grid: `side`^d square or cubic cells over the box.
#[derive(Debug, Clone)]
pub struct Cells<V> {
    /// Cells per box side.
    pub side: usize,
    /// Box side L.
    pub box_side: f64,
    /// First particle of cell c is `start[c]`; the last cell ends at `start[cells]`.
    pub start: Vec<u32>,
    dim: PhantomData<V>,
}

impl<V: Vector> Cells<V> {
    /// A grid of `side`^d cells.
    pub fn new(side: usize, box_side: f64) -> Self {
        Self {
            side,
            box_side,
            start: vec![0; side.pow(V::D as u32) + 1],
            dim: PhantomData,
        }
    }

    /// Number of cells.
    pub fn count(&self) -> usize {
        self.side.pow(V::D as u32)
    }

    /// Cell of a fixed-point position: sum over axes of c_a side^a.
    #[inline]
    pub fn of(&self, x: &V::Fixed) -> usize {
        let s = self.side as u64;
        let x = x.as_ref();
        let mut c = 0;
        for a in (0..V::D).rev() {
            c = c * s + ((u64::from(x[a]) * s) >> 32);
        }
        c as usize
    }

    /// Fixed-point units per sigma.
    pub fn units(&self) -> f64 {
        4_294_967_296.0 / self.box_side
    }
}

/// Particles, their sort buffer and the cell grid.
#[derive(Debug, Clone)]
pub struct State<V: Vector> {
    /// The particles, ordered by cell.
    pub p: Vec<P<V>>,
    spare: Vec<P<V>>,
    /// The grid.
    pub cells: Cells<V>,
}

impl<V: Vector> State<V> {
    /// Particles at fixed-point positions `pos` with scaled velocities `vel` (ids
    /// 0..n), on `side`^d cells.
    pub fn new(pos: &[V::Fixed], vel: &[V], side: usize, box_side: f64) -> Self {
        let p: Vec<P<V>> = pos
            .iter()
            .zip(vel)
            .enumerate()
            .map(|(k, (&x, &v))| P {
                v,
                x,
                id: k as u32,
                last: NO_PARTNER,
            })
            .collect();
        let mut s = Self {
            spare: p.clone(),
            p,
            cells: Cells::new(side, box_side),
        };
        s.stream_and_sort(0.0, 1.0);
        s
    }

    /// Multiplies every velocity by `f`, moves every particle by `v dt` (periodic) and
    /// sorts by cell (used at the start; steps stream inside the collision pass).
    pub fn stream_and_sort(&mut self, dt: f64, f: f64) {
        let n = self.p.len();
        let cells = self.cells.count();
        let blocks = rayon::current_num_threads().clamp(1, 64).min(n.max(1));
        let per = n.div_ceil(blocks).max(1);
        let step = dt * self.cells.units();
        let grid = &self.cells;
        let counts: Vec<Vec<u32>> = self
            .p
            .par_chunks_mut(per)
            .map(|ps| {
                let mut h = vec![0u32; cells];
                stream_block(ps, &mut h, step, grid);
                h
            })
            .collect();
        let ranges = (0..counts.len())
            .map(|b| (b * per, ((b + 1) * per).min(n)))
            .collect::<Vec<_>>();
        self.scatter(counts, &ranges, f);
    }

    /// Sorts the particles by the cells they are now in, stably, multiplying their
    /// velocities by `f`. `counts[b]` is the per-cell count of the particles in
    /// `ranges[b]` (consecutive ranges covering all particles, in order). A stable sort
    /// by cell has one result, so how the ranges were cut does not change the output.
    pub fn scatter(&mut self, mut counts: Vec<Vec<u32>>, ranges: &[(usize, usize)], f: f64) {
        let cells = self.cells.count();
        let mut at = 0u32;
        for c in 0..cells {
            self.cells.start[c] = at;
            for h in counts.iter_mut() {
                let count = h[c];
                h[c] = at;
                at += count;
            }
        }
        self.cells.start[cells] = at;
        let dst = Dst(self.spare.as_mut_ptr());
        let (src, grid) = (&self.p, &self.cells);
        counts
            .par_iter_mut()
            .zip(ranges)
            .for_each(|(next, &(a, e))| {
                for &q in &src[a..e] {
                    let q = P { v: q.v * f, ..q };
                    let c = grid.of(&q.x);
                    let to = next[c] as usize;
                    next[c] += 1;
                    // SAFETY: `to` < n, and every destination index is handed out exactly
                    // once over all ranges (their offset ranges are disjoint).
                    unsafe { dst.put(to, q) };
                }
            });
        std::mem::swap(&mut self.p, &mut self.spare);
    }

    /// Multiplies every velocity by `f` (no move, no sort).
    pub fn scale_velocities(&mut self, f: f64) {
        self.p.par_iter_mut().for_each(|q| q.v *= f);
    }

    /// Sum of v^2 over all particles (scaled units), in a fixed order.
    pub fn sum_v2(&self) -> f64 {
        self.p.iter().map(|q| q.v.length_squared()).sum()
    }

    /// Total scaled momentum.
    pub fn momentum(&self) -> V {
        self.p.iter().map(|q| q.v).sum()
    }

    /// Positions and scaled velocities indexed by particle id.
    pub fn by_id(&self) -> (Vec<V>, Vec<V>) {
        let n = self.p.len();
        let mut pos = vec![V::ZERO; n];
        let mut vel = vec![V::ZERO; n];
        let u = 1.0 / self.cells.units();
        for q in &self.p {
            let i = q.id as usize;
            let x = q.x.as_ref();
            pos[i] = V::from_fn(|a| f64::from(x[a]) * u);
            vel[i] = q.v;
        }
        (pos, vel)
    }
}

/// Moves a block of particles by `v * step` (`step` = dt in fixed-point units per
/// sigma) and counts them into their new cells.
#[inline]
pub fn stream_block<V: Vector>(ps: &mut [P<V>], h: &mut [u32], step: f64, grid: &Cells<V>) {
    for q in ps.iter_mut() {
        for (a, x) in q.x.as_mut().iter_mut().enumerate() {
            // Truncation to u32 is the periodic wrap (modulo 2^32 = one box).
            *x = x.wrapping_add((q.v[a] * step) as i64 as u32);
        }
        h[grid.of(&q.x)] += 1;
    }
}

/// The scatter's destination (each index written by one block only).
struct Dst<V: Vector>(*mut P<V>);

// SAFETY: the scatter writes disjoint indices from different threads and never reads.
unsafe impl<V: Vector> Sync for Dst<V> {}
unsafe impl<V: Vector> Send for Dst<V> {}

impl<V: Vector> Dst<V> {
    /// # Safety
    /// `k` must be in bounds and written by no other thread.
    #[inline]
    unsafe fn put(&self, k: usize, v: P<V>) {
        unsafe { *self.0.add(k) = v };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DVec2, DVec3};

    /// 1000 particles on `side`^d cells of a box of 100, streamed by 3 time units.
    fn sorts<V: Vector>(side: usize) {
        let u = 4_294_967_296.0 / 100.0;
        let mul = [37, 91, 53];
        let pos: Vec<V::Fixed> = (0..1000)
            .map(|k| {
                let mut x = V::Fixed::default();
                for (a, c) in x.as_mut().iter_mut().enumerate() {
                    *c = ((k * mul[a] % 100) as f64 * u) as u32;
                }
                x
            })
            .collect();
        let vel: Vec<V> = (0..1000)
            .map(|k| V::from_fn(|a| (k % (7 - 2 * a)) as f64 - 2.0))
            .collect();
        let mut s = State::new(&pos, &vel, side, 100.0);
        s.stream_and_sort(3.0, 1.0);
        let mut ids: Vec<u32> = s.p.iter().map(|q| q.id).collect();
        ids.sort_unstable();
        assert_eq!(ids, (0..1000).collect::<Vec<u32>>());
        assert_eq!(s.cells.count(), side.pow(V::D as u32));
        for c in 0..s.cells.count() {
            for k in s.cells.start[c]..s.cells.start[c + 1] {
                let q = s.p[k as usize];
                assert_eq!(s.cells.of(&q.x), c);
            }
        }
        let (pos, _) = s.by_id();
        for p in &pos {
            assert!(p.as_slice().iter().all(|x| (0.0..100.0).contains(x)));
        }
    }

    #[test]
    fn sorting_keeps_every_particle_and_orders_them_by_cell() {
        sorts::<DVec2>(10);
        sorts::<DVec3>(6);
    }

    #[test]
    fn the_cell_index_runs_axis_0_fastest() {
        let c = Cells::<DVec3>::new(4, 1.0);
        let q = 1u32 << 30; // a quarter of the box: cell 1 on that axis
        assert_eq!(c.of(&[q, 0, 0]), 1);
        assert_eq!(c.of(&[0, q, 0]), 4);
        assert_eq!(c.of(&[0, 0, 3 * q]), 48);
        assert_eq!(Cells::<DVec2>::new(4, 1.0).of(&[q, 2 * q]), 9);
    }
}
