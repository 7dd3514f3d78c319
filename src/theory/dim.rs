//! The dimension of the gas, [`Dim`]: disks (d = 2) or spheres (d = 3), and what follows from
//! it alone: the box (λ_H, L, N), the collision frequencies and the Haff time scale.
//!
//! Owns: [`Dim`] with its geometry and collision-rate methods. The other `impl Dim` blocks of
//! the theory module sit beside the formulas they share with d = 2: structure (`g₀`, S(0)),
//! transport (ζ*, a₂, η*, L_c, s⊥) and collision statistics (P(φ), P(|b|), Γ). Every d = 2
//! free function of the module is the `Dim::Two` case of one of these methods, value for value.
//! Sources: theory.md §0, §4 (d = 2) and §10 (d = 3).

use std::f64::consts::{PI, SQRT_2};

/// Dimension of the gas: smooth inelastic hard disks (d = 2) or spheres (d = 3).
///
/// Conventions of both (theory.md §0, §10): σ = m = k_B = 1, T = m⟨v²⟩/d with T(0) = 1,
/// τ = (binary collisions)/N with each collision counted once, number densities in σ⁻ᵈ.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Dim {
    /// Hard disks, d = 2 (the default of scenes).
    #[default]
    Two,
    /// Hard spheres, d = 3.
    Three,
}

impl Dim {
    /// The dimension d, 2 or 3.
    pub const fn d(self) -> u32 {
        match self {
            Dim::Two => 2,
            Dim::Three => 3,
        }
    }

    /// The dimension of `d` (2 or 3, e.g. an engine vector's `D`), or `None` for any other.
    pub const fn from_d(d: usize) -> Option<Dim> {
        match d {
            2 => Some(Dim::Two),
            3 => Some(Dim::Three),
            _ => None,
        }
    }

    /// The dimension as a float.
    pub(super) fn df(self) -> f64 {
        f64::from(self.d())
    }

    // -----------------------------------------------------------------------------------------
    // Geometry of the box
    // -----------------------------------------------------------------------------------------

    /// Homogeneous mean free path λ_H in σ, for number density `n` (σ⁻ᵈ): 1/(2√2 nσ) for disks,
    /// 1/(√2 π nσ²) for spheres.
    ///
    /// Both equal ⟨|v|⟩/ν_B with ν_B = [`Dim::boltzmann_collision_frequency`]. 11.2540 σ at
    /// n = 0.02 σ⁻³. Source: theory.md §4 and §10.1.
    pub fn lambda_h(self, n: f64) -> f64 {
        match self {
            Dim::Two => 1.0 / (2.0 * SQRT_2 * n),
            Dim::Three => 1.0 / (SQRT_2 * PI * n),
        }
    }

    /// Side L = `box_mfp` · λ_H(n) of the square or cubic periodic box, in σ.
    ///
    /// 900.316 σ at n = 0.02 σ⁻³ for `box_mfp` = 80. Source: theory.md §3 and §10.1.
    pub fn box_side(self, n: f64, box_mfp: f64) -> f64 {
        box_mfp * self.lambda_h(n)
    }

    /// Number of particles N = n Lᵈ (rounded to the nearest integer) in the box of side
    /// L = `box_mfp` · λ_H at number density `n` (σ⁻ᵈ).
    ///
    /// For spheres N = box_mfp³/(2√2 π³ n²): 14 595 378 at n = 0.02 and 583 815 at n = 0.1 for
    /// L = 80 λ_H. Source: theory.md §7 and §10.1.
    pub fn particles_for(self, n: f64, box_mfp: f64) -> usize {
        let side = self.box_side(n, box_mfp);
        let volume = match self {
            Dim::Two => side * side,
            Dim::Three => side * side * side,
        };
        (n * volume).round() as usize
    }

    // -----------------------------------------------------------------------------------------
    // Collision frequency and Haff's time scale
    // -----------------------------------------------------------------------------------------

    /// Boltzmann (low-density, g₀ = 1) collision frequency per particle,
    /// ν_B = 2π^{(d−1)/2}/Γ(d/2) · nσ^{d−1}√(T/m): 2nσ√(πT/m) for disks, 4nσ²√(πT/m) for spheres.
    ///
    /// `n` in σ⁻ᵈ, `t` the temperature (k_BT = m⟨v²⟩/d, units of T(0)); per unit time. It is the
    /// Maxwellian rate, = n σ^{d−1}⟨|g|⟩ times the hemisphere integral of ĝ·σ̂ (2 or π).
    /// In 2D it is also BDKS's ν₀ = nT/η₀; in 3D ν₀ = (4/5)ν_B (see [`Dim::nu0_over_nu_b`]).
    /// Source: theory.md §4 and §10.1.
    pub fn boltzmann_collision_frequency(self, n: f64, t: f64) -> f64 {
        match self {
            Dim::Two => 2.0 * n * (PI * t).sqrt(),
            Dim::Three => 4.0 * n * (PI * t).sqrt(),
        }
    }

    /// Enskog collision frequency per particle ν_E = g₀ ν_B, with g₀ = [`Dim::g0`]`(n)`
    /// (Henderson for disks, Carnahan–Starling for spheres): for spheres 4nσ²g₀√(πT/m).
    ///
    /// `n` in σ⁻ᵈ, `t` in units of T(0); per unit time. 0.145580 at n = 0.02 σ⁻³, T = 1.
    /// Source: theory.md §4 and §10.1.
    pub fn enskog_collision_frequency(self, n: f64, t: f64) -> f64 {
        self.g0(n) * self.boltzmann_collision_frequency(n, t)
    }

    /// Binary collisions per unit time in the whole box, dK/dt = N ν_E/2 (each collision counted
    /// once), for `n_particles` = N at density `n` and temperature `t`; dτ/dt = ν_E/2.
    ///
    /// Per unit time. Source: theory.md §4 and §10.1.
    pub fn binary_collision_rate(self, n: f64, t: f64, n_particles: usize) -> f64 {
        n_particles as f64 * self.enskog_collision_frequency(n, t) / 2.0
    }

    /// Haff time scale t₀ = 2/(ζ*₀ g₀ ν_B(T₀)) with T₀ = 1, ζ*₀ = [`Dim::zeta0`] the cooling rate
    /// per collision, so that T(t) = T₀/(1 + t/t₀)² and τ(t) = ln(1 + t/t₀)/ζ*₀.
    ///
    /// Pass `g0` = [`Dim::g0`]`(n)` for MD (Enskog) or 1 for the Boltzmann gas (g₀ cancels in
    /// τ). Units of time; 216.919 at n = 0.02 σ⁻³ and 38.924 at n = 0.1 σ⁻³ for spheres at
    /// α = 0.9 (Enskog). Source: theory.md §4 and §10.1.
    pub fn haff_t0(self, n: f64, alpha: f64, g0: f64) -> f64 {
        2.0 / (self.zeta0(alpha) * g0 * self.boltzmann_collision_frequency(n, 1.0))
    }
}
