//! The neighbour grid: a periodic square lattice of cells, each a doubly linked list.
//!
//! Owns: which cell each disk is in and the per-cell membership lists. Cells are at
//! least one diameter wide and at least three per side, so every disk that can touch
//! disk i within its current cell stay is in the 3x3 block around i's cell.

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

/// Periodic cell grid with O(1) insert, remove and move.
#[derive(Debug, Clone)]
pub struct Grid {
    /// Cells per side.
    pub per_side: u32,
    /// Cell side (sigma).
    pub side: f64,
    head: Vec<u32>,
    next: Vec<u32>,
    prev: Vec<u32>,
    cell_of: Vec<u32>,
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
            next: vec![NONE; particles],
            prev: vec![NONE; particles],
            cell_of: vec![NONE; particles],
        }
    }

    /// Cell coordinates of a position (clamped into the grid).
    pub fn locate(&self, x: f64, y: f64) -> (u32, u32) {
        let m = self.per_side - 1;
        let cx = ((x / self.side).floor().max(0.0) as u32).min(m);
        let cy = ((y / self.side).floor().max(0.0) as u32).min(m);
        (cx, cy)
    }

    /// Index of the cell at coordinates `(cx, cy)`.
    #[inline]
    pub fn index(&self, cx: u32, cy: u32) -> u32 {
        cy * self.per_side + cx
    }

    /// Coordinates of cell `c` (one division; the hot paths use [`Grid::xy`]).
    #[inline]
    pub fn coords(&self, c: u32) -> (u32, u32) {
        (c % self.per_side, c / self.per_side)
    }

    /// Coordinates of the cell disk `i` is in.
    #[inline]
    pub fn xy(&self, i: u32) -> (u32, u32) {
        let p = self.cell_of[i as usize];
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
        self.next[i as usize]
    }

    /// The list heads and links, for tight scanning loops: `heads[c]` is the first disk
    /// of cell `c`, `next[i]` the disk after `i`.
    #[inline]
    pub fn lists(&self) -> (&[u32], &[u32]) {
        (&self.head, &self.next)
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
        let h = self.head[c as usize];
        self.next[i as usize] = h;
        self.prev[i as usize] = NONE;
        if h != NONE {
            self.prev[h as usize] = i;
        }
        self.head[c as usize] = i;
        self.cell_of[i as usize] = (y << 16) | x;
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
        let (p, n) = (self.prev[i as usize], self.next[i as usize]);
        if p == NONE {
            self.head[c as usize] = n;
        } else {
            self.next[p as usize] = n;
        }
        if n != NONE {
            self.prev[n as usize] = p;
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
        let n = self.per_side;
        let (xl, xr) = (self.wrap(cx, -1), self.wrap(cx, 1));
        let rows = [self.wrap(cy, -1) * n, cy * n, self.wrap(cy, 1) * n];
        let mut out = [0; 9];
        for (k, r) in rows.into_iter().enumerate() {
            out[3 * k] = r + xl;
            out[3 * k + 1] = r + cx;
            out[3 * k + 2] = r + xr;
        }
        out
    }

    /// The 3 cells that enter the 3x3 block of disk `i`, which has just moved along `d`.
    #[inline]
    pub fn new_face(&self, i: u32, d: Dir) -> [u32; 3] {
        let (cx, cy) = self.xy(i);
        let n = self.per_side;
        match d {
            Dir::East | Dir::West => {
                let x = self.wrap(cx, if d == Dir::East { 1 } else { -1 });
                [
                    self.wrap(cy, -1) * n + x,
                    cy * n + x,
                    self.wrap(cy, 1) * n + x,
                ]
            }
            Dir::North | Dir::South => {
                let r = self.wrap(cy, if d == Dir::North { 1 } else { -1 }) * n;
                [r + self.wrap(cx, -1), r + cx, r + self.wrap(cx, 1)]
            }
        }
    }

    /// Bytes held per disk and per cell (for the memory report).
    pub fn bytes(&self) -> usize {
        4 * (self.head.len() + 3 * self.next.len())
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
