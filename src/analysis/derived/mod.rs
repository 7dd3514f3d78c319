//! The rules behind the paper's derived times and rates: tau*, tau_st and s_n.
//!
//! Owns (each rule is applied to the runs of one scene and engine; Delta tau is the
//! scene's collision window):
//! - **Smoothed a2.** M(tau) is the centred moving average of a2 over the snapshots
//!   within Delta tau / 2 of tau, averaged over runs; its error is the standard error
//!   over runs (one run: the scatter inside the average over the square root of its
//!   length). The baseline m0 is the mean a2 over tau in [5, 10] (the first 5 tau relax
//!   the elastic start), with its error likewise.
//! - **Clustering onset** tau_cl: the first snapshot where the run-averaged density
//!   contrast delta/n_H, above its warm-up noise floor ([`above_noise`]), reaches 0.5
//!   (with 4000 disks in 900 cells the Poisson contrast alone is 0.47): cell densities then differ from n_H by half of it
//!   (the paper: clusters form from tau\* on, while at tau\* itself delta "has not
//!   increased much"). The threshold is on the contrast itself, not on delta/delta_el:
//!   the noise level delta_el falls as 1/sqrt(N), so a threshold relative to it would
//!   fire at a ten times smaller contrast in a DSMC run of 2e6 particles than in MD of
//!   16000, before the a2 maximum.
//! - **tau\*** is the snapshot of the maximum of M over [10, tau_cl], at least
//!   Delta tau / 2 before tau_cl (else a2 was still rising). Its significance, the rise
//!   M(tau\*) - m0 in combined standard errors, is reported beside it
//!   (`tau_star_rise_se`) rather than used as a gate: a maximum taken over the ~9
//!   independent Delta tau windows before the onset exceeds 3 SE in pure noise about
//!   3.5 % of the time (measured in the tests), and a gate at 3 made the headline number
//!   of the n = 0.0125 scene vanish when 2 of its 10 runs were missing. A weak maximum now
//!   shows as a wide bootstrap error. A gas that never clusters (a stable box, a run too
//!   short) has no tau\*, and then no tau_st nor literal s_n either.
//! - **tau_st** is the hinge of a least-squares fit of the run-averaged a2 over
//!   [5, tau\*] by a constant that turns, at tau_st, into a straight line (continuous);
//!   tau_st is searched over the snapshot times in [10, tau\* - Delta tau].
//! - **s_n**, both ways, in [`growth`]; the errors of all of these by bootstrap over runs
//!   in [`report`].

use super::run::RunAnalysis;

/// The density contrast delta/n_H at which clustering has begun.
pub const CONTRAST: f64 = 0.5;

/// Whether the gas clustered: the run-averaged density contrast above its homogeneous
/// noise floor, sqrt(delta^2 - delta_el^2) with delta_el the runs' mean warm-up contrast,
/// ever reaches [`CONTRAST`] (tau >= 5). The floor matters in small boxes: with N = 1000
/// disks in 900 cells the Poisson contrast alone is about 0.95.
pub fn clustered(runs: &[&RunAnalysis]) -> bool {
    a2_series(runs).delta.iter().any(|&d| d >= CONTRAST)
}

/// The contrast `delta` above the noise floor `floor`: sqrt(delta^2 - floor^2), 0 below.
pub fn above_noise(delta: f64, floor: f64) -> f64 {
    (delta * delta - floor * floor).max(0.0).sqrt()
}

/// The a2 of each run on the snapshot times all runs share, tau >= 5, and the run
/// average of the density contrast delta/n_H there, above the runs' mean warm-up noise
/// floor ([`above_noise`]).
struct A2 {
    tau: Vec<f64>,
    runs: Vec<Vec<f64>>,
    delta: Vec<f64>,
}

fn a2_series(runs: &[&RunAnalysis]) -> A2 {
    let Some(first) = runs.first() else {
        return A2 {
            tau: vec![],
            runs: vec![],
            delta: vec![],
        };
    };
    let keys: Vec<(i64, f64)> = first
        .rows
        .iter()
        .filter(|(k, r)| r.tau >= 5.0 && runs.iter().all(|x| x.rows.contains_key(k)))
        .map(|(k, r)| (*k, r.tau))
        .collect();
    let floors: Vec<f64> = runs
        .iter()
        .filter_map(|r| r.elastic_mean(|s| s.delta))
        .collect();
    let floor = if floors.is_empty() {
        0.0
    } else {
        mean(&floors)
    };
    let delta = keys
        .iter()
        .map(|k| {
            let d: Vec<f64> = runs.iter().map(|r| r.rows[&k.0].stats.delta).collect();
            above_noise(mean(&d), floor)
        })
        .collect();
    A2 {
        tau: keys.iter().map(|k| k.1).collect(),
        runs: runs
            .iter()
            .map(|r| keys.iter().map(|k| r.rows[&k.0].stats.a2).collect())
            .collect(),
        delta,
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn sd(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return 0.0;
    }
    let m = mean(v);
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

impl A2 {
    /// Mean over runs and its error of the per-run averages over the indices `idx`.
    fn average(&self, idx: &[usize]) -> (f64, f64) {
        let per_run: Vec<f64> = self
            .runs
            .iter()
            .map(|r| mean(&idx.iter().map(|&i| r[i]).collect::<Vec<_>>()))
            .collect();
        let m = mean(&per_run);
        let err = if per_run.len() > 1 {
            sd(&per_run) / (per_run.len() as f64).sqrt()
        } else {
            let one: Vec<f64> = idx.iter().map(|&i| self.runs[0][i]).collect();
            sd(&one) / (one.len() as f64).sqrt()
        };
        (m, err)
    }

    fn within(&self, lo: f64, hi: f64) -> Vec<usize> {
        (0..self.tau.len())
            .filter(|&i| self.tau[i] >= lo - 1e-9 && self.tau[i] <= hi + 1e-9)
            .collect()
    }

    /// The maximum of the smoothed a2 before the clusters form: (tau\*, M(tau\*), its
    /// rise above the baseline in combined standard errors).
    fn tau_star(&self, dtau: f64) -> Option<(f64, f64, f64)> {
        let base = self.within(5.0, 10.0);
        if base.len() < 2 {
            return None;
        }
        let (m0, e0) = self.average(&base);
        let onset =
            (0..self.tau.len()).find(|&i| self.tau[i] >= 10.0 && self.delta[i] >= CONTRAST)?;
        let t_cl = self.tau[onset];
        let (t, m, e) = self.tau[..onset]
            .iter()
            .filter(|&&t| t >= 10.0)
            .map(|&t| {
                let (m, e) = self.average(&self.within(t - dtau / 2.0, t + dtau / 2.0));
                (t, m, e)
            })
            .max_by(|x, y| x.1.total_cmp(&y.1))?;
        let err = e.hypot(e0);
        let rise = if err > 0.0 {
            (m - m0) / err
        } else if m > m0 {
            f64::INFINITY
        } else {
            0.0
        };
        (t <= t_cl - dtau / 2.0).then_some((t, m, rise))
    }

    /// The hinge of the constant-then-line fit of the run-averaged a2 over [5, end].
    fn hinge(&self, end: f64, dtau: f64) -> Option<f64> {
        let idx = self.within(5.0, end);
        let t: Vec<f64> = idx.iter().map(|&i| self.tau[i]).collect();
        let a: Vec<f64> = idx
            .iter()
            .map(|&i| mean(&self.runs.iter().map(|r| r[i]).collect::<Vec<_>>()))
            .collect();
        t.iter()
            .copied()
            .filter(|&h| h >= 10.0 && h <= end - dtau)
            .map(|h| (h, hinge_ssr(&t, &a, h)))
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .map(|p| p.0)
    }
}

/// Residual sum of squares of the best fit a = c + s max(0, t - h).
fn hinge_ssr(t: &[f64], a: &[f64], h: f64) -> f64 {
    let x: Vec<f64> = t.iter().map(|&v| (v - h).max(0.0)).collect();
    let (mx, ma) = (mean(&x), mean(a));
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    let sxa: f64 = x.iter().zip(a).map(|(v, w)| (v - mx) * (w - ma)).sum();
    let s = if sxx > 0.0 { sxa / sxx } else { 0.0 };
    let c = ma - s * mx;
    x.iter().zip(a).map(|(v, w)| (w - c - s * v).powi(2)).sum()
}

/// tau\*, tau_st and the rise of a2 at tau\* in standard errors, of a set of runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Times {
    /// tau\*.
    pub star: Option<f64>,
    /// tau_st.
    pub st: Option<f64>,
    /// (M(tau\*) - m0) over their combined standard error.
    pub rise_se: Option<f64>,
    /// M(tau\*): the smoothed, run-averaged a2 at its maximum.
    pub a2_max: Option<f64>,
}

/// tau\*, tau_st and the significance of the a2 maximum, of a set of runs.
pub fn times(runs: &[&RunAnalysis], dtau: f64) -> Times {
    let a = a2_series(runs);
    let found = a.tau_star(dtau);
    let star = found.map(|f| f.0);
    Times {
        star,
        st: star.and_then(|s| a.hinge(s, dtau)),
        rise_se: found.map(|f| f.2),
        a2_max: found.map(|f| f.1),
    }
}

pub mod growth;
pub mod report;

#[cfg(test)]
mod synthetic;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod truth;
