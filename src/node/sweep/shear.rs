//! The shear mode of a run: its amplitude R(τ) at every snapshot and its growth rate.
//!
//! Owns: [`ratio`], the observer [`Probe`] that records it, and [`growth`], the fit of
//! the growth rate s with its window rule.
//!
//! **R(τ).** For the d(d − 1) transverse modes of the box's smallest wave number k = 2π/L
//! (k along axis a, velocity component c ≠ a: in 2D (x, v_y) and (y, v_x), in 3D the six
//! pairs), R = (1/modes) Σ_modes |Σ_i c_i e^{i k r_{i,a}}|² / (N ⟨c²⟩), c the component
//! about the mean velocity and ⟨c²⟩ its mean square at that snapshot. For independent
//! velocities each term is |complex Gaussian|²/its mean, an exponential variable of mean 1,
//! so R has mean 1 and SD 1/√modes in an uncorrelated gas. A mode holding a flow u sin(kx)
//! adds N u²/(4⟨c²⟩) to its term: R grows as e^{2sτ} while the mode grows at rate s
//! relative to the thermal speed (⟨c²⟩ scales out the cooling), and saturates when the flow
//! is no longer small against the thermal speed.
//!
//! **The window.** The noise level is R_w = 1, the elastic gas's (exact in equilibrium:
//! velocities are independent of positions; the warm-up mean is reported beside it as a
//! check, it is too noisy to divide by). With the peak R_p of R over τ ∈ [0, τ_end]
//! (τ_end the run's clustering onset if it clustered, else its end): a run *grows* when
//! R_p ≥ [`GROWN`] R_w. The fit runs from the last snapshot before
//! the peak where R < [`FROM`] R_w (after it R stays above the noise, so the mode's own
//! growth dominates the fresh noise fed into it; below L_c the HCS enhances the stable
//! mode's level ~ 1/(1 − (L/L_c)²), a few R_w, and never reaches [`GROWN`] R_w) to the first
//! snapshot after it where R ≥ R_p/[`BELOW_PEAK`] (before saturation bends ln R over).
//! s = half the least-squares slope of ln R over the window; its SE is the slope's
//! regression SE (residuals taken as independent, which they are not: the spread of s over
//! runs is the error the sweep uses).

use crate::engine::{CollisionRecord, Control, Observer, Snapshot, Vector};
use std::f64::consts::TAU;

/// A run grows when its peak R reaches this many times its warm-up level.
pub const GROWN: f64 = 20.0;
/// The window starts after R last exceeds this many times the warm-up level.
pub const FROM: f64 = 3.0;
/// The window ends where R reaches the peak over this factor.
pub const BELOW_PEAK: f64 = 3.0;
/// Fewest snapshots in a window.
pub const MIN_POINTS: usize = 5;

/// R of one configuration (see the module docs); NaN for fewer than two particles.
pub fn ratio<V: Vector>(pos: &[V], vel: &[V], box_side: f64) -> f64 {
    let (d, n) = (V::D, vel.len());
    if n < 2 {
        return f64::NAN;
    }
    let mut mean = [0.0; 3];
    for v in vel {
        for (m, c) in mean.iter_mut().zip(v.as_slice()) {
            *m += c / n as f64;
        }
    }
    let k = TAU / box_side;
    // sums[a][c] = Σ c_i e^{i k r_a} (re, im); msq[c] = Σ c_i².
    let (mut sums, mut msq) = ([[(0.0, 0.0); 3]; 3], [0.0; 3]);
    for (r, v) in pos.iter().zip(vel) {
        let (r, v) = (r.as_slice(), v.as_slice());
        for a in 0..d {
            let (sin, cos) = (k * r[a]).sin_cos();
            for c in (0..d).filter(|&c| c != a) {
                let u = v[c] - mean[c];
                sums[a][c].0 += u * cos;
                sums[a][c].1 += u * sin;
            }
        }
        for c in 0..d {
            msq[c] += (v[c] - mean[c]).powi(2);
        }
    }
    let mut total = 0.0;
    for (a, row) in sums.iter().enumerate().take(d) {
        for (c, &(re, im)) in row.iter().enumerate().take(d) {
            if c != a {
                total += (re * re + im * im) / msq[c];
            }
        }
    }
    total / (d * (d - 1)) as f64
}

/// Records R at every snapshot into `series` and passes everything on to `inner`.
pub struct Probe<'a, O> {
    inner: O,
    series: &'a mut Vec<(f64, f64)>,
}

impl<'a, O> Probe<'a, O> {
    /// A probe in front of `inner`, writing (tau, R) into `series`.
    pub fn new(inner: O, series: &'a mut Vec<(f64, f64)>) -> Self {
        Self { inner, series }
    }
}

impl<V: Vector, O: Observer<V>> Observer<V> for Probe<'_, O> {
    fn on_collision(&mut self, c: &CollisionRecord<V>) {
        self.inner.on_collision(c);
    }
    fn on_snapshot(&mut self, s: &Snapshot<'_, V>) -> Control {
        self.series.push((s.tau, ratio(s.pos, s.vel, s.box_side)));
        self.inner.on_snapshot(s)
    }
    fn wants_collisions(&self) -> bool {
        self.inner.wants_collisions()
    }
}

/// A fitted growth rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Growth {
    /// s, per unit tau (half the slope of ln R).
    pub s: f64,
    /// Its regression SE.
    pub se: f64,
    /// First tau of the window.
    pub from: f64,
    /// Last tau of the window.
    pub to: f64,
}

/// What [`growth`] found in one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fit {
    /// Mean R over the warm-up (tau < 0), the check on R_w = 1.
    pub warm: f64,
    /// Peak R over [0, end].
    pub peak: f64,
    /// The growth rate, when the run grew ([`GROWN`]) and the window has
    /// [`MIN_POINTS`] snapshots.
    pub growth: Option<Growth>,
}

/// The window rule of the module docs over `series` (tau, R), up to tau `end`.
pub fn growth(series: &[(f64, f64)], end: f64) -> Fit {
    let warm: Vec<f64> = series
        .iter()
        .filter(|p| p.0 < 0.0 && p.1.is_finite())
        .map(|p| p.1)
        .collect();
    let floor = 1.0;
    let warm = warm.iter().sum::<f64>() / warm.len() as f64;
    let run: Vec<(f64, f64)> = series
        .iter()
        .copied()
        .filter(|p| p.0 >= 0.0 && p.0 <= end && p.1 > 0.0)
        .collect();
    let Some(top) = (0..run.len()).max_by(|&a, &b| run[a].1.total_cmp(&run[b].1)) else {
        return Fit {
            warm,
            peak: f64::NAN,
            growth: None,
        };
    };
    let peak = run[top].1;
    let grown = peak >= GROWN * floor;
    let first = (0..top)
        .rev()
        .find(|&i| run[i].1 < FROM * floor)
        .map_or(0, |i| i + 1);
    let last = (first..=top)
        .find(|&i| run[i].1 >= peak / BELOW_PEAK)
        .unwrap_or(top);
    let window = &run[first..=last];
    let growth = (grown && window.len() >= MIN_POINTS)
        .then(|| slope(window))
        .flatten()
        .map(|(b, se)| Growth {
            s: b / 2.0,
            se: se / 2.0,
            from: window[0].0,
            to: window[window.len() - 1].0,
        });
    Fit { warm, peak, growth }
}

/// Least-squares slope of ln y against x and its regression SE.
fn slope(p: &[(f64, f64)]) -> Option<(f64, f64)> {
    let n = p.len() as f64;
    if p.len() < 3 {
        return None;
    }
    let (mx, my) = (
        p.iter().map(|q| q.0).sum::<f64>() / n,
        p.iter().map(|q| q.1.ln()).sum::<f64>() / n,
    );
    let sxx: f64 = p.iter().map(|q| (q.0 - mx).powi(2)).sum();
    let sxy: f64 = p.iter().map(|q| (q.0 - mx) * (q.1.ln() - my)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let b = sxy / sxx;
    let rss: f64 = p
        .iter()
        .map(|q| (q.1.ln() - my - b * (q.0 - mx)).powi(2))
        .sum();
    Some((b, (rss / (n - 2.0) / sxx).sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DVec2, DVec3};
    use rand::{RngExt, SeedableRng};
    use rand_distr::StandardNormal;

    fn rng(seed: u64) -> rand_xoshiro::Xoshiro256PlusPlus {
        rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed)
    }

    #[test]
    fn a_pure_shear_flow_on_a_lattice_gives_half_of_n() {
        // v_y = u sin(kx), v_x = u sin(ky) on a 100 x 100 lattice: each mode's sum is
        // N u / 2 (times i), |.|^2 = N^2 u^2 / 4, <c^2> = u^2 / 2, so R = N / 2 exactly.
        let (m, l, u) = (100, 50.0, 0.3);
        let k = TAU / l;
        let mut pos = vec![];
        let mut vel = vec![];
        for i in 0..m {
            for j in 0..m {
                let p = DVec2::new(l * i as f64 / m as f64, l * j as f64 / m as f64);
                pos.push(p);
                vel.push(DVec2::new(u * (k * p.y).sin(), u * (k * p.x).sin()));
            }
        }
        let r = ratio(&pos, &vel, l);
        assert!((r / (m * m) as f64 * 2.0 - 1.0).abs() < 1e-9, "{r}");
    }

    #[test]
    fn a_known_shear_amplitude_over_thermal_noise_gives_the_known_r() {
        // v_y = u sin(kx) + Gaussian (T = 1), v_x Gaussian, uniform positions, N = 40000.
        // Mode (x, v_y): (N u^2/4 + T) / (T + u^2/2); mode (y, v_x): 1. With u = 1 the
        // first is 6667.3; the cross term between flow and noise has relative SD
        // 2 sqrt(2T/N)/u = 1.4 %, the noise mode's SD is 1 (R's 0.5 of 3334): 5 % is
        // 3.5 SE.
        let (n, l, u) = (40_000, 200.0, 1.0);
        let k = TAU / l;
        let mut g = rng(7);
        let pos: Vec<DVec2> = (0..n)
            .map(|_| DVec2::new(g.random::<f64>() * l, g.random::<f64>() * l))
            .collect();
        let vel: Vec<DVec2> = pos
            .iter()
            .map(|p| {
                let (a, b): (f64, f64) = (g.sample(StandardNormal), g.sample(StandardNormal));
                DVec2::new(a, u * (k * p.x).sin() + b)
            })
            .collect();
        let want = ((n as f64 * u * u / 4.0 + 1.0) / (1.0 + u * u / 2.0) + 1.0) / 2.0;
        let r = ratio(&pos, &vel, l);
        assert!((r / want - 1.0).abs() < 0.05, "{r} vs {want}");
    }

    #[test]
    fn an_uncorrelated_maxwellian_gas_gives_r_near_one() {
        // Each configuration's R is a mean of `modes` Exp(1) variables (mean 1, SD
        // 1/sqrt(modes)); the mean over 300 configurations has SE 1/sqrt(300 modes),
        // 0.041 (2D) and 0.024 (3D): 4 SE allowed.
        let mut g = rng(11);
        let (n, l, configs) = (500, 30.0, 300);
        let mut r2 = 0.0;
        let mut r3 = 0.0;
        // R of one uncorrelated configuration: uniform positions, Gaussian velocities.
        fn one<V: Vector>(g: &mut rand_xoshiro::Xoshiro256PlusPlus, n: usize, l: f64) -> f64 {
            let p: Vec<V> = (0..n)
                .map(|_| V::from_fn(|_| g.random::<f64>() * l))
                .collect();
            let v: Vec<V> = (0..n)
                .map(|_| V::from_fn(|_| g.sample(StandardNormal)))
                .collect();
            ratio(&p, &v, l)
        }
        for _ in 0..configs {
            r2 += one::<DVec2>(&mut g, n, l) / f64::from(configs);
            r3 += one::<DVec3>(&mut g, n, l) / f64::from(configs);
        }
        assert!((r2 - 1.0).abs() < 4.0 / (2.0 * 300f64).sqrt(), "2D {r2}");
        assert!((r3 - 1.0).abs() < 4.0 / (6.0 * 300f64).sqrt(), "3D {r3}");
    }

    #[test]
    fn the_window_finds_a_known_growth_and_none_in_noise() {
        // R = 1 in the warm-up, then 1 + 0.5 e^{2 s tau} with s = 0.04 up to a plateau
        // at 500: the window runs from R = 3 to 500/3, where the slope of ln(1 + x) is
        // x/(1 + x) of ln x's, 0.67 to 0.99 of it: s within 15 %.
        let s = 0.04;
        let series: Vec<(f64, f64)> = (-5..=200)
            .map(|t| {
                let t = f64::from(t);
                let r = if t < 0.0 {
                    1.0
                } else {
                    (1.0 + 0.5 * (2.0 * s * t).exp()).min(500.0)
                };
                (t, r)
            })
            .collect();
        let f = growth(&series, f64::INFINITY);
        let g = f.growth.expect("grows");
        assert!((g.s / s - 1.0).abs() < 0.15, "{g:?}");
        assert!(g.from > 10.0 && g.to < 90.0, "{g:?}");
        // 2D's R about an enhanced stable level (3 R_w), each snapshot independent: a
        // mean of two Exp(1), P(R > 20) = e^{-13.3} 14.3 = 2e-5 per snapshot: no growth.
        let mut rg = rng(3);
        let mut e = || -(1.0 - rg.random::<f64>()).ln();
        let noise: Vec<(f64, f64)> = (-5..=200)
            .map(|t| {
                let level = if t < 0 { 1.0 } else { 3.0 };
                (f64::from(t), level * (e() + e()) / 2.0)
            })
            .collect();
        assert!(growth(&noise, f64::INFINITY).growth.is_none());
    }
}
