//! The particles of a DSMC run, kept ordered by cell.
//!
//! Owns: the particle records, free streaming with periodic wrap, and the counting sort
//! that keeps the particles ordered by cell every step (so that a cell's particles are
//! one contiguous range: random access is what makes DSMC slow).
//!
//! Unlike the MD engine's structure of arrays, a DSMC particle is one 32-byte record
//! (position in 32-bit fixed point, which only picks cells and wraps by overflow;
//! scaled velocity as f64; id; last partner):
//! the sort moves every particle every step, and one record per particle is one write
//! stream instead of six (measured: the sort took about 30 ns per particle with six
//! arrays). With the sort's second buffer that is 64 bytes per particle.

use glam::DVec2;
use rayon::prelude::*;

/// No partner yet.
pub const NO_PARTNER: u32 = u32::MAX;

/// One simulated particle.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct P {
    /// Scaled velocity.
    pub v: DVec2,
    /// Position x in units of L / 2^32 (fixed point: the periodic wrap is integer
    /// overflow, exact and branch-free).
    pub x: u32,
    /// Position y, likewise.
    pub y: u32,
    /// Stable id.
    pub id: u32,
    /// Id of the last collision partner (NO_PARTNER before the first).
    pub last: u32,
}

/// The cell grid: `side` x `side` square cells over the box.
#[derive(Debug, Clone)]
pub struct Cells {
    /// Cells per box side.
    pub side: usize,
    /// Box side L.
    pub box_side: f64,
    /// First particle of cell c is `start[c]`; the last cell ends at `start[cells]`.
    pub start: Vec<u32>,
}

impl Cells {
    /// A grid of `side` x `side` cells.
    pub fn new(side: usize, box_side: f64) -> Self {
        Self {
            side,
            box_side,
            start: vec![0; side * side + 1],
        }
    }

    /// Number of cells.
    pub fn count(&self) -> usize {
        self.side * self.side
    }

    /// Cell of a fixed-point position.
    #[inline]
    pub fn of(&self, x: u32, y: u32) -> usize {
        let s = self.side as u64;
        let cx = (u64::from(x) * s) >> 32;
        let cy = (u64::from(y) * s) >> 32;
        (cy * s + cx) as usize
    }

    /// Fixed-point units per sigma.
    pub fn units(&self) -> f64 {
        4_294_967_296.0 / self.box_side
    }
}

/// Particles, their sort buffer and the cell grid.
#[derive(Debug, Clone)]
pub struct State {
    /// The particles, ordered by cell.
    pub p: Vec<P>,
    spare: Vec<P>,
    /// The grid.
    pub cells: Cells,
}

impl State {
    /// Particles at fixed-point positions `pos` with scaled velocities `vel` (ids
    /// 0..n), on `side`^2 cells.
    pub fn new(pos: &[(u32, u32)], vel: &[DVec2], side: usize, box_side: f64) -> Self {
        let p: Vec<P> = pos
            .iter()
            .zip(vel)
            .enumerate()
            .map(|(k, (&(x, y), &v))| P {
                v,
                x,
                y,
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
                    let c = grid.of(q.x, q.y);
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
    pub fn momentum(&self) -> DVec2 {
        self.p.iter().map(|q| q.v).sum()
    }

    /// Positions and scaled velocities indexed by particle id.
    pub fn by_id(&self) -> (Vec<DVec2>, Vec<DVec2>) {
        let n = self.p.len();
        let mut pos = vec![DVec2::ZERO; n];
        let mut vel = vec![DVec2::ZERO; n];
        let u = 1.0 / self.cells.units();
        for q in &self.p {
            let i = q.id as usize;
            pos[i] = DVec2::new(f64::from(q.x) * u, f64::from(q.y) * u);
            vel[i] = q.v;
        }
        (pos, vel)
    }
}

/// Moves a block of particles by `v * step` (`step` = dt in fixed-point units per
/// sigma) and counts them into their new cells.
#[inline]
pub fn stream_block(ps: &mut [P], h: &mut [u32], step: f64, grid: &Cells) {
    for q in ps.iter_mut() {
        // Truncation to u32 is the periodic wrap (modulo 2^32 = one box).
        q.x = q.x.wrapping_add((q.v.x * step) as i64 as u32);
        q.y = q.y.wrapping_add((q.v.y * step) as i64 as u32);
        h[grid.of(q.x, q.y)] += 1;
    }
}

/// The scatter's destination (each index written by one block only).
struct Dst(*mut P);

// SAFETY: the scatter writes disjoint indices from different threads and never reads.
unsafe impl Sync for Dst {}
unsafe impl Send for Dst {}

impl Dst {
    /// # Safety
    /// `k` must be in bounds and written by no other thread.
    #[inline]
    unsafe fn put(&self, k: usize, v: P) {
        unsafe { *self.0.add(k) = v };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sorting_keeps_every_particle_and_orders_them_by_cell() {
        let u = 4_294_967_296.0 / 100.0;
        let pos: Vec<(u32, u32)> = (0..1000)
            .map(|k| {
                (
                    ((k * 37 % 100) as f64 * u) as u32,
                    ((k * 91 % 100) as f64 * u) as u32,
                )
            })
            .collect();
        let vel: Vec<DVec2> = (0..1000)
            .map(|k| DVec2::new((k % 7) as f64 - 3.0, (k % 5) as f64 - 2.0))
            .collect();
        let mut s = State::new(&pos, &vel, 10, 100.0);
        s.stream_and_sort(3.0, 1.0);
        let mut ids: Vec<u32> = s.p.iter().map(|q| q.id).collect();
        ids.sort_unstable();
        assert_eq!(ids, (0..1000).collect::<Vec<u32>>());
        for c in 0..100 {
            for k in s.cells.start[c]..s.cells.start[c + 1] {
                let q = s.p[k as usize];
                assert_eq!(s.cells.of(q.x, q.y), c);
            }
        }
        let (pos, _) = s.by_id();
        assert!(
            pos.iter()
                .all(|p| (0.0..100.0).contains(&p.x) && (0.0..100.0).contains(&p.y))
        );
    }
}
