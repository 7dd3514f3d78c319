//! The pairs of a frame that are in contact.
//!
//! Owns: finding them from geometry alone. MD snapshots are taken at a collision, so the
//! pair that just collided sits at contact (|r| = sigma within roundoff) in every frame:
//! at N = 1000 that one pair raises g(r) in the first bin visibly. Exporters name the
//! pairs (ids, the smaller first) so that an analysis can leave them out. A pair counts
//! when |r| - sigma < [`TOLERANCE`] (minimum image in the periodic box).

use glam::DVec2;

/// Contact tolerance, in sigma.
pub const TOLERANCE: f64 = 1e-9;

/// The pairs `(i, j)`, i < j, of disks of diameter 1 at `pos` in a periodic box of side
/// `l` whose centres are closer than 1 + [`TOLERANCE`]; sorted.
pub fn contacts(pos: &[DVec2], l: f64) -> Vec<(u32, u32)> {
    // Cells of side at least 1 + tolerance, at least 3 a side (so the 3 x 3 block has no
    // repeated cell).
    let side = ((l / (1.0 + TOLERANCE)).floor() as usize).clamp(1, 4096);
    let mut out = Vec::new();
    if side < 3 {
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                push_if_touching(&mut out, pos, l, i, j);
            }
        }
        return out;
    }
    let cell = |p: DVec2| {
        let c = |x: f64| ((x.rem_euclid(l) / l * side as f64) as usize).min(side - 1);
        (c(p.x), c(p.y))
    };
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); side * side];
    for (k, p) in pos.iter().enumerate() {
        let (x, y) = cell(*p);
        grid[y * side + x].push(k as u32);
    }
    for (k, p) in pos.iter().enumerate() {
        let (x, y) = cell(*p);
        for dy in [side - 1, 0, 1] {
            for dx in [side - 1, 0, 1] {
                let c = ((y + dy) % side) * side + (x + dx) % side;
                for &j in grid[c].iter().filter(|&&j| j as usize > k) {
                    push_if_touching(&mut out, pos, l, k, j as usize);
                }
            }
        }
    }
    out.sort_unstable();
    out
}

fn push_if_touching(out: &mut Vec<(u32, u32)>, pos: &[DVec2], l: f64, i: usize, j: usize) {
    let image = |d: f64| d - l * (d / l).round();
    let d = pos[i] - pos[j];
    let r = DVec2::new(image(d.x), image(d.y)).length();
    if r - 1.0 < TOLERANCE {
        out.push((i as u32, j as u32));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_touching_pair_across_the_boundary_and_nothing_else() {
        let l = 20.0;
        let pos = vec![
            DVec2::new(0.2, 5.0),
            DVec2::new(l - 0.8, 5.0), // touches disk 0 through the boundary
            DVec2::new(10.0, 10.0),
            DVec2::new(11.0 + 1e-6, 10.0), // 1e-6 apart: not in contact
            DVec2::new(3.0, 3.0),
            DVec2::new(3.0, 3.0 + 1.0 - 1e-12), // touching (roundoff overlap)
        ];
        assert_eq!(contacts(&pos, l), vec![(0, 1), (4, 5)]);
        // Tiny boxes take the all-pairs path and agree.
        let small = [DVec2::new(0.5, 0.5), DVec2::new(1.5, 0.5)];
        assert_eq!(contacts(&small, 2.5), vec![(0, 1)]);
    }
}
