//! Collision statistics of an elastic, uncorrelated gas in d = 2 and 3: the angle φ between the
//! two velocities of a colliding pair, the impact parameter, and the finite-N value of Γ.
//!
//! Owns: the `Dim` methods [`Dim::p_phi_elastic`], [`Dim::phi_mean_over_pi`],
//! [`Dim::phi_mean_elastic_over_pi`], [`Dim::p_b_elastic`], [`Dim::b_mean_elastic`],
//! [`Dim::b2_mean_elastic`] and [`Dim::gamma_finite_n`]. φ is what the analysis measures (the
//! lab-frame angle in [0, π] between v_i and v_j, not the angle between g and σ̂), and |b| is
//! (σ/2)|sin χ| with χ the angle between g and σ̂, as in `src/analysis/collisions/`.
//! Sources: theory.md §5 (d = 2) and §10.5 (d = 3).

use super::Dim;
use super::quadrature::{PHI_TOL, elastic_norm, integrate, phi_kernel, phi_norm};
use std::f64::consts::PI;

impl Dim {
    /// Collision-weighted density of the angle φ ∈ [0, π] between the two velocities of a
    /// colliding pair in an elastic Maxwellian gas, P_el(φ) = K_d(φ)/Z_d with
    /// K_d(φ) = sin^{d−2}φ ∫₀^{π/2} sin^{d−1}u √(1 − cos φ sin u) du, by quadrature.
    ///
    /// Per radian (∫₀^π P dφ = 1); for spheres 0 at 0 and π, 0.129631 at 30°, 0.520650 at 90°,
    /// 0.537882 at 120°. Returns 0 outside [0, π]. Source: theory.md §5 and §10.5.
    pub fn p_phi_elastic(self, phi: f64) -> f64 {
        if !(0.0..=PI).contains(&phi) {
            return 0.0;
        }
        phi_kernel(self, phi, 0.0) / elastic_norm(self)
    }

    /// Mean collision angle ⟨φ⟩/π for the first-order Sonine HCS distribution with kurtosis
    /// `a2`; the kernel weight is [1 + a₂(11/8 − 35 sin²u/16)] (disks) or
    /// [1 + a₂(23/8 − 63 sin²u/16)] (spheres).
    ///
    /// Dimensionless (fraction of π), by quadrature; for spheres 0.560660 (a₂ = 0) and 0.560871
    /// (a₂ᵛᴺᴱ at α = 0.9). Source: theory.md §5 and §10.5.
    pub fn phi_mean_over_pi(self, a2: f64) -> f64 {
        let first = integrate(&|p| p * phi_kernel(self, p, a2), 0.0, PI, PHI_TOL);
        first / phi_norm(self, a2) / PI
    }

    /// Mean collision angle ⟨φ⟩_el/π of a colliding pair in an elastic uncorrelated gas.
    ///
    /// Dimensionless (fraction of π); 0.595167 (107.130°) for disks, 0.560660 (100.919°) for
    /// spheres. An unweighted pair gives 1/2 in both. Source: theory.md §5 and §10.5.
    pub fn phi_mean_elastic_over_pi(self) -> f64 {
        self.phi_mean_over_pi(0.0)
    }

    /// Collision-weighted density of |b| = (σ/2)|sin χ| ∈ [0, σ/2] under molecular chaos: 2/σ
    /// (uniform) for disks, 8|b|/σ² for spheres (rate ∝ cos χ dΩ, so sin χ has density 2 sin χ).
    ///
    /// Per unit |b| (σ = 1); 0 outside [0, 1/2]. The geometric impact parameter σ sin χ of
    /// spheres has density 2b/σ² on [0, σ]. Any isotropic velocity distribution gives the same
    /// law. Source: theory.md §5 and §10.5.
    pub fn p_b_elastic(self, b: f64) -> f64 {
        if !(0.0..=0.5).contains(&b) {
            return 0.0;
        }
        match self {
            Dim::Two => 2.0,
            Dim::Three => 8.0 * b,
        }
    }

    /// ⟨|b|⟩ of [`Dim::p_b_elastic`]: σ/4 (disks), σ/3 (spheres).
    ///
    /// In σ. Source: theory.md §5 and §10.5.
    pub fn b_mean_elastic(self) -> f64 {
        match self {
            Dim::Two => 0.25,
            Dim::Three => 1.0 / 3.0,
        }
    }

    /// ⟨b²⟩ of [`Dim::p_b_elastic`]: σ²/12 (disks), σ²/8 (spheres).
    ///
    /// In σ². Source: theory.md §5 and §10.5.
    pub fn b2_mean_elastic(self) -> f64 {
        match self {
            Dim::Two => 1.0 / 12.0,
            Dim::Three => 0.125,
        }
    }

    /// Elastic finite-N value of Γ = ⟨c_i·c_j/|c_i − c_j|⟩_coll with zero total momentum,
    /// Γ_N = −⟨c²⟩/((N − 1)⟨|c₁₂|⟩) = −(d/2)Γ(d/2)/(√2 Γ((d+1)/2))/(N − 1), c = v/v₀,
    /// v₀ = √(2T/m): −√(2/π)/(N − 1) for disks, −(3/4)√(π/2)/(N − 1) for spheres.
    ///
    /// Dimensionless, to leading order in 1/N, for `n_particles` = N ≥ 2; −0.939986/(N − 1)
    /// for spheres. Source: theory.md §5 and §10.5.
    pub fn gamma_finite_n(self, n_particles: usize) -> f64 {
        let coefficient = match self {
            Dim::Two => (2.0 / PI).sqrt(),
            Dim::Three => 0.75 * (PI / 2.0).sqrt(),
        };
        -coefficient / (n_particles as f64 - 1.0)
    }
}
