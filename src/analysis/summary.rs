//! Averages over the runs of one scene and engine, and the derived numbers of the paper.
//!
//! Owns: `summary.json` and the rules behind each number (errors are standard errors
//! of the mean over runs unless said otherwise; a number that does not apply is `null`,
//! never invented). tau\*, tau_st and s_n follow the rules in [`super::derived`].
//! - **HCS plateau**: tau in [5, tau_st] (the first 5 tau relax the elastic start), or
//!   [5, end] when the gas stayed homogeneous (its contrast above the warm-up noise
//!   floor never reached [`super::derived::CONTRAST`], [`super::derived::clustered`]);
//!   when it clustered but no tau_st was found, there is
//!   no plateau, and `a2_hcs`, `zeta_star_measured`, `g_contact_hcs` are null.
//! - `a2_hcs`: per run, the mean a2 over the plateau; `zeta_star_measured`: per run, the
//!   least-squares slope of ln T against tau over the plateau, divided by -2.
//! - `t_over_haff_at_tau_star` (and `_at_tau_st`): per run, T at the snapshot nearest
//!   tau\* over exp(-2 zeta* tau) with the paper's zeta* = (2+d)/(4d)(1 - alpha^2); the
//!   `_sonine` siblings use zeta_eff (first Sonine, per actual collision); the
//!   `_granular` and `_granular_sonine` ones use the granular temperature (each cell's
//!   mean flow removed on the 30 x 30 grid) relative to its value at tau = 0.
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

/// Least-squares slope of y against x (None for fewer than three points).
pub fn slope(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() < 3 {
        return None;
    }
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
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
    // The scene's density: for DSMC the simulated particles per area differ from it.
    let density = serde_json::from_str::<Value>(&start.meta_json)
        .ok()
        .and_then(|m| m["density"].as_f64())
        .unwrap_or(n / (l * l));
    let dtau = start.collision_window;
    let derived = super::derived::report::derive(runs, dtau, alpha);
    let tau_st = derived.times.st;
    // The plateau: [5, tau_st]; [5, end] if the gas never clustered; none at all if it
    // clustered but no tau_st was found (never an average over the clustered regime).
    let plateau_end = match tau_st {
        Some(t) => Some(t),
        None if super::derived::clustered(runs) => None,
        None => Some(f64::INFINITY),
    };
    let end = plateau_end.unwrap_or(f64::NEG_INFINITY);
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
            r.audit.verdict().err().map(|e| {
                let run = r.start.as_ref().map_or(0, |s| s.run);
                let gaps: Vec<String> = r
                    .lacking()
                    .iter()
                    .map(|(a, b)| format!("{a}..{b}"))
                    .collect();
                let e = if gaps.is_empty() {
                    e
                } else {
                    format!("{e}; lacks the snapshots at tau {}", gaps.join(", "))
                };
                match (r.lost, r.rows.values().next_back()) {
                    (true, Some(last)) => {
                        format!(
                            "run {run}: engine gone at tau {:.2} before its run end; {e}",
                            last.tau
                        )
                    }
                    (true, None) => {
                        format!("run {run}: engine gone before its first snapshot; {e}")
                    }
                    _ => format!("run {run}: {e}"),
                }
            })
        })
        .collect();
    let mut v = json!({
        "scene": scene, "engine": engine, "particles": start.particles, "runs": runs.len(),
        "alpha": alpha, "density": density, "box_mfp": l * 2.0 * 2f64.sqrt() * density,
        "a2_hcs": a2_hcs.0, "a2_hcs_err": a2_hcs.1,
        "zeta_star_measured": zeta.0, "zeta_star_measured_err": zeta.1,
        "phi_mean_elastic_over_pi": phi_el.0, "phi_mean_elastic_over_pi_err": phi_el.1,
        "g_contact_elastic": if md { g_el.0 } else { None }, "g_contact_elastic_err": if md { g_el.1 } else { None },
        "g_contact_hcs": if md { g_hcs.0 } else { None }, "g_contact_hcs_err": if md { g_hcs.1 } else { None },
        "collision_rate_elastic_over_theory": rate.0, "collision_rate_elastic_over_theory_err": rate.1,
        "windows": { "hcs_plateau": plateau_end.map(|e| json!([5.0, e.is_finite().then_some(e)])) },
        "complete": missing.is_empty(), "missing": missing,
    });
    derived.write(&mut v);
    v
}
