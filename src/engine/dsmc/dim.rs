//! What changes with the dimension: the `dimension` knob ([`Dimension`]) and the
//! low-density hard-core numbers of DSMC in d = 2 (disks) and d = 3 (spheres).
//!
//! Owns (sigma = m = 1, density n in sigma^-d, T the granular temperature):
//! - the collision cross-section Omega: 2 sigma for a disk (impact parameters in
//!   [-sigma, sigma]), pi sigma^2 for a sphere;
//! - the Boltzmann collision frequency per particle, nu = n Omega <|g|>:
//!   2 n sigma sqrt(pi T) (2D), 4 n sigma^2 sqrt(pi T) (3D);
//! - the mean free path lambda = 1 / (sqrt 2 n Omega): 1 / (2 sqrt 2 n sigma) (2D, the
//!   paper's lambda_H), 1 / (sqrt 2 pi n sigma^2) (3D);
//! - the first-Sonine critical length of the shear instability, L_c / lambda (2D from
//!   [`crate::theory`], 3D from the same d-dimensional formulas, see [`lc_sonine`]).
//!
//! The 2D numbers are computed exactly as the 2D-only engine did (same operations, same
//! order), so 2D runs are unchanged bit for bit.

use crate::theory;
use std::f64::consts::{PI, SQRT_2};

/// The dimension of a DSMC run: the one dimension type of the crate.
pub use crate::theory::Dim as Dimension;

impl Dimension {
    /// The collision cross-section Omega in sigma^(d-1): 2 (disk), pi (sphere).
    #[inline]
    pub fn cross_section(self) -> f64 {
        match self {
            Self::Two => 2.0,
            Self::Three => PI,
        }
    }

    /// c in nu = c n sqrt(pi T), the collision frequency per particle: 2 (2D), 4 (3D).
    #[inline]
    pub fn nu_coef(self) -> f64 {
        match self {
            Self::Two => 2.0,
            Self::Three => 4.0,
        }
    }

    /// The collision frequency per particle at temperature 1, c n sqrt(pi).
    #[inline]
    pub fn nu(self, density: f64) -> f64 {
        self.nu_coef() * density * PI.sqrt()
    }

    /// sqrt 2 Omega = 1 / (n lambda): 2 sqrt 2 (2D), sqrt 2 pi (3D).
    #[inline]
    pub fn inv_lambda_coef(self) -> f64 {
        match self {
            Self::Two => 2.0 * SQRT_2,
            Self::Three => SQRT_2 * PI,
        }
    }

    /// The mean free path lambda at density `n`, in sigma.
    pub fn lambda(self, n: f64) -> f64 {
        match self {
            Self::Two => theory::lambda_h(n),
            Self::Three => 1.0 / (self.inv_lambda_coef() * n),
        }
    }

    /// The first-Sonine critical box side L_c / lambda at restitution `alpha`.
    pub fn lc_over_lambda(self, alpha: f64) -> f64 {
        match self {
            Self::Two => theory::lc_over_lambda_h(alpha, theory::a2_vne(alpha)),
            Self::Three => lc_sonine(3, alpha),
        }
    }

    /// `x` times `l`^d, multiplied in that order (x l l for 2D, as the 2D engine did).
    #[inline]
    pub fn times_power(self, x: f64, l: f64) -> f64 {
        (0..self.d()).fold(x, |acc, _| acc * l)
    }

    /// The d-th root.
    #[inline]
    pub fn root(self, x: f64) -> f64 {
        match self {
            Self::Two => x.sqrt(),
            Self::Three => x.cbrt(),
        }
    }
}

/// The van Noije-Ernst kurtosis of the homogeneous cooling state in `d` dimensions,
/// 16 (1 - a)(1 - 2a^2) / (9 + 24 d - a (41 - 8 d) + 30 a^2 (1 - a)).
pub fn a2_vne(d: usize, alpha: f64) -> f64 {
    let (d, a) = (d as f64, alpha);
    16.0 * (1.0 - a) * (1.0 - 2.0 * a * a)
        / (9.0 + 24.0 * d - a * (41.0 - 8.0 * d) + 30.0 * a * a * (1.0 - a))
}

/// L_c / lambda in `d` dimensions, first Sonine (a2 of van Noije-Ernst), as in
/// `docs/theory/theory.md` section 2 for general d.
///
/// The shear mode u_perp k decays at eta k^2 / n while the scaled mode grows at
/// zeta* nu_0 / 2 (nu_0 = n T / eta_0, BDKS units); they balance at
/// k_c^2 = zeta* n^2 T / (2 eta* eta_0^2), so L_c = 2 pi / k_c = 4 pi eta_0 Omega
/// sqrt(eta* / zeta*) lambda with eta_0 = (d + 2) Gamma(d/2) / (8 pi^((d-1)/2)) sqrt T,
/// zeta* = (2 + d)/(4 d) (1 - a^2)(1 + 3 a2 / 16), eta* = 1 / (nu*_eta - zeta* / 2),
/// nu*_eta = 3/(4 d) (1 - a + 2 d / 3)(1 + a)(1 - a2 / 32). For d = 2 this is
/// 4 sqrt(pi) sqrt(eta*/zeta*) = 23.356 at alpha = 0.9 (the paper's 23.36); d = 3 gives
/// 5 pi^(3/2) / 4 sqrt(eta*/zeta*) = 25.30.
pub fn lc_sonine(d: usize, alpha: f64) -> f64 {
    let a2 = a2_vne(d, alpha);
    let (df, a) = (d as f64, alpha);
    let zeta = (2.0 + df) / (4.0 * df) * (1.0 - a * a) * (1.0 + 3.0 * a2 / 16.0);
    let nu_eta = 3.0 / (4.0 * df) * (1.0 - a + 2.0 * df / 3.0) * (1.0 + a) * (1.0 - a2 / 32.0);
    let eta = 1.0 / (nu_eta - zeta / 2.0);
    let (eta0, omega) = match d {
        2 => (1.0 / (2.0 * PI.sqrt()), 2.0),
        _ => (5.0 / (16.0 * PI.sqrt()), PI),
    };
    4.0 * PI * eta0 * omega * (eta / zeta).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DVec2, DVec3};

    #[test]
    fn the_d_dimensional_formulas_give_the_2d_theory() {
        let (a, b) = (
            lc_sonine(2, 0.9),
            theory::lc_over_lambda_h(0.9, theory::a2_vne(0.9)),
        );
        assert!((a / b - 1.0).abs() < 1e-12, "{a} {b}");
        assert!((a2_vne(2, 0.9) / theory::a2_vne(0.9) - 1.0).abs() < 1e-12);
        assert!(
            (a2_vne(3, 0.9) + 0.014560).abs() < 1e-6,
            "{}",
            a2_vne(3, 0.9)
        );
        assert!(
            (lc_sonine(3, 0.9) - 25.30).abs() < 0.01,
            "{}",
            lc_sonine(3, 0.9)
        );
    }

    #[test]
    fn the_3d_numbers_are_the_hard_sphere_ones() {
        let d = Dimension::of::<DVec3>();
        assert_eq!((d.d(), Dimension::of::<DVec2>()), (3, Dimension::Two));
        // lambda = <|g|> / (sqrt 2 nu) at T = 1: <|g|> = 4 / sqrt(pi).
        let n = 0.01;
        let mean_g = 4.0 / PI.sqrt();
        assert!((d.lambda(n) * d.nu(n) * SQRT_2 / mean_g - 1.0).abs() < 1e-12);
        assert!((d.nu(n) - n * d.cross_section() * mean_g).abs() < 1e-15);
        assert_eq!(d.times_power(2.0, 3.0), 54.0);
        assert!((d.root(27.0) - 3.0).abs() < 1e-15);
    }
}
