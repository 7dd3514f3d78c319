//! The DSMC engine in 3D (smooth inelastic hard spheres) against kinetic theory: the
//! elastic collision rate and Maxwellian, the homogeneous cooling state (zeta per
//! collision and a2) against the d-dimensional Sonine theory (run in 2D as well, by the
//! same generic code), the spatial model (momentum, the records, a homogeneous gas), the
//! guards, and thread-count independence.
//!
//! Theory, for d dimensions (sigma = m = 1; T = 2 E / (d N); tau = binary collisions / N;
//! T = T0 exp(-2 zeta tau)):
//! - A collision removes (1 - alpha^2) w^2 / 4, w = |g . s|, so dT/dtau =
//!   -(2/d) <(1 - alpha^2) w^2 / 4>_coll and zeta = (1 - alpha^2) <w^2>_coll / (4 d T).
//! - s has weight |g . s| (impact parameter b uniform over the (d-1)-ball), so
//!   <cos^2> = 1 - <b^2> = 1 - (d-1)/(d+1) = 2/(d+1); g has weight |g| and, Maxwellian,
//!   variance 2T per axis, so <g^3>/<g> = 2T (d+1). Hence <w^2>_coll = 4T in every d and
//!   zeta0 = (1 - alpha^2)/d: 0.095 (2D), 0.063333 (3D) at alpha = 0.9. (BDKS's
//!   (d+2)/(4d)(1 - alpha^2) is per nu_0 = n T / eta_0; nu / nu_0 = (d+2)/4.)
//! - With f = f_M (1 + a2 S2), <g^p> = <g^p>_M (1 + a2 p (p-2)/16) in every d, so
//!   zeta = zeta0 (1 + 3 a2/16) / (1 - a2/16) (first Sonine).
//! - a2 of van Noije & Ernst, 16(1-a)(1-2a^2)/(9 + 24d - a(41 - 8d) + 30a^2(1-a)):
//!   -0.026862 (2D), -0.014560 (3D).
//! - Second Sonine (f = f_M (1 + a2 S2 + a3 S3); the <c^4> and <c^6> HCS conditions
//!   linear in a2 and a3, Brilliantov & Poeschel 2006; exact Gaussian integrals with s
//!   along x, the method of `docs/theory/theory.py` taken to d dimensions and a3, which
//!   gives back the vNE a2 when a3 = 0): 2D a2 = -0.029671, a3 = -0.009366, zeta / zeta0
//!   = 0.992305 (the repository's independent 2D probe measured a2 = -0.030 +- 0.001);
//!   3D a2 = -0.015662, a3 = -0.003872, zeta / zeta0 = 0.995968.
//! - Elastic: nu = 4 n sigma^2 sqrt(pi T) per particle (2 n sigma sqrt(pi T) in 2D); the
//!   3D Maxwellian has v^2 / 2T ~ Gamma(3/2), per-snapshot SD of a2 sqrt(8 / (15 N)).

use crate::dsmc_physics::output_on_threads;
use crate::util::{mean_se, slope};
use glam::{DVec2, DVec3};
use gran_node::engine::dsmc::{
    Dimension, Dsmc3, DsmcCore, DsmcKnobs, DsmcParams, DsmcReport, Model, Warning,
};
use gran_node::engine::{CollisionRecord, Control, Observer, Snapshot, Vector};

/// One snapshot: tau, T, a2, real time, collisions.
type Row = (f64, f64, f64, f64, u64);

/// Snapshot rows, the last positions and velocities, and (if `records`) the energy the
/// collision records removed and, per snapshot, the v0 of the first record after it.
#[derive(Default)]
struct Series<V: Vector> {
    rows: Vec<Row>,
    pos: Vec<V>,
    vel: Vec<V>,
    records: bool,
    loss: f64,
    losses: Vec<f64>,
    first_v0: Vec<Option<f64>>,
}

impl<V: Vector> Observer<V> for Series<V> {
    fn on_collision(&mut self, c: &CollisionRecord<V>) {
        self.loss += c.energy_loss();
        if let Some(v0 @ None) = self.first_v0.last_mut() {
            *v0 = Some(c.v0);
        }
    }
    fn on_snapshot(&mut self, s: &Snapshot<'_, V>) -> Control {
        self.rows
            .push((s.tau, s.temperature(), s.a2(), s.time, s.collisions));
        (self.pos, self.vel) = (s.pos.to_vec(), s.vel.to_vec());
        self.losses.push(self.loss);
        self.first_v0.push(None);
        Control::Continue
    }
    fn wants_collisions(&self) -> bool {
        self.records
    }
}

/// A scene at n = 0.01 sigma^-d, the box `box_mfp` mean free paths of `dim`.
fn params(
    dim: Dimension,
    n: usize,
    alpha: f64,
    model: Model,
    box_mfp: f64,
    seed: u64,
) -> DsmcParams {
    let density = 0.01;
    DsmcParams {
        density,
        box_side: box_mfp * dim.lambda(density),
        restitution: alpha,
        warmup_tau: 2.0,
        tau_max: 50.0,
        snapshot_every: 1.0,
        seed,
        knobs: DsmcKnobs {
            particles: n,
            cell_size: 0.5,
            dt: 0.1,
            model,
        },
    }
}

fn run<V: Vector>(p: DsmcParams, records: bool) -> (Series<V>, DsmcCore<V>, DsmcReport) {
    let mut s = Series::<V> {
        records,
        ..Default::default()
    };
    let mut d = DsmcCore::<V>::new(p);
    let r = d.run(&mut s);
    (s, d, r)
}

/// Collision rate per particle, 2 collisions / (N t), between the first snapshot at or
/// after `from` and the last one at or before `to`.
fn rate(rows: &[Row], n: usize, from: f64, to: f64) -> f64 {
    let a = rows.iter().find(|x| x.0 >= from - 1e-9).expect("from");
    let b = rows.iter().rev().find(|x| x.0 <= to + 1e-9).expect("to");
    2.0 * (b.4 - a.4) as f64 / (n as f64 * (b.3 - a.3))
}

/// erf, Abramowitz & Stegun 7.1.26 (|error| < 1.5e-7).
fn erf(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.327_591_1 * x);
    let p = [
        0.254_829_592,
        -0.284_496_736,
        1.421_413_741,
        -1.453_152_027,
        1.061_405_429,
    ];
    let poly = p.iter().rev().fold(0.0, |acc, c| acc * t + c) * t;
    1.0 - poly * (-x * x).exp()
}

/// P(3/2, x): the fraction of a 3D Maxwellian (T = 1) with v^2 / 2 below x.
fn gamma_3_2(x: f64) -> f64 {
    erf(x.sqrt()) - 2.0 * (x / std::f64::consts::PI).sqrt() * (-x).exp()
}

#[test]
fn elastic_spheres_collide_at_boltzmanns_rate_and_stay_maxwellian() {
    // 16 runs of 1e4 spheres, all at the same speed (T = 1) in +- pairs along a
    // Fibonacci lattice (zero momentum), relaxing elastically; measured over tau 5-20.
    let (runs, n) = (16u64, 10_000usize);
    let dim = Dimension::Three;
    let (mut rates, mut a2s, mut speeds) = (vec![], vec![], vec![]);
    for k in 0..runs {
        let mut p = params(dim, n, 1.0, Model::Homogeneous, 10.0, 30 + k);
        (p.warmup_tau, p.tau_max) = (0.0, 20.0);
        let vel: Vec<DVec3> = (0..n)
            .map(|i| {
                let z = 1.0 - (2 * (i / 2) + 1) as f64 / (n / 2) as f64;
                let (r, phi) = ((1.0 - z * z).sqrt(), (i / 2) as f64 * 2.399_963);
                let v = DVec3::new(r * phi.cos(), r * phi.sin(), z) * 3f64.sqrt();
                if i % 2 == 0 { v } else { -v }
            })
            .collect();
        let mut s = Series::<DVec3>::default();
        let mut d = Dsmc3::with_velocities(p, &vel);
        let r = d.run(&mut s);
        // Energy: the real temperature is the start's to roundoff (the engine's
        // renormalisation would have moved it had the collisions not kept energy).
        assert!((r.temperature - 1.0).abs() < 1e-9, "T {}", r.temperature);
        assert!(
            d.momentum().length() / (n as f64) < 1e-12,
            "{:?}",
            d.momentum()
        );
        rates.push(rate(&s.rows, n, 5.0, 20.0) / (4.0 * p.density * std::f64::consts::PI.sqrt()));
        let late: Vec<f64> = s.rows.iter().filter(|x| x.0 >= 5.0).map(|x| x.2).collect();
        a2s.push(late.iter().sum::<f64>() / late.len() as f64);
        speeds.extend(s.vel.iter().map(|v| v.length_squared() / 2.0));
    }
    // Rate: about 1.5e5 collisions a run, 2.4e6 in all: SE about 0.07 % (from the
    // spread of the 16 runs). Measured: 0.99943 +- 0.00066.
    let (rate, rate_se) = mean_se(&rates);
    // a2: per-snapshot SD sqrt(8/(15 N)) = 0.0073; the SE is the spread of the run
    // means. Measured: -0.00057 +- 0.00034.
    let (a2, a2_se) = mean_se(&a2s);
    eprintln!("3D elastic: rate / 4 n sqrt(pi T) = {rate} +- {rate_se}; a2 {a2} +- {a2_se}");
    assert!(rate_se < 0.002, "rate SE {rate_se}");
    assert!((rate - 1.0).abs() < 0.01, "rate {rate} +- {rate_se}");
    assert!(
        (rate - 1.0).abs() < 4.0 * rate_se,
        "rate {rate} +- {rate_se}"
    );
    assert!(a2_se < 0.002, "a2 SE {a2_se}");
    assert!(a2.abs() < 3.0 * a2_se, "a2 {a2} +- {a2_se}");
    // Speeds: u = P(3/2, v^2/2) is uniform on (0, 1) for a 3D Maxwellian; chi^2 over 20
    // bins of the 1.6e5 last speeds, 19 degrees of freedom: above 43.8 with p = 0.001.
    let mut bins = [0.0f64; 20];
    for &x in &speeds {
        bins[((gamma_3_2(x) * 20.0) as usize).min(19)] += 1.0;
    }
    let e = speeds.len() as f64 / 20.0;
    let chi2: f64 = bins.iter().map(|o| (o - e) * (o - e) / e).sum();
    eprintln!("3D elastic: speed chi2 {chi2} (19 dof)");
    assert!(chi2 < 43.8, "chi2 {chi2} of {bins:?}");
}

/// HCS at alpha = 0.9 (homogeneous model), `runs` runs of 1e5: per run zeta (slope of
/// ln T over tau 5-50, / -2) and the mean a2 over those snapshots; (mean, SE) of each.
fn hcs<V: Vector>(runs: u64) -> ((f64, f64), (f64, f64)) {
    let (z, a): (Vec<f64>, Vec<f64>) = (0..runs)
        .map(|k| {
            let p = params(
                Dimension::of::<V>(),
                100_000,
                0.9,
                Model::Homogeneous,
                10.0,
                20 + k,
            );
            let rows: Vec<Row> = run::<V>(p, false)
                .0
                .rows
                .into_iter()
                .filter(|x| x.0 >= 5.0)
                .collect();
            let (t, y): (Vec<f64>, Vec<f64>) = rows.iter().map(|x| (x.0, x.1.ln())).unzip();
            let a2 = rows.iter().map(|x| x.2).sum::<f64>() / rows.len() as f64;
            (-0.5 * slope(&t, &y), a2)
        })
        .unzip();
    (mean_se(&z), mean_se(&a))
}

/// First-Sonine zeta per collision, zeta0 (1 + 3 a2/16) / (1 - a2/16).
fn zeta_first_sonine(zeta0: f64, a2: f64) -> f64 {
    zeta0 * (1.0 + 3.0 * a2 / 16.0) / (1.0 - a2 / 16.0)
}

#[test]
fn spheres_cool_by_the_second_sonine_law() {
    // 8 runs of 1e5 spheres, 4.5e6 collisions each in tau 5-50; SEs from the spread of
    // the runs. Measured: zeta 0.063074 +- 0.000015 (second Sonine 0.063078, first
    // 0.063103, lowest order 0.063333) and a2 -0.01573 +- 0.00019 (second Sonine
    // -0.01566, vNE -0.01456: 6 SE away).
    let ((z, ze), (a2, a2e)) = hcs::<DVec3>(8);
    let zeta0 = (1.0 - 0.81) / 3.0;
    let a2_vne = -0.014_560;
    let (a2_ss, zeta_ss) = (-0.015_662, zeta0 * 0.995_968);
    eprintln!(
        "3D HCS: zeta {z} +- {ze} (lowest order {zeta0}, first Sonine {}, second {zeta_ss}); \
         a2 {a2} +- {a2e} (vNE {a2_vne}, second Sonine {a2_ss})",
        zeta_first_sonine(zeta0, a2_vne)
    );
    assert!(ze < 3e-5 && a2e < 3e-4, "SEs {ze} {a2e}");
    // a2 is the second-Sonine value and not the first-Sonine one (like 2D, where a3
    // matters too).
    assert!(
        (a2 - a2_ss).abs() < 3.0 * a2e,
        "a2 {a2} +- {a2e} vs {a2_ss}"
    );
    assert!(
        (a2 - a2_vne).abs() > 3.0 * a2e,
        "a2 {a2} +- {a2e} vs vNE {a2_vne}"
    );
    // zeta: the Sonine correction below the lowest order is resolved; the measured a2
    // in the first-Sonine formula and the second-Sonine value both agree.
    assert!(zeta0 - z > 10.0 * ze, "zeta {z} +- {ze} vs {zeta0}");
    assert!(
        (z - zeta_ss).abs() < 3.0 * ze,
        "zeta {z} +- {ze} vs {zeta_ss}"
    );
    let own = zeta_first_sonine(zeta0, a2);
    // Its error: the a2 SE times d zeta / d a2 = zeta0 / 4, and the a3 term zeta0 a3 / 32.
    let band = 3.0 * ze.hypot(zeta0 / 4.0 * a2e) + zeta0 * 0.003_872 / 32.0;
    assert!((z - own).abs() < band, "zeta {z} vs {own} (a2 {a2})");
}

#[test]
fn disks_cool_by_the_same_d_dimensional_law() {
    // The same code and formulas at d = 2: zeta0 = (1 - alpha^2)/2 = 0.095. Measured
    // (4 runs of 1e5): zeta 0.094257 +- 0.000013 (second Sonine 0.094269, first 0.094363;
    // `dsmc_physics` finds 0.0943 with 2e5), a2 -0.02968 +- 0.00035 (second Sonine
    // -0.02967).
    let ((z, ze), (a2, a2e)) = hcs::<DVec2>(4);
    let zeta0 = (1.0 - 0.81) / 2.0;
    let (a2_ss, zeta_ss) = (-0.029_671, zeta0 * 0.992_305);
    eprintln!("2D HCS: zeta {z} +- {ze} (second Sonine {zeta_ss}); a2 {a2} +- {a2e} ({a2_ss})");
    assert!(ze < 3e-5 && a2e < 6e-4, "SEs {ze} {a2e}");
    assert!(
        (z - zeta_ss).abs() < 3.0 * ze,
        "zeta {z} +- {ze} vs {zeta_ss}"
    );
    assert!(
        (a2 - a2_ss).abs() < 3.0 * a2e,
        "a2 {a2} +- {a2e} vs {a2_ss}"
    );
}

#[test]
fn a_spatial_sphere_gas_keeps_momentum_and_its_records_account_for_the_energy() {
    // 4e4 spheres in a box of 8 mean free paths (below L_c = 25.3) on 16^3 cells of
    // 0.5 (9.8 per cell); elastic warm-up of 5, then alpha = 0.9 to tau = 10.
    let mut p = params(Dimension::Three, 40_000, 0.9, Model::Spatial, 8.0, 4);
    (p.warmup_tau, p.tau_max) = (5.0, 10.0);
    let (s, d, r) = run::<DVec3>(p, true);
    assert_eq!((r.model.0, r.cells_per_side), (Model::Spatial, 16));
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    // Momentum: zero at the start, zero to roundoff now (|P| / (N v0)).
    assert!(
        d.momentum().length() / 40_000.0 < 1e-12,
        "{:?}",
        d.momentum()
    );
    // The elastic rate, in the cells: about 1.6e5 collisions over tau -4..0, Poisson SE
    // 0.25 %.
    let nu = rate(&s.rows, 40_000, -4.0, 0.0) / (4.0 * p.density * std::f64::consts::PI.sqrt());
    eprintln!("3D spatial: elastic rate / theory {nu}");
    assert!((nu - 1.0).abs() < 0.01, "rate {nu}");
    // Each record's v0 is sqrt(2T) of its snapshot (T = 2 E / (3 N)), and the records'
    // losses add up to the energy lost, 3/2 N (T_a - T_b), between snapshots.
    for (k, w) in s.rows.windows(2).enumerate() {
        let v0 = s.first_v0[k].expect("a collision after each snapshot");
        assert!(
            (v0 * v0 / 2.0 / w[0].1 - 1.0).abs() < 1e-9,
            "v0 {v0}, T {}",
            w[0].1
        );
        let lost = 1.5 * 40_000.0 * (w[0].1 - w[1].1);
        let recorded = s.losses[k + 1] - s.losses[k];
        assert!(
            (recorded - lost).abs() <= 1e-9 * 1.5 * 40_000.0 * w[0].1,
            "{recorded} {lost}"
        );
    }
    // Positions: in the cube, and homogeneous: counts on 4^3 blocks against Poisson,
    // chi^2 with 63 degrees of freedom above 103.5 with p = 0.001.
    let l = p.box_side;
    let mut blocks = [0.0f64; 64];
    for x in &s.pos {
        assert!(x.to_array().iter().all(|c| (0.0..l).contains(c)), "{x:?}");
        let b = (*x / l * 4.0).floor().as_uvec3().min(glam::UVec3::splat(3));
        blocks[(b.z * 16 + b.y * 4 + b.x) as usize] += 1.0;
    }
    let e = 40_000.0 / 64.0;
    let chi2: f64 = blocks.iter().map(|o| (o - e) * (o - e) / e).sum();
    eprintln!("3D spatial: density chi2 {chi2} (63 dof)");
    assert!(chi2 < 103.5, "chi2 {chi2}");
}

/// The warnings of a short 3D run.
fn warnings(n: usize, model: Model, box_mfp: f64, cell: f64, dt: f64) -> Vec<Warning> {
    let mut p = params(Dimension::Three, n, 0.9, model, box_mfp, 6);
    (p.knobs.cell_size, p.knobs.dt, p.tau_max) = (cell, dt, 2.0);
    let w = Dsmc3::new(p).run(&mut ()).warnings;
    eprintln!("3D guards, box {box_mfp}, cells {cell}, dt {dt}: {w:?}");
    w
}

#[test]
fn the_3d_guards_fire_on_a_long_step_a_large_cell_and_few_particles() {
    // Homogeneous, dt = 1.5 mean free times: the ratio is dt nu = 1.5 exactly.
    let w = warnings(5_000, Model::Homogeneous, 10.0, 0.5, 1.5);
    assert!(
        matches!(w[..], [Warning::TimeStep { ratio, .. }] if (ratio - 1.5).abs() < 1e-12),
        "{w:?}"
    );
    // Spatial, the same step: the local nu_l = 4 n_l sqrt(pi T_l) of the densest and
    // hottest patch sets it, a bit above 1.5 (the 2D law, 2 n_l sqrt(pi T_l), would
    // give half). 15^3 cells of 11.9 particles, 125 patches of 3^3 cells (about 320
    // particles: 6 % noise). (With a side the patch does not divide, the last patch
    // along each axis is thinner and noisier: 16^3 cells gave 2.45 from corner patches
    // of one cell.)
    let w = warnings(40_000, Model::Spatial, 7.5, 0.5, 1.5);
    assert!(
        matches!(w[..], [Warning::TimeStep { ratio, .. }] if ratio > 1.5 && ratio < 2.0),
        "{w:?}"
    );
    // Cells of 2 mean free paths (8^3 cells, 39 per cell, patches of 8): the ratio is
    // 2 n_l / n for the densest patch (the 2D lambda would give 1.27 n_l / n).
    let w = warnings(20_000, Model::Spatial, 16.0, 2.0, 0.1);
    assert!(
        matches!(w[..], [Warning::CellSize { ratio, .. }] if ratio > 2.0 && ratio < 2.6),
        "{w:?}"
    );
    // Cells of 0.25 mean free paths in a box of 8: 32^3 cells for 2e4 particles.
    let w = warnings(20_000, Model::Spatial, 8.0, 0.25, 0.1);
    let few = 20_000.0 / 32_768.0;
    assert!(
        w.contains(&Warning::FewParticles { per_cell: few }),
        "{w:?}"
    );
}

#[test]
fn auto_picks_the_model_by_the_3d_critical_length() {
    // L_c = 25.3 lambda in 3D, 23.4 lambda_H in 2D: a box of 24 is spatial in 2D only.
    for (box_mfp, two, three) in [
        (24.0, Model::Spatial, Model::Homogeneous),
        (30.0, Model::Spatial, Model::Spatial),
        (20.0, Model::Homogeneous, Model::Homogeneous),
    ] {
        let p = params(Dimension::Three, 1000, 0.9, Model::Auto, box_mfp, 1);
        let q = params(Dimension::Two, 1000, 0.9, Model::Auto, box_mfp, 1);
        assert_eq!(p.model_in(Dimension::Three).0, three, "{box_mfp}");
        assert_eq!(q.model_in(Dimension::Two).0, two, "{box_mfp}");
        let d = Dsmc3::new(p);
        assert_eq!((d.model().0, d.dimension()), (three, Dimension::Three));
    }
    let why = params(Dimension::Three, 1000, 0.9, Model::Auto, 24.0, 1)
        .model_in(Dimension::Three)
        .1;
    assert!(why.contains("L_c = 25.3"), "{why}");
}

#[test]
fn one_and_two_threads_give_identical_3d_output() {
    let mut p = params(Dimension::Three, 20_000, 0.9, Model::Spatial, 8.0, 9);
    p.tau_max = 3.0;
    let (one, two) = (
        output_on_threads::<DVec3>(p, 1),
        output_on_threads::<DVec3>(p, 2),
    );
    assert!(one.len() > 1_000_000);
    assert!(one == two, "1 and 2 threads differ");
}
