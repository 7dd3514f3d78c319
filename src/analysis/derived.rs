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
//!   contrast delta/n_H reaches 0.5: cell densities then differ from n_H by half of it
//!   (the paper: clusters form from tau\* on, while at tau\* itself delta "has not
//!   increased much"). The threshold is on the contrast itself, not on delta/delta_el:
//!   the noise level delta_el falls as 1/sqrt(N), so a threshold relative to it would
//!   fire at a ten times smaller contrast in a DSMC run of 2e6 particles than in MD of
//!   16000, before the a2 maximum.
//! - **tau\*** is the snapshot of the maximum of M over [10, tau_cl]; it must lie more
//!   than 3 combined standard errors above m0 (a maximum taken over the ~9 independent
//!   Delta tau windows before the onset lets pure noise pass about 3.5 % of the time,
//!   measured in the tests; 2.5 would let 12 % pass) and at
//!   least Delta tau / 2 before tau_cl (else a2 was still rising). A gas that never clusters (a stable box, a run too
//!   short) has no tau\*, and then no tau_st nor s_n either. (Scanning for the first
//!   maximum that a2 then falls from significantly fails here: once clusters form, a2
//!   differs so much from run to run that no fall is significant with a few runs.)
//! - **tau_st** is the hinge of a least-squares fit of the run-averaged a2 over
//!   [5, tau\*] by a constant that turns, at tau_st, into a straight line (continuous);
//!   tau_st is searched over the snapshot times in [10, tau\* - Delta tau].
//! - Errors of tau\* and tau_st: jackknife over runs (each rule re-applied with one run
//!   left out); null when a left-out set finds no value or there is one run.
//! - **s_n**, per run: the slope of ln(n_M/n_H - 1 - b) against tau, b the run's own
//!   homogeneous noise level of n_M/n_H - 1 (its warm-up mean), fitted from tau\* to the
//!   first snapshot at least Delta tau later where the 3-point average of
//!   n_M/n_H - 1 - b reaches a third of its maximum over the run (before saturation).
//!   Subtracting b makes the fit see the clusters, not the noise maximum of 900 cells.

use super::run::RunAnalysis;

/// The density contrast delta/n_H at which clustering has begun.
pub const CONTRAST: f64 = 0.5;

/// Whether the gas clustered: the run-averaged density contrast above its homogeneous
/// noise floor, sqrt(delta^2 - delta_el^2) with delta_el the runs' mean warm-up contrast,
/// ever reaches [`CONTRAST`] (tau >= 5). The floor matters in small boxes: with N = 1000
/// disks in 900 cells the Poisson contrast alone is about 0.95.
pub fn clustered(runs: &[&RunAnalysis]) -> bool {
    let floors: Vec<f64> = runs
        .iter()
        .filter_map(|r| r.elastic_mean(|s| s.delta))
        .collect();
    let floor = if floors.is_empty() {
        0.0
    } else {
        mean(&floors)
    };
    a2_series(runs)
        .delta
        .iter()
        .any(|&d| (d * d - floor * floor).max(0.0).sqrt() >= CONTRAST)
}

/// The a2 of each run on the snapshot times all runs share, tau >= 5, and the run
/// average of the density contrast delta/n_H there.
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
    let delta = keys
        .iter()
        .map(|k| {
            mean(
                &runs
                    .iter()
                    .map(|r| r.rows[&k.0].stats.delta)
                    .collect::<Vec<_>>(),
            )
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

    /// The maximum of the smoothed a2 before the clusters form.
    fn tau_star(&self, dtau: f64) -> Option<f64> {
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
        (m - m0 > 3.0 * e.hypot(e0) && t <= t_cl - dtau / 2.0).then_some(t)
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

/// tau* and tau_st.
type Times = (Option<f64>, Option<f64>);

/// tau* and tau_st of a set of runs.
fn times(runs: &[&RunAnalysis], dtau: f64) -> Times {
    let a = a2_series(runs);
    let star = a.tau_star(dtau);
    let st = star.and_then(|s| a.hinge(s, dtau));
    (star, st)
}

/// A value and its jackknife error over runs.
pub type WithErr = (Option<f64>, Option<f64>);

/// (tau*, tau_st), each with its jackknife error.
pub fn tau_star_and_st(runs: &[&RunAnalysis], dtau: f64) -> (WithErr, WithErr) {
    let (star, st) = times(runs, dtau);
    let r = runs.len();
    let leave_out: Vec<Times> = (0..r)
        .filter(|_| r > 1)
        .map(|i| {
            let rest: Vec<&RunAnalysis> = (0..r).filter(|&j| j != i).map(|j| runs[j]).collect();
            times(&rest, dtau)
        })
        .collect();
    let jack = |pick: fn(&Times) -> Option<f64>| -> Option<f64> {
        let v: Option<Vec<f64>> = leave_out.iter().map(pick).collect();
        let v = v.filter(|v| v.len() > 1)?;
        let m = mean(&v);
        let k = v.len() as f64;
        Some(((k - 1.0) / k * v.iter().map(|x| (x - m).powi(2)).sum::<f64>()).sqrt())
    };
    ((star, star.and(jack(|p| p.0))), (st, st.and(jack(|p| p.1))))
}

/// One run's s_n and its fit window, given tau*.
pub fn s_n(run: &RunAnalysis, tau_star: f64, dtau: f64) -> Option<(f64, [f64; 2])> {
    let b = run.elastic_mean(|s| s.n_max - 1.0)?;
    let pts: Vec<(f64, f64)> = run
        .rows
        .values()
        .filter(|r| r.tau >= tau_star - 1e-9)
        .map(|r| (r.tau, r.stats.n_max - 1.0 - b))
        .collect();
    if pts.len() < 3 {
        return None;
    }
    let smooth: Vec<f64> = (0..pts.len())
        .map(|i| {
            let w = &pts[i.saturating_sub(1)..(i + 2).min(pts.len())];
            w.iter().map(|p| p.1).sum::<f64>() / w.len() as f64
        })
        .collect();
    let top = smooth.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let end =
        (0..pts.len()).find(|&i| pts[i].0 >= tau_star + dtau - 1e-9 && smooth[i] >= top / 3.0)?;
    let (t, y): (Vec<f64>, Vec<f64>) = pts[..=end]
        .iter()
        .filter(|p| p.1 > 0.0)
        .map(|p| (p.0, p.1.ln()))
        .unzip();
    let slope = super::summary::slope(&t, &y)?;
    Some((slope, [tau_star, pts[end].0]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::fields::SnapshotStats;
    use crate::analysis::run::Row;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    /// A synthetic run: a2 flat at -0.03 until 20, rising linearly to -0.01 at 40, then
    /// falling; n_M/n_H - 1 = b + 0.05 e^(0.15 (tau - 40)) capped at 8 (b = 0.8);
    /// delta/n_H = 0.2 (1 + e^(0.15 (tau - 50))) (a contrast of 0.5 from tau = 53); a2
    /// noise of `noise` per snapshot.
    fn run(seed: u64, noise: f64) -> RunAnalysis {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        let gauss = Normal::new(0.0, noise).expect("normal");
        let mut r = RunAnalysis::default();
        for k in -5i64..=150 {
            let tau = k as f64;
            let a2 = if tau < 20.0 {
                -0.03
            } else if tau < 40.0 {
                -0.03 + 0.001 * (tau - 20.0)
            } else {
                -0.01 - 0.002 * (tau - 40.0)
            };
            let a2 = if tau < 0.0 {
                0.0
            } else {
                a2 + gauss.sample(&mut rng)
            };
            let n_max = 1.8 + (0.05 * (0.15 * (tau - 40.0)).exp()).min(8.0);
            let stats = SnapshotStats {
                temperature: (-0.19 * tau.max(0.0)).exp(),
                temperature_granular: (-0.19 * tau.max(0.0)).exp(),
                a2,
                delta: 0.2 * (1.0 + (0.15 * (tau - 50.0)).exp()).min(10.0),
                n_max: if tau < 0.0 { 1.8 } else { n_max },
                delta_u: 0.05,
            };
            r.rows.insert(
                k,
                Row {
                    tau,
                    time: tau,
                    collisions: 0,
                    stats,
                },
            );
        }
        r
    }

    #[test]
    fn tau_star_tau_st_and_s_n_are_found_where_they_were_put() {
        let runs: Vec<RunAnalysis> = (0..8).map(|s| run(s, 0.003)).collect();
        let refs: Vec<&RunAnalysis> = runs.iter().collect();
        let ((star, star_err), (st, st_err)) = tau_star_and_st(&refs, 5.0);
        let (star, st) = (star.expect("tau*"), st.expect("tau_st"));
        // The smoothed maximum is at 40 to within a snapshot or two (a2 noise 0.003 per
        // snapshot over 8 runs and 5 points: SE 0.0005 against slopes of 0.001/tau).
        assert!((star - 40.0).abs() <= 2.0, "tau* {star}");
        assert!((st - 20.0).abs() <= 3.0, "tau_st {st}");
        assert!(star_err.is_some() && st_err.is_some());
        // s_n: the exponential's rate, 0.15 (no noise on n_M here; the cap is far above
        // the third-of-maximum end of the fit).
        let (s, window) = s_n(&runs[0], star, 5.0).expect("s_n");
        assert!((s - 0.15).abs() < 0.005, "s_n {s} over {window:?}");
    }

    #[test]
    fn a_flat_a2_has_no_tau_star() {
        let flat: Vec<RunAnalysis> = (100..108)
            .map(|s| {
                let mut r = run(s, 0.003);
                for row in r.rows.values_mut().filter(|x| x.tau >= 0.0) {
                    row.stats.a2 = -0.03;
                }
                r
            })
            .collect();
        let refs: Vec<&RunAnalysis> = flat.iter().collect();
        let ((star, _), (st, _)) = tau_star_and_st(&refs, 5.0);
        assert!(star.is_none() && st.is_none(), "{star:?} {st:?}");
        // Pure noise around a constant, clusters from 50: the 3-SE rule lets through
        // about 3.5 % of such gases (8 runs each): 7 of 200 expected, binomial SD 2.6.
        let noisy = |g: u64| -> Vec<RunAnalysis> {
            (0..8)
                .map(|s| {
                    let mut r = run(1000 * g + s, 0.003);
                    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7 + 1000 * g + s);
                    let gauss = Normal::new(0.0, 0.003).expect("normal");
                    for row in r.rows.values_mut().filter(|x| x.tau >= 0.0) {
                        row.stats.a2 = -0.03 + gauss.sample(&mut rng);
                    }
                    r
                })
                .collect()
        };
        let alarms = (0..200)
            .filter(|&g| {
                let runs = noisy(g);
                let refs: Vec<&RunAnalysis> = runs.iter().collect();
                tau_star_and_st(&refs, 5.0).0.0.is_some()
            })
            .count();
        eprintln!("false tau*: {alarms} of 200");
        assert!(alarms <= 14, "{alarms} of 200 flat gases got a tau*");
    }

    /// `r` with a run start (what `summary` needs to say anything).
    fn started(mut r: RunAnalysis) -> RunAnalysis {
        r.start = Some(crate::protocol::RunStart {
            scene: "s".into(),
            engine: "md".into(),
            run: 0,
            seed: 0,
            particles: 16000,
            box_side: 565.7,
            restitution: 0.9,
            snapshot_every: 1.0,
            collision_window: 5.0,
            record_probability: 1.0,
            software: "test".into(),
            meta_json: r#"{"density": 0.05}"#.into(),
        });
        r
    }

    #[test]
    fn t_over_haff_comes_four_ways_at_tau_st_and_tau_star() {
        // T = exp(-0.19 tau) is Haff's law with zeta* = 0.095 (alpha = 0.9) exactly, and
        // the synthetic granular temperature equals it: the zeta* ratios are 1; the
        // zeta_eff ones exp(-2 (zeta* - zeta_eff) tau) at the snapshot nearest the time.
        let runs: Vec<RunAnalysis> = (0..8).map(|s| started(run(s, 0.003))).collect();
        let refs: Vec<&RunAnalysis> = runs.iter().collect();
        let v = crate::analysis::summary::summary("s", "md", &refs);
        let z_eff = crate::theory::zeta_eff(0.9, crate::theory::a2_vne(0.9));
        for at in ["tau_st", "tau_star"] {
            let t = v[at].as_f64().expect("time");
            let key = |s: &str| {
                v[format!("t_over_haff_at_{at}{s}")]
                    .as_f64()
                    .expect("ratio")
            };
            for s in ["", "_granular"] {
                assert!((key(s) - 1.0).abs() < 1e-9, "{at}{s}: {}", key(s));
            }
            let want = (-2.0 * (0.095 - z_eff) * t.round()).exp();
            for s in ["_sonine", "_granular_sonine"] {
                assert!(
                    (key(s) / want - 1.0).abs() < 1e-9,
                    "{at}{s}: {} vs {want}",
                    key(s)
                );
            }
        }
    }

    #[test]
    fn a_clustered_gas_without_tau_st_has_no_plateau_values() {
        // Clusters from tau = 53 (contrast 0.5) but a flat a2: no tau*, no tau_st. The
        // plateau values must be null, not averages over the clustered regime (the n =
        // 0.0125 paper scene with 8 of its 10 runs gave g_contact_hcs 5.09 that way).
        let flat: Vec<RunAnalysis> = (200..208)
            .map(|s| {
                let mut r = run(s, 0.003);
                for row in r.rows.values_mut().filter(|x| x.tau >= 0.0) {
                    row.stats.a2 = -0.03;
                }
                started(r)
            })
            .collect();
        let refs: Vec<&RunAnalysis> = flat.iter().collect();
        assert!(clustered(&refs));
        let s = crate::analysis::summary::summary("flat", "md", &refs);
        assert!(
            s["tau_st"].is_null() && s["zeta_star_measured"].is_null(),
            "{s}"
        );
        for k in ["a2_hcs", "zeta_star_measured", "g_contact_hcs"] {
            assert!(
                s.get(k).is_some_and(|v| v.is_null()),
                "{k} = {:?}",
                s.get(k)
            );
        }
        assert!(s["windows"]["hcs_plateau"].is_null(), "{s}");
        // A stable box (contrast never 0.5): the plateau is [5, end], as before.
        let stable: Vec<RunAnalysis> = (300..308)
            .map(|s| {
                let mut r = run(s, 0.003);
                for row in r.rows.values_mut() {
                    row.stats.a2 = -0.03;
                    row.stats.delta = 0.2;
                }
                started(r)
            })
            .collect();
        let refs: Vec<&RunAnalysis> = stable.iter().collect();
        assert!(!clustered(&refs));
        let s = crate::analysis::summary::summary("stable", "md", &refs);
        assert!(
            (s["a2_hcs"].as_f64().expect("a2_hcs") + 0.03).abs() < 1e-12,
            "{s}"
        );
        assert_eq!(s["windows"]["hcs_plateau"], serde_json::json!([5.0, null]));
    }
}
