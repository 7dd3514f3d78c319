//! The collision rule of smooth inelastic hard disks (Brey & Ruiz-Montero, Eq. (1)).
//!
//! Owns: the velocity map and its energy loss; pure.
//! `v_i' = v_i - (1+alpha)/2 (g . s) s`, `v_j' = v_j + (1+alpha)/2 (g . s) s`, with
//! `g = v_i - v_j` and `s` the unit vector from j to i at contact. It conserves momentum
//! exactly (the same impulse with opposite signs) and removes `(1 - alpha^2) (g . s)^2 / 4`
//! of kinetic energy (m = 1).

use crate::engine::Vector;
#[cfg(test)]
use glam::DVec2;

/// Post-collision velocities and the kinetic energy removed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome<V: Vector> {
    /// New velocity of disk i.
    pub vi: V,
    /// New velocity of disk j.
    pub vj: V,
    /// Kinetic energy removed, `(1 - alpha^2) w^2 / 4`.
    pub loss: f64,
}

/// Applies the collision rule with restitution `alpha` and unit normal `s` (j to i).
#[inline]
pub fn collide<V: Vector>(vi: V, vj: V, s: V, alpha: f64) -> Outcome<V> {
    let gn = (vi - vj).dot(s);
    let impulse = s * (0.5 * (1.0 + alpha) * gn);
    Outcome {
        vi: vi - impulse,
        vj: vj + impulse,
        loss: 0.25 * (1.0 - alpha * alpha) * gn * gn,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_relative_velocity_is_reversed_and_scaled_by_alpha() {
        let (vi, vj) = (DVec2::new(-1.0, 0.3), DVec2::new(0.7, -0.2));
        let s = DVec2::new(0.6, 0.8);
        let o = collide(vi, vj, s, 0.9);
        let before = (vi - vj).dot(s);
        let after = (o.vi - o.vj).dot(s);
        assert!((after + 0.9 * before).abs() < 1e-15);
        // Tangential relative velocity is untouched (smooth disks).
        let t = s.perp();
        assert!(((o.vi - o.vj).dot(t) - (vi - vj).dot(t)).abs() < 1e-15);
    }

    #[test]
    fn momentum_is_conserved_and_energy_loss_is_exact() {
        let (vi, vj) = (DVec2::new(1.3, -0.4), DVec2::new(-0.2, 0.9));
        let s = DVec2::new(1.0, 1.0).normalize();
        for alpha in [1.0, 0.9, 0.3] {
            let o = collide(vi, vj, s, alpha);
            assert!(((o.vi + o.vj) - (vi + vj)).length() < 1e-15);
            let e0 = 0.5 * (vi.length_squared() + vj.length_squared());
            let e1 = 0.5 * (o.vi.length_squared() + o.vj.length_squared());
            assert!((e0 - e1 - o.loss).abs() < 1e-14, "alpha {alpha}");
        }
    }
}
