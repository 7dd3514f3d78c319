//! Cooling rate, kurtosis, shear viscosity, critical length and shear-mode rate in d dimensions.
//!
//! Owns: the `Dim` methods of the first Sonine approximation (van Noije & Ernst 1998; Brey,
//! Dufty, Kim & Santos 1998 (BDKS); Brey & Cubero 2001), their Enskog extension at finite
//! density (Garzó & Dufty 1999 for d = 3, in the d-general form of Garzó 2005 and Garzó, Dufty &
//! Hrenya 2007), and the conversion between BDKS's time unit ν₀ = nT/η₀ and the collision time
//! τ. In 2D ν₀ is the collision frequency, so the two units coincide; in 3D ν₀ = (4/5)ν_B.
//! Sources: theory.md §1–§2 (d = 2) and §10.3–§10.4 (d = 3).

use super::{Dim, collision_frequency_hcs_factor};
use std::f64::consts::{PI, SQRT_2};

/// Common numerator 16(1−α)(1−2α²) of the linear a₂ formulas.
fn sonine_numerator(alpha: f64) -> f64 {
    16.0 * (1.0 - alpha) * (1.0 - 2.0 * alpha * alpha)
}

impl Dim {
    /// Ratio ν₀/ν_B = 4/(d+2) of BDKS's time unit ν₀ = nT/η₀ to the Maxwellian collision
    /// frequency per particle ν_B ([`Dim::boltzmann_collision_frequency`]): 1 for disks, 4/5 for
    /// spheres.
    ///
    /// η₀ = (d+2)Γ(d/2)/(8π^{(d−1)/2})·√(mT)/σ^{d−1} is the elastic first-Sonine viscosity.
    /// A rate r* in BDKS units is r*·ν₀/ν_B per unit τ (dτ/dt = ν_B/2 at g₀ = 1).
    /// Source: theory.md §0 and §10.3 (re-derived in theory3d.py).
    pub fn nu0_over_nu_b(self) -> f64 {
        match self {
            Dim::Two => 1.0,
            Dim::Three => 0.8,
        }
    }

    /// Lowest-order cooling rate per binary collision, ζ*₀ = (1 − α²)/d, in τ units:
    /// T = T₀e^{−2ζ*₀τ}, τ = collisions/N.
    ///
    /// From ΔE = −(1−α²)(m/4)w² per collision and ⟨w²⟩_coll = 4T/m in any d; equals
    /// [`Dim::zeta0_bdks`]·[`Dim::nu0_over_nu_b`]. 0.095 (disks, = `zeta0`) and 0.063333
    /// (spheres) at α = 0.9. Source: theory.md §0 and §10.3.
    pub fn zeta0(self, alpha: f64) -> f64 {
        (1.0 - alpha * alpha) / self.df()
    }

    /// Lowest-order cooling rate in BDKS units (per ν₀ = nT/η₀), ζ*₀ = (2+d)/(4d)·(1−α²).
    ///
    /// 0.095 (disks) and 0.079167 (spheres, 5(1−α²)/12) at α = 0.9. This is the ζ* of η* and
    /// L_c. Source: BDKS 1998, Brey & Cubero 2001 (theory.md §1, §10.3).
    pub fn zeta0_bdks(self, alpha: f64) -> f64 {
        let d = self.df();
        (2.0 + d) / (4.0 * d) * (1.0 - alpha * alpha)
    }

    /// Kurtosis a₂ of the HCS, van Noije & Ernst (1998), linear in a₂:
    /// a₂ = 16(1−α)(1−2α²)/[9 + 24d − α(41 − 8d) + 30α²(1−α)].
    ///
    /// Dimensionless; −0.026862 (disks) and −0.014560 (spheres) at α = 0.9; 0 at α = 1.
    /// Source: theory.md §1 and §10.3 (re-derived exactly for d = 3 in theory3d.py).
    pub fn a2_vne(self, alpha: f64) -> f64 {
        let d = self.df();
        let den = 9.0 + 24.0 * d - alpha * (41.0 - 8.0 * d) + 30.0 * alpha * alpha * (1.0 - alpha);
        sonine_numerator(alpha) / den
    }

    /// Kurtosis from the "alternative" linearization, a₂ᵛᴺᴱ/(1 + a₂ᵛᴺᴱ) =
    /// 16(1−α)(1−2α²)/[25 + 24d − α(57 − 8d) − 2α²(1−α)].
    ///
    /// Dimensionless; −0.027603 (disks) and −0.014776 (spheres) at α = 0.9. Source: theory.md
    /// §1 and §10.3.
    pub fn a2_alt(self, alpha: f64) -> f64 {
        let d = self.df();
        let den = 25.0 + 24.0 * d - alpha * (57.0 - 8.0 * d) - 2.0 * alpha * alpha * (1.0 - alpha);
        sonine_numerator(alpha) / den
    }

    /// First-Sonine cooling rate per Maxwellian collision in τ units, ζ*₀(1 + 3a₂/16) with
    /// ζ*₀ = [`Dim::zeta0`] (the factor is the same in every d).
    ///
    /// 0.094522 (disks) and 0.063160 (spheres) at α = 0.9 with a₂ᵛᴺᴱ. Source: theory.md §1 and
    /// §10.3.
    pub fn zeta_sonine(self, alpha: f64, a2: f64) -> f64 {
        self.zeta0(alpha) * (1.0 + 3.0 * a2 / 16.0)
    }

    /// First-Sonine cooling rate in BDKS units, (2+d)/(4d)(1−α²)(1 + 3a₂/16).
    ///
    /// 0.094522 (disks) and 0.078951 (spheres) at α = 0.9 with a₂ᵛᴺᴱ. Source: BDKS 1998
    /// (theory.md §1, §10.3).
    pub fn zeta_sonine_bdks(self, alpha: f64, a2: f64) -> f64 {
        self.zeta0_bdks(alpha) * (1.0 + 3.0 * a2 / 16.0)
    }

    /// Cooling rate per *actual* collision, ζ*₀(1 + 3a₂/16)/(1 − a₂/16) (T = T₀e^{−2ζ_eff τ}
    /// with τ = collisions counted/N); the HCS collision-frequency factor 1 − a₂/16 holds in
    /// d = 2 and 3.
    ///
    /// 0.094363 (disks) and 0.063103 (spheres) at α = 0.9 with a₂ᵛᴺᴱ. Source: theory.md §1
    /// and §10.3.
    pub fn zeta_eff(self, alpha: f64, a2: f64) -> f64 {
        self.zeta_sonine(alpha, a2) / collision_frequency_hcs_factor(a2)
    }

    /// Shear-viscosity collision frequency in BDKS units,
    /// ν*_η = (3/(4d))(1 − α + 2d/3)(1+α)(1 − a₂/32); for spheres (3−α)(1+α)/4·(1 − a₂/32).
    ///
    /// 0.997500 (a₂ = 0) and 0.997954 (a₂ᵛᴺᴱ) for spheres at α = 0.9. Source: BDKS 1998, Brey
    /// & Cubero 2001; re-derived in theory.py (d = 2) and theory3d.py (d = 3).
    pub fn nu_eta_star(self, alpha: f64, a2: f64) -> f64 {
        let d = self.df();
        3.0 / (4.0 * d) * (1.0 - alpha + 2.0 * d / 3.0) * (1.0 + alpha) * (1.0 - a2 / 32.0)
    }

    /// Reduced shear viscosity of the dilute gas, η* = 1/(ν*_η − ζ*/2), in units of η₀, with
    /// ζ* = [`Dim::zeta_sonine_bdks`].
    ///
    /// 1.043932 (a₂ = 0) and 1.043320 (a₂ᵛᴺᴱ) for spheres at α = 0.9. Source: BDKS 1998, Brey
    /// & Cubero 2001 (theory.md §2, §10.4).
    pub fn eta_star(self, alpha: f64, a2: f64) -> f64 {
        1.0 / (self.nu_eta_star(alpha, a2) - self.zeta_sonine_bdks(alpha, a2) / 2.0)
    }

    /// Enskog shear viscosity at number density `n` (σ⁻ᵈ), in units of the dilute η₀:
    /// η* = η*_k[1 + 2^{d−1}/(d+2)·φχ(1+α)] + d/(d+2)·γ*, with
    /// η*_k = [1 − 2^{d−2}/(d+2)·(1+α)(1−3α)φχ]/(χν*_η − χζ*/2) and the bulk viscosity
    /// γ* = 2^{2d+1}/(π(d+2))·φ²χ(1+α)(1 − a₂/16); φ = [`Dim::packing_fraction`], χ = [`Dim::g0`].
    ///
    /// Equals [`Dim::eta_star`] at n = 0; 1.048207 at n = 0.02 σ⁻³ (spheres, α = 0.9, a₂ᵛᴺᴱ).
    /// Source: Garzó & Dufty 1999 (d = 3), Garzó 2005 (any d); theory.md §10.4.
    pub fn eta_star_enskog(self, n: f64, alpha: f64, a2: f64) -> f64 {
        let (phi, chi) = (self.packing_fraction(n), self.g0(n));
        let d = self.df();
        let two_d = 2f64.powi(self.d() as i32);
        let zeta = chi * self.zeta_sonine_bdks(alpha, a2);
        let nu = chi * self.nu_eta_star(alpha, a2);
        let kinetic = (1.0
            - two_d / 4.0 / (d + 2.0) * (1.0 + alpha) * (1.0 - 3.0 * alpha) * phi * chi)
            / (nu - zeta / 2.0);
        let bulk = 2.0 * two_d * two_d / (PI * (d + 2.0)) * phi * phi * chi * (1.0 + alpha);
        let bulk = bulk * collision_frequency_hcs_factor(a2);
        kinetic * (1.0 + two_d / 2.0 / (d + 2.0) * phi * chi * (1.0 + alpha)) + d / (d + 2.0) * bulk
    }

    /// Prefactor C_d(2+d)Γ(d/2)/(2π^{(d−3)/2}) of the paper's Eq. (lc): 4√(2π) = 10.0265 for
    /// disks (C₂ = 2√2), 5√2π^{3/2}/4 = 9.843506 for spheres (C₃ = π√2).
    ///
    /// It is 2η₀k/(n√(mT)) × L/λ_H for the box's smallest k = 2π/L, the numerator of
    /// [`Dim::kstar`]. Source: theory.md §2 and §10.4 (derived there for d = 3).
    pub fn lc_prefactor(self) -> f64 {
        match self {
            Dim::Two => 4.0 * (2.0 * PI).sqrt(),
            Dim::Three => 5.0 * SQRT_2 * PI * PI.sqrt() / 4.0,
        }
    }

    /// Critical box length of the shear instability of the dilute gas,
    /// L_c/λ_H = [`Dim::lc_prefactor`]·√(η*/(2ζ*)) with η* = [`Dim::eta_star`] and
    /// ζ* = [`Dim::zeta_sonine_bdks`] (BDKS units on both).
    ///
    /// In λ_H; 25.3027 (a₂ᵛᴺᴱ) and 25.2755 (a₂ = 0) for spheres at α = 0.9. Source: theory.md
    /// §2 and §10.4.
    pub fn lc_over_lambda_h(self, alpha: f64, a2: f64) -> f64 {
        let zeta = self.zeta_sonine_bdks(alpha, a2);
        self.lc_prefactor() * (self.eta_star(alpha, a2) / (2.0 * zeta)).sqrt()
    }

    /// Critical box length at number density `n` (Enskog), L_c/λ_H = prefactor·√(η*/(2χζ*)),
    /// η* = [`Dim::eta_star_enskog`], χ = [`Dim::g0`]`(n)`; λ_H is still the dilute
    /// [`Dim::lambda_h`].
    ///
    /// In λ_H; 25.0301 (a₂ᵛᴺᴱ) and 25.0032 (a₂ = 0) at n = 0.02 σ⁻³ for spheres, α = 0.9.
    /// Source: Garzó 2005; theory.md §10.4.
    pub fn lc_over_lambda_h_enskog(self, n: f64, alpha: f64, a2: f64) -> f64 {
        let zeta = self.g0(n) * self.zeta_sonine_bdks(alpha, a2);
        self.lc_prefactor() * (self.eta_star_enskog(n, alpha, a2) / (2.0 * zeta)).sqrt()
    }

    /// Smallest reduced wave number of the box, k* = 2η₀k/(n√(mT)) with k = 2π/L and
    /// L = `box_mfp`·λ_H, i.e. k* = [`Dim::lc_prefactor`]/`box_mfp` (independent of n); for
    /// disks the paper's 2π/(√π nσL).
    ///
    /// Dimensionless; 0.123044 for spheres at L = 80 λ_H. Source: theory.md §2 and §10.4.
    pub fn kstar(self, box_mfp: f64) -> f64 {
        self.lc_prefactor() / box_mfp
    }

    /// Growth rate of the shear mode of the dilute gas, scaled by v₀(t), per unit τ:
    /// s⊥ = (ν₀/ν_B)(ζ* − η*k*²/2) with ζ* = [`Dim::zeta_sonine_bdks`], η* = [`Dim::eta_star`],
    /// k* = [`Dim::kstar`]`(box_mfp)`; = ζ*_τ − (4/(d+2))η*k*²/2.
    ///
    /// Per unit τ (Maxwellian collisions, as `s_perp`); 0.056842 (a₂ᵛᴺᴱ) and 0.057011 (a₂ = 0)
    /// for spheres at α = 0.9, L = 80 λ_H. Vanishes at `box_mfp` = [`Dim::lc_over_lambda_h`].
    /// Source: linearized Navier–Stokes, theory.md §2 and §10.4.
    pub fn s_perp(self, alpha: f64, a2: f64, box_mfp: f64) -> f64 {
        let k = self.kstar(box_mfp);
        let zeta = self.zeta_sonine_bdks(alpha, a2);
        self.nu0_over_nu_b() * (zeta - self.eta_star(alpha, a2) * k * k / 2.0)
    }

    /// Growth rate of the shear mode at number density `n` (Enskog), per unit τ:
    /// s⊥ = (ν₀/(χν_B))(χζ* − η*k*²/2), η* = [`Dim::eta_star_enskog`], χ = [`Dim::g0`]`(n)`.
    ///
    /// Per unit τ; 0.056978 (a₂ᵛᴺᴱ) at n = 0.02 σ⁻³ for spheres, α = 0.9, L = 80 λ_H. Vanishes
    /// at `box_mfp` = [`Dim::lc_over_lambda_h_enskog`]. Source: theory.md §10.4.
    pub fn s_perp_enskog(self, n: f64, alpha: f64, a2: f64, box_mfp: f64) -> f64 {
        let (k, chi) = (self.kstar(box_mfp), self.g0(n));
        let zeta = chi * self.zeta_sonine_bdks(alpha, a2);
        let eta = self.eta_star_enskog(n, alpha, a2);
        self.nu0_over_nu_b() / chi * (zeta - eta * k * k / 2.0)
    }
}
