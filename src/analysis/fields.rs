//! Per-snapshot observables: temperature, a2, and the density and velocity fields on the
//! analysis grid (the paper's 30 x 30 for disks, [`grid_side_3d`]^3 for spheres).
//!
//! Owns: the estimators of one snapshot, following the paper and theory.md §6, §9, §10,
//! written once over the dimension d:
//! - T = m <v^2> / d, a2 = d <v^4> / ((d + 2) <v^2>^2) - 1 (lab frame, global);
//! - cell densities n_c = count / (L/G)^d; delta = sqrt(<(n_c - n_H)^2>) (reported over
//!   n_H), n_M / n_H with n_M the largest cell density;
//! - delta_u = <(n_c / n_H) (u_c / v0)^2> over cells, u_c the mean velocity of the cell's
//!   particles and v0 = sqrt(2T/m) from the current global temperature (so that it does
//!   not decay with T).

use crate::engine::Vector;
use glam::DVec2;

/// Cells per side of the analysis grid (the paper's 30 x 30).
pub const GRID: usize = crate::protocol::blob::CELL_GRID;

/// Observables of one snapshot (real units; velocities may come scaled, see `scale`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SnapshotStats {
    /// Temperature T = <v^2>/2 (m = 1, 2D).
    pub temperature: f64,
    /// Granular temperature: T with each cell's mean flow removed,
    /// sum_i |v_i - u_c(i)|^2 / (2 N) on the 30 x 30 grid.
    pub temperature_granular: f64,
    /// Kurtosis coefficient a2.
    pub a2: f64,
    /// delta / n_H.
    pub delta: f64,
    /// n_M / n_H.
    pub n_max: f64,
    /// delta_u (scaled by the current v0).
    pub delta_u: f64,
}

pub use crate::protocol::cells::CellSums;

/// The observables a snapshot's cell sums give.
pub trait CellStats {
    /// The snapshot's observables; velocities multiplied by `scale` give real ones (the
    /// scale cancels in everything but T).
    fn stats(&self, scale: f64) -> SnapshotStats;
}

impl<V: Vector> CellStats for CellSums<V> {
    fn stats(&self, scale: f64) -> SnapshotStats {
        let d = V::D as f64;
        let n: f64 = self.count.iter().sum();
        let m2 = self.sum_v2.iter().sum::<f64>() / n;
        let m4 = self.sum_v4.iter().sum::<f64>() / n;
        let cells = self.count.len() as f64;
        let mean = n / cells;
        let var = self.count.iter().map(|&c| (c - mean).powi(2)).sum::<f64>() / cells;
        let max = self.count.iter().copied().fold(0.0, f64::max);
        // v0^2 = 2T/m = 2 <v^2> / d in the snapshot's own units (exactly <v^2> for disks):
        // u_c / v0 is scale free.
        let v0_sq = 2.0 * m2 / d;
        let du = self
            .count
            .iter()
            .zip(&self.sum_v)
            .filter(|(c, _)| **c > 0.0)
            .map(|(&c, p)| (c / mean) * (*p / c).length_squared() / v0_sq)
            .sum::<f64>()
            / cells;
        // sum |v - u_c|^2 = sum v^2 - |sum_c v|^2 / count_c, cell by cell.
        let flow: f64 = self
            .count
            .iter()
            .zip(&self.sum_v)
            .filter(|(c, _)| **c > 0.0)
            .map(|(&c, p)| p.length_squared() / c)
            .sum();
        let thermal = (self.sum_v2.iter().sum::<f64>() - flow).max(0.0) / n;
        SnapshotStats {
            temperature: m2 / d * scale * scale,
            temperature_granular: thermal / d * scale * scale,
            // a2 = d <v^4> / ((d + 2) <v^2>^2) - 1 (m4 / (2 m2^2) - 1 for disks).
            a2: if V::D == 2 {
                m4 / (2.0 * m2 * m2) - 1.0
            } else {
                d * m4 / ((d + 2.0) * m2 * m2) - 1.0
            },
            delta: var.sqrt() / mean,
            n_max: max / mean,
            delta_u: du,
        }
    }
}

/// Particles a cell of the paper's MD grid holds: 16000 disks in 30 x 30 cells.
pub const PAPER_CELL_COUNT: f64 = 16000.0 / 900.0;

/// Cells per side of the field grid of a 3D scene of `particles` spheres (the real gas's
/// N = n L^3, not a DSMC run's simulated count, so MD and DSMC of a scene share it): the
/// finest cubic grid whose cells hold at least [`PAPER_CELL_COUNT`] spheres on average,
/// at most [`GRID`] and at least 2 an axis. The thresholds on the fields (the contrast
/// 0.5 of the onset, n_M = 5 n_H at the end of the s_n fits, the noise level 2.5 b below
/// that) were set on cells of this occupancy. A grid of about one lambda_H a cell would
/// hold 4.6 spheres at n = 0.05, whose Poisson noise alone (contrast 0.47, n_M/n_H about
/// 3 over 10^4 cells) leaves no room for them; the maps use that finer grid instead
/// ([`super::maps3`]).
pub fn grid_side_3d(particles: f64) -> usize {
    let s = (particles / PAPER_CELL_COUNT).cbrt() + 1e-9;
    if s.is_finite() {
        (s.floor() as usize).clamp(2, GRID)
    } else {
        2
    }
}

/// Observables of a 3D snapshot (spheres) on a grid of `side`^3 cells, `scale` as in
/// [`CellStats::stats`]: T = <v^2>/3, a2 = 3 <v^4> / (5 <v^2>^2) - 1 (theory.md §10),
/// and the fields as for disks on the cubic grid ([`grid_side_3d`]).
pub fn sphere_stats(
    pos: &[glam::DVec3],
    vel: &[glam::DVec3],
    l: f64,
    side: usize,
    scale: f64,
) -> SnapshotStats {
    CellSums::on_grid(pos, vel, l, side).stats(scale)
}

/// Statistics of the particles at `pos` with velocities `vel` in a box of side `l`,
/// velocities multiplied by `scale` to get real ones.
pub fn snapshot_stats(pos: &[DVec2], vel: &[DVec2], l: f64, scale: f64) -> SnapshotStats {
    CellSums::of(pos, vel, l).stats(scale)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_distr::StandardNormal;

    fn gas(n: usize, l: f64, seed: u64) -> (Vec<DVec2>, Vec<DVec2>) {
        let mut r = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        let pos = (0..n)
            .map(|_| DVec2::new(r.random::<f64>() * l, r.random::<f64>() * l))
            .collect();
        let vel = (0..n)
            .map(|_| DVec2::new(r.sample(StandardNormal), r.sample(StandardNormal)))
            .collect();
        (pos, vel)
    }

    #[test]
    fn a_maxwellian_ideal_gas_gives_the_noise_floors() {
        // N = 64000 uniform positions, Gaussian velocities. Per-snapshot SE (theory.md
        // section 6 and the 2D Maxwellian): a2 about sqrt(20/N)/2 = 0.0088; delta/n_H
        // 0.1185 +- 0.0028; n_M/n_H 1.40 +- 0.047; delta_u = (1-1/900) 900/N +- 3.3 %.
        let n = 64000;
        let (pos, vel) = gas(n, 100.0, 1);
        let s = snapshot_stats(&pos, &vel, 100.0, 1.0);
        assert!(s.a2.abs() < 4.0 * 0.0088, "a2 {}", s.a2);
        assert!((s.delta - 0.1185).abs() < 4.0 * 0.0028, "delta {}", s.delta);
        assert!((s.n_max - 1.40).abs() < 4.0 * 0.047, "n_max {}", s.n_max);
        let du = 899.0 / n as f64;
        assert!(
            (s.delta_u / du - 1.0).abs() < 4.0 * 0.033,
            "delta_u {}",
            s.delta_u
        );
        assert!(
            (s.temperature - 1.0).abs() < 4.0 * (1.0 / n as f64).sqrt(),
            "T {}",
            s.temperature
        );
    }

    #[test]
    fn the_granular_temperature_removes_the_cell_flow() {
        // A thermal gas at T = 1 plus a flow of +-1 in x alternating by grid column
        // (constant inside each cell): T = 1 + 1/2. With the cells' own mean flow removed,
        // what remains is the thermal part less each cell's sample mean, T (1 - C/N), C =
        // 900 cells: 0.98594 for N = 64000. SE of the thermal T from N disks: sd of v^2/2
        // is 1 in 2D, so sqrt(1/N) = 0.004; of the total T, with the cross term v_x u of sd
        // 1: sqrt(2/N) = 0.0056 (0.006 below). 4 SE each.
        let n = 64000;
        let l = 100.0;
        let (pos, mut vel) = gas(n, l, 4);
        for (p, v) in pos.iter().zip(vel.iter_mut()) {
            let column = (p.x * GRID as f64 / l) as usize;
            v.x += if column.is_multiple_of(2) { 1.0 } else { -1.0 };
        }
        let s = snapshot_stats(&pos, &vel, l, 1.0);
        assert!(
            (s.temperature - 1.5).abs() < 4.0 * 0.006,
            "T {}",
            s.temperature
        );
        let want = 1.0 - 900.0 / n as f64;
        assert!(
            (s.temperature_granular - want).abs() < 4.0 * 0.004,
            "T_granular {} want {want}",
            s.temperature_granular
        );
    }

    #[test]
    fn all_particles_in_one_cell_give_n_max_900() {
        let (_, vel) = gas(1000, 90.0, 2);
        let pos = vec![DVec2::new(1.0, 1.0); 1000];
        let s = snapshot_stats(&pos, &vel, 90.0, 1.0);
        assert!((s.n_max - 900.0).abs() < 1e-9);
        // delta/n_H = sqrt(899) when one cell holds everything.
        assert!((s.delta - 899f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn the_velocity_scale_changes_only_the_temperature() {
        let (pos, vel) = gas(5000, 50.0, 3);
        let a = snapshot_stats(&pos, &vel, 50.0, 1.0);
        let b = snapshot_stats(&pos, &vel, 50.0, 1e-4);
        assert!((b.temperature / a.temperature - 1e-8).abs() < 1e-20);
        assert_eq!(
            (a.a2, a.delta, a.n_max, a.delta_u),
            (b.a2, b.delta, b.n_max, b.delta_u)
        );
    }

    /// E[max] and SD of the largest of `cells` independent Poisson(`mu`) counts.
    fn poisson_max(mu: f64, cells: f64) -> (f64, f64) {
        let (mut cdf, mut p, mut m1, mut m2) = (0.0, (-mu).exp(), 0.0, 0.0);
        let mut prev = 0.0;
        for k in 0..2000 {
            cdf += p;
            let f = cdf.powf(cells);
            let pk = f - prev;
            (m1, m2) = (m1 + pk * k as f64, m2 + pk * (k * k) as f64);
            prev = f;
            p *= mu / (k + 1) as f64;
        }
        (m1, (m2 - m1 * m1).sqrt())
    }

    #[test]
    fn a_maxwellian_ideal_gas_of_spheres_gives_the_noise_floors_on_the_cubic_grid() {
        // N = 64000 uniform spheres with Gaussian velocities: grid_side_3d gives 15 an
        // axis (3375 cells, mu = 18.96 a cell). Expected, with SEs of one snapshot:
        // delta/n_H = sqrt((1 - 1/C)/mu) (multinomial) = 0.2296, relative SE of a
        // variance over C cells sqrt((2 + 1/mu)/C) / 2 = 1.23 %; n_M/n_H the mean of the
        // largest of C Poisson counts over mu, its SD from the same law (computed);
        // delta_u = C d / (2 N) = 0.0791 (each cell's |sum v|^2 / (count v0^2) is
        // (d/2) chi^2_d / d), relative SE sqrt(2 / (d C)) = 1.4 %; T within sqrt(2/(3N));
        // a2 within sqrt(8/(15 N)) (the delta method on the 3D Maxwellian). 4 SE each.
        use glam::DVec3;
        let n = 64000usize;
        let l = 100.0;
        let side = grid_side_3d(n as f64);
        assert_eq!(side, 15);
        let mut r = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(9);
        let pos: Vec<DVec3> = (0..n)
            .map(|_| DVec3::new(r.random::<f64>(), r.random::<f64>(), r.random::<f64>()) * l)
            .collect();
        let g = |r: &mut rand_xoshiro::Xoshiro256PlusPlus| r.sample::<f64, _>(StandardNormal);
        let vel: Vec<DVec3> = (0..n)
            .map(|_| DVec3::new(g(&mut r), g(&mut r), g(&mut r)))
            .collect();
        let s = sphere_stats(&pos, &vel, l, side, 1.0);
        let cells = (side * side * side) as f64;
        let mu = n as f64 / cells;
        let delta = ((1.0 - 1.0 / cells) / mu).sqrt();
        let se = delta * ((2.0 + 1.0 / mu) / cells).sqrt() / 2.0;
        assert!(
            (s.delta - delta).abs() < 4.0 * se,
            "delta {} want {delta}",
            s.delta
        );
        let (max, sd) = poisson_max(mu, cells);
        assert!(
            (s.n_max - max / mu).abs() < 4.0 * sd / mu,
            "n_max {} want {}",
            s.n_max,
            max / mu
        );
        let du = cells * 3.0 / (2.0 * n as f64);
        let rel = (2.0 / (3.0 * cells)).sqrt();
        assert!(
            (s.delta_u / du - 1.0).abs() < 4.0 * rel,
            "delta_u {} want {du}",
            s.delta_u
        );
        assert!(
            (s.temperature - 1.0).abs() < 4.0 * (2.0 / (3.0 * n as f64)).sqrt(),
            "T {}",
            s.temperature
        );
        let a2_se = (8.0 / (15.0 * n as f64)).sqrt();
        assert!(s.a2.abs() < 4.0 * a2_se, "a2 {}", s.a2);
    }

    #[test]
    fn the_cubic_grid_holds_at_least_the_papers_count_a_cell() {
        // 16000/900 a cell: 480000 spheres fill 30^3 exactly; 4556 (3d-small-hcs) 6^3;
        // tiny and absurd counts stay within [2, 30].
        assert_eq!(grid_side_3d(480000.0), 30);
        assert_eq!(grid_side_3d(479000.0), 29);
        assert_eq!(grid_side_3d(4556.0), 6);
        assert_eq!(grid_side_3d(10.0), 2);
        assert_eq!(grid_side_3d(1e12), GRID);
        assert_eq!(grid_side_3d(f64::NAN), 2);
        for side in [2usize, 6, 15, 29] {
            let n = PAPER_CELL_COUNT * (side * side * side) as f64;
            assert!(n / (grid_side_3d(n).pow(3) as f64) >= PAPER_CELL_COUNT * (1.0 - 1e-9));
        }
    }
}
