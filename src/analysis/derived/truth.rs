//! The derived estimators against known truth on synthetic data that looks like real
//! data ([`super::synthetic`]): s_n both ways on Poisson density fields of the paper's
//! particle numbers, tau\* and tau_st on a2 curves with the noise of 10 runs, and their
//! bootstrap errors against the scatter they claim.

use super::growth;
use super::synthetic::{Growth, a2_curve, clusters};
use super::times;
use crate::analysis::run::RunAnalysis;
use crate::analysis::stats::bootstrap;

/// Mean, sample SD and standard error of the mean.
fn stats(v: &[f64]) -> (f64, f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    (m, sd, sd / n.sqrt())
}

/// The growth rate put into the fields (the paper's MD s_n at n = 0.0125).
const RATE: f64 = 0.163;

/// Fits both s_n estimators to each of `runs` (30 runs of fields with the known
/// [`RATE`]) and asserts: at least 28 fits each, the corrected estimator's mean within 3
/// SE of the truth (SE from the runs' own scatter), the literal one biased low by more.
fn recovers_the_rate(what: &str, runs: &[RunAnalysis]) {
    let fit = |f: &dyn Fn(&RunAnalysis) -> Option<growth::Fit>| -> Vec<f64> {
        runs.iter().filter_map(f).map(|f| f.rate).collect()
    };
    let c = fit(&|r| growth::corrected(r, 5.0));
    let l = fit(&|r| growth::literal(r, 45.0, 5.0));
    assert!(
        c.len() >= 28 && l.len() >= 28,
        "{what}: fits {} {}",
        c.len(),
        l.len()
    );
    let ((cm, csd, cse), (lm, _, lse)) = (stats(&c), stats(&l));
    eprintln!(
        "{what}: s_n_corrected {cm:.4} +- {cse:.4} (sd {csd:.4}, bias {:+.1} %), \
         s_n literal {lm:.4} +- {lse:.4} (bias {:+.1} %)",
        100.0 * (cm / RATE - 1.0),
        100.0 * (lm / RATE - 1.0)
    );
    assert!(
        (cm - RATE).abs() < 3.0 * cse,
        "{what}: corrected {cm} +- {cse}"
    );
    assert!(lm < RATE - 3.0 * lse, "{what}: literal {lm} +- {lse}");
}

#[test]
fn s_n_corrected_recovers_the_growth_rate_of_noisy_fields() {
    // 30 runs per particle number; per-run SDs of the corrected rate measured at 0.042,
    // 0.016, 0.0024 (SE of the 30-run mean 0.0077, 0.0030, 0.00044): the corrected
    // estimator must be within 3 SE of the truth. The paper's literal fit from tau* (45
    // here: the cluster amplitude is 0.15 there) reads the noise maximum of 900 cells
    // first and is biased low by far more than 3 SE.
    for (n, seed) in [(16000.0, 0u64), (64000.0, 1000), (2.048e6, 2000)] {
        let runs: Vec<RunAnalysis> = (0..30)
            .map(|s| clusters(Growth::paper(n, RATE), seed + s))
            .collect();
        recovers_the_rate(&format!("N {n}"), &runs);
    }
}

#[test]
fn s_n_corrected_recovers_the_growth_rate_of_noisy_fields_on_the_3d_grid() {
    // The same fields on the cubic grid of a 3D scene with N = 149000 real spheres
    // (`nodes/3d-dsmc-unstable.toml`: grid_side_3d gives 20 an axis, 8000 cells), read
    // with MD's count (18.6 a cell) and with that DSMC scene's 1.31e6 simulated spheres
    // (164 a cell); per-run SDs of the corrected rate measured at 0.046 and 0.011.
    let side = crate::analysis::fields::grid_side_3d(149000.0);
    assert_eq!(side, 20);
    for (n, seed) in [(149000.0, 5000u64), (1.31072e6, 6000)] {
        let runs: Vec<RunAnalysis> = (0..30)
            .map(|s| {
                let g = Growth::paper(n, RATE);
                super::synthetic::clusters_on::<glam::DVec3>(g, side, seed + s)
            })
            .collect();
        recovers_the_rate(&format!("3D N {n}"), &runs);
    }
}

/// tau\*, tau_st and their bootstrap errors for 10 runs of an a2 curve.
fn ensemble(rise: f64, noise: f64, seed: u64) -> [(Option<f64>, Option<f64>); 2] {
    let runs: Vec<RunAnalysis> = (0..10)
        .map(|s| a2_curve(25.0, 45.0, rise, noise, seed + s))
        .collect();
    let refs: Vec<&RunAnalysis> = runs.iter().collect();
    let t = times(&refs, 5.0);
    let err = bootstrap(10, |idx| {
        let pick: Vec<&RunAnalysis> = idx.iter().map(|&i| refs[i]).collect();
        let t = times(&pick, 5.0);
        vec![t.star, t.st]
    });
    [(t.star, err[0]), (t.st, err[1])]
}

#[test]
fn tau_star_and_tau_st_are_found_in_the_noise_of_ten_runs() {
    // a2 flat at -0.028 until 25, up by 0.02 at 45, then down; per-snapshot noise
    // sqrt(20/N)/2 = 0.0177 for N = 16000 (the 2D Maxwellian's); 10 runs per ensemble,
    // 60 ensembles. The means over ensembles must lie within 3 SE (SD/sqrt(60)) of 45
    // and 25, and the mean bootstrap error must match the scatter it claims to within
    // the SD's own uncertainty for 60 samples (9 %) and the bootstrap's known bias for a
    // sample of 10 (a factor sqrt(9/10)) with room: between 0.7 and 1.4 of it.
    let noise = (20.0f64 / 16000.0).sqrt() / 2.0;
    let all: Vec<[(Option<f64>, Option<f64>); 2]> =
        (0..60).map(|g| ensemble(0.02, noise, 100 * g)).collect();
    for (k, (name, truth)) in [("tau*", 45.0), ("tau_st", 25.0)].into_iter().enumerate() {
        let v: Vec<f64> = all.iter().filter_map(|e| e[k].0).collect();
        let errs: Vec<f64> = all.iter().filter_map(|e| e[k].1).collect();
        assert!(v.len() >= 57, "{name} found in {} of 60", v.len());
        let (m, sd, se) = stats(&v);
        let boot = errs.iter().sum::<f64>() / errs.len() as f64;
        eprintln!("{name}: {m:.2} +- {se:.2} (scatter {sd:.2}, mean bootstrap SE {boot:.2})");
        assert!(
            (m - truth).abs() < 3.0 * se,
            "{name} {m} +- {se} vs {truth}"
        );
        assert!(
            boot > 0.7 * sd && boot < 1.4 * sd,
            "{name}: bootstrap {boot} vs scatter {sd}"
        );
    }
    // A weak maximum (a rise of 0.004: under 2 SE of the smoothed, run-averaged a2)
    // degrades into a wide error instead of vanishing.
    let weak = ensemble(0.004, noise, 7);
    let (star, err) = weak[0];
    assert!(star.is_some(), "weak maximum lost");
    // Below the old 3-SE gate, which returned no tau* at all for it.
    let runs: Vec<RunAnalysis> = (0..10)
        .map(|s| a2_curve(25.0, 45.0, 0.004, noise, 7 + s))
        .collect();
    let rise = times(&runs.iter().collect::<Vec<_>>(), 5.0).rise_se;
    eprintln!("weak maximum: tau* {star:?} +- {err:?}, rise {rise:?} SE");
    assert!(rise.is_some_and(|r| r < 3.0), "rise {rise:?}");
    let strong: f64 = all.iter().filter_map(|e| e[0].1).sum::<f64>() / all.len() as f64;
    assert!(err.expect("error") > 1.5 * strong, "{err:?} vs {strong}");
}
