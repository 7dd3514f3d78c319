//! Averages over the runs of one scene and engine, and the derived numbers of the paper.
//!
//! Owns: `summary.json` and the rules behind each number (errors are standard errors
//! of the mean over runs; a number that does not apply is `null`, never invented):
//! - **HCS plateau.** a(tau) is the run-averaged a2 at the snapshots with tau >= 5 (the
//!   first 5 tau relax the elastic start). Its noise sigma is the standard deviation of
//!   a(tau) over tau in [5, 10]. Starting at tau = 5 the plateau extends snapshot by
//!   snapshot until three consecutive points leave m +- 4 sigma, m the plateau mean so
//!   far; `tau_st` is the last point before those three. If the data end first, the gas
//!   stayed homogeneous: `tau_st` is null and the plateau runs to the end.
//! - `a2_hcs`: per run, the mean a2 over the plateau; `zeta_star_measured`: per run, the
//!   least-squares slope of ln T against tau over the plateau, divided by -2.
//! - `tau_star`: tau of the maximum of a(tau) after `tau_st` (null without `tau_st`);
//!   `t_over_haff_at_tau_star`: run-averaged T(tau*) / exp(-2 zeta* tau*) with the paper's
//!   zeta* = (2+d)/(4d)(1 - alpha^2); the `_sonine` sibling uses zeta_eff (first Sonine, per
//!   actual collision).
//! - `s_n`: per run, the slope of ln(n_M/n_H - 1) against tau over [tau_st, tau*].
//! - Elastic references: windows with tau < 0 (`g_contact_elastic`,
//!   `phi_mean_elastic_over_pi`, `collision_rate_elastic_over_theory` against Enskog's
//!   2 n sigma g0 sqrt(pi T) with Henderson's g0 for MD, g0 = 1 for DSMC);
//!   `g_contact_hcs`: windows inside the plateau.

use super::run::RunAnalysis;
use crate::theory;
use serde_json::{Value, json};

/// Mean and standard error (None for fewer than two values: no error).
fn mean_se(v: &[f64]) -> (Option<f64>, Option<f64>) {
    if v.is_empty() {
        return (None, None);
    }
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (Some(m), None);
    }
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (Some(m), Some((var / n).sqrt()))
}

fn slope(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() < 3 {
        return None;
    }
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Run-averaged series of `f` over the snapshots common to all runs, tau >= `from`.
fn averaged(
    runs: &[&RunAnalysis],
    from: f64,
    f: impl Fn(&super::run::Row) -> f64,
) -> Vec<(f64, f64)> {
    let Some(first) = runs.first() else {
        return vec![];
    };
    first
        .rows
        .iter()
        .filter(|(_, r)| r.tau >= from)
        .filter_map(|(k, r)| {
            let v: Option<Vec<f64>> = runs.iter().map(|run| run.rows.get(k).map(&f)).collect();
            let v = v?;
            Some((r.tau, v.iter().sum::<f64>() / v.len() as f64))
        })
        .collect()
}

/// The plateau's end tau (None: it lasts to the end) and the tau range it covers.
fn plateau(a: &[(f64, f64)]) -> (Option<f64>, f64) {
    let base: Vec<f64> = a.iter().filter(|(t, _)| *t <= 10.0).map(|p| p.1).collect();
    let (m0, _) = mean_se(&base);
    let Some(m0) = m0 else {
        return (None, f64::INFINITY);
    };
    let sd = (base.iter().map(|x| (x - m0).powi(2)).sum::<f64>() / base.len().max(2) as f64).sqrt();
    let (mut sum, mut n, mut out, mut last_in) = (0.0, 0.0, 0, None);
    for &(t, v) in a {
        let m = if n > 0.0 { sum / n } else { v };
        if n > 0.0 && (v - m).abs() > 4.0 * sd.max(1e-12) {
            out += 1;
            if out >= 3 {
                let end = last_in.unwrap_or(t);
                return (Some(end), end);
            }
        } else {
            out = 0;
            last_in = Some(t);
            sum += v;
            n += 1.0;
        }
    }
    (None, f64::INFINITY)
}

/// `summary.json` of the runs of one scene and engine.
pub fn summary(scene: &str, engine: &str, runs: &[&RunAnalysis]) -> Value {
    let Some(start) = runs.iter().find_map(|r| r.start.as_ref()) else {
        return json!({ "scene": scene, "engine": engine, "complete": false, "missing": ["run_start"] });
    };
    let (n, l, alpha) = (
        f64::from(start.particles),
        start.box_side,
        start.restitution,
    );
    let density = n / (l * l);
    let a = averaged(runs, 5.0, |r| r.stats.a2);
    let (tau_st, end) = plateau(&a);
    let in_plateau = |t: f64| t >= 5.0 && t <= end;
    let per_run = |f: &dyn Fn(&RunAnalysis) -> Option<f64>| -> Vec<f64> {
        runs.iter().filter_map(|r| f(r)).collect()
    };
    let a2_hcs = mean_se(&per_run(&|r| {
        let v: Vec<f64> = r
            .rows
            .values()
            .filter(|x| in_plateau(x.tau))
            .map(|x| x.stats.a2)
            .collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    }));
    let zeta = mean_se(&per_run(&|r| {
        let (t, y): (Vec<f64>, Vec<f64>) = r
            .rows
            .values()
            .filter(|x| in_plateau(x.tau))
            .map(|x| (x.tau, x.stats.temperature.ln()))
            .unzip();
        slope(&t, &y).map(|s| -0.5 * s)
    }));
    let tau_star = tau_st.and_then(|ts| {
        a.iter()
            .filter(|(t, _)| *t > ts)
            .max_by(|x, y| x.1.total_cmp(&y.1))
            .map(|p| p.0)
    });
    let temp_at = |t: f64| {
        averaged(runs, t, |r| r.stats.temperature)
            .first()
            .map(|p| p.1)
    };
    let z0 = theory::zeta0(alpha);
    let z_eff = theory::zeta_eff(alpha, theory::a2_vne(alpha));
    let haff = tau_star.and_then(|t| {
        temp_at(t).map(|temp| {
            (
                temp / (-2.0 * z0 * t).exp(),
                temp / (-2.0 * z_eff * t).exp(),
            )
        })
    });
    let s_n = match (tau_st, tau_star) {
        (Some(a0), Some(b0)) => mean_se(&per_run(&|r| {
            let (t, y): (Vec<f64>, Vec<f64>) = r
                .rows
                .values()
                .filter(|x| x.tau >= a0 && x.tau <= b0 && x.stats.n_max > 1.0)
                .map(|x| (x.tau, (x.stats.n_max - 1.0).ln()))
                .unzip();
            slope(&t, &y)
        })),
        _ => (None, None),
    };
    let md = engine == "md";
    let g0 = if md {
        theory::g0_henderson(density)
    } else {
        1.0
    };
    let win_mean = |pick: &dyn Fn(f64) -> bool,
                    f: &dyn Fn(&super::run::Window, &RunAnalysis) -> f64| {
        mean_se(&per_run(&|r| {
            let v: Vec<f64> = r
                .windows()
                .iter()
                .filter(|w| pick(w.tau))
                .map(|w| f(w, r))
                .collect();
            (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
        }))
    };
    let elastic = |t: f64| t < 0.0;
    let g_el = win_mean(&elastic, &|w, _| w.stats.g_contact);
    let g_hcs = win_mean(
        &|t| in_plateau(t) && in_plateau(t + start.collision_window),
        &|w, _| w.stats.g_contact,
    );
    let phi_el = win_mean(&elastic, &|w, _| w.stats.phi_mean_over_pi);
    let rate = win_mean(&elastic, &|w, r| {
        let temp = r
            .rows
            .values()
            .find(|x| x.tau >= w.tau)
            .map_or(1.0, |x| x.stats.temperature);
        w.rate / (2.0 * density * g0 * (std::f64::consts::PI * temp).sqrt())
    });
    let missing: Vec<String> = runs
        .iter()
        .filter_map(|r| {
            r.audit
                .verdict()
                .err()
                .map(|e| format!("run {}: {e}", r.start.as_ref().map_or(0, |s| s.run)))
        })
        .collect();
    json!({
        "scene": scene, "engine": engine, "particles": start.particles, "runs": runs.len(),
        "alpha": alpha, "density": density, "box_mfp": l * 2.0 * 2f64.sqrt() * density,
        "tau_st": tau_st, "tau_star": tau_star,
        "s_n": s_n.0, "s_n_err": s_n.1,
        "t_over_haff_at_tau_star": haff.map(|h| h.0),
        "t_over_haff_at_tau_star_sonine": haff.map(|h| h.1),
        "a2_hcs": a2_hcs.0, "a2_hcs_err": a2_hcs.1,
        "zeta_star_measured": zeta.0, "zeta_star_measured_err": zeta.1,
        "phi_mean_elastic_over_pi": phi_el.0, "phi_mean_elastic_over_pi_err": phi_el.1,
        "g_contact_elastic": if md { g_el.0 } else { None }, "g_contact_elastic_err": if md { g_el.1 } else { None },
        "g_contact_hcs": if md { g_hcs.0 } else { None }, "g_contact_hcs_err": if md { g_hcs.1 } else { None },
        "collision_rate_elastic_over_theory": rate.0, "collision_rate_elastic_over_theory_err": rate.1,
        "windows": { "hcs_plateau": [5.0, if end.is_finite() { Some(end) } else { None }],
                     "s_n_fit": match (tau_st, tau_star) { (Some(a0), Some(b0)) => json!([a0, b0]), _ => Value::Null } },
        "complete": missing.is_empty(), "missing": missing,
    })
}
