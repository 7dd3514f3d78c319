//! Collisional averages of one Delta tau interval, from collision records.
//!
//! Owns: the estimators of the paper's section on collision statistics (theory.md §3, §5):
//! - g(sigma+) by Eq. (g): `(1/(N n pi sigma dt)) sum_k (1 + alpha_k)/alpha_k / w_k`, w the
//!   pre-collisional normal relative speed, dt the real time of the interval, alpha_k the
//!   restitution actually applied (so TC-elastic records count as elastic);
//! - the impact parameter |b| = (sigma/2)|sin chi|, chi between g and sigma_hat: uniform on
//!   [0, sigma/2] under molecular chaos for disks, density 8|b|/sigma^2 for spheres;
//! - Gamma = <c_i . c_j / |c_i - c_j|>, c = v / v0;
//! - the angle phi in [0, pi] between v_i and v_j, its histogram and mean.
//!
//! Spheres ([`IntervalSums::add3`], theory.md §10.5): the same sums with three components;
//! Eq. (g) over the sphere's contact shell, `(1/(N n 2 pi sigma^2 dt)) sum_k ...`.
//!
//! Subsampled records (probability p) carry weight 1/p; sums are reweighted, never
//! treated as complete.

use crate::protocol::blob::{WireRecord, WireRecord3};
use crate::theory::Dim;
use std::f64::consts::PI;

/// Bins of the P(phi) histogram over [0, pi].
pub const PHI_BINS: usize = 36;
/// Bins of the P(|b|) histogram over [0, 1/2].
pub const B_BINS: usize = 20;

/// Running sums of one interval.
#[derive(Debug, Clone, PartialEq)]
pub struct IntervalSums {
    /// Records seen.
    pub records: u64,
    /// Sum of weights (estimated collisions).
    pub weight: f64,
    inv_w: f64,
    gamma: f64,
    phi: f64,
    phi_hist: [f64; PHI_BINS],
    b_hist: [f64; B_BINS],
    /// Records per |b| bin, unweighted: the chi-square is on counts (a record kept with
    /// probability p stands for 1/p collisions, but it is one Poisson count).
    b_counts: [u64; B_BINS],
    /// The gas's dimension (the 3D forms of Eq. (g) and of the |b| law).
    dim: Dim,
}

impl Default for IntervalSums {
    fn default() -> Self {
        Self::new(Dim::Two)
    }
}

impl IntervalSums {
    /// Empty sums of a gas of dimension `dim`.
    pub fn new(dim: Dim) -> Self {
        Self {
            dim,
            records: 0,
            weight: 0.0,
            inv_w: 0.0,
            gamma: 0.0,
            phi: 0.0,
            phi_hist: [0.0; PHI_BINS],
            b_hist: [0.0; B_BINS],
            b_counts: [0; B_BINS],
        }
    }
}

/// One collision's terms of the sums.
struct Pair {
    /// Its weight 1/p.
    wt: f64,
    /// The restitution applied.
    alpha: f64,
    /// The pre-collisional normal relative speed (real units).
    w: f64,
    /// c_i . c_j.
    dot: f64,
    /// |c_i - c_j|.
    g_len: f64,
    /// |g x sigma_hat| in units of c: |g| |sin chi|.
    perp: f64,
    /// |c_i| |c_j|.
    norms: f64,
}

/// The averages of one interval.
#[derive(Debug, Clone, PartialEq)]
pub struct IntervalStats {
    /// g(sigma+) by Eq. (g).
    pub g_contact: f64,
    /// <phi> / pi.
    pub phi_mean_over_pi: f64,
    /// Gamma.
    pub gamma: f64,
    /// P(phi) per radian, bin centres at (k + 1/2) pi / PHI_BINS.
    pub p_phi: Vec<f64>,
    /// P(|b|) per unit |b| (sigma = 1); uniform (disks) is 2, spheres' law 8 |b|.
    pub p_b: Vec<f64>,
    /// Chi-square of the |b| histogram against the molecular-chaos law of the dimension,
    /// uniform (disks) or proportional to |b| (spheres) (B_BINS - 1 degrees of freedom).
    pub b_chi2: f64,
}

impl IntervalSums {
    /// Adds one record kept with probability `p`.
    pub fn add(&mut self, r: &WireRecord, p: f64) {
        let (ci, cj) = (
            [f64::from(r.ci[0]), f64::from(r.ci[1])],
            [f64::from(r.cj[0]), f64::from(r.cj[1])],
        );
        let s = r.sigma_hat();
        let g = [ci[0] - cj[0], ci[1] - cj[1]];
        let gn = (g[0] * s.x + g[1] * s.y).abs();
        self.put(Pair {
            wt: 1.0 / p,
            alpha: f64::from(r.restitution),
            w: gn * f64::from(r.v0),
            dot: ci[0] * cj[0] + ci[1] * cj[1],
            g_len: g[0].hypot(g[1]),
            perp: (g[0] * s.y - g[1] * s.x).abs(),
            norms: ci[0].hypot(ci[1]) * cj[0].hypot(cj[1]),
        });
    }

    /// Adds one 3D record kept with probability `p` (sums of the gas of [`Self::new`]
    /// with [`Dim::Three`]): the same sums with three components; |b| = (sigma/2)|sin chi|
    /// from |g x sigma_hat| / |g|.
    pub fn add3(&mut self, r: &WireRecord3, p: f64) {
        use glam::DVec3;
        let ci = DVec3::from_array(r.ci.map(f64::from));
        let cj = DVec3::from_array(r.cj.map(f64::from));
        let s = r.sigma_hat();
        let g = ci - cj;
        self.put(Pair {
            wt: 1.0 / p,
            alpha: f64::from(r.restitution),
            w: g.dot(s).abs() * f64::from(r.v0),
            dot: ci.dot(cj),
            g_len: g.length(),
            perp: g.cross(s).length(),
            norms: ci.length() * cj.length(),
        });
    }

    /// Adds one collision's terms, the same in every dimension.
    fn put(&mut self, c: Pair) {
        let Pair {
            wt,
            alpha,
            w,
            dot,
            g_len,
            perp,
            norms,
        } = c;
        self.records += 1;
        self.weight += wt;
        if w > 0.0 {
            self.inv_w += wt * (1.0 + alpha) / alpha / w;
        }
        if g_len > 0.0 {
            self.gamma += wt * dot / g_len;
            let b = 0.5 * perp / g_len;
            let bin = ((b * 2.0 * B_BINS as f64) as usize).min(B_BINS - 1);
            self.b_hist[bin] += wt;
            self.b_counts[bin] += 1;
        }
        if norms > 0.0 {
            let phi = (dot / norms).clamp(-1.0, 1.0).acos();
            self.phi += wt * phi;
            self.phi_hist[((phi / PI * PHI_BINS as f64) as usize).min(PHI_BINS - 1)] += wt;
        }
    }

    /// The interval's averages, for `n` particles at density `density` over real time `dt`.
    pub fn finish(&self, n: f64, density: f64, dt: f64) -> IntervalStats {
        let wsum = self.weight.max(f64::MIN_POSITIVE);
        let phi_w = PI / PHI_BINS as f64;
        let b_w = 0.5 / B_BINS as f64;
        let counted: u64 = self.b_counts.iter().sum();
        let expect = (counted as f64 / B_BINS as f64).max(f64::MIN_POSITIVE);
        // Eq. (g): the contact shell's area is 2 pi sigma (disks) or 4 pi sigma^2
        // (spheres), so the 3D denominator has 2 pi where the 2D one has pi.
        let g_contact = match self.dim {
            Dim::Two => self.inv_w / (n * density * PI * dt),
            Dim::Three => self.inv_w / (n * density * 2.0 * PI * dt),
        };
        // The |b| law: uniform (disks); P = 8 |b| (spheres), bin k of B holding the
        // fraction (2k + 1)/B^2 of the records.
        let b_chi2 = match self.dim {
            Dim::Two => self
                .b_counts
                .iter()
                .map(|&h| (h as f64 - expect).powi(2) / expect)
                .sum(),
            Dim::Three => self
                .b_counts
                .iter()
                .enumerate()
                .map(|(k, &h)| {
                    let e = (counted as f64 * (2 * k + 1) as f64 / (B_BINS * B_BINS) as f64)
                        .max(f64::MIN_POSITIVE);
                    (h as f64 - e).powi(2) / e
                })
                .sum(),
        };
        IntervalStats {
            g_contact,
            phi_mean_over_pi: self.phi / wsum / PI,
            gamma: self.gamma / wsum,
            p_phi: self.phi_hist.iter().map(|h| h / wsum / phi_w).collect(),
            p_b: self.b_hist.iter().map(|h| h / wsum / b_w).collect(),
            b_chi2,
        }
    }
}

#[cfg(test)]
mod tests;
