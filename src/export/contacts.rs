//! The pairs of a frame that are in contact.
//!
//! Owns: finding them from geometry alone. MD snapshots are taken at a collision, so the
//! pair that just collided sits at contact (|r| = sigma within roundoff) in every frame:
//! at N = 1000 that one pair raises g(r) in the first bin visibly. Exporters name the
//! pairs (ids, the smaller first) so that an analysis can leave them out. A pair counts
//! when |r| - sigma < [`TOLERANCE`] (minimum image in the periodic box), disks or
//! spheres alike.

use crate::engine::Vector;

/// Contact tolerance, in sigma.
pub const TOLERANCE: f64 = 1e-9;

/// The pairs `(i, j)`, i < j, of disks or spheres of diameter 1 at `pos` in a periodic
/// box of side `l` (a square or a cube) whose centres are closer than 1 + [`TOLERANCE`];
/// sorted. Cells of side at least 1 + tolerance, at most about one per particle (so a
/// sparse box costs no more memory than its particles), linked by a head per cell and a
/// next per particle; each particle looks at the 3^d cells around its own.
pub fn contacts<V: Vector>(pos: &[V], l: f64) -> Vec<(u32, u32)> {
    let d = V::D;
    let by_size = (l / (1.0 + TOLERANCE)).floor() as usize;
    let per_side = match d {
        2 => (pos.len() as f64).sqrt(),
        _ => (pos.len() as f64).cbrt(),
    };
    let side = by_size.min(per_side.ceil() as usize).max(1);
    let mut out = Vec::new();
    if side < 3 {
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                push_if_touching(&mut out, pos, l, i, j);
            }
        }
        return out;
    }
    // Cell coordinates, axis 0 first; a cell's number is sum c_k side^k.
    let coords = |p: V| -> [usize; 3] {
        let mut c = [0; 3];
        for (k, ck) in c.iter_mut().enumerate().take(d) {
            *ck = ((p[k].rem_euclid(l) / l * side as f64) as usize).min(side - 1);
        }
        c
    };
    let number = |c: [usize; 3]| (0..d).rev().fold(0, |acc, k| acc * side + c[k]);
    let mut head = vec![u32::MAX; side.pow(d as u32)];
    let mut next = vec![u32::MAX; pos.len()];
    for (k, p) in pos.iter().enumerate() {
        next[k] = std::mem::replace(&mut head[number(coords(*p))], k as u32);
    }
    // The 3^d neighbour offsets (side - 1 is -1 modulo side).
    let offsets: Vec<[usize; 3]> = (0..3usize.pow(d as u32))
        .map(|m| {
            let mut o = [0; 3];
            for (k, ok) in o.iter_mut().enumerate().take(d) {
                *ok = [side - 1, 0, 1][m / 3usize.pow(k as u32) % 3];
            }
            o
        })
        .collect();
    for (k, p) in pos.iter().enumerate() {
        let c = coords(*p);
        for o in &offsets {
            let mut at = [0; 3];
            for a in 0..d {
                at[a] = (c[a] + o[a]) % side;
            }
            let mut j = head[number(at)];
            while j != u32::MAX {
                if j as usize > k {
                    push_if_touching(&mut out, pos, l, k, j as usize);
                }
                j = next[j as usize];
            }
        }
    }
    out.sort_unstable();
    out
}

fn push_if_touching<V: Vector>(out: &mut Vec<(u32, u32)>, pos: &[V], l: f64, i: usize, j: usize) {
    let image = |d: f64| d - l * (d / l).round();
    let d = pos[i] - pos[j];
    let r = V::from_fn(|k| image(d[k])).length();
    if r - 1.0 < TOLERANCE {
        out.push((i as u32, j as u32));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DVec2, DVec3};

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

    #[test]
    fn finds_touching_spheres_across_faces_edges_and_corners_on_the_3d_grid() {
        let l = 10.0;
        let mut pos: Vec<DVec3> = (0..30)
            .map(|k| {
                DVec3::new(
                    3.0 + 0.2 * k as f64,
                    1.5 * (k % 5) as f64 + 2.0,
                    5.0 + 0.1 * k as f64,
                )
            })
            .collect();
        // Across the z face, and across the corner (all three axes at once).
        pos[0] = DVec3::new(4.0, 4.0, 0.3);
        pos[1] = DVec3::new(4.0, 4.0, l - 0.7);
        let s = 1.0 / 3f64.sqrt();
        pos[2] = DVec3::new(0.1, 0.1, 0.1);
        pos[3] = DVec3::new(0.1 - s, 0.1 - s, 0.1 - s).map(|x| x.rem_euclid(l));
        // 1e-6 apart: not in contact.
        pos[4] = DVec3::new(8.0, 8.0, 8.0);
        pos[5] = DVec3::new(8.0, 9.0 + 1e-6, 8.0);
        let brute: Vec<(u32, u32)> = (0..pos.len())
            .flat_map(|i| (i + 1..pos.len()).map(move |j| (i, j)))
            .filter(|&(i, j)| {
                let d = (pos[i] - pos[j]).map(|x| x - l * (x / l).round());
                d.length() - 1.0 < TOLERANCE
            })
            .map(|(i, j)| (i as u32, j as u32))
            .collect();
        let got = contacts(&pos, l);
        assert!(got.contains(&(0, 1)) && got.contains(&(2, 3)), "{got:?}");
        assert!(!got.contains(&(4, 5)), "{got:?}");
        assert_eq!(got, brute);
    }
}
