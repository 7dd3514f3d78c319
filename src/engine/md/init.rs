//! The initial state: a homogeneous random start without overlaps, Gaussian velocities.
//!
//! Owns: how run `seed` turns into positions and velocities. Positions come by random
//! sequential addition (uniform trial positions, rejected on overlap, checked through a
//! scratch cell grid); velocities are Gaussian, with the centre-of-mass velocity removed
//! and scaled so that T(0) = 1 exactly (`<v^2>/2 = d/2`). Written once over [`Vector`].

use super::cells::{Grid, NONE};
use crate::engine::Vector;
#[cfg(test)]
use glam::DVec2;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// The random start could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InitError {
    /// Random sequential addition gave up.
    #[error(
        "could not place {wanted} disks without overlap in a box of side {box_side} \
         (placed {placed}); lower the density"
    )]
    Crowded {
        /// Disks asked for.
        wanted: usize,
        /// Disks placed before giving up.
        placed: usize,
        /// Box side.
        box_side: f64,
    },
}

/// Positions in `[0, L)^d` and velocities of a fresh run.
pub type Start<V> = (Vec<V>, Vec<V>);

/// Positions in `[0, L)^d` and velocities of a fresh run.
pub fn random_start<V: Vector>(n: usize, box_side: f64, seed: u64) -> Result<Start<V>, InitError> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let pos = place(&mut rng, n, box_side)?;
    Ok((pos, velocities(&mut rng, n)))
}

fn place<V: Vector>(rng: &mut Xoshiro256PlusPlus, n: usize, l: f64) -> Result<Vec<V>, InitError> {
    let mut grid = Grid::<V>::new(l, 1.0, n);
    let mut pos = Vec::with_capacity(n);
    let budget = 2000 * n as u64 + 10_000;
    let mut tries = 0u64;
    while pos.len() < n {
        tries += 1;
        if tries > budget {
            return Err(InitError::Crowded {
                wanted: n,
                placed: pos.len(),
                box_side: l,
            });
        }
        let p = V::from_fn(|_| rng.random::<f64>() * l);
        if free(&grid, &pos, p, l) {
            grid.insert(pos.len() as u32, grid.locate(p));
            pos.push(p);
        }
    }
    Ok(pos)
}

/// True if a disk at `p` overlaps none already placed (with a 1e-9 sigma margin).
fn free<V: Vector>(grid: &Grid<V>, pos: &[V], p: V, l: f64) -> bool {
    let half = 0.5 * l;
    for &c in grid.block(grid.locate(p)).as_ref() {
        let mut k = grid.first(c);
        while k != NONE {
            let q = pos[k as usize];
            let d = V::from_fn(|a| super::predict::min_image(q[a] - p[a], l, half));
            if d.length_squared() < (1.0 + 1e-9) * (1.0 + 1e-9) {
                return false;
            }
            k = grid.next(k);
        }
    }
    true
}

fn velocities<V: Vector>(rng: &mut Xoshiro256PlusPlus, n: usize) -> Vec<V> {
    crate::engine::maxwellian(rng, n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn start_has_no_overlap_zero_momentum_and_unit_temperature() {
        let (pos, vel) = random_start::<DVec2>(500, 40.0, 3).expect("dilute start");
        for a in 0..pos.len() {
            for b in 0..a {
                let d = pos[a] - pos[b];
                let dx = crate::engine::md::predict::min_image(d.x, 40.0, 20.0);
                let dy = crate::engine::md::predict::min_image(d.y, 40.0, 20.0);
                assert!(dx * dx + dy * dy >= 1.0, "overlap {a} {b}");
            }
        }
        let p: DVec2 = vel.iter().copied().sum();
        assert!(p.length() < 1e-12);
        let ke: f64 = vel.iter().map(|v| 0.5 * v.length_squared()).sum::<f64>() / 500.0;
        assert!((ke - 1.0).abs() < 1e-14);
    }

    #[test]
    fn too_dense_a_start_is_an_error_not_a_hang() {
        assert!(matches!(
            random_start::<DVec2>(200, 10.0, 1),
            Err(InitError::Crowded { .. })
        ));
    }
}
