//! Numerical integration for the collision-angle statistics: the angle kernel K_d(φ; a₂) of d = 2
//! and 3, its normalization Z_d(a₂) = ∫₀^π K_d dφ (with the elastic Z_d cached), and the
//! adaptive Simpson quadrature they are computed with.

use super::Dim;
use std::f64::consts::PI;
use std::sync::OnceLock;

/// Absolute tolerance of the inner quadrature of the angle kernel K(φ).
const KERNEL_TOL: f64 = 1e-13;

/// Absolute tolerance of the outer quadratures over φ.
pub(super) const PHI_TOL: f64 = 1e-12;

/// Maximum bisection depth of the adaptive quadrature.
const MAX_DEPTH: u32 = 40;

/// Integrand of K_d(φ; a₂): sin^{d−1}u √(1 − cos φ sin u)·[1 + a₂(A_d − B_d sin²u)], with
/// (A₂, B₂) = (11/8, 35/16) and (A₃, B₃) = (23/8, 63/16) (theory.md §5, §10.5).
fn kernel_integrand(dim: Dim, u: f64, cos_phi: f64, a2: f64) -> f64 {
    let s = u.sin();
    let root = (1.0 - cos_phi * s).max(0.0).sqrt();
    match dim {
        Dim::Two => {
            let weight = 1.0 + a2 * (11.0 / 8.0 - 35.0 * s * s / 16.0);
            s * root * weight
        }
        Dim::Three => {
            let weight = 1.0 + a2 * (23.0 / 8.0 - 63.0 * s * s / 16.0);
            s * s * root * weight
        }
    }
}

/// Unnormalized angle density K_d(φ; a₂) = sin^{d−2}φ ∫₀^{π/2} kernel du (theory.md §5, §10.5).
pub(super) fn phi_kernel(dim: Dim, phi: f64, a2: f64) -> f64 {
    let c = phi.cos();
    let inner = integrate(
        &|u| kernel_integrand(dim, u, c, a2),
        0.0,
        PI / 2.0,
        KERNEL_TOL,
    );
    match dim {
        Dim::Two => inner,
        Dim::Three => phi.sin() * inner,
    }
}

/// Normalization Z_d(a₂) = ∫₀^π K_d(φ; a₂) dφ.
pub(super) fn phi_norm(dim: Dim, a2: f64) -> f64 {
    integrate(&|p| phi_kernel(dim, p, a2), 0.0, PI, PHI_TOL)
}

/// Elastic normalization Z_d = ∫₀^π K_d(φ) dφ, computed once per dimension and cached:
/// 2.961922 (d = 2) and 1.508494 (d = 3) per radian.
pub(super) fn elastic_norm(dim: Dim) -> f64 {
    static TWO: OnceLock<f64> = OnceLock::new();
    static THREE: OnceLock<f64> = OnceLock::new();
    let cell = match dim {
        Dim::Two => &TWO,
        Dim::Three => &THREE,
    };
    *cell.get_or_init(|| phi_norm(dim, 0.0))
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
pub(super) fn integrate(f: &dyn Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> f64 {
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
