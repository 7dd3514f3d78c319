//! The neighbour grid: a periodic square (cubic) lattice of cells, each a singly linked
//! list, in `V::D` dimensions.
//!
//! Owns: which cell each disk is in, the per-cell membership lists, and the order in
//! which disks are renumbered ([`Grid::cell_order`]: row by row of cells, the last axis
//! slowest). Cells are at least one diameter wide and at least three per side, so every
//! disk that can touch disk i within its current cell stay is in the 3^D block around
//! i's cell. A cell holds about one disk, so removal walks its list from the head
//! instead of keeping back links. The code is written once over [`Vector`]; for disks
//! it does what the 2D grid always did, in the same order.

use crate::engine::Vector;
use crate::engine::space::Cells;
use std::marker::PhantomData;

/// Sentinel for "no disk" in the linked lists.
pub const NONE: u32 = u32::MAX;

/// Direction of a cell crossing: along `axis`, towards + (`up`) or -.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dir {
    /// The axis, 0..D.
    pub axis: u8,
    /// Towards larger coordinates.
    pub up: bool,
}

/// A disk's cell (coordinates packed [`Grid::BITS`] bits an axis, axis 0 lowest) and
/// the next disk of that cell's list.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Member {
    /// Packed cell coordinates.
    pub cell: u32,
    /// Next disk of the same cell, or [`NONE`].
    pub next: u32,
}

/// Periodic cell grid with O(1) insert and move (removal walks one short list).
#[derive(Debug, Clone)]
pub struct Grid<V: Vector> {
    /// Cells per side.
    pub per_side: u32,
    /// Cell side (sigma).
    pub side: f64,
    head: Vec<u32>,
    members: Vec<Member>,
    _dim: PhantomData<V>,
}

impl<V: Vector> Grid<V> {
    /// Bits of one packed coordinate: 16 for disks, 10 for spheres.
    pub const BITS: u32 = 32 / V::D as u32;
    const MASK: u32 = (1 << Self::BITS) - 1;

    /// A grid over a box of side `box_side` with cells of about `target` sigma
    /// (rounded so that a whole number fits; at least 3 and at most 2^BITS per side).
    pub fn new(box_side: f64, target: f64, particles: usize) -> Self {
        let per_side = ((box_side / target).floor() as u32).clamp(3, Self::MASK + 1);
        let cells = (0..V::D).fold(1usize, |c, _| c * per_side as usize);
        Self {
            per_side,
            side: box_side / per_side as f64,
            head: vec![NONE; cells],
            members: vec![
                Member {
                    cell: NONE,
                    next: NONE
                };
                particles
            ],
            _dim: PhantomData,
        }
    }

    /// Packed cell coordinates of a position (clamped into the grid).
    pub fn locate(&self, r: V) -> u32 {
        let m = self.per_side - 1;
        (0..V::D).fold(0, |p, a| {
            let c = ((r[a] / self.side).floor().max(0.0) as u32).min(m);
            p | c << (a as u32 * Self::BITS)
        })
    }

    /// Coordinate `a` of packed cell `p`.
    #[inline]
    pub fn coord(p: u32, a: usize) -> u32 {
        (p >> (a as u32 * Self::BITS)) & Self::MASK
    }

    /// Index of the cell at packed coordinates `p`, row by row (axis 0 fastest). (For
    /// disks, numbering strips of 8 rows column by column instead cost 7 % at N = 4000
    /// and gained nothing measurable at N = 256000.)
    #[inline]
    pub fn index(&self, p: u32) -> u32 {
        (0..V::D)
            .rev()
            .fold(0, |i, a| i * self.per_side + Self::coord(p, a))
    }

    /// Packed coordinates of the cell disk `i` is in.
    #[inline]
    pub fn cell_of(&self, i: u32) -> u32 {
        self.members[i as usize].cell
    }

    /// First disk of cell `c`'s list, or [`NONE`].
    #[inline]
    pub fn first(&self, c: u32) -> u32 {
        self.head[c as usize]
    }

    /// Disk after `i` in its cell's list, or [`NONE`].
    #[inline]
    pub fn next(&self, i: u32) -> u32 {
        self.members[i as usize].next
    }

    /// The list heads and links, for tight scanning loops: `heads[c]` is the first disk
    /// of cell `c`, `members[i].next` the disk after `i`.
    #[inline]
    pub fn lists(&self) -> (&[u32], &[Member]) {
        (&self.head, &self.members)
    }

    /// Puts disk `i` (currently in no cell) into the cell at packed coordinates `p`.
    #[inline]
    pub fn insert(&mut self, i: u32, p: u32) {
        let c = self.index(p);
        self.members[i as usize] = Member {
            cell: p,
            next: self.head[c as usize],
        };
        self.head[c as usize] = i;
    }

    /// Moves disk `i` one cell along `d`; returns whether it wrapped around the box.
    #[inline]
    pub fn shift(&mut self, i: u32, d: Dir) -> bool {
        let p = self.cell_of(i);
        let a = d.axis as usize;
        let (c, m) = (Self::coord(p, a), self.per_side - 1);
        let (n, wrapped) = match (d.up, c) {
            (true, c) if c == m => (0, true),
            (true, c) => (c + 1, false),
            (false, 0) => (m, true),
            (false, c) => (c - 1, false),
        };
        let sh = a as u32 * Self::BITS;
        let q = (p & !(Self::MASK << sh)) | n << sh;
        self.unlink(i, self.index(p));
        self.insert(i, q);
        wrapped
    }

    #[inline]
    fn unlink(&mut self, i: u32, c: u32) {
        let n = self.members[i as usize].next;
        let mut k = self.head[c as usize];
        if k == i {
            self.head[c as usize] = n;
            return;
        }
        while self.members[k as usize].next != i {
            k = self.members[k as usize].next;
        }
        self.members[k as usize].next = n;
    }

    /// Every disk, cell by cell in index order (see [`Grid::index`]), each cell in list
    /// order. Disks near in space come out near in this order.
    pub fn cell_order(&self) -> Vec<u32> {
        let mut out = Vec::with_capacity(self.members.len());
        for &h in &self.head {
            let mut k = h;
            while k != NONE {
                out.push(k);
                k = self.members[k as usize].next;
            }
        }
        out
    }

    /// Renumbers the disks as [`super::state::Disks::permute`] does, keeping every
    /// list's order.
    pub fn permute(&mut self, order: &[u32], inv: &[u32]) {
        let map = |k: u32| if k == NONE { NONE } else { inv[k as usize] };
        for h in &mut self.head {
            *h = map(*h);
        }
        super::state::gather(&mut self.members, order);
        for m in &mut self.members {
            m.next = map(m.next);
        }
    }

    /// Wrapped coordinate `c + off` for `off` in -1..=1.
    #[inline]
    pub fn wrap(&self, c: u32, off: i32) -> u32 {
        let x = c as i32 + off;
        let n = self.per_side as i32;
        (if x < 0 {
            x + n
        } else if x >= n {
            x - n
        } else {
            x
        }) as u32
    }

    /// Per axis, the index contributions of the coordinates -1, 0, +1 around `p`.
    #[inline]
    fn parts(&self, p: u32) -> [[u32; 3]; 3] {
        let mut out = [[0; 3]; 3];
        let mut stride = 1;
        for (a, part) in out.iter_mut().enumerate().take(V::D) {
            let c = Self::coord(p, a);
            *part = [
                self.wrap(c, -1) * stride,
                c * stride,
                self.wrap(c, 1) * stride,
            ];
            stride *= self.per_side;
        }
        out
    }

    /// The 3^D cells of the block around the cell of disk `i`.
    #[inline]
    pub fn block_of(&self, i: u32) -> <V as Cells>::Block {
        self.block(self.cell_of(i))
    }

    /// The 3^D cells of the block around packed cell `p`, axis 0 fastest.
    #[inline]
    pub fn block(&self, p: u32) -> <V as Cells>::Block {
        let parts = self.parts(p);
        let mut out = <V as Cells>::Block::default();
        for (k, o) in out.as_mut().iter_mut().enumerate() {
            let mut r = k;
            let mut idx = 0;
            for part in parts.iter().take(V::D) {
                idx += part[r % 3];
                r /= 3;
            }
            *o = idx;
        }
        out
    }

    /// The 3^(D-1) cells that enter the block of disk `i`, which has just moved along
    /// `d`, the remaining axes in block order.
    #[inline]
    pub fn new_face(&self, i: u32, d: Dir) -> <V as Cells>::Face {
        let parts = self.parts(self.cell_of(i));
        let a = d.axis as usize;
        let fixed = parts[a][if d.up { 2 } else { 0 }];
        let mut out = <V as Cells>::Face::default();
        for (k, o) in out.as_mut().iter_mut().enumerate() {
            let mut r = k;
            let mut idx = fixed;
            for (b, part) in parts.iter().enumerate().take(V::D) {
                if b != a {
                    idx += part[r % 3];
                    r /= 3;
                }
            }
            *o = idx;
        }
        out
    }

    /// Bytes held per disk and per cell (for the memory report).
    pub fn bytes(&self) -> usize {
        4 * self.head.len() + size_of::<Member>() * self.members.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DVec2, DVec3};

    type G2 = Grid<DVec2>;
    const EAST: Dir = Dir { axis: 0, up: true };
    const WEST: Dir = Dir { axis: 0, up: false };
    const NORTH: Dir = Dir { axis: 1, up: true };

    fn xy(x: u32, y: u32) -> u32 {
        y << 16 | x
    }

    #[test]
    fn lists_follow_inserts_moves_and_removes() {
        let mut g = G2::new(10.0, 2.0, 4);
        assert_eq!(g.per_side, 5);
        for i in 0..4 {
            g.insert(i, 0);
        }
        g.unlink(2, 0);
        assert_eq!(list(&g, 0), vec![3, 1, 0]);
        assert!(g.shift(3, WEST));
        assert_eq!(g.cell_of(3), xy(4, 0));
        assert!(!g.shift(3, NORTH));
        assert_eq!(g.cell_of(3), xy(4, 1));
    }

    #[test]
    fn numbering_is_a_bijection() {
        for side in [3.0, 7.0, 8.0, 19.0, 40.0] {
            let g = G2::new(side, 1.0, 1);
            let n = g.per_side;
            let mut seen = vec![false; (n * n) as usize];
            for y in 0..n {
                for x in 0..n {
                    let c = g.index(xy(x, y));
                    assert_eq!(c, y * n + x, "side {side}");
                    assert!(!std::mem::replace(&mut seen[c as usize], true));
                }
            }
        }
        let g = Grid::<DVec3>::new(7.0, 1.0, 1);
        let mut seen = vec![false; 343];
        for z in 0..7 {
            for y in 0..7 {
                for x in 0..7 {
                    let c = g.index(z << 20 | y << 10 | x);
                    assert_eq!(c, (z * 7 + y) * 7 + x);
                    assert!(!std::mem::replace(&mut seen[c as usize], true));
                }
            }
        }
    }

    #[test]
    fn renumbering_keeps_each_cell_list_in_order() {
        let mut g = G2::new(10.0, 2.0, 6);
        for (i, (x, y)) in [(2, 1), (3, 0), (2, 1), (0, 0), (3, 0), (2, 1)]
            .into_iter()
            .enumerate()
        {
            g.insert(i as u32, xy(x, y));
        }
        let order = g.cell_order();
        let mut inv = vec![0; 6];
        for (s, &o) in order.iter().enumerate() {
            inv[o as usize] = s as u32;
        }
        let before: Vec<Vec<u32>> = (0..25).map(|c| list(&g, c)).collect();
        g.permute(&order, &inv);
        for (c, old) in before.iter().enumerate() {
            let mapped: Vec<u32> = old.iter().map(|&k| inv[k as usize]).collect();
            assert_eq!(list(&g, c as u32), mapped);
        }
        // Renumbered in cell order: each list is a run of consecutive slots.
        assert_eq!(g.cell_order(), (0..6).collect::<Vec<u32>>());
    }

    fn list<V: Vector>(g: &Grid<V>, c: u32) -> Vec<u32> {
        let mut out = vec![];
        let mut k = g.first(c);
        while k != NONE {
            out.push(k);
            k = g.next(k);
        }
        out
    }

    #[test]
    fn the_2d_block_is_rows_of_three_from_below() {
        let g = G2::new(20.0, 2.0, 1);
        assert_eq!(g.wrap(0, -1), 9);
        let b = g.block(xy(0, 5));
        let want = [49, 40, 41, 59, 50, 51, 69, 60, 61];
        assert_eq!(b, want);
    }

    #[test]
    fn new_face_cells_are_the_ones_entering_the_block() {
        fn check<V: Vector>(g: &mut Grid<V>, start: u32, d: Dir) {
            g.insert(0, start);
            let old: Vec<u32> = g.block_of(0).as_ref().to_vec();
            g.shift(0, d);
            let new = g.block_of(0);
            let mut entering: Vec<u32> = new
                .as_ref()
                .iter()
                .copied()
                .filter(|x| !old.contains(x))
                .collect();
            let mut face = g.new_face(0, d).as_ref().to_vec();
            face.sort();
            entering.sort();
            assert_eq!(face, entering, "{d:?}");
            g.unlink(0, g.index(g.cell_of(0)));
        }
        let mut g = G2::new(20.0, 2.0, 1);
        for d in [EAST, WEST, NORTH, Dir { axis: 1, up: false }] {
            check(&mut g, xy(4, 5), d);
            check(&mut g, xy(9, 0), d);
        }
        let mut g = Grid::<DVec3>::new(10.0, 2.0, 1);
        for axis in 0..3 {
            for up in [true, false] {
                check(&mut g, 1 << 20 | 4 << 10 | 2, Dir { axis, up });
                check(&mut g, 4 << 20 | 4, Dir { axis, up });
            }
        }
        assert_eq!(g.block(0).len(), 27);
    }
}
