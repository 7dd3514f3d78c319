//! Density and flow maps of one snapshot, for the field figures.
//!
//! Owns: binning a snapshot into a square grid of counts and velocity sums — from its
//! particles (any grid) or from its 30 x 30 cell sums — and the two fields drawn from
//! them: the density n / n_H, and the vorticity of the momentum density j = n u,
//! w = dj_y/dx - dj_x/dy (central differences, periodic), which is defined in empty
//! cells too. Velocities are divided by the snapshot's own v0 = sqrt(<v^2>), so maps of
//! a cooling gas stay comparable; w is in units of n_H v0 / lambda_H.

use super::fields::CellSums;
use glam::DVec2;

/// Most cells per side of a fine map (the paper boxes need 80).
pub const MAX_SIDE: usize = 200;
/// Most panels in a strip figure.
pub const STRIP_PANELS: usize = 7;

/// One snapshot on one grid.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldMap {
    /// Tau of the snapshot.
    pub tau: f64,
    /// Cells per side.
    pub side: usize,
    /// Particles per cell, row by row (y major).
    pub count: Vec<f32>,
    /// Sum of v / v0 per cell.
    pub flow: Vec<[f32; 2]>,
    /// Mean free path lambda_H over the cell side.
    pub cells_per_lambda: f64,
    /// The vorticity magnitude |curl j| per cell where it comes precomputed (the slice
    /// and projection of a 3D snapshot, [`super::maps3`]); None for disks, whose
    /// vorticity is the signed scalar of [`FieldMap::vorticity`].
    pub magnitude: Option<Vec<f32>>,
}

/// Cells per side for maps of about one lambda_H = 1 / (2 sqrt 2 n) per cell.
pub fn fine_side(box_side: f64, density: f64) -> usize {
    let lambda = 1.0 / (2.0 * 2f64.sqrt() * density);
    let s = (box_side / lambda).round();
    if s.is_finite() {
        (s as usize).clamp(super::fields::GRID, MAX_SIDE)
    } else {
        super::fields::GRID
    }
}

impl FieldMap {
    /// Bins particles at positions `pos` (inside a box of side `l`) with velocities `vel`;
    /// `density` is the scene's (a DSMC particle may stand for several disks, so it is
    /// not the particles per area), which sets lambda_H.
    pub fn of_particles(
        tau: f64,
        pos: &[DVec2],
        vel: &[DVec2],
        (l, density): (f64, f64),
        side: usize,
    ) -> Self {
        let n = pos.len().max(1) as f64;
        let v0 = (vel.iter().map(|v| v.length_squared()).sum::<f64>() / n).sqrt();
        let inv = if v0 > 0.0 { 1.0 / v0 } else { 0.0 };
        let mut m = Self::empty(tau, side, l, density);
        let cell = |x: f64| ((x / l * side as f64).floor().max(0.0) as usize).min(side - 1);
        for (r, v) in pos.iter().zip(vel) {
            let c = cell(r.y) * side + cell(r.x);
            m.count[c] += 1.0;
            m.flow[c][0] += (v.x * inv) as f32;
            m.flow[c][1] += (v.y * inv) as f32;
        }
        m
    }

    /// A map of the cell sums of a reduced snapshot (their own grid); `density` as for
    /// [`FieldMap::of_particles`].
    pub fn of_cells(tau: f64, sums: &CellSums, (l, density): (f64, f64)) -> Self {
        let side = (sums.count.len() as f64).sqrt().round() as usize;
        let n: f64 = sums.count.iter().sum();
        let v0 = (sums.sum_v2.iter().sum::<f64>() / n.max(1.0)).sqrt();
        let inv = if v0 > 0.0 { 1.0 / v0 } else { 0.0 };
        let mut m = Self::empty(tau, side, l, density);
        for (k, (&c, p)) in sums.count.iter().zip(&sums.sum_v).enumerate() {
            m.count[k] = c as f32;
            m.flow[k] = [(p.x * inv) as f32, (p.y * inv) as f32];
        }
        m
    }

    fn empty(tau: f64, side: usize, l: f64, density: f64) -> Self {
        let lambda = 1.0 / (2.0 * 2f64.sqrt() * density);
        Self {
            tau,
            side,
            count: vec![0.0; side * side],
            flow: vec![[0.0; 2]; side * side],
            cells_per_lambda: lambda / (l / side as f64),
            magnitude: None,
        }
    }

    fn mean_count(&self) -> f64 {
        let n: f64 = self.count.iter().map(|&c| f64::from(c)).sum();
        (n / self.count.len() as f64).max(f64::MIN_POSITIVE)
    }

    /// n / n_H per cell.
    pub fn density(&self) -> Vec<f64> {
        let m = self.mean_count();
        self.count.iter().map(|&c| f64::from(c) / m).collect()
    }

    /// j / (n_H v0) per cell.
    pub fn momentum(&self) -> Vec<DVec2> {
        let m = self.mean_count();
        let f = |p: [f32; 2]| DVec2::new(f64::from(p[0]), f64::from(p[1])) / m;
        self.flow.iter().map(|&p| f(p)).collect()
    }

    /// The vorticity of j per cell, in units of n_H v0 / lambda_H: signed for disks, its
    /// magnitude for a view of a 3D snapshot.
    pub fn vorticity(&self) -> Vec<f64> {
        if let Some(m) = &self.magnitude {
            return m.iter().map(|&w| f64::from(w)).collect();
        }
        let (s, j) = (self.side, self.momentum());
        let at = |x: usize, y: usize| j[(y % s) * s + (x % s)];
        let mut w = vec![0.0; s * s];
        for y in 0..s {
            for x in 0..s {
                let djy = at(x + 1, y).y - at(x + s - 1, y).y;
                let djx = at(x, y + 1).x - at(x, y + s - 1).x;
                // Central differences over two cells, in units of lambda_H.
                w[y * s + x] = 0.5 * (djy - djx) * self.cells_per_lambda;
            }
        }
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_uniform_rotation_has_uniform_vorticity() {
        // A homogeneous gas in solid rotation about the centre, u = W (-y, x): the
        // vorticity of j = n u is 2 W n, except across the periodic seam.
        let (l, side) = (40.0, 20);
        let mut pos = Vec::new();
        for y in 0..200 {
            for x in 0..200 {
                pos.push(DVec2::new((x as f64 + 0.5) * 0.2, (y as f64 + 0.5) * 0.2));
            }
        }
        let w = 0.01;
        let vel: Vec<DVec2> = pos
            .iter()
            .map(|r| {
                let d = *r - DVec2::splat(l / 2.0);
                DVec2::new(-w * d.y, w * d.x)
            })
            .collect();
        let m = FieldMap::of_particles(0.0, &pos, &vel, (l, 25.0), side);
        assert!(m.density().iter().all(|&d| (d - 1.0).abs() < 1e-12));
        let v0 = (vel.iter().map(|v| v.length_squared()).sum::<f64>() / pos.len() as f64).sqrt();
        // 2 W / v0 per sigma, times lambda_H (n = 25: lambda_H = 1 / (2 sqrt 2 * 25)).
        let want = 2.0 * w / v0 / (2.0 * 2f64.sqrt() * 25.0);
        let omega = m.vorticity();
        for y in 2..side - 2 {
            for x in 2..side - 2 {
                let got = omega[y * side + x];
                assert!(
                    (got / want - 1.0).abs() < 1e-4,
                    "{got} vs {want} at {x},{y}"
                );
            }
        }
    }

    #[test]
    fn vorticity_does_not_depend_on_how_many_particles_stand_for_the_gas() {
        // The same solid rotation sampled by 100^2 and 300^2 particles (a DSMC particle
        // stands for several disks): the scene density, not the count, sets lambda_H.
        let (l, w) = (30.0, 0.02);
        let flow = |k: usize| {
            let pos: Vec<DVec2> = (0..k * k)
                .map(|i| DVec2::new((i % k) as f64 + 0.5, (i / k) as f64 + 0.5) * (l / k as f64))
                .collect();
            let vel: Vec<DVec2> = pos
                .iter()
                .map(|r| DVec2::new(-w * (r.y - 15.0), w * (r.x - 15.0)))
                .collect();
            FieldMap::of_particles(0.0, &pos, &vel, (l, 0.05), 10).vorticity()
        };
        let (a, b) = (flow(100), flow(300));
        for (x, y) in a.iter().zip(&b).skip(22).take(5) {
            assert!((x / y - 1.0).abs() < 1e-3, "{x} vs {y}");
        }
    }

    #[test]
    fn cell_sums_give_the_map_the_particles_give() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let l = 50.0;
        let pos: Vec<DVec2> = (0..3000)
            .map(|_| DVec2::new(rng.random::<f64>() * l, rng.random::<f64>() * l))
            .collect();
        let vel: Vec<DVec2> = (0..3000)
            .map(|_| DVec2::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5))
            .collect();
        let a = FieldMap::of_particles(1.0, &pos, &vel, (l, 1.2), super::super::fields::GRID);
        let b = FieldMap::of_cells(1.0, &CellSums::of(&pos, &vel, l), (l, 1.2));
        assert_eq!(a.count, b.count);
        for (x, y) in a.vorticity().iter().zip(b.vorticity()) {
            assert!((x - y).abs() < 1e-5 * (1.0 + x.abs()), "{x} vs {y}");
        }
    }

    #[test]
    fn fine_maps_have_about_one_lambda_per_cell() {
        // The paper box: L = 80 lambda_H.
        let n = 0.05;
        let l = 80.0 / (2.0 * 2f64.sqrt() * n);
        assert_eq!(fine_side(l, n), 80);
        assert_eq!(fine_side(1.0, 1e-9), super::super::fields::GRID);
        assert_eq!(fine_side(1e9, 1.0), MAX_SIDE);
    }
}
