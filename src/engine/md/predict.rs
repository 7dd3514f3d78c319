//! Event prediction for disks of unit diameter: pair contact times and cell exits.
//!
//! Owns: the pure time-to-event formulas. Roundoff rules (Bannerman et al. 2014): an
//! overlapping pair that approaches collides now (dt = 0, never negative); a receding
//! pair, overlapping or not, has no event; the root is taken in the cancellation-free
//! form `t = c / (-b + sqrt(b^2 - a c))`.

use crate::engine::Vector;
#[cfg(test)]
use glam::DVec2;

/// Time until two unit-diameter disks (spheres) touch, or `f64::INFINITY` if they never do on
/// their current straight paths.
///
/// `dr = r_j - r_i` (minimum image) and `dv = v_j - v_i`, both at the same instant.
#[inline]
pub fn contact_time<V: Vector>(dr: V, dv: V) -> f64 {
    let b = dr.dot(dv);
    if b >= 0.0 {
        return f64::INFINITY;
    }
    let c = dr.length_squared() - 1.0;
    if c <= 0.0 {
        return 0.0;
    }
    let disc = b * b - dv.length_squared() * c;
    if disc <= 0.0 {
        return f64::INFINITY;
    }
    c / (disc.sqrt() - b)
}

/// Time until a coordinate `x` moving at speed `v` leaves `[lo, hi]`, with the side it
/// leaves by (`true` = upper). Never negative; infinite at rest.
#[inline]
pub fn exit_time(x: f64, v: f64, lo: f64, hi: f64) -> (f64, bool) {
    if v > 0.0 {
        (((hi - x) / v).max(0.0), true)
    } else if v < 0.0 {
        (((lo - x) / v).max(0.0), false)
    } else {
        (f64::INFINITY, true)
    }
}

/// Minimum-image wrap of one displacement component in a periodic box of side `l`.
#[inline]
pub fn min_image(d: f64, l: f64, half: f64) -> f64 {
    if d > half {
        d - l
    } else if d < -half {
        d + l
    } else {
        d
    }
}

/// `x` wrapped into `[0, l)`.
#[inline]
pub fn wrap_into(x: f64, l: f64) -> f64 {
    let y = x.rem_euclid(l);
    if y >= l { 0.0 } else { y }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn head_on_pair_touches_when_gap_closes() {
        // Centres 3 apart closing at speed 2: the gap of 2 closes in 1.
        let t = contact_time(DVec2::new(3.0, 0.0), DVec2::new(-2.0, 0.0));
        assert!((t - 1.0).abs() < 1e-15, "{t}");
    }

    #[test]
    fn receding_or_missing_pairs_never_touch() {
        assert!(contact_time(DVec2::new(3.0, 0.0), DVec2::new(1.0, 0.0)).is_infinite());
        // Impact parameter 1.5 > 1 misses.
        assert!(contact_time(DVec2::new(3.0, 1.5), DVec2::new(-1.0, 0.0)).is_infinite());
    }

    #[test]
    fn overlapping_pairs_collide_now_only_when_approaching() {
        let dr = DVec2::new(0.999, 0.0);
        assert_eq!(contact_time(dr, DVec2::new(-1.0, 0.0)), 0.0);
        assert!(contact_time(dr, DVec2::new(1.0, 0.0)).is_infinite());
    }

    #[test]
    fn grazing_root_is_accurate() {
        // Impact parameter b: contact when x^2 + b^2 = 1 => x = sqrt(1 - b^2).
        let b = 0.999_999;
        let t = contact_time(DVec2::new(10.0, b), DVec2::new(-1.0, 0.0));
        let exact = 10.0 - (1.0f64 - b * b).sqrt();
        assert!((t - exact).abs() < 1e-12, "{t} vs {exact}");
    }

    #[test]
    fn exits_by_the_side_it_moves_to() {
        assert_eq!(exit_time(0.5, 2.0, 0.0, 1.0), (0.25, true));
        assert_eq!(exit_time(0.5, -0.5, 0.0, 1.0), (1.0, false));
        assert_eq!(exit_time(1.0 + 1e-15, 1.0, 0.0, 1.0).0, 0.0);
        assert!(exit_time(0.5, 0.0, 0.0, 1.0).0.is_infinite());
    }

    #[test]
    fn min_image_wraps_to_nearest() {
        assert_eq!(min_image(9.0, 10.0, 5.0), -1.0);
        assert_eq!(min_image(-9.0, 10.0, 5.0), 1.0);
        assert_eq!(min_image(4.0, 10.0, 5.0), 4.0);
    }
}
