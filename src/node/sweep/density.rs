//! The density sweep's answer: MD minus DSMC against n, and its n -> 0 limit.
//!
//! Owns: pairing each MD point with the DSMC point of the same scene (the density
//! sweep's variants come in MD, DSMC pairs), the difference of each compared quantity
//! with its error (the two engines' errors, bootstrap over runs where the summary has
//! one, combined in quadrature: the runs are independent), the weighted least-squares
//! line through the differences against n and its intercept at n = 0 with its error,
//! `density.csv`, `table.md` (the table README shows), the charts and the reading.

use super::{Point, Q, q};
use crate::config::EngineKind;
use crate::figures::chart::{Chart, Corner, Mark, Series};
use std::fmt::Write as _;

/// The compared quantities: the number, its column name in `density.csv`, its label,
/// its decimals.
pub const QUANTITIES: [(Q, &str, &str, usize); 7] = [
    (q::ONSET, "tau_cl", "τ_cl", 1),
    (q::TAU_STAR, "tau_star", "τ*", 1),
    (q::A2_MAX, "a2_max", "a2 maximum", 4),
    (
        q::HAFF_AT_TAU_STAR,
        "t_over_haff_at_tau_star",
        "T/T_Haff at τ*",
        3,
    ),
    (q::S_N, "s_n", "s_n (paper's fit)", 3),
    (q::S_N_CORRECTED, "s_n_corrected", "s_n (corrected)", 3),
    (q::DELTA_U_100, "delta_u_100", "δ_u/δ_u^el at τ = 100", 1),
];

/// A value and its error.
type Ve = (f64, f64);

/// One quantity of one point (tau_cl only when every run clustered: a mean over the
/// runs that did would be biased early).
fn value(p: &Point, key: Q) -> Option<Ve> {
    if matches!(key, Q::Onset) && p.unclustered > 0 {
        return None;
    }
    p.get(key)
}

/// One density: MD, DSMC and their difference, per quantity (None where either lacks
/// it).
pub struct Pair<'a> {
    /// The density.
    pub n: f64,
    /// The MD point.
    pub md: &'a Point,
    /// The DSMC point.
    pub dsmc: &'a Point,
}

impl Pair<'_> {
    /// MD minus DSMC of `key`, with its error.
    pub fn difference(&self, key: Q) -> Option<Ve> {
        let (a, b) = (value(self.md, key)?, value(self.dsmc, key)?);
        Some((a.0 - b.0, a.1.hypot(b.1)))
    }
}

/// The (MD, DSMC) pairs of a density sweep's points.
pub fn pairs(points: &[Point]) -> Vec<Pair<'_>> {
    points
        .chunks(2)
        .filter(|c| {
            c.len() == 2 && c[0].engine() == EngineKind::Md && c[1].engine() == EngineKind::Dsmc
        })
        .map(|c| Pair {
            n: c[0].variant.x,
            md: &c[0],
            dsmc: &c[1],
        })
        .collect()
}

/// A weighted straight line y = a + b x: (a, its error, b, chi^2 per degree of freedom
/// or NaN with none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    /// Intercept at x = 0.
    pub intercept: f64,
    /// Its standard error.
    pub intercept_err: f64,
    /// Slope.
    pub slope: f64,
    /// chi^2 per degree of freedom (NaN for two points).
    pub chi2_dof: f64,
}

/// The weighted least-squares line through (x, y, err); None for fewer than two points
/// with positive errors.
pub fn fit(pts: &[(f64, f64, f64)]) -> Option<Line> {
    let p: Vec<&(f64, f64, f64)> = pts.iter().filter(|p| p.2 > 0.0).collect();
    if p.len() < 2 {
        return None;
    }
    let w = |e: f64| 1.0 / (e * e);
    let s: f64 = p.iter().map(|q| w(q.2)).sum();
    let sx: f64 = p.iter().map(|q| w(q.2) * q.0).sum();
    let sxx: f64 = p.iter().map(|q| w(q.2) * q.0 * q.0).sum();
    let sy: f64 = p.iter().map(|q| w(q.2) * q.1).sum();
    let sxy: f64 = p.iter().map(|q| w(q.2) * q.0 * q.1).sum();
    let det = s * sxx - sx * sx;
    if det <= 0.0 {
        return None;
    }
    let (a, b) = ((sxx * sy - sx * sxy) / det, (s * sxy - sx * sy) / det);
    let chi2: f64 = p.iter().map(|q| w(q.2) * (q.1 - a - b * q.0).powi(2)).sum();
    let dof = p.len() as f64 - 2.0;
    Some(Line {
        intercept: a,
        intercept_err: (sxx / det).sqrt(),
        slope: b,
        chi2_dof: if dof > 0.0 { chi2 / dof } else { f64::NAN },
    })
}

fn differences(pairs: &[Pair<'_>], key: Q) -> Vec<(f64, f64, f64)> {
    pairs
        .iter()
        .filter_map(|p| p.difference(key).map(|d| (p.n, d.0, d.1)))
        .collect()
}

fn pm(v: Option<Ve>, d: usize) -> String {
    v.map_or("—".into(), |(a, e)| format!("{a:.d$} ± {e:.d$}"))
}

/// `density.csv`: one row per density and quantity.
pub fn csv(points: &[Point]) -> String {
    let mut s = String::from("n,particles,quantity,md,md_err,dsmc,dsmc_err,diff,diff_err\n");
    let o = |v: Option<Ve>| v.map_or(",".into(), |(a, e)| format!("{a},{e}"));
    for p in pairs(points) {
        for (k, name, _, _) in QUANTITIES {
            let _ = writeln!(
                s,
                "{},{},{name},{},{},{}",
                p.n,
                p.md.variant.y,
                o(value(p.md, k)),
                o(value(p.dsmc, k)),
                o(p.difference(k))
            );
        }
    }
    s
}

/// `table.md`: per quantity, MD - DSMC at each density and the intercept at n = 0.
pub fn table(points: &[Point]) -> String {
    let ps = pairs(points);
    let mut s = String::from("| quantity |");
    for p in &ps {
        let _ = write!(s, " n = {} |", p.n);
    }
    s += " n → 0 (linear fit) | χ²/dof |\n|---|";
    s += &"---|".repeat(ps.len() + 2);
    s += "\n";
    for (k, _, label, d) in QUANTITIES {
        let _ = write!(s, "| {label} |");
        for p in &ps {
            let _ = write!(s, " {} |", pm(p.difference(k), d));
        }
        let line = fit(&differences(&ps, k));
        let _ = writeln!(
            s,
            " {} | {} |",
            pm(line.map(|l| (l.intercept, l.intercept_err)), d),
            line.map_or("—".into(), |l| format!("{:.2}", l.chi2_dof))
        );
    }
    s
}

/// The reading: one sentence per quantity.
pub fn reading(points: &[Point]) -> String {
    let ps = pairs(points);
    let mut s = format!(
        "MD minus DSMC (the same box, alpha, noise per cell) at {} densities; the n -> 0 \
         intercept of a weighted straight line in n is the Boltzmann limit's residual, \
         which kinetic theory says is 0.\n",
        ps.len()
    );
    for (k, _, label, d) in QUANTITIES {
        let line = fit(&differences(&ps, k));
        let _ = writeln!(
            s,
            "{label}: n -> 0 intercept {}{}.",
            pm(line.map(|l| (l.intercept, l.intercept_err)), d),
            line.map_or(String::new(), |l| format!(
                " ({:.1} SE from 0; slope {:.3e} per unit n)",
                l.intercept.abs() / l.intercept_err.max(1e-300),
                l.slope
            ))
        );
    }
    s
}

/// One chart per quantity: the differences with error bars, the fitted line, zero.
pub fn charts(points: &[Point]) -> Vec<(String, Chart)> {
    let ps = pairs(points);
    QUANTITIES
        .iter()
        .map(|&(k, name, label, _)| {
            let d = differences(&ps, k);
            let mut series = vec![Series {
                label: "MD − DSMC".into(),
                points: d.clone(),
                mark: Mark::ErrorDots,
                color: 0,
            }];
            let top = d.iter().map(|p| p.0).fold(0.0, f64::max);
            if let Some(l) = fit(&d) {
                series.push(Series {
                    label: format!(
                        "linear fit: {:.3} ± {:.3} at n = 0",
                        l.intercept, l.intercept_err
                    ),
                    points: (0..=20)
                        .map(|i| {
                            let x = top * f64::from(i) / 20.0;
                            (x, l.intercept + l.slope * x, 0.0)
                        })
                        .collect(),
                    mark: Mark::Line,
                    color: 1,
                });
            }
            series.push(Series {
                label: "Boltzmann limit (0)".into(),
                points: vec![(0.0, 0.0, 0.0), (top, 0.0, 0.0)],
                mark: Mark::Dashed,
                color: 5,
            });
            let chart = Chart {
                title: format!("{label}: MD − DSMC against density"),
                x: "density n (σ⁻²)".into(),
                y: format!("Δ {label}"),
                log_y: false,
                log_x: false,
                x_range: Some((0.0, top * 1.05)),
                series,
                // The low-density differences sit near 0 at the upper left.
                legend: Corner::LowerLeft,
            };
            (format!("density_{name}"), chart)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_weighted_line_finds_a_known_intercept() {
        // y = 0.3 + 2 x exactly: intercept 0.3, chi^2 0; with errors 0.1 at x = 0, 1, 2
        // (equal weights) the intercept's SE is sqrt(sum x^2 / det) 0.1 = 0.0913.
        let pts = [(0.0, 0.3, 0.1), (1.0, 2.3, 0.1), (2.0, 4.3, 0.1)];
        let l = fit(&pts).expect("fit");
        assert!((l.intercept - 0.3).abs() < 1e-12 && (l.slope - 2.0).abs() < 1e-12);
        assert!((l.intercept_err - 0.1 * (5.0f64 / 6.0).sqrt()).abs() < 1e-12);
        assert!(l.chi2_dof.abs() < 1e-20);
        // A point with 10x the error barely moves a two-point line.
        let l = fit(&[(0.0, 0.0, 0.1), (1.0, 1.0, 0.1), (2.0, 10.0, 1.0)]).expect("fit");
        assert!(l.intercept.abs() < 0.2, "{l:?}");
        assert!(fit(&[(0.0, 1.0, 0.1)]).is_none());
    }
}
