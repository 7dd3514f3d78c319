//! Kinetic-theory reference values for smooth inelastic hard disks.
//!
//! This module owns the *reference numbers* that the simulations are tested against: pure
//! functions of the physical parameters, with no state and no simulation. Every formula is quoted
//! from `shared/research/theory.md` (which derives or checks each of them in `theory.py`), and the
//! unit tests compare each function with `tests/data/theory_values.json`, a verbatim copy of the
//! numbers that script computed.
//!
//! Setting and conventions (theory.md, header and §0):
//! - smooth inelastic hard disks, d = 2, with σ = m = k_B = 1, so lengths are in σ, number
//!   densities in σ⁻² and masses in m;
//! - the energy unit is the initial kinetic energy per particle, ⟨v²⟩/2 = 1, so T(0) = 1 and
//!   v₀(0) = √2; times are in units of σ√(m/T(0));
//! - τ = (number of binary collisions)/N, each collision counted once; Haff's law is then
//!   T = T₀ e^{−2ζ*τ};
//! - λ_H = 1/(2√2 nσ) is the homogeneous mean free path, and box sizes are given in units of λ_H
//!   (the paper uses L = 80 λ_H);
//! - a₂ is the kurtosis coefficient of the Sonine expansion; a₂ = 0 gives the lowest order.

use std::f64::consts::{PI, SQRT_2};
use std::sync::OnceLock;

/// Dimension of the system (disks).
const DIM: f64 = 2.0;

/// Absolute tolerance of the inner quadrature of the angle kernel K(φ).
const KERNEL_TOL: f64 = 1e-13;

/// Absolute tolerance of the outer quadratures over φ.
const PHI_TOL: f64 = 1e-12;

/// Maximum bisection depth of the adaptive quadrature.
const MAX_DEPTH: u32 = 40;

// ---------------------------------------------------------------------------------------------
// Geometry of the box
// ---------------------------------------------------------------------------------------------

/// Homogeneous mean free path λ_H = 1/(2√2 nσ), in σ, for number density `n` (σ⁻²).
///
/// Source: the paper's definition (theory.md, header); it equals ⟨|v|⟩/ν_B (theory.md §4).
pub fn lambda_h(n: f64) -> f64 {
    1.0 / (2.0 * SQRT_2 * n)
}

/// Side L = `box_mfp` · λ_H(n) of the square periodic box, in σ.
///
/// `box_mfp` is the side in units of λ_H (80 in the paper); `n` is in σ⁻². Source: theory.md §3
/// (L = 565.685 σ at n = 0.05, 2262.742 σ at n = 0.0125).
pub fn box_side(n: f64, box_mfp: f64) -> f64 {
    box_mfp * lambda_h(n)
}

/// Number of particles N = n L² (rounded to the nearest integer) in a box of side
/// L = `box_mfp` · λ_H at number density `n` (σ⁻²).
///
/// N = box_mfp²/(8n): 16000 at n = 0.05 and 64000 at n = 0.0125 for L = 80 λ_H ("N = 800/n",
/// theory.md §7).
pub fn particles_for(n: f64, box_mfp: f64) -> usize {
    let side = box_side(n, box_mfp);
    (n * side * side).round() as usize
}

// ---------------------------------------------------------------------------------------------
// Cooling rate and kurtosis (theory.md §1)
// ---------------------------------------------------------------------------------------------

/// Lowest-order dimensionless cooling rate ζ*₀ = (2+d)/(4d)·(1−α²), for d = 2: (1−α²)/2.
///
/// Per binary collision in τ units (T = T₀e^{−2ζ*τ}); 0.095 at α = 0.9. Source: BDKS 1998,
/// Brey & Cubero 2001 (theory.md §1), and the paper's Eq. (zeta).
pub fn zeta0(alpha: f64) -> f64 {
    (2.0 + DIM) / (4.0 * DIM) * (1.0 - alpha * alpha)
}

/// Kurtosis a₂ of the homogeneous cooling state, van Noije & Ernst (1998), linear in a₂:
/// a₂ = 16(1−α)(1−2α²)/[9 + 24d − α(41 − 8d) + 30α²(1−α)] with d = 2.
///
/// Dimensionless; −0.026862 at α = 0.9. Source: theory.md §1 (re-derived exactly in theory.py).
pub fn a2_vne(alpha: f64) -> f64 {
    let den = 9.0 + 24.0 * DIM - alpha * (41.0 - 8.0 * DIM) + 30.0 * alpha * alpha * (1.0 - alpha);
    sonine_numerator(alpha) / den
}

/// Kurtosis a₂ from the "alternative" linearization (divide the HCS condition by 1 + a₂ first):
/// a₂ = 16(1−α)(1−2α²)/[25 + 24d − α(57 − 8d) − 2α²(1−α)] = a₂ᵛᴺᴱ/(1 + a₂ᵛᴺᴱ), d = 2.
///
/// Dimensionless; −0.027603 at α = 0.9. Source: theory.md §1 (attribution to Brilliantov &
/// Pöschel unverified there; the formula is derived in theory.py).
pub fn a2_alt(alpha: f64) -> f64 {
    let den = 25.0 + 24.0 * DIM - alpha * (57.0 - 8.0 * DIM) - 2.0 * alpha * alpha * (1.0 - alpha);
    sonine_numerator(alpha) / den
}

/// Common numerator 16(1−α)(1−2α²) of the linear a₂ formulas.
fn sonine_numerator(alpha: f64) -> f64 {
    16.0 * (1.0 - alpha) * (1.0 - 2.0 * alpha * alpha)
}

/// First-Sonine cooling rate ζ* = ζ*₀(1 + 3a₂/16) (the same factor for every d; BDKS write
/// 1 + 3c*/32 with c* = 2a₂).
///
/// Dimensionless, per Maxwellian collision time as in BDKS (ζ = ζ*ν₀); a₂ = 0 gives ζ*₀.
/// 0.094522 at α = 0.9 with a₂ᵛᴺᴱ. Source: van Noije & Ernst 1998, BDKS 1998 (theory.md §1).
pub fn zeta_sonine(alpha: f64, a2: f64) -> f64 {
    zeta0(alpha) * (1.0 + 3.0 * a2 / 16.0)
}

/// Ratio ν/ν_M = 1 − a₂/16 of the HCS collision frequency to the Maxwellian one (first order in
/// a₂; the exact d = 2 ansatz value is (1+3a₂/32)(1−5a₂/32)).
///
/// Dimensionless; 1.001679 with a₂ᵛᴺᴱ at α = 0.9. Source: theory.md §1.
pub fn collision_frequency_hcs_factor(a2: f64) -> f64 {
    1.0 - a2 / 16.0
}

/// Cooling rate per *actual* collision, ζ_eff = ζ*₀(1 + 3a₂/16)/(1 − a₂/16), so that
/// T = T₀e^{−2ζ_eff τ} with τ = (collisions counted)/N.
///
/// Dimensionless; 0.094363 at α = 0.9 with a₂ᵛᴺᴱ. Source: theory.md §1 (= ζ*₀⟨w²⟩_coll/(4T/m)).
pub fn zeta_eff(alpha: f64, a2: f64) -> f64 {
    zeta_sonine(alpha, a2) / collision_frequency_hcs_factor(a2)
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
    3.0 / (4.0 * DIM) * (1.0 - alpha + 2.0 * DIM / 3.0) * (1.0 + alpha) * (1.0 - a2 / 32.0)
}

/// Reduced shear viscosity η* = 1/(ν*_η − ζ*/2), with ζ* = ζ*₀(1 + 3a₂/16) the first-Sonine
/// cooling rate (ζ*₀ when a₂ = 0).
///
/// Dimensionless (units of the elastic η₀); 1.026958 (a₂ = 0) and 1.025803 (a₂ᵛᴺᴱ) at α = 0.9.
/// Source: BDKS 1998, Brey & Cubero 2001 (theory.md §2).
pub fn eta_star(alpha: f64, a2: f64) -> f64 {
    1.0 / (nu_eta_star(alpha, a2) - zeta_sonine(alpha, a2) / 2.0)
}

/// Prefactor C_d(2+d)Γ(d/2)/(2π^{(d−3)/2}) of the paper's Eq. (lc) for d = 2: 4√(2π) = 10.0265.
///
/// It is also the numerator of k* for a box measured in λ_H (see [`kstar`]).
fn four_sqrt_two_pi() -> f64 {
    4.0 * (2.0 * PI).sqrt()
}

/// Critical box length of the shear instability, L_c/λ_H = 4√(2π)·√(η*/(2ζ*)) (paper's Eq. (lc)
/// for d = 2), with η* = [`eta_star`] and ζ* = [`zeta_sonine`].
///
/// In units of λ_H; 23.3562 with a₂ᵛᴺᴱ (the paper's 23.36) and 23.3104 at lowest order (a₂ = 0),
/// α = 0.9. Source: theory.md §2.
pub fn lc_over_lambda_h(alpha: f64, a2: f64) -> f64 {
    four_sqrt_two_pi() * (eta_star(alpha, a2) / (2.0 * zeta_sonine(alpha, a2))).sqrt()
}

/// Smallest reduced wave number of the box, k* = 2π/(√π nσ L) with L = `box_mfp`·λ_H, i.e.
/// k* = 4√(2π)/`box_mfp` (independent of n).
///
/// Dimensionless; √(2π)/20 = 0.125331 at L = 80 λ_H (k*² = π/200). Source: theory.md §2.
pub fn kstar(box_mfp: f64) -> f64 {
    four_sqrt_two_pi() / box_mfp
}

/// Growth rate of the shear (transverse velocity) mode, scaled by v₀(t) and per unit τ:
/// s⊥ = ζ* − η*k*²/2, with ζ* = [`zeta_sonine`], η* = [`eta_star`], k* = [`kstar`]`(box_mfp)`.
///
/// Per unit τ (collisions per particle counted once); 0.086465 with a₂ᵛᴺᴱ and 0.086934 at
/// lowest order for α = 0.9, L = 80 λ_H (the paper's 8.64·10⁻², 2s⊥ = 0.173). Source: linearized
/// Navier–Stokes, theory.md §2. It vanishes at `box_mfp` = [`lc_over_lambda_h`].
pub fn s_perp(alpha: f64, a2: f64, box_mfp: f64) -> f64 {
    let k = kstar(box_mfp);
    zeta_sonine(alpha, a2) - eta_star(alpha, a2) * k * k / 2.0
}

// ---------------------------------------------------------------------------------------------
// Structure: packing, contact value, S(0) (theory.md §3)
// ---------------------------------------------------------------------------------------------

/// Packing (area) fraction η = πnσ²/4 of disks at number density `n` (σ⁻²).
///
/// Dimensionless; 0.039270 at n = 0.05, 0.009817 at n = 0.0125. Source: theory.md §3.
pub fn packing_fraction(n: f64) -> f64 {
    PI * n / 4.0
}

/// Henderson (1975) pair correlation at contact for hard disks, g₀ = (1 − 7η/16)/(1 − η)², with
/// η = [`packing_fraction`]`(n)`; identical to the paper's 1 + π(25−4πn)n/(4(4−πn)²).
///
/// Dimensionless; 1.064807 at n = 0.05, 1.015547 at n = 0.0125. Source: theory.md §3.
pub fn g0_henderson(n: f64) -> f64 {
    let eta = packing_fraction(n);
    (1.0 - 7.0 * eta / 16.0) / ((1.0 - eta) * (1.0 - eta))
}

/// Contact value of g in the homogeneous cooling state as measured by the paper's Eq. (g)
/// (in+out shell average): g_HCS = (1+α)/(2α)·g₀, g₀ = [`g0_henderson`]`(n)`.
///
/// Dimensionless; 1.123963 (n = 0.05) and 1.071966 (n = 0.0125) at α = 0.9, the paper's Fig. 6
/// lines. Source: paper's Eq. (ghcs), theory.md §3.
pub fn g_hcs(n: f64, alpha: f64) -> f64 {
    (1.0 + alpha) / (2.0 * alpha) * g0_henderson(n)
}

/// Henderson equation of state Z = βp/n = (1 + η²/8)/(1 − η)² = 1 + 2ηg₀.
fn henderson_z(eta: f64) -> f64 {
    (1.0 + eta * eta / 8.0) / ((1.0 - eta) * (1.0 - eta))
}

/// Derivative dZ/dη of the Henderson EOS, [η(1−η)/4 + 2(1 + η²/8)]/(1 − η)³.
fn henderson_dz_deta(eta: f64) -> f64 {
    (eta * (1.0 - eta) / 4.0 + 2.0 * (1.0 + eta * eta / 8.0)) / (1.0 - eta).powi(3)
}

/// Static structure factor at k → 0 of elastic hard disks, S(0) = [∂(βp)/∂n]⁻¹ = 1/(Z + ηZ′(η))
/// from the Henderson EOS Z = (1 + η²/8)/(1 − η)², η = [`packing_fraction`]`(n)`.
///
/// Dimensionless; 0.85278 at n = 0.05, 0.96136 at n = 0.0125. It reduces the variance of cell
/// counts relative to Poisson. Source: theory.md §3.
pub fn structure_factor_s0(n: f64) -> f64 {
    let eta = packing_fraction(n);
    1.0 / (henderson_z(eta) + eta * henderson_dz_deta(eta))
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
    g0_henderson(n) * boltzmann_collision_frequency(n, t)
}

/// Boltzmann (low-density, g₀ = 1) collision frequency per particle in 2D, ν_B = 2nσ√(πT/m);
/// also ν₀ = nT/η₀ of BDKS.
///
/// `n` in σ⁻², `t` in units of T(0); result per unit time. Source: theory.md §0 and §4.
pub fn boltzmann_collision_frequency(n: f64, t: f64) -> f64 {
    2.0 * n * (PI * t).sqrt()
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
    2.0 / (zeta0(alpha) * g0 * boltzmann_collision_frequency(n, 1.0))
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

/// Integrand of K(φ; a₂): sin u √(1 − cos φ sin u)·[1 + a₂(11/8 − 35 sin²u/16)].
fn kernel_integrand(u: f64, cos_phi: f64, a2: f64) -> f64 {
    let s = u.sin();
    let weight = 1.0 + a2 * (11.0 / 8.0 - 35.0 * s * s / 16.0);
    s * (1.0 - cos_phi * s).max(0.0).sqrt() * weight
}

/// Unnormalized angle density K(φ; a₂) = ∫₀^{π/2} kernel du (theory.md §5).
fn phi_kernel(phi: f64, a2: f64) -> f64 {
    let c = phi.cos();
    integrate(&|u| kernel_integrand(u, c, a2), 0.0, PI / 2.0, KERNEL_TOL)
}

/// Normalization Z(a₂) = ∫₀^π K(φ; a₂) dφ.
fn phi_norm(a2: f64) -> f64 {
    integrate(&|p| phi_kernel(p, a2), 0.0, PI, PHI_TOL)
}

/// Collision-weighted density of the angle φ ∈ [0, π] between the two velocities of a colliding
/// pair in an elastic, uncorrelated (Maxwellian) gas, P_el(φ) = K(φ)/Z with
/// K(φ) = ∫₀^{π/2} sin u √(1 − cos φ sin u) du and Z = ∫₀^π K dφ, computed by quadrature.
///
/// Per radian (∫₀^π P dφ = 1); 0.13185 at 0°, 0.33762 at 90°, 0.45016 at 180°. Returns 0 outside
/// [0, π]. Source: theory.md §5 (derived analytically there).
pub fn p_phi_elastic(phi: f64) -> f64 {
    if !(0.0..=PI).contains(&phi) {
        return 0.0;
    }
    phi_kernel(phi, 0.0) / elastic_norm()
}

/// Elastic normalization Z = ∫₀^π K(φ) dφ = 2.961922 per radian, computed once and cached.
fn elastic_norm() -> f64 {
    static NORM: OnceLock<f64> = OnceLock::new();
    *NORM.get_or_init(|| phi_norm(0.0))
}

/// Mean collision angle ⟨φ⟩/π of a colliding pair for the first-order Sonine HCS distribution
/// with kurtosis `a2`: the kernel weight is [1 + a₂(11/8 − 35 sin²u/16)] inside K(φ).
///
/// Dimensionless (fraction of π), by quadrature; 0.595167 for a₂ = 0 and 0.595758 for a₂ᵛᴺᴱ at
/// α = 0.9 (d⟨φ⟩/da₂ = −0.0220π). Source: theory.md §5.
pub fn phi_mean_over_pi(a2: f64) -> f64 {
    let first = integrate(&|p| p * phi_kernel(p, a2), 0.0, PI, PHI_TOL);
    first / phi_norm(a2) / PI
}

/// Mean collision angle ⟨φ⟩_el/π of a colliding pair in an elastic uncorrelated gas, computed by
/// quadrature of P_el(φ) = K(φ)/Z.
///
/// Dimensionless (fraction of π); 0.595167 (107.130°; the paper's "≃ 0.59π ∼ 107°"). An unweighted
/// pair would give 1/2. Source: theory.md §5.
pub fn phi_mean_elastic_over_pi() -> f64 {
    phi_mean_over_pi(0.0)
}

/// Elastic finite-N value of Γ = ⟨c_i·c_j/|c_i − c_j|⟩_coll with zero total momentum:
/// Γ_N = −√(2/π)/(N − 1), for `n_particles` = N ≥ 2 (Γ = 0 exactly under molecular chaos).
///
/// Dimensionless; −4.99e-5, −1.25e-5 and −3.9e-7 for N = 16000, 64000, 2.048·10⁶.
/// Source: theory.md §5.
pub fn gamma_finite_n(n_particles: usize) -> f64 {
    -(2.0 / PI).sqrt() / (n_particles as f64 - 1.0)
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

// ---------------------------------------------------------------------------------------------
// Quadrature
// ---------------------------------------------------------------------------------------------

/// One Simpson panel [a, b] with its end and mid values and its Simpson estimate.
#[derive(Clone, Copy)]
struct Panel {
    a: f64,
    b: f64,
    fa: f64,
    fm: f64,
    fb: f64,
    area: f64,
}

impl Panel {
    /// Builds the panel, evaluating `f` at the midpoint only.
    fn new(f: &dyn Fn(f64) -> f64, a: f64, b: f64, fa: f64, fb: f64) -> Self {
        let fm = f(0.5 * (a + b));
        let area = (b - a) / 6.0 * (fa + 4.0 * fm + fb);
        Self {
            a,
            b,
            fa,
            fm,
            fb,
            area,
        }
    }

    /// Splits the panel at its midpoint.
    fn halves(&self, f: &dyn Fn(f64) -> f64) -> (Self, Self) {
        let m = 0.5 * (self.a + self.b);
        (
            Self::new(f, self.a, m, self.fa, self.fm),
            Self::new(f, m, self.b, self.fm, self.fb),
        )
    }
}

/// Adaptive Simpson quadrature of `f` over [a, b] to absolute tolerance `tol`.
fn integrate(f: &dyn Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> f64 {
    let whole = Panel::new(f, a, b, f(a), f(b));
    refine(f, whole, tol, MAX_DEPTH)
}

/// Recursive step of [`integrate`], with Richardson extrapolation of accepted panels.
fn refine(f: &dyn Fn(f64) -> f64, panel: Panel, tol: f64, depth: u32) -> f64 {
    let (left, right) = panel.halves(f);
    let delta = left.area + right.area - panel.area;
    if depth == 0 || delta.abs() <= 15.0 * tol {
        return left.area + right.area + delta / 15.0;
    }
    refine(f, left, tol / 2.0, depth - 1) + refine(f, right, tol / 2.0, depth - 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::Value;

    const ALPHA: f64 = 0.9;
    const BOX_MFP: f64 = 80.0;
    const CELLS: usize = 900;
    /// Relative tolerance for every comparison with theory_values.json.
    const REL: f64 = 1e-6;

    /// The reference numbers written by shared/research/theory.py (verbatim copy).
    fn reference() -> Value {
        serde_json::from_str(include_str!("../tests/data/theory_values.json"))
            .expect("theory_values.json parses")
    }

    /// Number stored under `path` (keys separated by '/').
    fn value(path: &str) -> f64 {
        let root = reference();
        let node = path.split('/').fold(&root, |v, k| &v[k]);
        node.as_f64()
            .unwrap_or_else(|| panic!("no number under {path}"))
    }

    fn assert_rel(what: &str, actual: f64, expected: f64, rel: f64) {
        let err = ((actual - expected) / expected).abs();
        println!("{what}: {actual:.12} vs {expected:.12} (rel {err:.2e})");
        assert!(
            err <= rel,
            "{what}: {actual} vs {expected}, rel err {err:e}"
        );
    }

    fn assert_abs(what: &str, actual: f64, expected: f64, abs: f64) {
        let err = (actual - expected).abs();
        println!("{what}: {actual:.12} vs {expected} (abs {err:.2e})");
        assert!(
            err <= abs,
            "{what}: {actual} vs {expected}, abs err {err:e}"
        );
    }

    fn check(key: &str, actual: f64) {
        assert_rel(key, actual, value(key), REL);
    }

    #[test]
    fn box_geometry() {
        check("L_n0.05", box_side(0.05, BOX_MFP));
        check("L_n0.0125", box_side(0.0125, BOX_MFP));
        check("L_n0.05", BOX_MFP * lambda_h(0.05));
        assert_rel("lambda_H(0.05)", lambda_h(0.05), 7.0711, 1e-5);
        assert_rel("lambda_H(0.0125)", lambda_h(0.0125), 28.284, 2e-5);
        assert_eq!(particles_for(0.05, BOX_MFP), 16000);
        assert_eq!(particles_for(0.0125, BOX_MFP), 64000);
        // theory.md §7: cell size 80/30 λ_H ("2.7 λ_H" in the paper).
        assert_abs("cell / lambda_H", BOX_MFP / 30.0, 2.7, 0.05);
    }

    #[test]
    fn cooling_rate_and_kurtosis() {
        check("zeta0", zeta0(ALPHA));
        check("a2_vNE", a2_vne(ALPHA));
        check("a2_alt_BP", a2_alt(ALPHA));
        let a2 = a2_vne(ALPHA);
        assert_rel(
            "a2_alt = a2_vNE/(1+a2_vNE)",
            a2_alt(ALPHA),
            a2 / (1.0 + a2),
            1e-12,
        );
        check("zeta_sonine_vNE", zeta_sonine(ALPHA, a2));
        check("zeta_sonine_alt", zeta_sonine(ALPHA, a2_alt(ALPHA)));
        check("zeta_eff_per_actual_collision_vNE", zeta_eff(ALPHA, a2));
        // theory.md §1 table prints the factor to 6 decimals.
        assert_abs(
            "nu/nu_M",
            collision_frequency_hcs_factor(a2),
            1.001679,
            5e-7,
        );
        assert_eq!(zeta_sonine(ALPHA, 0.0), zeta0(ALPHA));
        assert_eq!(collision_frequency_hcs_factor(0.0), 1.0);
    }

    #[test]
    fn viscosity_critical_length_and_shear_rate() {
        let a2 = a2_vne(ALPHA);
        check("eta_star_vNE", eta_star(ALPHA, a2));
        check("eta_star_lowest", eta_star(ALPHA, 0.0));
        // ν*_η has no key of its own: recover it from η* and ζ* of the same json.
        let nu_v = 1.0 / value("eta_star_vNE") + value("zeta_sonine_vNE") / 2.0;
        let nu_0 = 1.0 / value("eta_star_lowest") + value("zeta0") / 2.0;
        assert_rel("nu_eta* vNE (from json)", nu_eta_star(ALPHA, a2), nu_v, REL);
        assert_rel(
            "nu_eta* lowest (from json)",
            nu_eta_star(ALPHA, 0.0),
            nu_0,
            REL,
        );
        // theory.md §2 table, printed to 6 decimals.
        assert_abs(
            "nu_eta* lowest (table)",
            nu_eta_star(ALPHA, 0.0),
            1.021250,
            5e-7,
        );
        assert_abs(
            "nu_eta* vNE (table)",
            nu_eta_star(ALPHA, a2),
            1.022107,
            5e-7,
        );
        check("Lc_over_lambdaH_vNE", lc_over_lambda_h(ALPHA, a2));
        check("Lc_over_lambdaH_lowest", lc_over_lambda_h(ALPHA, 0.0));
        check("kstar_L80", kstar(BOX_MFP));
        assert_rel("k*^2 = pi/200", kstar(BOX_MFP).powi(2), PI / 200.0, 1e-12);
        check("s_perp_vNE", s_perp(ALPHA, a2, BOX_MFP));
        check("s_perp_lowest", s_perp(ALPHA, 0.0, BOX_MFP));
        let per_coll = s_perp(ALPHA, a2, BOX_MFP) / collision_frequency_hcs_factor(a2);
        check("s_perp_vNE_per_actual_collision", per_coll);
        // The shear mode is marginal exactly at the critical length.
        let lc = lc_over_lambda_h(ALPHA, a2);
        assert_abs("s_perp(L_c)", s_perp(ALPHA, a2, lc), 0.0, 1e-15);
    }

    #[test]
    fn paper_numbers() {
        let a2 = a2_vne(ALPHA);
        // The paper prints L_c ≃ 23.36 and 2 s⊥ ≃ 0.173: half a unit of the last printed digit.
        let lc = value("paper/Lc_over_lambdaH");
        assert_abs("paper L_c", lc_over_lambda_h(ALPHA, a2), lc, 0.005);
        let two_s = value("paper/2s_perp");
        assert_abs(
            "paper 2 s_perp",
            2.0 * s_perp(ALPHA, a2, BOX_MFP),
            two_s,
            0.0005,
        );
        // The paper's s⊥ = 8.64e-2 is truncated (theory.md §2): one unit of the last digit.
        let s = value("paper/s_perp");
        assert_abs("paper s_perp", s_perp(ALPHA, a2, BOX_MFP), s, 1e-4);
        // ⟨φ⟩ ≃ 0.59π ∼ 107°, and the Fig. 6 g_HCS lines 1.1240 / 1.0720 (theory.md §7).
        assert_abs("paper <phi>/pi", phi_mean_elastic_over_pi(), 0.59, 0.01);
        assert_abs("paper g_HCS n=0.05", g_hcs(0.05, ALPHA), 1.1240, 5e-5);
        assert_abs("paper g_HCS n=0.0125", g_hcs(0.0125, ALPHA), 1.0720, 5e-5);
        assert_eq!(value("paper/L_over_lambdaH"), BOX_MFP);
    }

    #[test]
    fn structure() {
        for (n, tag) in [(0.05, "n0.05"), (0.0125, "n0.0125")] {
            check(&format!("g0_{tag}"), g0_henderson(n));
            check(&format!("gHCS_{tag}"), g_hcs(n, ALPHA));
            check(&format!("S0_{tag}"), structure_factor_s0(n));
            // The paper's form of g₀ and the EOS identity Z = 1 + 2ηg₀.
            let paper = 1.0 + PI * (25.0 - 4.0 * PI * n) * n / (4.0 * (4.0 - PI * n).powi(2));
            assert_rel("g0 paper form", g0_henderson(n), paper, 1e-14);
            let eta = packing_fraction(n);
            let z = 1.0 + 2.0 * eta * g0_henderson(n);
            assert_rel("Z = 1 + 2 eta g0", henderson_z(eta), z, 1e-14);
        }
        assert_abs("packing 0.05", packing_fraction(0.05), 0.039270, 5e-7);
        assert_abs("packing 0.0125", packing_fraction(0.0125), 0.009817, 5e-7);
    }

    #[test]
    fn collision_frequency_and_haff() {
        for (n, tag) in [(0.05, "n0.05"), (0.0125, "n0.0125")] {
            check(&format!("nuE_T1_{tag}"), enskog_collision_frequency(n, 1.0));
            check(
                &format!("t0_Haff_T1_{tag}"),
                haff_t0(n, ALPHA, g0_henderson(n)),
            );
            let ratio = enskog_collision_frequency(n, 1.0) / boltzmann_collision_frequency(n, 1.0);
            assert_rel("nu_E/nu_B = g0", ratio, g0_henderson(n), 1e-14);
            // Mean free path ⟨|v|⟩/ν_B = √(πT/2)/ν_B = λ_H, at any T.
            let mfp = (PI * 2.0 / 2.0).sqrt() / boltzmann_collision_frequency(n, 2.0);
            assert_rel("<|v|>/nu_B = lambda_H", mfp, lambda_h(n), 1e-14);
        }
        let a2 = a2_vne(ALPHA);
        // theory.md §4 prints these to 3 significant digits.
        let haff = [(15.0, 5.78e-2, 5.90e-2), (50.0, 7.49e-5, 7.98e-5)];
        for (tau, lowest, sonine) in haff {
            assert_rel(
                "Haff zeta0",
                haff_temperature(tau, zeta0(ALPHA)),
                lowest,
                1e-3,
            );
            assert_rel(
                "Haff zeta_eff",
                haff_temperature(tau, zeta_eff(ALPHA, a2)),
                sonine,
                1e-3,
            );
        }
        let (n, z) = (0.05, zeta0(ALPHA));
        let t0 = haff_t0(n, ALPHA, g0_henderson(n));
        for tau in [0.5, 5.0, 15.0, 50.0] {
            let t = haff_time_of_tau(tau, t0, z);
            assert_rel("tau(t(tau))", haff_tau_of_time(t, t0, z), tau, 1e-12);
            let via_t = haff_temperature_of_time(t, t0);
            assert_rel("T(t) = T(tau)", via_t, haff_temperature(tau, z), 1e-12);
        }
        // Near t = 0, dτ/dt = ν_E(T₀)/2.
        let h = 1e-6;
        let rate = haff_tau_of_time(h, t0, z) / h;
        assert_rel(
            "dtau/dt",
            rate,
            enskog_collision_frequency(n, 1.0) / 2.0,
            1e-6,
        );
    }

    #[test]
    fn collision_angle() {
        // Both sides are quadratures converged far below 1e-6 (tolerances 1e-12..1e-13).
        check("phi_mean_el_over_pi", phi_mean_elastic_over_pi());
        check("phi_mean_el_deg", phi_mean_elastic_over_pi() * 180.0);
        let a2 = a2_vne(ALPHA);
        check("phi_mean_HCS_over_pi", phi_mean_over_pi(a2));
        // The script's d⟨φ⟩/da₂ is a forward difference with step 0.01, reproduced as such.
        let slope = (phi_mean_over_pi(0.01) - phi_mean_elastic_over_pi()) / 0.01;
        check("dphi_da2_over_pi", slope);
        for deg in [0, 30, 60, 90, 120, 150, 180] {
            let key = format!("P_phi_el_table_per_rad/{deg}");
            check(&key, p_phi_elastic(f64::from(deg).to_radians()));
        }
        // theory.md §5: normalization ratio Z(a₂)/Z(0) = 1 − a₂/16 (first order in a₂, exact
        // here since the weight is linear in a₂).
        let ratio = phi_norm(a2) / phi_norm(0.0);
        assert_rel(
            "Z(a2)/Z(0)",
            ratio,
            collision_frequency_hcs_factor(a2),
            1e-9,
        );
        let total = integrate(&p_phi_elastic, 0.0, PI, 1e-10);
        assert_rel("int P_el dphi", total, 1.0, 1e-9);
        assert_eq!(p_phi_elastic(-0.1), 0.0);
        // theory.md §5 quotes Z = 2.961922 per radian (6 decimals).
        assert_abs("Z", elastic_norm(), 2.961922, 5e-7);
    }

    #[test]
    fn finite_n_gamma_and_cell_noise() {
        let sizes = [(16000, Some(0.05)), (64000, Some(0.0125)), (2048000, None)];
        for (n_particles, density) in sizes {
            check(
                &format!("Gamma_finiteN_{n_particles}"),
                gamma_finite_n(n_particles),
            );
            let du = delta_u_elastic(n_particles, CELLS);
            check(&format!("delta_u_el_scaled_N{n_particles}"), du);
            let ideal = delta_el_ideal(n_particles, CELLS);
            check(&format!("delta_el_rel_ideal_N{n_particles}"), ideal);
            // DSMC (no density given) has no excluded volume: S(0) = 1.
            let reduced = density.map_or(ideal, |n| delta_el_finite_density(n, n_particles, CELLS));
            check(&format!("delta_el_rel_S0_N{n_particles}"), reduced);
        }
    }
}
