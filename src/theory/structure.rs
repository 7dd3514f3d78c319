//! Equilibrium structure of the hard-particle fluid: packing fraction, contact value g₀ and the
//! k → 0 structure factor S(0), for disks (Henderson 1975) and spheres (Carnahan–Starling 1969).
//!
//! Owns: the equations of state behind g₀ and S(0), [`g0_carnahan_starling`], and the `Dim`
//! methods [`Dim::packing_fraction`], [`Dim::close_packing`], [`Dim::g0`], [`Dim::g_hcs`],
//! [`Dim::compressibility_factor`] and [`Dim::structure_factor_s0`]. The d = 2 free functions of the module (`g0_henderson`, …) are
//! the `Dim::Two` cases. Sources: theory.md §3 (d = 2) and §10.2 (d = 3).

use super::Dim;
use std::f64::consts::{PI, SQRT_2};

/// Carnahan–Starling (1969) pair correlation at contact of hard spheres,
/// g₀ = (1 − φ/2)/(1 − φ)³, for packing fraction `phi` = πnσ³/6.
///
/// Dimensionless; 1 at φ = 0, 1.026682 at φ = π·0.02/6 (n = 0.02 σ⁻³). Consistent with the CS
/// equation of state Z = (1 + φ + φ² − φ³)/(1 − φ)³ = 1 + 4φg₀. Source: theory.md §10.2.
pub fn g0_carnahan_starling(phi: f64) -> f64 {
    (1.0 - phi / 2.0) / (1.0 - phi).powi(3)
}

/// Henderson packing-fraction form of the disk contact value, g₀ = (1 − 7η/16)/(1 − η)².
pub(super) fn henderson_g0(eta: f64) -> f64 {
    (1.0 - 7.0 * eta / 16.0) / ((1.0 - eta) * (1.0 - eta))
}

/// Henderson equation of state Z = βp/n = (1 + η²/8)/(1 − η)² = 1 + 2ηg₀.
pub(super) fn henderson_z(eta: f64) -> f64 {
    (1.0 + eta * eta / 8.0) / ((1.0 - eta) * (1.0 - eta))
}

/// Derivative dZ/dη of the Henderson EOS, [η(1−η)/4 + 2(1 + η²/8)]/(1 − η)³.
fn henderson_dz_deta(eta: f64) -> f64 {
    (eta * (1.0 - eta) / 4.0 + 2.0 * (1.0 + eta * eta / 8.0)) / (1.0 - eta).powi(3)
}

/// Carnahan–Starling equation of state Z = βp/n = (1 + φ + φ² − φ³)/(1 − φ)³.
pub(super) fn carnahan_starling_z(phi: f64) -> f64 {
    (1.0 + phi + phi * phi - phi.powi(3)) / (1.0 - phi).powi(3)
}

impl Dim {
    /// Packing fraction of `n` (σ⁻ᵈ): πnσ²/4 for disks (area), πnσ³/6 for spheres (volume).
    ///
    /// Dimensionless; 0.010472 at n = 0.02 σ⁻³, 0.052360 at n = 0.1 σ⁻³. Source: theory.md §3
    /// and §10.2.
    pub fn packing_fraction(self, n: f64) -> f64 {
        match self {
            Dim::Two => PI * n / 4.0,
            Dim::Three => PI * n / 6.0,
        }
    }

    /// Close packing: π/(2√3) = 0.9069 (hexagonal disks), π/(3√2) = 0.7405 (fcc/hcp spheres).
    ///
    /// The packing fractions at which the formulas here stop making sense (CS and Henderson
    /// diverge only at 1). Source: theory.md §10.2.
    pub fn close_packing(self) -> f64 {
        match self {
            Dim::Two => PI / (2.0 * 3f64.sqrt()),
            Dim::Three => PI / (3.0 * SQRT_2),
        }
    }

    /// Pair correlation at contact g₀ of the elastic fluid at number density `n` (σ⁻ᵈ):
    /// Henderson for disks (= `g0_henderson`), [`g0_carnahan_starling`] for spheres.
    ///
    /// Dimensionless; 1.026682 (n = 0.02 σ⁻³) and 1.144322 (n = 0.1 σ⁻³) for spheres.
    /// Source: theory.md §3 and §10.2.
    pub fn g0(self, n: f64) -> f64 {
        let eta = self.packing_fraction(n);
        match self {
            Dim::Two => henderson_g0(eta),
            Dim::Three => g0_carnahan_starling(eta),
        }
    }

    /// Contact value of the HCS measured by the in+out shell average of Eq. (g),
    /// g_HCS = (1+α)/(2α)·g₀ with g₀ = [`Dim::g0`]`(n)`; the factor holds in any d.
    ///
    /// Dimensionless; 1.083719 at n = 0.02 σ⁻³, α = 0.9 for spheres. Source: theory.md §3.
    pub fn g_hcs(self, n: f64, alpha: f64) -> f64 {
        (1.0 + alpha) / (2.0 * alpha) * self.g0(n)
    }

    /// Compressibility factor Z = βp/n of the elastic fluid at number density `n` (σ⁻ᵈ):
    /// Henderson (1 + η²/8)/(1 − η)² = 1 + 2ηg₀ for disks, Carnahan–Starling
    /// (1 + φ + φ² − φ³)/(1 − φ)³ = 1 + 4φg₀ for spheres.
    ///
    /// Dimensionless; 1.043006 at n = 0.02 σ⁻³ for spheres. Source: theory.md §3 and §10.2.
    pub fn compressibility_factor(self, n: f64) -> f64 {
        let eta = self.packing_fraction(n);
        match self {
            Dim::Two => henderson_z(eta),
            Dim::Three => carnahan_starling_z(eta),
        }
    }

    /// Static structure factor at k → 0 of the elastic fluid, S(0) = [∂(βp)/∂n]⁻¹ = 1/(Z + ηZ′):
    /// Henderson EOS for disks, Carnahan–Starling for spheres, where it is
    /// S(0) = (1 − φ)⁴/(1 + 4φ + 4φ² − 4φ³ + φ⁴).
    ///
    /// Dimensionless; 0.919836 (n = 0.02 σ⁻³) and 0.661106 (n = 0.1 σ⁻³) for spheres. It scales
    /// the variance of cell counts relative to Poisson. Source: theory.md §3 and §10.2.
    pub fn structure_factor_s0(self, n: f64) -> f64 {
        let eta = self.packing_fraction(n);
        match self {
            Dim::Two => 1.0 / (henderson_z(eta) + eta * henderson_dz_deta(eta)),
            Dim::Three => {
                let p = eta;
                let den = 1.0 + 4.0 * p + 4.0 * p * p - 4.0 * p.powi(3) + p.powi(4);
                (1.0 - p).powi(4) / den
            }
        }
    }
}
