//! Physics of the MD engine: conservation, bookkeeping, equilibrium collision frequency,
//! homogeneous cooling, collapse and determinism. Seeds are fixed; every tolerance is
//! derived from theory or from the statistics stated next to it.

use crate::util::{Recorder, mean_se, params, repo, slope, theory};
use gran_node::config;
use gran_node::engine::md::{Md, MdParams, Outcome};

fn run(p: MdParams) -> (Recorder, gran_node::engine::md::RunReport) {
    let mut rec = Recorder::default();
    let report = Md::new(p).expect("random start").run(&mut rec);
    (rec, report)
}

#[test]
fn elastic_run_conserves_energy_and_momentum_without_overlap() {
    // 10^6 collisions: N = 1000 disks for tau = 1000 (warm-up 0).
    let (rec, report) = run(params(1000, 0.05, 1.0, 0.0, 1000.0, 50.0, 11));
    assert_eq!(report.outcome, Outcome::Completed);
    assert_eq!(report.events.collisions, 1_000_000);
    let e0 = rec.snaps[0].energy;
    let v0 = (2.0f64).sqrt(); // thermal speed at T = 1
    for s in &rec.snaps {
        let drift = (s.energy - e0).abs() / e0;
        assert!(drift < 1e-10, "energy drift {drift:e} at tau {}", s.tau);
        let p = s.momentum / (1000.0 * v0);
        assert!(p < 1e-12, "momentum |P|/(N v0) = {p:e} at tau {}", s.tau);
    }
    assert_eq!(
        report.overlaps, 0,
        "deepest overlap {:e} sigma",
        report.max_overlap
    );
}

#[test]
fn cooling_through_fifteen_decades_stays_exact() {
    // Stable box (L = 10 lambda_H at n = 0.0125): T falls as exp(-0.19 tau), below 1e-14
    // by tau = 180. Velocities are rescaled about every 7 tau; bookkeeping, Haff cooling
    // and the absence of overlaps must survive every rescale.
    let p = params(1000, 0.0125, 0.9, 2.0, 180.0, 2.0, 8);
    let (rec, report) = run(p);
    assert_eq!(report.outcome, Outcome::Completed);
    assert!(
        report.events.rebuilds >= 20,
        "only {} rescales",
        report.events.rebuilds
    );
    let last = rec.snaps.last().expect("snapshots");
    assert!(last.temperature < 1e-14, "T = {:e}", last.temperature);
    assert!(last.temperature > 1e-18, "T = {:e}", last.temperature);
    // Haff over the whole run: zeta within 2 % of zeta_eff (one run, tau 5 to 180; the
    // spread of single runs measured over 20 runs at tau <= 50 is 0.6 %).
    let hcs: Vec<_> = rec.snaps.iter().filter(|s| s.tau >= 5.0).collect();
    let tau: Vec<f64> = hcs.iter().map(|s| s.tau).collect();
    let ln_t: Vec<f64> = hcs.iter().map(|s| s.temperature.ln()).collect();
    let zeta = -0.5 * slope(&tau, &ln_t);
    let zeta_eff = theory("zeta_eff_per_actual_collision_vNE");
    assert!((zeta - zeta_eff).abs() < 0.02 * zeta_eff, "zeta {zeta}");
    for (k, w) in rec.snaps.windows(2).enumerate() {
        let drop = w[0].energy - w[1].energy;
        if w[1].tau > 0.0 {
            let rel = (rec.losses[k + 1] - drop).abs() / drop;
            assert!(
                rel < 1e-9,
                "interval ending at tau {}: rel {rel:e}",
                w[1].tau
            );
        }
    }
    assert_eq!(
        report.overlaps, 0,
        "deepest overlap {:e}",
        report.max_overlap
    );
}

#[test]
fn warm_up_snapshots_are_flagged_elastic() {
    let (rec, _) = run(params(500, 0.05, 0.9, 3.0, 3.0, 1.0, 4));
    let flags: Vec<(f64, bool)> = rec.snaps.iter().map(|s| (s.tau, s.elastic)).collect();
    assert_eq!(
        flags,
        vec![
            (-3.0, true),
            (-2.0, true),
            (-1.0, true),
            (0.0, true),
            (1.0, false),
            (2.0, false),
            (3.0, false)
        ]
    );
    // Snapshots fall exactly at tau = k * snapshot_every in collision counts.
    for s in &rec.snaps {
        assert_eq!(s.collisions as f64, (s.tau + 3.0) * 500.0);
    }
}

/// Per interval, the energy the collision records say was dissipated equals the drop of
/// kinetic energy between the bounding snapshots (roundoff only: 1e-9 relative).
fn check_bookkeeping(p: MdParams) {
    let (rec, report) = run(p);
    assert_eq!(report.outcome, Outcome::Completed);
    let mut checked = 0;
    for (k, w) in rec.snaps.windows(2).enumerate() {
        let drop = w[0].energy - w[1].energy;
        let loss = rec.losses[k + 1];
        if w[1].tau <= 0.0 {
            assert!(loss == 0.0 && drop.abs() < 1e-12 * w[0].energy);
            continue;
        }
        let rel = (loss - drop).abs() / drop;
        assert!(
            rel < 1e-9,
            "interval ending at tau {}: loss {loss} drop {drop}",
            w[1].tau
        );
        checked += 1;
    }
    assert!(checked >= 40, "only {checked} inelastic intervals");
}

#[test]
fn energy_loss_of_the_records_matches_the_energy_drop() {
    // Crosses several velocity rescales (T falls by e^-9.4 over tau = 50).
    check_bookkeeping(params(1000, 0.0125, 0.9, 5.0, 50.0, 1.0, 5));
    // With the TC model, elastic records (restitution 1) carry no loss.
    let mut p = params(1000, 0.0125, 0.9, 5.0, 50.0, 1.0, 6);
    p.knobs.tc = Some(0.05);
    check_bookkeeping(p);
}

/// Measured collisions per particle per unit time over Enskog's 2 n sigma g0 sqrt(pi T)
/// (Henderson g0): the collision rate of hard disks in equilibrium is exactly
/// 2 n sigma g(sigma) <|g|>, so only Henderson's g0 is approximate (< 0.5 % here).
fn collision_frequency_ratio(density: f64, g0: f64, seed: u64) -> (f64, f64) {
    let (rec, _) = run(params(2000, density, 1.0, 20.0, 200.0, 5.0, seed));
    let snaps: Vec<_> = rec.snaps.iter().filter(|s| s.tau >= 0.0).collect();
    let n = 2000.0;
    let enskog = 2.0 * density * g0 * std::f64::consts::PI.sqrt(); // T = 1
    let per_interval: Vec<f64> = snaps
        .windows(2)
        .map(|w| 2.0 * (w[1].collisions - w[0].collisions) as f64 / (n * (w[1].time - w[0].time)))
        .map(|r| r / enskog)
        .collect();
    let (first, last) = (snaps[0], snaps[snaps.len() - 1]);
    let total = 2.0 * (last.collisions - first.collisions) as f64 / (n * (last.time - first.time));
    // Intervals of 10 collisions per disk are nearly independent: their spread gives SE.
    (total / enskog, mean_se(&per_interval).1)
}

#[test]
fn equilibrium_collision_frequency_is_enskogs() {
    let (r, se) = collision_frequency_ratio(0.05, theory("g0_n0.05"), 21);
    // Expected SE about 0.15 % (40 intervals of 10^4 collisions); 1 % is > 5 SE.
    assert!(se < 0.003, "SE {se}");
    assert!((r - 1.0).abs() < 0.01, "n = 0.05: ratio {r} (SE {se})");
    eprintln!("collision frequency / Enskog at n = 0.05: {r:.5} +- {se:.5}");
    // Dense: n = 0.2, packing 0.157, g0 = 1.311 (Henderson).
    let eta: f64 = std::f64::consts::PI * 0.2 / 4.0;
    let g0 = (1.0 - 7.0 * eta / 16.0) / (1.0 - eta).powi(2);
    let (r, se) = collision_frequency_ratio(0.2, g0, 22);
    assert!(se < 0.003, "SE {se}");
    assert!((r - 1.0).abs() < 0.01, "n = 0.2: ratio {r} (SE {se})");
    eprintln!("collision frequency / Enskog at n = 0.2: {r:.5} +- {se:.5}");
}

#[test]
fn stable_box_cools_by_haff_with_the_sonine_a2() {
    // nodes/small-hcs.toml: n = 0.0125, L = 10 lambda_H (< L_c = 23.4), N = 1000, alpha 0.9.
    let scene = config::load_scenes(repo("nodes/small-hcs.toml"))
        .expect("scene")
        .remove(0);
    assert!(scene.runs >= 10);
    let (mut zetas, mut a2s) = (vec![], vec![]);
    for k in 0..scene.runs {
        let (rec, report) = run(scene.md_params(k));
        assert_eq!(report.outcome, Outcome::Completed);
        let hcs: Vec<_> = rec
            .snaps
            .iter()
            .filter(|s| s.tau >= 5.0 && s.tau <= 50.0)
            .collect();
        let tau: Vec<f64> = hcs.iter().map(|s| s.tau).collect();
        let ln_t: Vec<f64> = hcs.iter().map(|s| s.temperature.ln()).collect();
        zetas.push(-0.5 * slope(&tau, &ln_t));
        a2s.push(hcs.iter().map(|s| s.a2).sum::<f64>() / hcs.len() as f64);
    }
    let (zeta, zeta_se) = mean_se(&zetas);
    let zeta_eff = theory("zeta_eff_per_actual_collision_vNE");
    // Cooling per actual collision: zeta_eff = 0.0943 (theory.md section 1) within 3 SE,
    // and the lowest-order 0.095, 0.7 % away, outside 3 SE: a 1 % band held both. The SE
    // (about 1e-4 over the runs, 0.11 % of zeta) must be below 0.2 % for that to tell.
    assert!(zeta_se < 0.002 * zeta_eff, "zeta SE {zeta_se}");
    assert!(
        (zeta - zeta_eff).abs() < 3.0 * zeta_se,
        "zeta {zeta} +- {zeta_se} vs zeta_eff {zeta_eff}"
    );
    let zeta0 = gran_node::theory::zeta0(0.9);
    assert!(
        (zeta - zeta0).abs() > 3.0 * zeta_se,
        "zeta {zeta} +- {zeta_se} cannot tell zeta_eff from the lowest-order {zeta0}"
    );
    // HCS a2: -0.030 +- 0.006. Statistics: one snapshot of N = 1000 has sd(a2) ~ 0.07;
    // over 46 snapshots and the runs the SE must come out <= 0.002 (checked). Finite-N
    // bias: with the energy fixed, a2 shifts by about -2/(2N) = -0.001, inside the band.
    let (a2, a2_se) = mean_se(&a2s);
    assert!(a2_se <= 0.002, "a2 SE {a2_se} over {} runs", a2s.len());
    assert!((a2 + 0.030).abs() < 0.006, "a2 {a2} +- {a2_se}");
    eprintln!("HCS: zeta = {zeta:.5} +- {zeta_se:.5}, a2 = {a2:.4} +- {a2_se:.4}");
}

#[test]
fn collapse_is_diagnosed_and_the_tc_model_prevents_it() {
    let scene = config::load_scenes(repo("nodes/collapse.toml"))
        .expect("scene")
        .remove(0);
    let (_, report) = run(scene.md_params(0));
    let Outcome::Collapsed(c) = report.outcome else {
        panic!("expected a collapse, got {:?}", report.outcome)
    };
    assert!(c.collisions >= scene.md.collapse_collisions);
    assert!(c.to_string().contains("inelastic collapse"));
    let tc = config::load_scenes(repo("nodes/collapse-tc.toml"))
        .expect("scene")
        .remove(0);
    let (_, report) = run(tc.md_params(0));
    assert_eq!(report.outcome, Outcome::Completed);
    assert!(report.tc_fraction() > 0.0 && report.tc_fraction() < 0.5);
}

/// Hash of everything a run reports but wall-clock time (bit patterns of every float).
fn fingerprint(p: MdParams) -> u64 {
    let mut rec = Recorder {
        keep_records: true,
        ..Recorder::default()
    };
    Md::new(p).expect("start").run(&mut rec);
    let mut h: u64 = 0xcbf29ce484222325;
    let mut eat = |x: u64| {
        h ^= x;
        h = h.wrapping_mul(0x100000001b3);
    };
    for c in &rec.kept {
        for f in [
            c.ci.x,
            c.ci.y,
            c.cj.x,
            c.cj.y,
            c.v0,
            c.sigma_hat.x,
            c.sigma_hat.y,
            c.time,
            c.tau,
        ] {
            eat(f.to_bits());
        }
        eat(((c.i as u64) << 32) | c.j as u64);
    }
    for s in &rec.snaps {
        for f in [s.tau, s.time, s.energy, s.a2] {
            eat(f.to_bits());
        }
    }
    h
}

#[test]
fn same_scene_and_seed_give_identical_output() {
    let p = params(500, 0.05, 0.9, 2.0, 20.0, 1.0, 99);
    assert_eq!(fingerprint(p), fingerprint(p));
    let q = MdParams { seed: 100, ..p };
    assert_ne!(fingerprint(p), fingerprint(q));
}
