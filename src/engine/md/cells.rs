//! The neighbour grid: a periodic square lattice of cells, each a singly linked list.
//!
//! Owns: which cell each disk is in, the per-cell membership lists, and the order in
//! which disks are renumbered ([`Grid::cell_order`]: row by row of cells). Cells are at least one diameter
//! wide and at least three per side, so every disk that can touch disk i within its
//! current cell stay is in the 3x3 block around i's cell. A cell holds about one disk,
//! so removal walks its list from the head instead of keeping back links.

/// Sentinel for "no disk" in the linked lists.
pub const NONE: u32 = u32::MAX;

/// Direction of a cell crossing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Dir {
    /// Towards +x.
    East = 0,
    /// Towards -x.
    West = 1,
    /// Towards +y.
    North = 2,
    /// Towards -y.
    South = 3,
}

/// A disk's cell (packed `y << 16 | x`) and the next disk of that cell's list.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Member {
    /// Packed cell coordinates.
    pub cell: u32,
    /// Next disk of the same cell, or [`NONE`].
    pub next: u32,
}

/// Periodic cell grid with O(1) insert and move (removal walks one short list).
#[derive(Debug, Clone)]
pub struct Grid {
    /// Cells per side.
    pub per_side: u32,
    /// Cell side (sigma).
    pub side: f64,
    head: Vec<u32>,
    members: Vec<Member>,
}

impl Grid {
    /// A grid over a box of side `box_side` with cells of about `target` sigma
    /// (rounded so that a whole number fits; at least 3 per side).
    pub fn new(box_side: f64, target: f64, particles: usize) -> Self {
        let per_side = ((box_side / target).floor() as u32).max(3);
        let cells = (per_side as usize) * (per_side as usize);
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
        }
    }

    /// Cell coordinates of a position (clamped into the grid).
    pub fn locate(&self, x: f64, y: f64) -> (u32, u32) {
        let m = self.per_side - 1;
        let cx = ((x / self.side).floor().max(0.0) as u32).min(m);
        let cy = ((y / self.side).floor().max(0.0) as u32).min(m);
        (cx, cy)
    }

    /// Index of the cell at coordinates `(cx, cy)`, row by row. (Numbering strips of 8
    /// rows column by column instead cost 7 % at N = 4000 and gained nothing measurable
    /// at N = 256000.)
    #[inline]
    pub fn index(&self, cx: u32, cy: u32) -> u32 {
        cy * self.per_side + cx
    }

    /// Coordinates of cell `c` (divisions; the hot paths use [`Grid::xy`]).
    #[inline]
    pub fn coords(&self, c: u32) -> (u32, u32) {
        (c % self.per_side, c / self.per_side)
    }

    /// Coordinates of the cell disk `i` is in.
    #[inline]
    pub fn xy(&self, i: u32) -> (u32, u32) {
        let p = self.members[i as usize].cell;
        (p & 0xffff, p >> 16)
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

    /// Puts disk `i` (currently in no cell) into cell `c`.
    pub fn insert(&mut self, i: u32, c: u32) {
        let (x, y) = self.coords(c);
        self.insert_xy(i, x, y);
    }

    /// Puts disk `i` (currently in no cell) into the cell at `(x, y)`.
    #[inline]
    pub fn insert_xy(&mut self, i: u32, x: u32, y: u32) {
        let c = self.index(x, y);
        self.members[i as usize] = Member {
            cell: (y << 16) | x,
            next: self.head[c as usize],
        };
        self.head[c as usize] = i;
    }

    /// Cell coordinate one step along `d` from `(cx, cy)`, wrapped, and whether the
    /// step crossed the periodic boundary.
    #[inline]
    pub fn step(&self, cx: u32, cy: u32, d: Dir) -> (u32, u32, bool) {
        let m = self.per_side - 1;
        match d {
            Dir::East if cx == m => (0, cy, true),
            Dir::East => (cx + 1, cy, false),
            Dir::West if cx == 0 => (m, cy, true),
            Dir::West => (cx - 1, cy, false),
            Dir::North if cy == m => (cx, 0, true),
            Dir::North => (cx, cy + 1, false),
            Dir::South if cy == 0 => (cx, m, true),
            Dir::South => (cx, cy - 1, false),
        }
    }

    /// Moves disk `i` one cell along `d`; returns whether it wrapped around the box.
    #[inline]
    pub fn shift(&mut self, i: u32, d: Dir) -> bool {
        let (cx, cy) = self.xy(i);
        let (nx, ny, wrapped) = self.step(cx, cy, d);
        self.unlink(i, self.index(cx, cy));
        self.insert_xy(i, nx, ny);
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

    /// The 9 cells of the 3x3 block around the cell of disk `i`.
    #[inline]
    pub fn block_of(&self, i: u32) -> [u32; 9] {
        let (cx, cy) = self.xy(i);
        self.block_xy(cx, cy)
    }

    /// The 9 cells of the 3x3 block around cell `c`.
    pub fn block(&self, c: u32) -> [u32; 9] {
        let (cx, cy) = self.coords(c);
        self.block_xy(cx, cy)
    }

    #[inline]
    fn block_xy(&self, cx: u32, cy: u32) -> [u32; 9] {
        let (xl, xr) = (self.wrap(cx, -1), self.wrap(cx, 1));
        let rows = [self.wrap(cy, -1), cy, self.wrap(cy, 1)];
        let mut out = [0; 9];
        for (k, y) in rows.into_iter().enumerate() {
            out[3 * k] = self.index(xl, y);
            out[3 * k + 1] = self.index(cx, y);
            out[3 * k + 2] = self.index(xr, y);
        }
        out
    }

    /// The 3 cells that enter the 3x3 block of disk `i`, which has just moved along `d`.
    #[inline]
    pub fn new_face(&self, i: u32, d: Dir) -> [u32; 3] {
        let (cx, cy) = self.xy(i);
        match d {
            Dir::East | Dir::West => {
                let x = self.wrap(cx, if d == Dir::East { 1 } else { -1 });
                [
                    self.index(x, self.wrap(cy, -1)),
                    self.index(x, cy),
                    self.index(x, self.wrap(cy, 1)),
                ]
            }
            Dir::North | Dir::South => {
                let y = self.wrap(cy, if d == Dir::North { 1 } else { -1 });
                [
                    self.index(self.wrap(cx, -1), y),
                    self.index(cx, y),
                    self.index(self.wrap(cx, 1), y),
                ]
            }
        }
    }

    /// Bytes held per disk and per cell (for the memory report).
    pub fn bytes(&self) -> usize {
        4 * self.head.len() + size_of::<Member>() * self.members.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_follow_inserts_moves_and_removes() {
        let mut g = Grid::new(10.0, 2.0, 4);
        assert_eq!(g.per_side, 5);
        for i in 0..4 {
            g.insert(i, 0);
        }
        g.unlink(2, 0);
        let mut seen = vec![];
        let mut k = g.first(0);
        while k != NONE {
            seen.push(k);
            k = g.next(k);
        }
        assert_eq!(seen, vec![3, 1, 0]);
        assert!(g.shift(3, Dir::West));
        assert_eq!(g.xy(3), (4, 0));
        assert!(!g.shift(3, Dir::North));
        assert_eq!(g.xy(3), (4, 1));
    }

    #[test]
    fn numbering_is_a_bijection() {
        for side in [3.0, 7.0, 8.0, 19.0, 40.0] {
            let g = Grid::new(side, 1.0, 1);
            let n = g.per_side;
            let mut seen = vec![false; (n * n) as usize];
            for y in 0..n {
                for x in 0..n {
                    let c = g.index(x, y);
                    assert_eq!(g.coords(c), (x, y), "side {side}");
                    assert!(!std::mem::replace(&mut seen[c as usize], true));
                }
            }
        }
    }

    #[test]
    fn renumbering_keeps_each_cell_list_in_order() {
        let mut g = Grid::new(10.0, 2.0, 6);
        for (i, c) in [(0, 7), (1, 3), (2, 7), (3, 0), (4, 3), (5, 7)] {
            g.insert(i, c);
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

    fn list(g: &Grid, c: u32) -> Vec<u32> {
        let mut out = vec![];
        let mut k = g.first(c);
        while k != NONE {
            out.push(k);
            k = g.next(k);
        }
        out
    }

    #[test]
    fn new_face_cells_are_the_ones_entering_the_block() {
        let g = Grid::new(20.0, 2.0, 1);
        assert_eq!(g.wrap(0, -1), 9);
        let mut g = g;
        g.insert(0, g.index(4, 5));
        let old: Vec<u32> = g.block_of(0).to_vec();
        g.shift(0, Dir::East);
        let new = g.block_of(0);
        let entering: Vec<u32> = new.iter().copied().filter(|x| !old.contains(x)).collect();
        let mut face = g.new_face(0, Dir::East).to_vec();
        face.sort();
        let mut e = entering.clone();
        e.sort();
        assert_eq!(face, e);
    }
}
