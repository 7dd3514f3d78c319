//! The statistics every number of the analysis is made with: one estimate type, one
//! convention for means and standard errors, and the bootstrap over runs.
//!
//! Owns: [`Est`] (a value and its standard error), [`mean`], [`sd`] and [`Est::of`]
//! (no value for no input; an unknown error, NaN, for one input), the least-squares
//! [`slope`], and [`bootstrap`] (statistics that are not smooth means: tau\*, tau_st, s_n,
//! T/T_Haff). Smooth means over runs take the standard error of the mean.

mod bootstrap;

pub use bootstrap::{RESAMPLES, bootstrap};
use serde::{Deserialize, Serialize};

/// A value and its standard error (NaN: not known, e.g. from a single run).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Est {
    /// The value (a mean over runs, unless said otherwise).
    pub value: f64,
    /// Its standard error.
    pub err: f64,
}

impl Est {
    /// No value and no error.
    pub const UNKNOWN: Est = Est {
        value: f64::NAN,
        err: f64::NAN,
    };

    /// Mean and standard error of the mean of `v`; None for no values, an unknown
    /// error (NaN) for one.
    pub fn of(v: &[f64]) -> Option<Est> {
        let value = mean(v)?;
        let n = v.len() as f64;
        let err = if v.len() > 1 {
            let var = v.iter().map(|x| (x - value).powi(2)).sum::<f64>() / (n - 1.0);
            (var / n).sqrt()
        } else {
            f64::NAN
        };
        Some(Est { value, err })
    }

    /// The error, or 0 when it is not known (for drawing and tables).
    pub fn err_or_zero(&self) -> f64 {
        if self.err.is_finite() { self.err } else { 0.0 }
    }

    /// The error, if known.
    pub fn known_err(&self) -> Option<f64> {
        self.err.is_finite().then_some(self.err)
    }
}

/// The mean of `v` (None for no values).
pub fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// The sample standard deviation of `v` (None for fewer than two values).
pub fn sd(v: &[f64]) -> Option<f64> {
    let m = mean(v).filter(|_| v.len() > 1)?;
    Some((v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt())
}

/// Least-squares slope of y against x (None for fewer than three points).
pub fn slope(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() < 3 {
        return None;
    }
    let (mx, my) = (mean(x)?, mean(y)?);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_convention_for_empty_single_and_many() {
        assert_eq!(Est::of(&[]), None);
        let one = Est::of(&[2.0]).expect("one");
        assert_eq!(one.value, 2.0);
        assert!(one.err.is_nan() && one.known_err().is_none() && one.err_or_zero() == 0.0);
        // 1, 2, 3: mean 2, SD 1, SE 1/sqrt(3).
        let three = Est::of(&[1.0, 2.0, 3.0]).expect("three");
        assert_eq!(three.value, 2.0);
        assert!((three.err - 1.0 / 3f64.sqrt()).abs() < 1e-15);
        assert_eq!(slope(&[0.0, 1.0, 2.0], &[1.0, 3.0, 5.0]), Some(2.0));
        assert_eq!(slope(&[0.0, 1.0], &[1.0, 3.0]), None);
    }
}
