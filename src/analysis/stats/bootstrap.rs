//! Bootstrap standard errors over runs, for statistics that are not smooth means.
//!
//! Owns: resampling the runs of one scene and engine with replacement
//! ([`RESAMPLES`] times, from a fixed seed, the runs taken in run-key order by the
//! caller, so the same runs give the same errors, byte for byte) and the standard
//! deviation of each statistic over the resamples. tau\* (an argmax) and tau_st (a hinge)
//! are the reason: a jackknife over runs is unreliable for them.

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Bootstrap resamples per error.
pub const RESAMPLES: usize = 1000;

/// The fixed seed of the resampling.
const SEED: u64 = 0x6772_616e_2d62_7374;

/// The bootstrap standard error of each of the statistics `f` returns for a set of run
/// indices (0..n, with repeats): the sample SD over the resamples in which it is
/// defined. None for fewer than two runs, or a statistic defined in fewer than half of
/// the resamples.
pub fn bootstrap(n: usize, f: impl Fn(&[usize]) -> Vec<Option<f64>>) -> Vec<Option<f64>> {
    let k = f(&(0..n).collect::<Vec<_>>()).len();
    if n < 2 {
        return vec![None; k];
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(SEED);
    let mut values: Vec<Vec<f64>> = vec![Vec::with_capacity(RESAMPLES); k];
    let mut pick = vec![0usize; n];
    for _ in 0..RESAMPLES {
        for p in pick.iter_mut() {
            *p = rng.random_range(0..n);
        }
        for (slot, v) in values.iter_mut().zip(f(&pick)) {
            slot.extend(v.filter(|x| x.is_finite()));
        }
    }
    values
        .iter()
        .map(|v| super::sd(v).filter(|_| v.len() * 2 >= RESAMPLES))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bootstrap_se_of_a_mean_is_the_standard_error() {
        // 40 values 0..39: SD 11.69, SE of the mean 1.849; the bootstrap SE of the mean
        // is sqrt((n-1)/n) of it (1.826), known to within its own resampling noise of
        // about 1/sqrt(2 * 1000) = 2.2 % (4 % below).
        let v: Vec<f64> = (0..40).map(f64::from).collect();
        let se = bootstrap(v.len(), |idx| {
            vec![Some(
                idx.iter().map(|&i| v[i]).sum::<f64>() / idx.len() as f64,
            )]
        })[0]
            .expect("se");
        let want = 1.849 * (39f64 / 40.0).sqrt();
        assert!(
            (se / want - 1.0).abs() < 0.04,
            "bootstrap SE {se} vs {want}"
        );
        // Deterministic, and undefined statistics are no error at all.
        let again = bootstrap(v.len(), |idx| {
            vec![
                Some(idx.iter().map(|&i| v[i]).sum::<f64>() / idx.len() as f64),
                None,
            ]
        });
        assert_eq!(again, vec![Some(se), None]);
        assert_eq!(bootstrap(1, |_| vec![Some(1.0)]), vec![None]);
    }
}
