//! Kinetic-theory reference values for smooth inelastic hard disks (d = 2) and spheres (d = 3).
//!
//! This module owns the *reference numbers* that the simulations are tested against: pure
//! functions of the physical parameters, with no state and no simulation. Every formula is quoted
//! from `docs/theory/theory.md` (which derives or checks each of them in `docs/theory/theory.py`
//! and `docs/theory/theory3d.py`), and the unit tests compare each function with
//! `tests/data/theory_values.json`, a verbatim copy of the numbers those scripts computed.
//!
//! The free functions below are the d = 2 API (disks, the paper's setting). The same quantities
//! for either dimension are methods of [`Dim`]: `Dim::Two.f(..)` equals `f(..)` value for value,
//! and `Dim::Three` gives the hard-sphere values (theory.md §10). Submodules: [`Dim`] and the box
//! (`dim`), `structure` (g₀, S(0)), `transport` (ζ*, a₂, η*, L_c, s⊥), `collisions` (P(φ),
//! P(|b|), Γ) and the quadrature behind P(φ).
//!
//! Setting and conventions (theory.md, header and §0):
//! - smooth inelastic hard disks, d = 2, with σ = m = k_B = 1, so lengths are in σ, number
//!   densities in σ⁻² and masses in m (spheres: σ⁻³, T = m⟨v²⟩/3 with T(0) = 1);
//! - the energy unit is the initial kinetic energy per particle, ⟨v²⟩/2 = 1, so T(0) = 1 and
//!   v₀(0) = √2; times are in units of σ√(m/T(0));
//! - τ = (number of binary collisions)/N, each collision counted once; Haff's law is then
//!   T = T₀ e^{−2ζ*τ};
//! - λ_H = 1/(2√2 nσ) is the homogeneous mean free path, and box sizes are given in units of λ_H
//!   (the paper uses L = 80 λ_H);
//! - a₂ is the kurtosis coefficient of the Sonine expansion; a₂ = 0 gives the lowest order.

mod collisions;
mod dim;
mod quadrature;
mod structure;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_3d;
mod transport;

pub use dim::Dim;
pub use structure::g0_carnahan_starling;

// ---------------------------------------------------------------------------------------------
// Geometry of the box
// ---------------------------------------------------------------------------------------------

/// Homogeneous mean free path λ_H = 1/(2√2 nσ), in σ, for number density `n` (σ⁻²).
///
/// Source: the paper's definition (theory.md, header); it equals ⟨|v|⟩/ν_B (theory.md §4).
pub fn lambda_h(n: f64) -> f64 {
    Dim::Two.lambda_h(n)
}

/// Side L = `box_mfp` · λ_H(n) of the square periodic box, in σ.
///
/// `box_mfp` is the side in units of λ_H (80 in the paper); `n` is in σ⁻². Source: theory.md §3
/// (L = 565.685 σ at n = 0.05, 2262.742 σ at n = 0.0125).
pub fn box_side(n: f64, box_mfp: f64) -> f64 {
    Dim::Two.box_side(n, box_mfp)
}

/// Number of particles N = n L² (rounded to the nearest integer) in a box of side
/// L = `box_mfp` · λ_H at number density `n` (σ⁻²).
///
/// N = box_mfp²/(8n): 16000 at n = 0.05 and 64000 at n = 0.0125 for L = 80 λ_H ("N = 800/n",
/// theory.md §7).
pub fn particles_for(n: f64, box_mfp: f64) -> usize {
    Dim::Two.particles_for(n, box_mfp)
}

// ---------------------------------------------------------------------------------------------
// Cooling rate and kurtosis (theory.md §1)
// ---------------------------------------------------------------------------------------------

/// Lowest-order dimensionless cooling rate ζ*₀ = (2+d)/(4d)·(1−α²), for d = 2: (1−α²)/2.
///
/// Per binary collision in τ units (T = T₀e^{−2ζ*τ}); 0.095 at α = 0.9. Source: BDKS 1998,
/// Brey & Cubero 2001 (theory.md §1), and the paper's Eq. (zeta). In d = 2 the BDKS value and the
/// per-collision value (1−α²)/d coincide; for spheres they differ ([`Dim::zeta0`],
/// [`Dim::zeta0_bdks`], theory.md §10.3).
pub fn zeta0(alpha: f64) -> f64 {
    Dim::Two.zeta0(alpha)
}

/// Kurtosis a₂ of the homogeneous cooling state, van Noije & Ernst (1998), linear in a₂:
/// a₂ = 16(1−α)(1−2α²)/[9 + 24d − α(41 − 8d) + 30α²(1−α)] with d = 2.
///
/// Dimensionless; −0.026862 at α = 0.9. Source: theory.md §1 (re-derived exactly in theory.py).
pub fn a2_vne(alpha: f64) -> f64 {
    Dim::Two.a2_vne(alpha)
}

/// Kurtosis a₂ from the "alternative" linearization (divide the HCS condition by 1 + a₂ first):
/// a₂ = 16(1−α)(1−2α²)/[25 + 24d − α(57 − 8d) − 2α²(1−α)] = a₂ᵛᴺᴱ/(1 + a₂ᵛᴺᴱ), d = 2.
///
/// Dimensionless; −0.027603 at α = 0.9. Source: theory.md §1 (attribution to Brilliantov &
/// Pöschel unverified there; the formula is derived in theory.py).
pub fn a2_alt(alpha: f64) -> f64 {
    Dim::Two.a2_alt(alpha)
}

/// First-Sonine cooling rate ζ* = ζ*₀(1 + 3a₂/16) (the same factor for every d; BDKS write
/// 1 + 3c*/32 with c* = 2a₂).
///
/// Dimensionless, per Maxwellian collision time as in BDKS (ζ = ζ*ν₀); a₂ = 0 gives ζ*₀.
/// 0.094522 at α = 0.9 with a₂ᵛᴺᴱ. Source: van Noije & Ernst 1998, BDKS 1998 (theory.md §1).
pub fn zeta_sonine(alpha: f64, a2: f64) -> f64 {
    Dim::Two.zeta_sonine(alpha, a2)
}

/// Ratio ν/ν_M = 1 − a₂/16 of the HCS collision frequency to the Maxwellian one (first order in
/// a₂; the exact ansatz value is (1+3a₂/32)(1−5a₂/32), in d = 2 and 3 alike).
///
/// Dimensionless; 1.001679 with a₂ᵛᴺᴱ at α = 0.9 (disks), 1.000910 for spheres. Source:
/// theory.md §1 and §10.3.
pub fn collision_frequency_hcs_factor(a2: f64) -> f64 {
    1.0 - a2 / 16.0
}

/// Cooling rate per *actual* collision, ζ_eff = ζ*₀(1 + 3a₂/16)/(1 − a₂/16), so that
/// T = T₀e^{−2ζ_eff τ} with τ = (collisions counted)/N.
///
/// Dimensionless; 0.094363 at α = 0.9 with a₂ᵛᴺᴱ. Source: theory.md §1 (= ζ*₀⟨w²⟩_coll/(4T/m)).
pub fn zeta_eff(alpha: f64, a2: f64) -> f64 {
    Dim::Two.zeta_eff(alpha, a2)
}

// ---------------------------------------------------------------------------------------------
// Shear viscosity, critical length, shear-mode rate (theory.md §2)
// ---------------------------------------------------------------------------------------------

/// Shear-viscosity collision frequency ν*_η = (3/(4d))(1 − α + 2d/3)(1+α)(1 − a₂/32); for d = 2,
/// (7−3α)(1+α)/8·(1 − a₂/32).
///
/// Dimensionless (units of ν₀ = nT/η₀); 1.021250 (a₂ = 0) and 1.022107 (a₂ᵛᴺᴱ) at α = 0.9.
/// Source: BDKS 1998 (1 − c*/64), Brey & Cubero 2001; re-derived in theory.py (theory.md §2).
pub fn nu_eta_star(alpha: f64, a2: f64) -> f64 {
    Dim::Two.nu_eta_star(alpha, a2)
}

/// Reduced shear viscosity η* = 1/(ν*_η − ζ*/2), with ζ* = ζ*₀(1 + 3a₂/16) the first-Sonine
/// cooling rate (ζ*₀ when a₂ = 0).
///
/// Dimensionless (units of the elastic η₀); 1.026958 (a₂ = 0) and 1.025803 (a₂ᵛᴺᴱ) at α = 0.9.
/// Source: BDKS 1998, Brey & Cubero 2001 (theory.md §2).
pub fn eta_star(alpha: f64, a2: f64) -> f64 {
    Dim::Two.eta_star(alpha, a2)
}

/// Critical box length of the shear instability, L_c/λ_H = 4√(2π)·√(η*/(2ζ*)) (paper's Eq. (lc)
/// for d = 2; prefactor [`Dim::lc_prefactor`]), with η* = [`eta_star`] and ζ* = [`zeta_sonine`].
///
/// In units of λ_H; 23.3562 with a₂ᵛᴺᴱ (the paper's 23.36) and 23.3104 at lowest order (a₂ = 0),
/// α = 0.9. Source: theory.md §2.
pub fn lc_over_lambda_h(alpha: f64, a2: f64) -> f64 {
    Dim::Two.lc_over_lambda_h(alpha, a2)
}

/// Smallest reduced wave number of the box, k* = 2π/(√π nσ L) with L = `box_mfp`·λ_H, i.e.
/// k* = 4√(2π)/`box_mfp` (independent of n).
///
/// Dimensionless; √(2π)/20 = 0.125331 at L = 80 λ_H (k*² = π/200). Source: theory.md §2.
pub fn kstar(box_mfp: f64) -> f64 {
    Dim::Two.kstar(box_mfp)
}

/// Growth rate of the shear (transverse velocity) mode, scaled by v₀(t) and per unit τ:
/// s⊥ = ζ* − η*k*²/2, with ζ* = [`zeta_sonine`], η* = [`eta_star`], k* = [`kstar`]`(box_mfp)`.
///
/// Per unit τ (collisions per particle counted once); 0.086465 with a₂ᵛᴺᴱ and 0.086934 at
/// lowest order for α = 0.9, L = 80 λ_H (the paper's 8.64·10⁻², 2s⊥ = 0.173). Source: linearized
/// Navier–Stokes, theory.md §2. It vanishes at `box_mfp` = [`lc_over_lambda_h`].
pub fn s_perp(alpha: f64, a2: f64, box_mfp: f64) -> f64 {
    Dim::Two.s_perp(alpha, a2, box_mfp)
}

// ---------------------------------------------------------------------------------------------
// Structure: packing, contact value, S(0) (theory.md §3)
// ---------------------------------------------------------------------------------------------

/// Packing (area) fraction η = πnσ²/4 of disks at number density `n` (σ⁻²).
///
/// Dimensionless; 0.039270 at n = 0.05, 0.009817 at n = 0.0125. Source: theory.md §3.
pub fn packing_fraction(n: f64) -> f64 {
    Dim::Two.packing_fraction(n)
}

/// Henderson (1975) pair correlation at contact for hard disks, g₀ = (1 − 7η/16)/(1 − η)², with
/// η = [`packing_fraction`]`(n)`; identical to the paper's 1 + π(25−4πn)n/(4(4−πn)²).
///
/// Dimensionless; 1.064807 at n = 0.05, 1.015547 at n = 0.0125. Source: theory.md §3.
pub fn g0_henderson(n: f64) -> f64 {
    Dim::Two.g0(n)
}

/// Contact value of g in the homogeneous cooling state as measured by the paper's Eq. (g)
/// (in+out shell average): g_HCS = (1+α)/(2α)·g₀, g₀ = [`g0_henderson`]`(n)`.
///
/// Dimensionless; 1.123963 (n = 0.05) and 1.071966 (n = 0.0125) at α = 0.9, the paper's Fig. 6
/// lines. Source: paper's Eq. (ghcs), theory.md §3.
pub fn g_hcs(n: f64, alpha: f64) -> f64 {
    Dim::Two.g_hcs(n, alpha)
}

/// Static structure factor at k → 0 of elastic hard disks, S(0) = [∂(βp)/∂n]⁻¹ = 1/(Z + ηZ′(η))
/// from the Henderson EOS Z = (1 + η²/8)/(1 − η)², η = [`packing_fraction`]`(n)`.
///
/// Dimensionless; 0.85278 at n = 0.05, 0.96136 at n = 0.0125. It reduces the variance of cell
/// counts relative to Poisson. Source: theory.md §3.
pub fn structure_factor_s0(n: f64) -> f64 {
    Dim::Two.structure_factor_s0(n)
}

// ---------------------------------------------------------------------------------------------
// Collision frequency and Haff's law (theory.md §4)
// ---------------------------------------------------------------------------------------------

/// Enskog collision frequency per particle in 2D, ν_E = 2nσg₀√(πT/m), g₀ = [`g0_henderson`]`(n)`.
///
/// `n` in σ⁻², `t` the temperature (k_BT = m⟨v²⟩/2, units of T(0)); result per unit time.
/// 0.188732 at n = 0.05 and 0.045000 at n = 0.0125 for T = 1; total collisions per unit time are
/// Nν_E/2. Source: theory.md §4.
pub fn enskog_collision_frequency(n: f64, t: f64) -> f64 {
    Dim::Two.enskog_collision_frequency(n, t)
}

/// Boltzmann (low-density, g₀ = 1) collision frequency per particle in 2D, ν_B = 2nσ√(πT/m);
/// also ν₀ = nT/η₀ of BDKS.
///
/// `n` in σ⁻², `t` in units of T(0); result per unit time. Source: theory.md §0 and §4.
pub fn boltzmann_collision_frequency(n: f64, t: f64) -> f64 {
    Dim::Two.boltzmann_collision_frequency(n, t)
}

/// Haff's law in collision time, T(τ)/T₀ = e^{−2ζτ}, with τ = (binary collisions)/N.
///
/// `zeta` is the cooling rate per collision ([`zeta0`] for the paper's Eq. (Haff), or
/// [`zeta_eff`] at first Sonine order); returns T in units of T₀ = T(0) = 1. Source: theory.md §0
/// and §4 (5.78e-2 vs 5.90e-2 at τ = 15 for ζ*₀ vs ζ_eff).
pub fn haff_temperature(tau: f64, zeta: f64) -> f64 {
    (-2.0 * zeta * tau).exp()
}

/// Haff time scale t₀ = 2/(ζ*₀ ν(T₀)) with ν(T₀) = g₀·2nσ√(πT₀/m) and T₀ = 1.
///
/// Pass `g0` = [`g0_henderson`]`(n)` for MD (Enskog) or 1 for the Boltzmann form the paper
/// prints (g₀ cancels in τ). Units of time; t₀ = 111.55 (n = 0.05) and 467.83 (n = 0.0125) with
/// the Enskog factor at α = 0.9. Source: theory.md §4 (paper's t₀ formula, t₀⁻¹ = ζ*ν₀(T₀)/2).
pub fn haff_t0(n: f64, alpha: f64, g0: f64) -> f64 {
    Dim::Two.haff_t0(n, alpha, g0)
}

/// Real time of Haff's law as a function of collision time, t(τ) = t₀(e^{ζτ} − 1).
///
/// `t0` from [`haff_t0`], `zeta` the cooling rate per collision; units of time. Source:
/// theory.md §4.
pub fn haff_time_of_tau(tau: f64, t0: f64, zeta: f64) -> f64 {
    t0 * (zeta * tau).exp_m1()
}

/// Collision time of Haff's law as a function of real time, τ(t) = ln(1 + t/t₀)/ζ.
///
/// `t` and `t0` in units of time; τ counts binary collisions per particle once. Source:
/// theory.md §4.
pub fn haff_tau_of_time(t: f64, t0: f64, zeta: f64) -> f64 {
    (t / t0).ln_1p() / zeta
}

/// Haff's law in real time, T(t)/T₀ = 1/(1 + t/t₀)².
///
/// `t` and `t0` in units of time; returns T in units of T₀. Source: theory.md §4.
pub fn haff_temperature_of_time(t: f64, t0: f64) -> f64 {
    let x = 1.0 + t / t0;
    1.0 / (x * x)
}

// ---------------------------------------------------------------------------------------------
// Collision statistics of an uncorrelated gas (theory.md §5)
// ---------------------------------------------------------------------------------------------

/// Collision-weighted density of the angle φ ∈ [0, π] between the two velocities of a colliding
/// pair in an elastic, uncorrelated (Maxwellian) gas, P_el(φ) = K(φ)/Z with
/// K(φ) = ∫₀^{π/2} sin u √(1 − cos φ sin u) du and Z = ∫₀^π K dφ, computed by quadrature.
///
/// Per radian (∫₀^π P dφ = 1); 0.13185 at 0°, 0.33762 at 90°, 0.45016 at 180°. Returns 0 outside
/// [0, π]. Source: theory.md §5 (derived analytically there).
pub fn p_phi_elastic(phi: f64) -> f64 {
    Dim::Two.p_phi_elastic(phi)
}

/// Mean collision angle ⟨φ⟩/π of a colliding pair for the first-order Sonine HCS distribution
/// with kurtosis `a2`: the kernel weight is [1 + a₂(11/8 − 35 sin²u/16)] inside K(φ).
///
/// Dimensionless (fraction of π), by quadrature; 0.595167 for a₂ = 0 and 0.595758 for a₂ᵛᴺᴱ at
/// α = 0.9 (d⟨φ⟩/da₂ = −0.0220π). Source: theory.md §5.
pub fn phi_mean_over_pi(a2: f64) -> f64 {
    Dim::Two.phi_mean_over_pi(a2)
}

/// Mean collision angle ⟨φ⟩_el/π of a colliding pair in an elastic uncorrelated gas, computed by
/// quadrature of P_el(φ) = K(φ)/Z.
///
/// Dimensionless (fraction of π); 0.595167 (107.130°; the paper's "≃ 0.59π ∼ 107°"). An unweighted
/// pair would give 1/2. Source: theory.md §5.
pub fn phi_mean_elastic_over_pi() -> f64 {
    Dim::Two.phi_mean_elastic_over_pi()
}

/// Elastic finite-N value of Γ = ⟨c_i·c_j/|c_i − c_j|⟩_coll with zero total momentum:
/// Γ_N = −√(2/π)/(N − 1), for `n_particles` = N ≥ 2 (Γ = 0 exactly under molecular chaos).
///
/// Dimensionless; −4.99e-5, −1.25e-5 and −3.9e-7 for N = 16000, 64000, 2.048·10⁶.
/// Source: theory.md §5.
pub fn gamma_finite_n(n_particles: usize) -> f64 {
    Dim::Two.gamma_finite_n(n_particles)
}

// ---------------------------------------------------------------------------------------------
// Noise floors of the cell fields (theory.md §6)
// ---------------------------------------------------------------------------------------------

/// Elastic (homogeneous) noise floor of the scaled flow field,
/// δ_u^el = ⟨(n_c/n_H)(u_c/v₀)²⟩ = (1 − p)/N̄_c · N/(N − 1) = (cells − 1)/(N − 1), with p = 1/cells,
/// N̄_c = N/cells, N = `n_particles` (Σv = 0).
///
/// Dimensionless; 5.619e-2, 1.405e-2 and 4.390e-4 for N = 16000, 64000, 2.048·10⁶ on 30×30 cells
/// (`cells` = 900). Independent of density structure. Source: theory.md §6.
pub fn delta_u_elastic(n_particles: usize, cells: usize) -> f64 {
    (cells as f64 - 1.0) / (n_particles as f64 - 1.0)
}

/// Ideal-gas (multinomial) relative density noise of the cell field,
/// δ_el/n_H = √((1 − p)/(Np)) = √((cells − 1)/N), p = 1/cells, N = `n_particles`.
///
/// Dimensionless; 0.23704, 0.11852 and 0.020951 for N = 16000, 64000, 2.048·10⁶ on 900 cells.
/// Applies to DSMC; for MD hard disks use [`delta_el_finite_density`]. Source: theory.md §6.
pub fn delta_el_ideal(n_particles: usize, cells: usize) -> f64 {
    ((cells as f64 - 1.0) / n_particles as f64).sqrt()
}

/// Relative density noise of the cell field at finite density, δ_el/n_H = √S(0)·√((cells − 1)/N),
/// with S(0) = [`structure_factor_s0`]`(n)`, N = `n_particles`.
///
/// Dimensionless; 0.2189 (n = 0.05, N = 16000) and 0.1162 (n = 0.0125, N = 64000) on 900 cells
/// (MD measured 0.2205 at n = 0.05). Source: theory.md §6 and §8b.
pub fn delta_el_finite_density(n: f64, n_particles: usize, cells: usize) -> f64 {
    structure_factor_s0(n).sqrt() * delta_el_ideal(n_particles, cells)
}
