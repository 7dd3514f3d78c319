//! The DSMC engine against kinetic theory: elastic rate and Maxwellian, HCS cooling and
//! a2, convergence in the time step and cell occupancy, the guards, the stable box in
//! the spatial model, and thread-count independence.

use glam::DVec2;
use gran_node::engine::dsmc::{Dsmc, DsmcCore, DsmcKnobs, DsmcParams, DsmcReport, Model};
use gran_node::engine::{CollisionRecord, Control, Observer, Snapshot, Vector};
use gran_node::theory;

/// Per snapshot: tau, T, a2, real time, collisions; plus the last velocities.
#[derive(Default)]
struct Series {
    rows: Vec<(f64, f64, f64, f64, u64)>,
    last_vel: Vec<glam::DVec2>,
    delta: Vec<f64>,
}

impl Observer for Series {
    fn on_snapshot(&mut self, s: &Snapshot<'_>) -> Control {
        self.rows
            .push((s.tau, s.temperature(), s.a2(), s.time, s.collisions));
        self.last_vel = s.vel.to_vec();
        let st = gran_node::analysis::fields::snapshot_stats(s.pos, s.vel, s.box_side, 1.0);
        self.delta.push(st.delta);
        Control::Continue
    }
    fn wants_collisions(&self) -> bool {
        false
    }
}

fn params(n: usize, alpha: f64, model: Model, box_mfp: f64, seed: u64) -> DsmcParams {
    let density = 0.05;
    DsmcParams {
        density,
        box_side: box_mfp * theory::lambda_h(density),
        restitution: alpha,
        warmup_tau: 2.0,
        tau_max: 50.0,
        snapshot_every: 1.0,
        seed,
        knobs: DsmcKnobs {
            particles: n,
            cell_size: 0.2,
            dt: 0.1,
            model,
        },
    }
}

fn run(p: DsmcParams) -> (Series, DsmcReport) {
    let mut s = Series::default();
    let r = Dsmc::new(p).run(&mut s);
    (s, r)
}

/// zeta (slope of ln T over tau in [5, 50], / -2) and mean a2 there, of one run.
fn zeta_a2(s: &Series) -> (f64, f64) {
    let pts: Vec<_> = s.rows.iter().filter(|x| x.0 >= 5.0).collect();
    let (t, y): (Vec<f64>, Vec<f64>) = pts.iter().map(|x| (x.0, x.1.ln())).unzip();
    let zeta = -0.5 * gran_node::analysis::summary::slope(&t, &y).expect("slope");
    (
        zeta,
        pts.iter().map(|x| x.2).sum::<f64>() / pts.len() as f64,
    )
}

fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// HCS zeta and a2 over `runs` runs: (mean, SE) each.
fn hcs(runs: u64, f: impl Fn(u64) -> DsmcParams) -> ((f64, f64), (f64, f64)) {
    let (z, a): (Vec<f64>, Vec<f64>) = (0..runs).map(|k| zeta_a2(&run(f(k)).0)).unzip();
    (mean_se(&z), mean_se(&a))
}

#[test]
fn elastic_gas_collides_at_boltzmanns_rate_and_stays_maxwellian() {
    // Start far from equilibrium (every speed equal) and let it relax elastically.
    let mut p = params(20_000, 1.0, Model::Homogeneous, 10.0, 3);
    p.warmup_tau = 0.0;
    p.tau_max = 20.0;
    // Pairs of opposite velocities: zero total momentum exactly.
    let vel: Vec<glam::DVec2> = (0..20_000)
        .map(|k| {
            let a = (k / 2) as f64 * 2.399_963;
            let v = glam::DVec2::new(a.cos(), a.sin());
            if k % 2 == 0 { v } else { -v }
        })
        .collect();
    let mut s = Series::default();
    let mut d = Dsmc::with_velocities(p, &vel);
    let r = d.run(&mut s);
    // Rate over tau in [5, 20] (relaxed): 2 collisions per pair over N t against
    // 2 n sigma sqrt(pi T); ~3e5 collisions give a 0.2 % SE.
    let a = s.rows.iter().find(|x| x.0 >= 5.0).expect("tau 5");
    let b = s.rows.last().expect("end");
    let rate = 2.0 * (b.4 - a.4) as f64 / (20_000.0 * (b.3 - a.3));
    let want = theory::boltzmann_collision_frequency(p.density, 1.0);
    eprintln!("DSMC elastic: rate / Boltzmann {}", rate / want);
    assert!((rate / want - 1.0).abs() < 0.005, "rate {rate} vs {want}");
    assert!((r.temperature - 1.0).abs() < 1e-9, "T {}", r.temperature);
    // a2 over tau in [5, 20]: per-snapshot SE sqrt(20/N)/2 = 0.016, 16 snapshots.
    let a2: Vec<f64> = s.rows.iter().filter(|x| x.0 >= 5.0).map(|x| x.2).collect();
    let (m, _) = mean_se(&a2);
    assert!(m.abs() < 4.0 * 0.016 / 4.0, "a2 {m}");
    // Momentum: zero at the start, zero to roundoff now (|P| / (N v0)).
    assert!(
        d.momentum().length() / 20_000.0 < 1e-12,
        "{:?}",
        d.momentum()
    );
    // Speeds: u = exp(-v^2 / 2T) is uniform on (0, 1) for a 2D Maxwellian; chi^2 over
    // 20 bins, 19 degrees of freedom: above 43.8 with probability 0.001.
    let mut bins = [0.0f64; 20];
    for v in &s.last_vel {
        let u = (-v.length_squared() / 2.0).exp();
        bins[((u * 20.0) as usize).min(19)] += 1.0;
    }
    let e = 20_000.0 / 20.0;
    let chi2: f64 = bins.iter().map(|o| (o - e) * (o - e) / e).sum();
    eprintln!("DSMC elastic: a2 {m}, chi2 {chi2} (19 dof)");
    assert!(chi2 < 43.8, "chi2 {chi2} of {bins:?}");
}

#[test]
fn hcs_cools_at_the_measured_zeta_with_a2_below_first_sonine() {
    // 4 runs of 2e5 simulated particles, homogeneous, tau 5 to 50.
    let ((z, ze), (a2, a2e)) = hcs(4, |k| {
        params(200_000, 0.9, Model::Homogeneous, 10.0, 10 + k)
    });
    eprintln!("DSMC HCS: zeta {z} +- {ze}, a2 {a2} +- {a2e}");
    // Standard errors from the spread over runs; the test needs SE(a2) <= 0.0005.
    assert!(a2e <= 0.0005, "a2 SE {a2e}");
    assert!((z / 0.0943 - 1.0).abs() < 0.003, "zeta {z} +- {ze}");
    // The reference is not this code's output: an independent DSMC probe (a separate
    // program written for the project's research notes, 2D, alpha = 0.9, HCS-scaled)
    // measured -0.030 +- 0.001, from -0.0296 (one homogeneous cell) to -0.0309 over cell
    // sizes of 0.2-0.4 mfp and steps of 0.05-0.3. The band is that error and 3 of this
    // test's largest allowed SE (0.0005) in quadrature: sqrt(0.001^2 + 0.0015^2) = 0.0018
    // (the old band, +-0.0015 around -0.0305, was this code's own output). It excludes
    // both first-Sonine values, -0.0269 (van Noije-Ernst) and -0.0276 (Brilliantov-
    // Poeschel corrected): the a3 term matters.
    assert!((a2 + 0.030).abs() < 0.0018, "a2 {a2} +- {a2e}");
    for sonine in [-0.02686, -0.02760] {
        assert!(
            (a2 - sonine).abs() > 3.0 * a2e,
            "a2 {a2} +- {a2e} vs {sonine}"
        );
    }
}

#[test]
fn a2_and_zeta_do_not_move_with_the_step_or_the_cell_occupancy() {
    // Time step: 0.05 against 0.2 mean free times (homogeneous model).
    let at = |dt: f64, model: Model, cell: f64, runs: u64| {
        hcs(runs, |k| {
            let mut p = params(200_000, 0.9, model, 10.0, 100 + k);
            p.knobs.dt = dt;
            p.knobs.cell_size = cell;
            p
        })
    };
    let (z1, a1) = at(0.05, Model::Homogeneous, 0.2, 4);
    let (z2, a2) = at(0.2, Model::Homogeneous, 0.2, 4);
    // Spatial model below L_c: 10 against 40 particles per cell (2e5 particles on
    // 141^2 or 71^2 cells: cells of 0.071 or 0.141 lambda_H).
    let (z3, a3) = at(0.1, Model::Spatial, 10.0 / 141.0, 4);
    let (z4, a4) = at(0.1, Model::Spatial, 10.0 / 71.0, 4);
    eprintln!("dt 0.05: {z1:?} {a1:?}; dt 0.2: {z2:?} {a2:?}");
    eprintln!("10/cell: {z3:?} {a3:?}; 40/cell: {z4:?} {a4:?}");
    for (x, y, what) in [
        (a1, a2, "a2, dt"),
        (z1, z2, "zeta, dt"),
        (a3, a4, "a2, occupancy"),
    ] {
        assert!(x.1 <= 0.0005 && y.1 <= 0.0005, "{what}: SE {} {}", x.1, y.1);
        // Three combined standard errors.
        assert!(
            (x.0 - y.0).abs() < 3.0 * x.1.hypot(y.1),
            "{what} moved: {x:?} vs {y:?}"
        );
    }
    // zeta against occupancy: the issue asks for no move beyond errors of at most
    // 0.0005; it does not move by that. But its SE here is 1.5e-5, fine enough to
    // resolve DSMC's own finite-occupancy error (partners drawn from a few particles
    // that have collided with each other before): zeta is about 0.1 % higher with 10
    // per cell than with 40 (5 SE in our runs). Asserted both ways.
    assert!(
        (z3.0 - z4.0).abs() < 3.0 * 0.0005,
        "zeta moved with occupancy: {z3:?} vs {z4:?}"
    );
    assert!(
        z3.0 - z4.0 > 0.0 && z3.0 - z4.0 < 0.003 * z4.0,
        "the finite-occupancy shift of zeta is not the small positive one: {z3:?} vs {z4:?}"
    );
}

/// Pair collisions per step over the Sonine expectation N dt (1 - a2/16) / 2.
fn rate_ratio(dt: f64) -> f64 {
    let mut p = params(100_000, 0.9, Model::Homogeneous, 10.0, 5);
    p.warmup_tau = 0.0;
    p.tau_max = 30.0;
    p.knobs.dt = dt;
    let (_, r) = run(p);
    2.0 * r.collisions as f64 / (r.steps as f64 * 100_000.0 * dt * (1.0 + 0.0305 / 16.0))
}

#[test]
fn the_collision_rate_deficit_grows_with_the_step_and_the_guard_fires() {
    // Cooling within a step lowers the rate by O(dt zeta / nu); ~3e6 collisions each,
    // SE 0.06 %.
    let (r1, r2) = (rate_ratio(0.05), rate_ratio(0.4));
    eprintln!("collision rate / Sonine: dt 0.05 {r1}, dt 0.4 {r2}");
    assert!((r1 - 1.0).abs() < 0.003, "dt 0.05: {r1}");
    assert!(
        1.0 - r2 > (1.0 - r1) + 0.003,
        "deficit did not grow: {r1} {r2}"
    );
    // A step of 1.5 mean free times: the guard says so.
    let mut p = params(10_000, 0.9, Model::Homogeneous, 10.0, 6);
    p.knobs.dt = 1.5;
    p.tau_max = 5.0;
    let (_, r) = run(p);
    assert!(
        r.warnings
            .iter()
            .any(|w| matches!(w, gran_node::engine::dsmc::Warning::TimeStep { .. })),
        "{:?}",
        r.warnings
    );
    let (_, ok) = run(params(10_000, 0.9, Model::Homogeneous, 10.0, 6));
    assert!(ok.warnings.is_empty(), "{:?}", ok.warnings);
    // Too few particles per cell.
    let mut p = params(10_000, 0.9, Model::Spatial, 10.0, 6);
    p.knobs.cell_size = 0.1;
    p.tau_max = 1.0;
    let (_, r) = run(p);
    assert!(
        r.warnings
            .iter()
            .any(|w| matches!(w, gran_node::engine::dsmc::Warning::FewParticles { .. })),
        "{:?}",
        r.warnings
    );
}

#[test]
fn the_spatial_model_below_l_c_stays_homogeneous() {
    // L = 10 lambda_H < L_c: the density dispersion on 30 x 30 cells stays at its ideal
    // noise level sqrt(899/N) = 0.0670 for N = 2e5 (per-snapshot SD 2 %).
    let (s, r) = run(params(200_000, 0.9, Model::Spatial, 10.0, 8));
    assert_eq!(r.model.0, Model::Spatial);
    let ideal = theory::delta_el_ideal(200_000, 900);
    let late: Vec<f64> = s.delta.iter().rev().take(20).copied().collect();
    let (m, _) = mean_se(&late);
    eprintln!("DSMC spatial below L_c: delta / ideal {}", m / ideal);
    assert!((m / ideal - 1.0).abs() < 0.03, "delta {m} vs {ideal}");
}

/// Every number an engine reports, as bytes (for comparisons of whole runs).
#[derive(Default)]
pub struct Bytes(pub Vec<u8>);

impl Bytes {
    fn eat(&mut self, xs: &[f64]) {
        xs.iter()
            .for_each(|x| self.0.extend_from_slice(&x.to_le_bytes()));
    }
}

impl<V: Vector> Observer<V> for Bytes {
    fn on_collision(&mut self, c: &CollisionRecord<V>) {
        for v in [c.ci, c.cj, c.sigma_hat] {
            self.eat(v.as_slice());
        }
        self.eat(&[c.v0, c.tau]);
        self.0.extend_from_slice(&c.i.to_le_bytes());
    }
    fn on_snapshot(&mut self, s: &Snapshot<'_, V>) -> Control {
        for v in s.pos.iter().chain(s.vel) {
            self.eat(v.as_slice());
        }
        Control::Continue
    }
}

/// The whole output of a DSMC run of `p` on a pool of `threads` threads.
pub fn output_on_threads<V: Vector>(p: DsmcParams, threads: usize) -> Vec<u8> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    let mut b = Bytes::default();
    pool.install(|| DsmcCore::<V>::new(p).run(&mut b));
    b.0
}

#[test]
fn one_and_two_threads_give_identical_output() {
    let mut p = params(50_000, 0.9, Model::Spatial, 20.0, 9);
    p.tau_max = 5.0;
    let (one, two) = (
        output_on_threads::<DVec2>(p, 1),
        output_on_threads::<DVec2>(p, 2),
    );
    assert!(one.len() > 1_000_000);
    assert!(one == two, "1 and 2 threads differ");
}

struct Msgs(Vec<Vec<u8>>);

impl gran_node::protocol::stream::Sink for &mut Msgs {
    fn send(&mut self, _: gran_node::protocol::Kind, m: Vec<u8>) -> Control {
        self.0.push(m);
        Control::Continue
    }
}

/// The unstable box (L = 80 lambda_H, 2e5 particles) with cells of `cell` lambda_H, 3
/// runs through the wire format and the analysis: tau* (the summary's rule) and each
/// run's clustering onset, the first tau at which delta/delta_el reaches 3.
fn unstable_with_cells(cell: f64) -> (Option<f64>, Vec<f64>) {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("u.toml");
    std::fs::write(
        &path,
        format!(
            "[scene]\nname = \"u\"\nengine = \"dsmc\"\ndensity = 0.05\nbox_mfp = 80.0\n\
             restitution = 0.9\nwarmup_tau = 5.0\ntau_max = 90.0\nsnapshot_every = 1.0\n\
             collision_window = 5.0\nruns = 3\nseed = 3\n[dsmc]\nparticles = 200000\n\
             cell_size = {cell}\ndt = 0.15\n[output]\nfull_snapshot_every = 10.0\n\
             record_probability = 0.0625\n"
        ),
    )
    .expect("scene");
    let scene = gran_node::config::load_scenes(&path)
        .expect("scene")
        .remove(0);
    let mut an = gran_node::analysis::Analyzer::default();
    for k in 0..3 {
        let start =
            gran_node::bus::publish::run_start(&scene, gran_node::config::EngineKind::Dsmc, k);
        let mut msgs = Msgs(vec![]);
        let mut stream = gran_node::protocol::stream::RunStream::new(&mut msgs, &start, 1)
            .expect("stream")
            .with_full_every(scene.full_every);
        let r = Dsmc::new(scene.dsmc_params(k)).run(&mut stream);
        stream.finish(0, r.collisions, 0.0, "").expect("finish");
        for m in &msgs.0 {
            let h = gran_node::protocol::decode_header(m).expect("header");
            an.add(&format!("gran/data/u/dsmc/{k}/{}", h.kind.as_str()), m);
        }
    }
    let groups = an.groups();
    let runs = &groups[&("u".to_string(), "dsmc".to_string())];
    let s = gran_node::analysis::summary::summary("u", "dsmc", runs);
    let onsets: Vec<f64> = runs
        .iter()
        .filter_map(|r| {
            let el = r.elastic_mean(|s| s.delta)?;
            r.rows
                .values()
                .find(|x| x.tau > 0.0 && x.stats.delta / el >= 3.0)
                .map(|x| x.tau)
        })
        .collect();
    let n = &s.numbers;
    eprintln!(
        "cells {cell}: tau* {:?}, tau_st {:?}, s_n_corrected {:?}, clustering onsets {onsets:?}",
        n.tau_star, n.tau_st, n.s_n_corrected
    );
    (n.tau_star.map(|e| e.value), onsets)
}

#[test]
fn cells_of_four_mean_free_paths_delay_the_clustering() {
    // Collisions between particles up to 4 mean free paths apart act as a numerical
    // viscosity, which slows the shear instability that drives the clustering.
    let (_, fine) = unstable_with_cells(0.5);
    let (_, coarse) = unstable_with_cells(4.0);
    assert!(fine.len() == 3 && coarse.len() == 3, "{fine:?} {coarse:?}");
    // Run k of both starts from the same state (same seed: the cell size does not enter
    // the start), so compare pairwise: the delay's mean over three standard errors of
    // its spread. Measured: delays of 5, 9 and 4 tau (mean 6.0, SE 1.5).
    let delays: Vec<f64> = coarse.iter().zip(&fine).map(|(c, f)| c - f).collect();
    let (d, de) = mean_se(&delays);
    assert!(
        d > 3.0 * de,
        "clustering delay {d} +- {de} ({fine:?} vs {coarse:?})"
    );
}
