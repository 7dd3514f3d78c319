//! Synthetic runs with known answers, built to look like real data (tests only).
//!
//! Owns two generators:
//! - [`clusters`]: the paper's 30 x 30 density field of N disks, Poisson noise in every
//!   cell, with one elongated cluster whose amplitude (n_M - n_H)/n_H, noise-free, grows
//!   as exp(s tau) until it saturates; read through the real [`CellStats`] (maximum over
//!   cells, contrast), as the analyzer reads an engine's snapshot.
//! - [`a2_curve`]: a2 flat on the HCS plateau until a known hinge, then rising linearly to
//!   a known maximum and falling, with Gaussian noise per snapshot of the size N disks
//!   give (sd sqrt(20/N)/2 for a Maxwellian in 2D).

use crate::analysis::fields::{CellStats, CellSums, GRID};
use crate::analysis::run::{Row, RunAnalysis};
use crate::engine::Vector;
use glam::DVec2;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal, Poisson};
use rand_xoshiro::Xoshiro256PlusPlus;

/// A growing cluster: its noise-free amplitude (n_M - n_H)/n_H is `a0 e^(rate tau)`,
/// capped at `cap`; zero in the warm-up (tau < 0).
#[derive(Debug, Clone, Copy)]
pub struct Growth {
    /// Disks in the box.
    pub particles: f64,
    /// The known growth rate s.
    pub rate: f64,
    /// The amplitude at tau = 0.
    pub a0: f64,
    /// The saturated amplitude.
    pub cap: f64,
}

impl Growth {
    /// The paper-like cluster: amplitude 0.15 at tau = 45 (where the paper's delta "has
    /// not increased much"), saturating at n_M/n_H = 9.
    pub fn paper(particles: f64, rate: f64) -> Self {
        Growth {
            particles,
            rate,
            a0: 0.15 * (-rate * 45.0).exp(),
            cap: 8.0,
        }
    }

    fn amplitude(&self, tau: f64) -> f64 {
        if tau < 0.0 {
            0.0
        } else {
            (self.a0 * (self.rate * tau).exp()).min(self.cap)
        }
    }
}

/// The cluster's shape on a grid of `side`^`d` cells: a periodic Gaussian ridge (a tube
/// in 3D) 1.5 cells across and 5 along one random axis, centred at a random point,
/// shifted to zero mean and scaled to a peak of 1.
fn shape(rng: &mut Xoshiro256PlusPlus, side: usize, d: usize) -> Vec<f64> {
    let g = side as f64;
    let centre: Vec<f64> = (0..d).map(|_| rng.random::<f64>() * g).collect();
    // Disks: the draw of the 2D generator before it (along x or along y).
    let along = if d == 2 {
        usize::from(!rng.random::<bool>())
    } else {
        rng.random_range(0..d)
    };
    let periodic = |x: f64| {
        let x = x.rem_euclid(g);
        x.min(g - x)
    };
    let raw: Vec<f64> = (0..side.pow(d as u32))
        .map(|c| {
            let r2: f64 = (0..d)
                .map(|k| {
                    let x = ((c / side.pow(k as u32)) % side) as f64 + 0.5;
                    let w = if k == along { 5.0 } else { 1.5 };
                    (periodic(x - centre[k]) / w).powi(2)
                })
                .sum();
            (-r2).exp()
        })
        .collect();
    let mean = raw.iter().sum::<f64>() / raw.len() as f64;
    let top = raw.iter().copied().fold(f64::MIN, f64::max) - mean;
    raw.iter().map(|v| (v - mean) / top).collect()
}

/// One run's density fields on the paper's 30 x 30 grid ([`clusters_on`] for disks).
pub fn clusters(growth: Growth, seed: u64) -> RunAnalysis {
    clusters_on::<DVec2>(growth, GRID, seed)
}

/// One run's density fields on `side`^d cells (d of `V`), snapshots at every integer tau
/// in [-20, 150]; a2 = 0 and no flow. Each run's cluster starts up to 5 tau earlier or
/// later (runs differ).
pub fn clusters_on<V: Vector>(growth: Growth, side: usize, seed: u64) -> RunAnalysis {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let f = shape(&mut rng, side, V::D);
    let shift = (rng.random::<f64>() - 0.5) * 10.0;
    let mean = growth.particles / f.len() as f64;
    // A Maxwellian's <v^2> and <v^4> per particle, so that a2 = 0: d and d (d + 2).
    let d = V::D as f64;
    let mut r = RunAnalysis::default();
    for k in -20i64..=150 {
        let tau = k as f64;
        let a = growth.amplitude(tau - shift);
        let count: Vec<f64> = f
            .iter()
            .map(|fi| {
                let mu = (mean * (1.0 + a * fi)).max(1e-9);
                Poisson::new(mu).expect("poisson").sample(&mut rng)
            })
            .collect();
        let sums = CellSums::<V> {
            sum_v: vec![V::ZERO; count.len()],
            sum_v2: count.iter().map(|c| d * c).collect(),
            sum_v4: count.iter().map(|c| d * (d + 2.0) * c).collect(),
            count,
        };
        insert(&mut r, k, sums.stats(1.0));
    }
    r
}

/// An a2 history: the plateau `base` until `hinge`, a straight rise to `base + rise` at
/// `top`, then a fall as steep; Gaussian noise of sd `noise` on every snapshot from tau
/// = 0 on (snapshots at every integer tau in [-20, 150]). The density contrast delta/n_H, 0.12 in the
/// homogeneous gas, crosses 0.5 at `top` + 12 (clusters form after the a2 maximum).
pub fn a2_curve(hinge: f64, top: f64, rise: f64, noise: f64, seed: u64) -> RunAnalysis {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let gauss = Normal::new(0.0, noise).expect("normal");
    let base = -0.028;
    let slope = rise / (top - hinge);
    let mut r = RunAnalysis::default();
    for k in -20i64..=150 {
        let tau = k as f64;
        let clean = if tau < hinge {
            base
        } else if tau < top {
            base + slope * (tau - hinge)
        } else {
            base + rise - slope * (tau - top)
        };
        let a2 = if tau < 0.0 {
            0.0
        } else {
            clean + gauss.sample(&mut rng)
        };
        let stats = crate::analysis::fields::SnapshotStats {
            temperature: (-0.19 * tau.max(0.0)).exp(),
            temperature_granular: (-0.19 * tau.max(0.0)).exp(),
            a2,
            delta: (0.12 + 0.38 * (0.2 * (tau - top - 12.0)).exp()).min(10.0),
            n_max: 1.4,
            delta_u: 0.05,
        };
        insert(&mut r, k, stats);
    }
    r
}

/// Adds snapshot `k` (tau = k) with `stats` to `r`.
pub fn insert(r: &mut RunAnalysis, k: i64, stats: crate::analysis::fields::SnapshotStats) {
    let tau = k as f64;
    r.rows.insert(
        k,
        Row {
            tau,
            time: tau,
            collisions: 0,
            stats,
        },
    );
}
