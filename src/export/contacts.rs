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
/// `l` whose centres are closer than 1 + [`TOLERANCE`]; sorted. Cells of side at least
/// 1 + tolerance, at most about one per disk (so a sparse box costs no more memory than
/// its disks), linked by a head per cell and a next per disk.
pub fn contacts(pos: &[DVec2], l: f64) -> Vec<(u32, u32)> {
    let by_size = (l / (1.0 + TOLERANCE)).floor() as usize;
    let side = by_size
        .min((pos.len() as f64).sqrt().ceil() as usize)
        .max(1);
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
    let mut head = vec![u32::MAX; side * side];
    let mut next = vec![u32::MAX; pos.len()];
    for (k, p) in pos.iter().enumerate() {
        let (x, y) = cell(*p);
        next[k] = std::mem::replace(&mut head[y * side + x], k as u32);
    }
    for (k, p) in pos.iter().enumerate() {
        let (x, y) = cell(*p);
        for dy in [side - 1, 0, 1] {
            for dx in [side - 1, 0, 1] {
                let mut j = head[((y + dy) % side) * side + (x + dx) % side];
                while j != u32::MAX {
                    if j as usize > k {
                        push_if_touching(&mut out, pos, l, k, j as usize);
                    }
                    j = next[j as usize];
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
        // A sparse box (the paper's n = 0.0125 is L = 2263 for N = 64000) uses about one
        // cell per disk, and still finds the pair.
        let mut sparse: Vec<DVec2> = (0..20)
            .map(|k| DVec2::new(100.0 * k as f64, 50.0))
            .collect();
        sparse.push(DVec2::new(2262.5, 50.0)); // touches disk 0 through the boundary
        assert_eq!(contacts(&sparse, 2263.0), vec![(0, 20)]);
    }
}
