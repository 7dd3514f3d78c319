//! Tests of the derived times against synthetic runs with known answers.
use super::*;
use crate::analysis::fields::SnapshotStats;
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
        synthetic::insert(&mut r, k, stats);
    }
    r
}

#[test]
fn tau_star_tau_st_and_s_n_are_found_where_they_were_put() {
    let runs: Vec<RunAnalysis> = (0..8).map(|s| run(s, 0.003)).collect();
    let refs: Vec<&RunAnalysis> = runs.iter().collect();
    let t = times(&refs, 5.0);
    let (star, st) = (t.star.expect("tau*"), t.st.expect("tau_st"));
    // The smoothed maximum is at 40 to within a snapshot or two (a2 noise 0.003 per
    // snapshot over 8 runs and 5 points: SE 0.0005 against slopes of 0.001/tau).
    assert!((star - 40.0).abs() <= 2.0, "tau* {star}");
    assert!((st - 20.0).abs() <= 3.0, "tau_st {st}");
    assert!(t.rise_se.expect("rise") > 10.0, "{t:?}");
    // Noise-free n_M/n_H - 1 = 0.8 + 0.05 e^(0.15 (tau - 40)): the corrected fit (offset
    // free in [0, b], b = 0.8) returns 0.15 exactly; the literal ln(n_M/n_H - 1) is
    // biased low by the offset.
    let c = growth::corrected(&runs[0], 5.0).expect("s_n corrected");
    assert!((c.rate - 0.15).abs() < 0.001, "{c:?}");
    let l = growth::literal(&runs[0], star, 5.0).expect("s_n");
    assert!(l.rate < 0.14, "{l:?}");
}

#[test]
fn a_flat_a2_has_only_insignificant_maxima() {
    // Pure noise around a constant, clusters from 53: tau* is still the maximum before
    // the onset, but its rise exceeds 3 SE in about 3.5 % of such gases (8 runs each):
    // 7 of 200 expected, binomial SD 2.6.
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
            times(&refs, 5.0).rise_se.is_some_and(|r| r > 3.0)
        })
        .count();
    eprintln!("significant tau* in flat a2: {alarms} of 200");
    assert!(
        alarms <= 14,
        "{alarms} of 200 flat gases got a 3-SE maximum"
    );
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
        dimension: 2,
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
    let v =
        serde_json::to_value(crate::analysis::summary::summary("s", "md", &refs)).expect("json");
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
    // Clusters from tau = 16 (contrast 0.5, a2 falling from tau = 4): tau* is at most
    // 13.5, leaving no hinge in [10, tau* - 5], so no tau_st. The plateau values must be
    // null, not averages over the clustered regime (the n = 0.0125 paper scene with 8
    // of its 10 runs gave g_contact_hcs 5.09 that way).
    let flat: Vec<RunAnalysis> = (200..208)
        .map(|s| started(synthetic::a2_curve(2.0, 4.0, 0.01, 0.003, s)))
        .collect();
    let refs: Vec<&RunAnalysis> = flat.iter().collect();
    assert!(clustered(&refs));
    let s =
        serde_json::to_value(crate::analysis::summary::summary("flat", "md", &refs)).expect("json");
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
    let s = serde_json::to_value(crate::analysis::summary::summary("stable", "md", &refs))
        .expect("json");
    assert!(
        (s["a2_hcs"].as_f64().expect("a2_hcs") + 0.03).abs() < 1e-12,
        "{s}"
    );
    assert_eq!(s["windows"]["hcs_plateau"], serde_json::json!([5.0, null]));
}

#[test]
fn a_synthetic_hcs_of_spheres_gives_the_3d_cooling_rate_and_a2() {
    // Four 3D runs whose T follows Haff's law with the first Sonine zeta_eff = 0.063103
    // per collision (alpha = 0.9) and a2 = a2_vne = -0.01456, with 1 % and 0.01 noise per
    // snapshot (tau -5 to 30). Over the plateau [5, 30] the slope of ln T has SE
    // 0.01 / sqrt(26 * 650) / 2 per run (sum of squares of tau about 1460), tiny: 1e-4 on
    // zeta is 25 SE of the mean of four; a2 averages 26 x 4 values, SE 0.001; 4 SE.
    use crate::analysis::fields::SnapshotStats;
    use crate::analysis::run::Row;
    use crate::theory::Dim;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let dim = Dim::Three;
    let (zeta, a2) = (dim.zeta_eff(0.9, dim.a2_vne(0.9)), dim.a2_vne(0.9));
    let l = dim.box_side(0.05, 10.0);
    let runs: Vec<RunAnalysis> = (0..4)
        .map(|seed| {
            let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
            let noise = Normal::new(0.0, 1.0).expect("normal");
            let mut r = started(RunAnalysis::default());
            if let Some(s) = r.start.as_mut() {
                (s.dimension, s.box_side, s.particles) = (3, l, 4556);
            }
            for k in -5..=30i64 {
                let tau = k as f64;
                let t = (-2.0 * zeta * tau.max(0.0)).exp() * (1.0 + 0.01 * noise.sample(&mut rng));
                let stats = SnapshotStats {
                    temperature: t,
                    temperature_granular: f64::NAN,
                    a2: a2 + 0.01 * noise.sample(&mut rng),
                    delta: f64::NAN,
                    n_max: f64::NAN,
                    delta_u: f64::NAN,
                };
                let row = Row {
                    tau,
                    time: tau,
                    collisions: 0,
                    stats,
                };
                r.rows.insert(k, row);
            }
            r
        })
        .collect();
    let refs: Vec<&RunAnalysis> = runs.iter().collect();
    let s = crate::analysis::summary::summary("s", "md", &refs);
    let z = s.numbers.zeta_star_measured.expect("zeta").value;
    assert!((z / zeta - 1.0).abs() < 0.005, "zeta {z}, want {zeta}");
    assert!((zeta - 0.063103).abs() < 1e-6, "{zeta}");
    let a = s.numbers.a2_hcs.expect("a2").value;
    assert!((a - a2).abs() < 0.004, "a2 {a}, want {a2}");
    // L over lambda_H of the summary's density (N / L^3 here: the run start's metadata
    // is not a scene's).
    let (b, n) = (s.box_mfp.expect("box"), s.density.expect("density"));
    assert!((n - 4556.0 / (l * l * l)).abs() < 1e-12, "density {n}");
    assert!((b - l / dim.lambda_h(n)).abs() < 1e-9, "box_mfp {b}");
    // These rows carry no density field (NaN): no onset, so no tau*, for the reason a
    // stable 2D gas has none.
    assert_eq!(
        s.absent.tau_star,
        Some(crate::analysis::summary::Absent::NoClustering)
    );
    assert!(s.numbers.t_over_haff_at_tau_star.is_none());
}
