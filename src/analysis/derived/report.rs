//! The derived numbers of one scene and engine with their bootstrap errors.
//!
//! Owns: tau\*, tau_st, s_n (literal and corrected, see [`super::growth`]) and T/T_Haff
//! at tau_st and tau\* four ways, each with `_err` the bootstrap standard error over runs
//! ([`crate::analysis::resample`]): every resample re-applies the whole rule, tau\* found
//! again included, so the error of s_n and T/T_Haff carries the uncertainty of the time
//! they are read at.
//! - T/T_Haff: per run, T at the snapshot nearest the time over exp(-2 z tau) with the
//!   paper's zeta* = (2+d)/(4d)(1 - alpha^2), or (`_sonine`) zeta_eff (first Sonine, per
//!   actual collision); the total kinetic temperature (T(0) = 1), or (`_granular`) the
//!   granular temperature (each 30 x 30 cell's mean flow removed) relative to its value
//!   at tau = 0; the mean over runs.

use super::growth::{self, Fit};
use super::{Times, times};
use crate::analysis::resample::bootstrap;
use crate::analysis::run::RunAnalysis;
use crate::theory;
use serde_json::{Value, json};

/// The T/T_Haff variants: key suffix, whether zeta_eff (else zeta*), whether granular.
const HAFF: [(&str, bool, bool); 4] = [
    ("", false, false),
    ("_sonine", true, false),
    ("_granular", false, true),
    ("_granular_sonine", true, true),
];

/// The derived numbers and their errors.
#[derive(Debug, Clone)]
pub struct Derived {
    /// tau\*, tau_st and the rise at tau\*.
    pub times: Times,
    /// Every run's literal fit (given the runs' tau\*).
    pub literal: Vec<Fit>,
    /// Every run's corrected fit.
    pub corrected: Vec<Fit>,
    /// (key, value, bootstrap error) of each number.
    pub values: Vec<(String, Option<f64>, Option<f64>)>,
}

/// The names of the bootstrapped numbers, in the order [`numbers`] gives them.
fn names() -> Vec<String> {
    let mut v: Vec<String> = ["tau_star", "tau_st", "s_n", "s_n_corrected"]
        .map(String::from)
        .to_vec();
    for at in ["tau_st", "tau_star"] {
        for (suffix, _, _) in HAFF {
            v.push(format!("t_over_haff_at_{at}{suffix}"));
        }
    }
    v
}

fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// The numbers of the runs `runs[idx]`, `corrected` holding each run's corrected rate.
fn numbers(
    runs: &[&RunAnalysis],
    corrected: &[Option<f64>],
    idx: &[usize],
    dtau: f64,
    zetas: (f64, f64),
) -> Vec<Option<f64>> {
    let pick: Vec<&RunAnalysis> = idx.iter().map(|&i| runs[i]).collect();
    let t = times(&pick, dtau);
    let literal: Vec<f64> = t.star.map_or(vec![], |s| {
        pick.iter()
            .filter_map(|r| growth::literal(r, s, dtau))
            .map(|f| f.rate)
            .collect()
    });
    let corr: Vec<f64> = idx.iter().filter_map(|&i| corrected[i]).collect();
    let mut v = vec![t.star, t.st, mean(&literal), mean(&corr)];
    for at in [t.st, t.star] {
        for (_, sonine, granular) in HAFF {
            let z = if sonine { zetas.1 } else { zetas.0 };
            v.push(haff_ratio(&pick, at, z, granular));
        }
    }
    v
}

/// The derived numbers of `runs` (in run-key order), collision window `dtau`.
pub fn derive(runs: &[&RunAnalysis], dtau: f64, alpha: f64) -> Derived {
    let zetas = (
        theory::zeta0(alpha),
        theory::zeta_eff(alpha, theory::a2_vne(alpha)),
    );
    let t = times(runs, dtau);
    let corrected_fits: Vec<Option<Fit>> =
        runs.iter().map(|r| growth::corrected(r, dtau)).collect();
    let corrected: Vec<Option<f64>> = corrected_fits.iter().map(|f| f.map(|f| f.rate)).collect();
    let all: Vec<usize> = (0..runs.len()).collect();
    let value = numbers(runs, &corrected, &all, dtau, zetas);
    let err = bootstrap(runs.len(), |idx| {
        numbers(runs, &corrected, idx, dtau, zetas)
    });
    let values = names()
        .into_iter()
        .zip(value)
        .zip(err)
        .map(|((k, v), e)| (k, v, v.and(e)))
        .collect();
    Derived {
        times: t,
        literal: t.star.map_or(vec![], |s| {
            runs.iter()
                .filter_map(|r| growth::literal(r, s, dtau))
                .collect()
        }),
        corrected: corrected_fits.into_iter().flatten().collect(),
        values,
    }
}

impl Derived {
    /// Writes the numbers, their `_err` siblings, `tau_star_rise_se` and the fit windows
    /// (`windows.s_n_fit_per_run`, `windows.s_n_corrected_fit_per_run`) into `v`.
    pub fn write(&self, v: &mut Value) {
        for (k, val, err) in &self.values {
            v[k] = json!(val);
            v[format!("{k}_err")] = json!(err);
        }
        v["tau_star_rise_se"] = json!(self.times.rise_se.filter(|r| r.is_finite()));
        let windows = |f: &[Fit]| f.iter().map(|f| f.window).collect::<Vec<_>>();
        v["windows"]["s_n_fit_per_run"] = json!(windows(&self.literal));
        v["windows"]["s_n_corrected_fit_per_run"] = json!(windows(&self.corrected));
    }

    /// The value of `key`, if derived.
    pub fn get(&self, key: &str) -> Option<f64> {
        self.values.iter().find(|x| x.0 == key).and_then(|x| x.1)
    }
}

/// T at the snapshot nearest `at` over Haff's law exp(-2 z tau), mean over runs: the
/// total kinetic temperature (T(0) = 1), or with `granular` the cells' flow removed,
/// relative to its own value at tau = 0 (the nearest snapshot).
fn haff_ratio(runs: &[&RunAnalysis], at: Option<f64>, z: f64, granular: bool) -> Option<f64> {
    let t = at?;
    let nearest = |r: &RunAnalysis, t: f64| {
        r.rows
            .values()
            .min_by(|x, y| (x.tau - t).abs().total_cmp(&(y.tau - t).abs()))
            .copied()
    };
    let v: Vec<f64> = runs
        .iter()
        .filter_map(|r| {
            let row = nearest(r, t)?;
            let temp = if granular {
                let zero = nearest(r, 0.0)?.stats.temperature_granular;
                (zero > 0.0).then(|| row.stats.temperature_granular / zero)?
            } else {
                row.stats.temperature
            };
            Some(temp / (-2.0 * z * row.tau).exp())
        })
        .collect();
    mean(&v)
}
