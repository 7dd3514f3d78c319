//! Density and vorticity-magnitude maps of a 3D snapshot: a mid-plane slice and a
//! projection, each drawn as a square [`FieldMap`].
//!
//! Owns: binning spheres into a periodic cubic grid of counts and momentum sums, the
//! magnitude of the vorticity of the momentum density j = n u there, |curl j| (central
//! differences, periodic, units of n_H v0 / lambda_H with lambda_H = 1/(sqrt 2 pi n)),
//! and the two views of it:
//! - the **slice**: the layer of cells at mid height (z in [L/2, L/2 + L/G) for G cells
//!   an axis), its density n / n_H and |curl j| per cell, and its in-plane flow for
//!   the arrows;
//! - the **projection**: every layer summed along z (column density over its mean),
//!   |curl j| averaged along z, the flow summed along z.
//!
//! Velocities are divided by the snapshot's own v0 = sqrt(<v^2>), as for disks
//! ([`super::maps`]). Grids: the field grid of [`super::fields::grid_side_3d`] for the
//! maps of every snapshot, and about one lambda_H a cell where that holds enough spheres
//! ([`fine_side_3d`]) for those the strips show.

use super::maps::FieldMap;
use glam::DVec3;

/// Most cells per side of a fine 3D map (64^3 cells: 0.26 M, binned per kept snapshot).
pub const MAX_SIDE_3D: usize = 64;

/// Spheres a cell of a fine 3D map holds at least, on average (a slice shows one layer
/// of cells: fewer, and its Poisson noise hides the flow).
pub const FINE_CELL_COUNT: f64 = 8.0;

/// Cells per side for fine 3D maps: about one lambda_H = 1/(sqrt 2 pi n) a cell, but
/// coarser where such a cell would hold fewer than [`FINE_CELL_COUNT`] spheres of the
/// scene's density (n lambda_H^3 is 4.6 at n = 0.05 and 0.28 at n = 0.2); from 2 to
/// [`MAX_SIDE_3D`].
pub fn fine_side_3d(box_side: f64, density: f64) -> usize {
    let lambda = crate::theory::Dim::Three.lambda_h(density);
    let by_lambda = (box_side / lambda).round();
    let by_count = (density * box_side.powi(3) / FINE_CELL_COUNT)
        .cbrt()
        .floor();
    let s = by_lambda.min(by_count);
    if s.is_finite() {
        (s.max(0.0) as usize).clamp(2, MAX_SIDE_3D)
    } else {
        2
    }
}

/// A snapshot binned on a cubic grid.
#[derive(Debug, Clone)]
pub struct Grid3 {
    side: usize,
    count: Vec<f64>,
    /// Sum of v / v0 per cell.
    flow: Vec<DVec3>,
    /// lambda_H over the cell side.
    cells_per_lambda: f64,
}

/// The two views of one snapshot.
#[derive(Debug, Clone)]
pub struct Views {
    /// The mid-plane slice.
    pub slice: FieldMap,
    /// The projection along z.
    pub projection: FieldMap,
}

impl Views {
    /// Both views of the spheres at `pos` with velocities `vel` in a box of side `l` at
    /// scene density `density`, on `side`^3 cells.
    pub fn of(
        tau: f64,
        pos: &[DVec3],
        vel: &[DVec3],
        (l, density): (f64, f64),
        side: usize,
    ) -> Self {
        let g = Grid3::of(pos, vel, (l, density), side);
        Views {
            slice: g.slice(tau),
            projection: g.projection(tau),
        }
    }
}

impl Grid3 {
    /// Bins the spheres (cell = x + G (y + G z)).
    pub fn of(pos: &[DVec3], vel: &[DVec3], (l, density): (f64, f64), side: usize) -> Self {
        let side = side.max(1);
        let n = pos.len().max(1) as f64;
        let v0 = (vel.iter().map(|v| v.length_squared()).sum::<f64>() / n).sqrt();
        let inv = if v0 > 0.0 { 1.0 / v0 } else { 0.0 };
        let cells = side * side * side;
        let lambda = crate::theory::Dim::Three.lambda_h(density);
        let mut g = Grid3 {
            side,
            count: vec![0.0; cells],
            flow: vec![DVec3::ZERO; cells],
            cells_per_lambda: lambda / (l / side as f64),
        };
        let k = side as f64 / l;
        let cell = |x: f64| ((x * k).floor().max(0.0) as usize).min(side - 1);
        for (r, v) in pos.iter().zip(vel) {
            let c = cell(r.x) + side * (cell(r.y) + side * cell(r.z));
            g.count[c] += 1.0;
            g.flow[c] += *v * inv;
        }
        g
    }

    fn mean_count(&self) -> f64 {
        (self.count.iter().sum::<f64>() / self.count.len() as f64).max(f64::MIN_POSITIVE)
    }

    /// |curl j| per cell, j in units of n_H v0, per lambda_H.
    pub fn vorticity_magnitude(&self) -> Vec<f64> {
        let s = self.side;
        let m = self.mean_count();
        let at =
            |x: usize, y: usize, z: usize| self.flow[(x % s) + s * ((y % s) + s * (z % s))] / m;
        let mut w = vec![0.0; s * s * s];
        for z in 0..s {
            for y in 0..s {
                for x in 0..s {
                    // d/dx_k of j over two cells, for k = x, y, z.
                    let dx = at(x + 1, y, z) - at(x + s - 1, y, z);
                    let dy = at(x, y + 1, z) - at(x, y + s - 1, z);
                    let dz = at(x, y, z + 1) - at(x, y, z + s - 1);
                    let curl = DVec3::new(dy.z - dz.y, dz.x - dx.z, dx.y - dy.x);
                    w[x + s * (y + s * z)] = 0.5 * curl.length() * self.cells_per_lambda;
                }
            }
        }
        w
    }

    fn map(&self, tau: f64) -> FieldMap {
        let s = self.side;
        FieldMap {
            tau,
            side: s,
            count: vec![0.0; s * s],
            flow: vec![[0.0; 2]; s * s],
            cells_per_lambda: self.cells_per_lambda,
            magnitude: Some(vec![0.0; s * s]),
        }
    }

    /// The layer of cells at mid height.
    pub fn slice(&self, tau: f64) -> FieldMap {
        let s = self.side;
        let w = self.vorticity_magnitude();
        let layer = s * s * (s / 2)..s * s * (s / 2 + 1);
        FieldMap {
            count: self.count[layer.clone()]
                .iter()
                .map(|&c| c as f32)
                .collect(),
            flow: self.flow[layer.clone()]
                .iter()
                .map(|f| [f.x as f32, f.y as f32])
                .collect(),
            magnitude: Some(w[layer].iter().map(|&v| v as f32).collect()),
            ..self.map(tau)
        }
    }

    /// Every layer summed along z; |curl j| averaged along z.
    pub fn projection(&self, tau: f64) -> FieldMap {
        let s = self.side;
        let w = self.vorticity_magnitude();
        let mut m = self.map(tau);
        let mut mag = vec![0.0f64; s * s];
        let (mut count, mut flow) = (vec![0.0f64; s * s], vec![DVec3::ZERO; s * s]);
        for (k, ((c, f), wk)) in self.count.iter().zip(&self.flow).zip(&w).enumerate() {
            let col = k % (s * s);
            count[col] += c;
            flow[col] += *f;
            mag[col] += wk / s as f64;
        }
        m.count = count.iter().map(|&c| c as f32).collect();
        m.flow = flow.iter().map(|f| [f.x as f32, f.y as f32]).collect();
        m.magnitude = Some(mag.iter().map(|&v| v as f32).collect());
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A simple cubic lattice of `k`^3 spheres filling a box of side `l`.
    fn lattice(k: usize, l: f64) -> Vec<DVec3> {
        (0..k * k * k)
            .map(|i| {
                let c = |j: usize| (j as f64 + 0.5) * l / k as f64;
                DVec3::new(c(i % k), c((i / k) % k), c(i / (k * k)))
            })
            .collect()
    }

    #[test]
    fn a_solid_rotation_about_any_axis_has_the_same_uniform_vorticity_magnitude() {
        // u = W e x (r - c): curl u = 2 W e, so |curl j| = 2 W n_H / v0 per sigma, times
        // lambda_H, away from the periodic seam, whatever the axis e.
        let (l, side, density) = (40.0, 16, 0.05);
        let pos = lattice(80, l);
        let w = 0.01;
        let lambda = 1.0 / (2f64.sqrt() * std::f64::consts::PI * density);
        for axis in [DVec3::Z, DVec3::X, DVec3::new(1.0, 1.0, 0.0).normalize()] {
            let vel: Vec<DVec3> = pos
                .iter()
                .map(|r| w * axis.cross(*r - DVec3::splat(l / 2.0)))
                .collect();
            let n = pos.len() as f64;
            let v0 = (vel.iter().map(|v| v.length_squared()).sum::<f64>() / n).sqrt();
            let want = 2.0 * w / v0 * lambda;
            let g = Grid3::of(&pos, &vel, (l, density), side);
            let mag = g.vorticity_magnitude();
            for z in 2..side - 2 {
                for y in 2..side - 2 {
                    for x in 2..side - 2 {
                        let got = mag[x + side * (y + side * z)];
                        assert!((got / want - 1.0).abs() < 1e-9, "{got} vs {want}");
                    }
                }
            }
            let (s, p) = (g.slice(1.0), g.projection(1.0));
            assert!(s.density().iter().all(|&d| (d - 1.0).abs() < 1e-6));
            assert!(p.density().iter().all(|&d| (d - 1.0).abs() < 1e-6));
            // The slice shows the mid layer itself: the same magnitude inside.
            let inner = |m: &FieldMap| m.vorticity()[5 + side * 5];
            assert!((inner(&s) / want - 1.0).abs() < 1e-6, "slice {}", inner(&s));
        }
    }

    #[test]
    fn a_cluster_in_the_mid_plane_shows_in_the_slice_and_diluted_in_the_projection() {
        // 1000 spheres on a lattice and 1000 more in one cell of the mid layer (z = 4 of
        // 8): the slice's density there is the cell's count over its layer's mean, the
        // projection's the column's over the mean column: about 57 against 32.
        let (l, side) = (8.0, 8);
        let mut pos = lattice(10, l);
        pos.extend(std::iter::repeat_n(DVec3::new(2.5, 3.5, 4.5), 1000));
        let vel = vec![DVec3::X; pos.len()];
        let g = Grid3::of(&pos, &vel, (l, 0.05), side);
        let (cell, layer) = (2 + side * 3, 64 * 4);
        let layer_mean: f64 = g.count[layer..layer + 64].iter().sum::<f64>() / 64.0;
        let slice = g.slice(0.0).density()[cell];
        let want = g.count[cell + layer] / layer_mean;
        assert!((slice - want).abs() < 1e-6 * want, "{slice} vs {want}");
        let column: f64 = (0..side).map(|z| g.count[cell + 64 * z]).sum();
        let proj = g.projection(0.0).density()[cell];
        let want = column / (2000.0 / 64.0);
        assert!((proj - want).abs() < 1e-6 * want, "{proj} vs {want}");
        assert!(
            slice > 50.0 && proj > 30.0 && proj < 0.6 * slice,
            "{slice} {proj}"
        );
    }

    #[test]
    fn the_fine_side_is_about_one_mean_free_path_a_cell_with_enough_spheres() {
        // n = 0.05 (lambda_H = 4.50, 4.6 spheres a lambda_H cube): L = 32 lambda_H holds
        // 149000 spheres, 26 cells of 8.5 each; at n = 0.0125 (lambda_H = 18.0, 294 a cube)
        // one lambda_H a cell; capped at 64 and 2.
        let lam = |n: f64| 1.0 / (2f64.sqrt() * std::f64::consts::PI * n);
        assert_eq!(fine_side_3d(32.0 * lam(0.05), 0.05), 26);
        assert_eq!(fine_side_3d(20.0 * lam(0.0125), 0.0125), 20);
        assert_eq!(fine_side_3d(1000.0 * lam(0.0125), 0.0125), MAX_SIDE_3D);
        assert_eq!(fine_side_3d(0.1, 0.05), 2);
        let (l, n) = (50.0 * lam(0.2), 0.2);
        let side = fine_side_3d(l, n) as f64;
        assert!(n * (l / side).powi(3) >= FINE_CELL_COUNT, "{side}");
    }
}
