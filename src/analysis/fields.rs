//! Per-snapshot observables: temperature, a2, and the 30x30 density and velocity fields.
//!
//! Owns: the estimators of one snapshot, following the paper and theory.md §6, §9 (and
//! for spheres, [`sphere_stats`], §10: T and a2 only):
//! - T = m <v^2> / d (d = 2), a2 = <v^4> / (2 <v^2>^2) - 1 (lab frame, global);
//! - cell densities n_c = count / (L/30)^2; delta = sqrt(<(n_c - n_H)^2>) (reported over
//!   n_H), n_M / n_H with n_M the largest cell density;
//! - delta_u = <(n_c / n_H) (u_c / v0)^2> over cells, u_c the mean velocity of the cell's
//!   particles and v0 = sqrt(2T/m) from the current global temperature (so that it does
//!   not decay with T).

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

impl CellStats for CellSums {
    fn stats(&self, scale: f64) -> SnapshotStats {
        let n: f64 = self.count.iter().sum();
        let m2 = self.sum_v2.iter().sum::<f64>() / n;
        let m4 = self.sum_v4.iter().sum::<f64>() / n;
        let cells = self.count.len() as f64;
        let mean = n / cells;
        let var = self.count.iter().map(|&c| (c - mean).powi(2)).sum::<f64>() / cells;
        let max = self.count.iter().copied().fold(0.0, f64::max);
        // v0^2 = <v^2> in the snapshot's own units (2D): u_c / v0 is scale free.
        let du = self
            .count
            .iter()
            .zip(&self.sum_v)
            .filter(|(c, _)| **c > 0.0)
            .map(|(&c, p)| (c / mean) * (*p / c).length_squared() / m2)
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
            temperature: 0.5 * m2 * scale * scale,
            temperature_granular: 0.5 * thermal * scale * scale,
            a2: m4 / (2.0 * m2 * m2) - 1.0,
            delta: var.sqrt() / mean,
            n_max: max / mean,
            delta_u: du,
        }
    }
}

/// Observables of a 3D snapshot (spheres) from its velocities alone, `scale` as in
/// [`CellStats::stats`]: T = <v^2>/3, a2 = 3 <v^4> / (5 <v^2>^2) - 1 (theory.md §10;
/// in d dimensions T = <v^2>/d, a2 = d <v^4> / ((d + 2) <v^2>^2) - 1). The fields of the
/// 30 x 30 grid (delta, n_M, delta_u, the granular temperature) are 2D only: NaN.
pub fn sphere_stats(vel: &[glam::DVec3], scale: f64) -> SnapshotStats {
    let n = vel.len() as f64;
    let m2 = vel.iter().map(|v| v.length_squared()).sum::<f64>() / n;
    let m4 = vel.iter().map(|v| v.length_squared().powi(2)).sum::<f64>() / n;
    SnapshotStats {
        temperature: m2 * scale * scale / 3.0,
        temperature_granular: f64::NAN,
        a2: 3.0 * m4 / (5.0 * m2 * m2) - 1.0,
        delta: f64::NAN,
        n_max: f64::NAN,
        delta_u: f64::NAN,
    }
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
}
