//! The derived numbers of one scene and engine with their bootstrap errors.
//!
//! Owns: tau\*, tau_st, `a2_max` (the smoothed a2 at tau\*), s_n (literal and corrected, see [`super::growth`]) and T/T_Haff
//! at tau_st and tau\* four ways, each with `_err` the bootstrap standard error over runs
//! ([`crate::analysis::stats`]): every resample re-applies the whole rule, tau\* found
//! again included, so the error of s_n and T/T_Haff carries the uncertainty of the time
//! they are read at.
//! - T/T_Haff: per run, T at the snapshot nearest the time over exp(-2 z tau) with the
//!   paper's zeta* = (2+d)/(4d)(1 - alpha^2), or (`_sonine`) zeta_eff (first Sonine, per
//!   actual collision); the total kinetic temperature (T(0) = 1), or (`_granular`) the
//!   granular temperature (each 30 x 30 cell's mean flow removed) relative to its value
//!   at tau = 0; the mean over runs.

use super::growth::{self, Fit};
use super::{Times, times};
use crate::analysis::run::RunAnalysis;
use crate::analysis::stats::bootstrap;
use crate::analysis::stats::{Est, mean};
use crate::analysis::summary::{Numbers, Windows};
use crate::theory;

/// The T/T_Haff variants, in the order of the summary's keys (plain, `_sonine`,
/// `_granular`, `_granular_sonine`): whether zeta_eff (else zeta\*), whether granular.
const HAFF: [(bool, bool); 4] = [(false, false), (true, false), (false, true), (true, true)];

/// The derived numbers and their errors.
#[derive(Debug, Clone)]
pub struct Derived {
    /// tau\*, tau_st and the rise at tau\*.
    pub times: Times,
    /// Every run's literal fit (given the runs' tau\*).
    pub literal: Vec<Fit>,
    /// Every run's corrected fit.
    pub corrected: Vec<Fit>,
    /// Each number of [`numbers`], in its order, with its bootstrap error.
    values: Vec<Option<Est>>,
}

/// Where each number [`numbers`] gives goes in a summary, in its order.
type Slot = fn(&mut Numbers) -> &mut Option<Est>;
const SLOTS: [Slot; 13] = [
    |n| &mut n.tau_star,
    |n| &mut n.tau_st,
    |n| &mut n.a2_max,
    |n| &mut n.s_n,
    |n| &mut n.s_n_corrected,
    |n| &mut n.t_over_haff_at_tau_st,
    |n| &mut n.t_over_haff_at_tau_st_sonine,
    |n| &mut n.t_over_haff_at_tau_st_granular,
    |n| &mut n.t_over_haff_at_tau_st_granular_sonine,
    |n| &mut n.t_over_haff_at_tau_star,
    |n| &mut n.t_over_haff_at_tau_star_sonine,
    |n| &mut n.t_over_haff_at_tau_star_granular,
    |n| &mut n.t_over_haff_at_tau_star_granular_sonine,
];

/// tau\*, tau_st, a2_max, s_n, s_n_corrected, then T/T_Haff at tau_st and at tau\*
/// ([`HAFF`] order) of the runs `runs[idx]` (the order of [`SLOTS`]), `corrected` holding each run's corrected
/// rate.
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
    let mut v = vec![t.star, t.st, t.a2_max, mean(&literal), mean(&corr)];
    for at in [t.st, t.star] {
        for (sonine, granular) in HAFF {
            let z = if sonine { zetas.1 } else { zetas.0 };
            v.push(haff_ratio(&pick, at, z, granular));
        }
    }
    v
}

/// The derived numbers of `runs` (in run-key order), collision window `dtau`.
pub fn derive(runs: &[&RunAnalysis], dtau: f64, alpha: f64, dim: theory::Dim) -> Derived {
    let zetas = (dim.zeta0(alpha), dim.zeta_eff(alpha, dim.a2_vne(alpha)));
    let t = times(runs, dtau);
    let corrected_fits: Vec<Option<Fit>> =
        runs.iter().map(|r| growth::corrected(r, dtau)).collect();
    let corrected: Vec<Option<f64>> = corrected_fits.iter().map(|f| f.map(|f| f.rate)).collect();
    let all: Vec<usize> = (0..runs.len()).collect();
    let value = numbers(runs, &corrected, &all, dtau, zetas);
    debug_assert_eq!(value.len(), SLOTS.len(), "a number without a slot");
    let err = bootstrap(runs.len(), |idx| {
        numbers(runs, &corrected, idx, dtau, zetas)
    });
    let values = value
        .into_iter()
        .zip(err)
        .map(|(v, e)| {
            v.map(|value| Est {
                value,
                err: e.unwrap_or(f64::NAN),
            })
        })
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
    /// Puts the numbers and the s_n fit windows into a summary's.
    pub fn fill(&self, n: &mut Numbers, w: &mut Windows) {
        for (slot, v) in SLOTS.iter().zip(&self.values) {
            *slot(n) = *v;
        }
        let windows = |f: &[Fit]| f.iter().map(|f| f.window).collect::<Vec<_>>();
        w.s_n_fit_per_run = windows(&self.literal);
        w.s_n_corrected_fit_per_run = windows(&self.corrected);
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
