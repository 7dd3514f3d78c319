//! The growth rate s_n of the largest cell density, two ways.
//!
//! Owns, per run, with y = n_M/n_H - 1 on the field grid (30 x 30 for disks), b the run's homogeneous
//! noise level of y (its warm-up mean: the maximum of 900 noisy cells) and y~ the
//! three-point running mean of y:
//! - [`literal`]: the paper's estimator, n_M = n_H + C e^(s_n tau): the least-squares
//!   slope of ln y over [tau\*, end], end the first snapshot at least Delta tau after
//!   tau\* where y~ reaches [`END_LEVEL`] (n_M = 5 n_H). Where clusters are still at the
//!   noise level, y is the noise maximum, flat: the slope is biased low, by more the
//!   fewer the particles per cell (measured on synthetic fields with a known rate of
//!   0.163 in `truth.rs`, 30 runs each: -48 % for N = 16000, -24 % for 64000, -3.3 %
//!   for 2.048e6, each +- 2 % or less; on the 20^3 grid of a 3D scene of 149000
//!   spheres, -51 % at 18.6 a cell and -17 % at 164).
//! - [`corrected`]: the noise-corrected estimator: a fit of y = e + C e^(s tau) (e, C
//!   and s free, e within [0, b]: what the noise adds to the cluster's peak cell) over
//!   [start, end], start the first snapshot where y~ reaches [`START_OVER_NOISE`] times
//!   b (the cluster stands out of the noise), end the first snapshot at least Delta tau
//!   later where y~ reaches [`END_LEVEL`] (no fit when 2.5 b is above it: fewer than
//!   about 4000 disks in the 900 cells). On the same fields: -5.3 +- 4.7 %,
//!   +1.7 +- 1.8 %, +0.5 +- 0.3 % (3D: +8.1 +- 5.1 %, +0.9 +- 1.3 %). Subtracting b itself from tau\* on (the earlier rule)
//!   was biased high by +57 %, +58 %, +12 %: once the cluster dominates, the noise adds
//!   far less than b to its peak.

use crate::analysis::run::RunAnalysis;

/// The corrected fit starts where y~ reaches this multiple of the noise level b.
pub const START_OVER_NOISE: f64 = 2.5;

/// Both fits end where y~ reaches this level (n_M = 5 n_H), before saturation: in the
/// paper's DSMC runs y still grows at its early rate there (0.16-0.19 per tau from 0.2
/// to 5), and slows to half of it by y = 10; the maximum over a run (15-25) is far into
/// saturation.
pub const END_LEVEL: f64 = 4.0;

/// One run's growth rate and the tau window it was fitted over.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fit {
    /// The growth rate.
    pub rate: f64,
    /// First and last tau of the fit.
    pub window: [f64; 2],
}

/// (tau, y) of the run's snapshots with tau >= 0, and y~.
fn excess(run: &RunAnalysis) -> (Vec<(f64, f64)>, Vec<f64>) {
    let pts: Vec<(f64, f64)> = run
        .rows
        .values()
        .filter(|r| r.tau >= 0.0)
        .map(|r| (r.tau, r.stats.n_max - 1.0))
        .collect();
    let smooth = (0..pts.len())
        .map(|i| {
            let w = &pts[i.saturating_sub(1)..(i + 2).min(pts.len())];
            w.iter().map(|p| p.1).sum::<f64>() / w.len() as f64
        })
        .collect();
    (pts, smooth)
}

/// The index of the first snapshot at least `dtau` after index `from` where y~ reaches
/// [`END_LEVEL`].
fn end(pts: &[(f64, f64)], smooth: &[f64], from: usize, dtau: f64) -> Option<usize> {
    (from..pts.len()).find(|&i| pts[i].0 >= pts[from].0 + dtau - 1e-9 && smooth[i] >= END_LEVEL)
}

/// The paper's estimator, given tau\*.
pub fn literal(run: &RunAnalysis, tau_star: f64, dtau: f64) -> Option<Fit> {
    let (pts, smooth) = excess(run);
    let from = pts.iter().position(|p| p.0 >= tau_star - 1e-9)?;
    let to = end(&pts, &smooth, from, dtau)?;
    let (t, y): (Vec<f64>, Vec<f64>) = pts[from..=to]
        .iter()
        .filter(|p| p.1 > 0.0)
        .map(|p| (p.0, p.1.ln()))
        .unzip();
    let rate = crate::analysis::summary::slope(&t, &y)?;
    Some(Fit {
        rate,
        window: [pts[from].0, pts[to].0],
    })
}

/// The noise-corrected estimator (needs no tau\*).
pub fn corrected(run: &RunAnalysis, dtau: f64) -> Option<Fit> {
    let b = run.elastic_mean(|s| s.n_max - 1.0)?;
    if b.is_nan() || b <= 0.0 {
        return None;
    }
    let (pts, smooth) = excess(run);
    if START_OVER_NOISE * b >= END_LEVEL {
        return None;
    }
    let from = (0..pts.len()).find(|&i| smooth[i] >= START_OVER_NOISE * b)?;
    let to = end(&pts, &smooth, from, dtau)?;
    let rate = offset_exponential_rate(&pts[from..=to], b)?;
    Some(Fit {
        rate,
        window: [pts[from].0, pts[to].0],
    })
}

/// Lowest and highest growth rate searched, and the search step.
const RATES: (f64, f64, f64) = (0.005, 1.0, 0.0005);

/// The rate s of the least-squares fit y = e + C e^(s (t - t0)), e in [0, max_offset]:
/// for each s on a grid the fit is linear in (e, C); None for fewer than 4 points or a
/// best rate at the edge of the grid (no exponential growth in the window).
fn offset_exponential_rate(pts: &[(f64, f64)], max_offset: f64) -> Option<f64> {
    if pts.len() < 4 {
        return None;
    }
    let t0 = pts[0].0;
    let steps = ((RATES.1 - RATES.0) / RATES.2).round() as usize;
    let (best, _) = (0..=steps)
        .map(|k| {
            let s = RATES.0 + k as f64 * RATES.2;
            (k, offset_fit_ssr(pts, t0, s, max_offset))
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    (best > 0 && best < steps).then_some(RATES.0 + best as f64 * RATES.2)
}

/// Residual sum of squares of the best y = e + C x, x = e^(s (t - t0)), e clamped to
/// [0, max_offset].
fn offset_fit_ssr(pts: &[(f64, f64)], t0: f64, s: f64, max_offset: f64) -> f64 {
    let x: Vec<f64> = pts.iter().map(|p| (s * (p.0 - t0)).exp()).collect();
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(pts).map(|(v, p)| (v - mx) * (p.1 - my)).sum();
    if sxx <= 0.0 {
        return f64::INFINITY;
    }
    let mut c = sxy / sxx;
    let mut e = my - c * mx;
    if !(0.0..=max_offset).contains(&e) {
        e = e.clamp(0.0, max_offset);
        let xx: f64 = x.iter().map(|v| v * v).sum();
        c = x.iter().zip(pts).map(|(v, p)| v * (p.1 - e)).sum::<f64>() / xx;
    }
    x.iter()
        .zip(pts)
        .map(|(v, p)| (p.1 - e - c * v).powi(2))
        .sum()
}
