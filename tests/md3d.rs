//! Physics of the MD engine in three dimensions (hard spheres): equilibrium collision
//! rate against Enskog with the Carnahan-Starling g0, the collisional angles of the
//! elastic gas, conservation, homogeneous cooling against DSMC and the first Sonine
//! approximation, collapse and the TC model. Seeds are fixed; each tolerance is stated
//! with the standard error it rests on.

use crate::util::{mean_se, repo};
use glam::DVec3;
use gran_node::config;
use gran_node::engine::dsmc::{Dsmc3, Model};
use gran_node::engine::md::{Md3, MdParams, Outcome, RunReport};
use gran_node::engine::{CollisionRecord, Control, Observer, Snapshot};
use gran_node::theory::Dim;

/// What the 3D tests keep of a run.
#[derive(Default)]
pub struct Rec3 {
    /// (tau, time, collisions, temperature, a2, |P| / (N v0), energy) per snapshot.
    pub snaps: Vec<[f64; 7]>,
    /// Angles phi between v_i and v_j of the elastic collisions at tau >= 0.
    pub phi: Vec<f64>,
    /// Squared impact parameters b^2 = 1 - (g . s)^2 / g^2 of those collisions.
    pub b2: Vec<f64>,
}

impl Observer<DVec3> for Rec3 {
    fn on_collision(&mut self, c: &CollisionRecord<DVec3>) {
        if c.tau < 0.0 || self.phi.len() >= 400_000 {
            return;
        }
        let g = c.ci - c.cj;
        let cos = c.ci.dot(c.cj) / (c.ci.length() * c.cj.length());
        self.phi.push(cos.clamp(-1.0, 1.0).acos());
        let gs = g.dot(c.sigma_hat);
        self.b2.push(1.0 - gs * gs / g.length_squared());
    }
    fn on_snapshot(&mut self, s: &Snapshot<'_, DVec3>) -> Control {
        let p: DVec3 = s.vel.iter().copied().sum();
        let n = s.vel.len() as f64;
        let t = s.temperature();
        self.snaps.push([
            s.tau,
            s.time,
            s.collisions as f64,
            t,
            s.a2(),
            p.length() * s.velocity_scale / (n * (2.0 * t).sqrt()),
            s.kinetic_energy_per_particle() * n,
        ]);
        Control::Continue
    }
}

pub fn run3(p: MdParams) -> (Rec3, RunReport) {
    let mut rec = Rec3::default();
    let report = Md3::new(p).expect("random start").run(&mut rec);
    (rec, report)
}

fn scene(name: &str) -> config::Scene {
    config::load_scenes(repo(&format!("nodes/{name}.toml")))
        .expect("scene")
        .remove(0)
}

/// Carnahan-Starling contact value at packing fraction `phi`.
fn g0_cs(phi: f64) -> f64 {
    (1.0 - phi / 2.0) / (1.0 - phi).powi(3)
}

/// Measured collisions per sphere per unit time over Enskog's 4 n sigma^2 g0 sqrt(pi T),
/// and its SE from the spread of the snapshot intervals (each about 5 collisions per
/// sphere, nearly independent). The rate of hard spheres in equilibrium is exactly
/// 4 n sigma^2 g(sigma) <|g|>/... with the true contact value; only CS's g0 is
/// approximate (< 0.3 % below packing 0.2).
fn rate_ratio(rec: &Rec3, n: f64, density: f64, g0: f64) -> (f64, f64) {
    let s: Vec<_> = rec.snaps.iter().filter(|s| s[0] >= 0.0).collect();
    let t = s[0][3];
    let enskog = 4.0 * density * g0 * (std::f64::consts::PI * t).sqrt();
    let per: Vec<f64> = s
        .windows(2)
        .map(|w| 2.0 * (w[1][2] - w[0][2]) / (n * (w[1][1] - w[0][1])) / enskog)
        .collect();
    let (a, b) = (s[0], s[s.len() - 1]);
    let total = 2.0 * (b[2] - a[2]) / (n * (b[1] - a[1])) / enskog;
    (total, mean_se(&per).1)
}

#[test]
fn elastic_spheres_collide_at_enskogs_rate_and_conserve_energy() {
    for (density, seed) in [(0.2, 31), (0.05, 32)] {
        let mut sc = scene("3d-elastic");
        sc.seed = seed;
        let mut p = sc.md_params(0);
        p.box_side = (p.particles as f64 / density).cbrt();
        let (rec, report) = run3(p);
        assert_eq!(report.outcome, Outcome::Completed);
        assert_eq!(report.overlaps, 0, "deepest {:e}", report.max_overlap);
        let e0 = rec.snaps[0][6];
        for s in &rec.snaps {
            assert!(
                (s[6] - e0).abs() < 1e-10 * e0,
                "energy drift at tau {}",
                s[0]
            );
            assert!(s[5] < 1e-12, "momentum {:e} at tau {}", s[5], s[0]);
        }
        let phi = std::f64::consts::PI * density / 6.0;
        let (r, se) = rate_ratio(&rec, p.particles as f64, density, g0_cs(phi));
        // 20 intervals of 5000 collisions: SE about 0.3 %; 1 % is > 3 SE.
        assert!(se < 0.0033, "n = {density}: SE {se}");
        assert!(
            (r - 1.0).abs() < 0.01,
            "n = {density}: rate / Enskog-CS {r} (SE {se})"
        );
        eprintln!("3D collision rate / Enskog-CS at n = {density}: {r:.5} +- {se:.5}");
    }
}

#[test]
fn elastic_collisions_have_the_3d_kernel() {
    let (rec, _) = run3(scene("3d-elastic").md_params(0));
    let k = rec.b2.len() as f64;
    assert!(k > 90_000.0, "{k} collisions");
    // P(b) = 2 b on [0, 1]: <b^2> = 1/2, per-collision sd 1/sqrt(12) = 0.289; SE 0.0009
    // over 1e5 collisions (correlations between collisions are weak); 4 SE.
    let b2 = rec.b2.iter().sum::<f64>() / k;
    assert!((b2 - 0.5).abs() < 0.0037, "<b^2> {b2}");
    // <phi>/pi of the elastic 3D gas (theory: Maxwellian pairs weighted by |g . s|):
    // per-collision sd about 0.2 pi, SE 0.0007 pi; 4 SE.
    let phi = rec.phi.iter().sum::<f64>() / k / std::f64::consts::PI;
    let want = Dim::Three.phi_mean_elastic_over_pi();
    assert!((phi - want).abs() < 0.0028, "<phi>/pi {phi} vs {want}");
    eprintln!("3D elastic: <b^2> = {b2:.4}, <phi>/pi = {phi:.4} (theory {want:.4})");
}

#[test]
fn collapse_is_diagnosed_in_3d_and_the_tc_model_prevents_it() {
    let sc = scene("3d-collapse");
    let (_, report) = run3(sc.md_params(0));
    let Outcome::Collapsed(c) = report.outcome else {
        panic!("expected a collapse, got {:?}", report.outcome)
    };
    assert!(c.collisions >= sc.md.collapse_collisions);
    let tc = scene("3d-collapse-tc");
    let (_, report) = run3(tc.md_params(0));
    assert_eq!(report.outcome, Outcome::Completed);
    assert!(report.tc_fraction() > 0.0 && report.tc_fraction() < 0.5);
    eprintln!(
        "3D collapse at tau {:.3}; with TC completed, TC-elastic fraction {:.3e}",
        c.tau,
        report.tc_fraction()
    );
}

/// Per run of a homogeneous cooling scene: zeta from the slope of ln T over tau in
/// [5, tau_max] (the transient of a2 is over by tau = 5) and the mean a2 there.
pub fn hcs_zeta_a2(snaps: &[[f64; 7]]) -> (f64, f64) {
    let hcs: Vec<_> = snaps.iter().filter(|s| s[0] >= 5.0).collect();
    let tau: Vec<f64> = hcs.iter().map(|s| s[0]).collect();
    let ln_t: Vec<f64> = hcs.iter().map(|s| s[3].ln()).collect();
    let zeta = -0.5 * crate::util::slope(&tau, &ln_t);
    (
        zeta,
        hcs.iter().map(|s| s[4]).sum::<f64>() / hcs.len() as f64,
    )
}

#[test]
fn md_and_dsmc_cool_alike_below_l_c_and_near_the_sonine_values() {
    // L = 10 lambda_H < L_c = 25.3 lambda_H: the HCS is stable. MD at n = 0.05 (4556
    // spheres) and DSMC's homogeneous Boltzmann solution of the same scene, 10 runs each.
    let sc = scene("3d-small-hcs");
    let dsmc_scene = sc.clone().with_engine(config::EngineKind::Dsmc);
    let (mut md, mut bz) = ((vec![], vec![]), (vec![], vec![]));
    for k in 0..sc.runs {
        let (rec, report) = run3(sc.md_params(k));
        assert_eq!(report.outcome, Outcome::Completed);
        let (z, a) = hcs_zeta_a2(&rec.snaps);
        md.0.push(z);
        md.1.push(a);
        let mut rec = Rec3::default();
        let mut dsmc = Dsmc3::new(dsmc_scene.dsmc_params(k));
        assert_eq!(dsmc.model().0, Model::Homogeneous, "{}", dsmc.model().1);
        dsmc.run(&mut rec);
        let (z, a) = hcs_zeta_a2(&rec.snaps);
        bz.0.push(z);
        bz.1.push(a);
    }
    let (zm, zm_se) = mean_se(&md.0);
    let (zb, zb_se) = mean_se(&bz.0);
    let (am, am_se) = mean_se(&md.1);
    let (ab, ab_se) = mean_se(&bz.1);
    eprintln!(
        "3D HCS: MD zeta {zm:.6} +- {zm_se:.6}, a2 {am:.5} +- {am_se:.5}; \
         DSMC zeta {zb:.6} +- {zb_se:.6}, a2 {ab:.5} +- {ab_se:.5}"
    );
    // Measured spreads: SE(zeta) about 6e-5 (0.1 %), SE(a2) about 9e-4 over 10 runs.
    assert!(zm_se < 1.5e-4 && zb_se < 1.5e-4, "zeta SEs {zm_se} {zb_se}");
    assert!(am_se < 2e-3 && ab_se < 2e-3, "a2 SEs {am_se} {ab_se}");
    // MD against the Boltzmann equation: within 3 combined SE (zeta per collision and a2
    // do not see g0 in Enskog's theory; velocity correlations at n = 0.05 are below it).
    let zs = (zm_se * zm_se + zb_se * zb_se).sqrt();
    assert!(
        (zm - zb).abs() < 3.0 * zs,
        "zeta MD {zm} vs DSMC {zb} (SE {zs})"
    );
    let asd = (am_se * am_se + ab_se * ab_se).sqrt();
    assert!(
        (am - ab).abs() < 3.0 * asd,
        "a2 MD {am} vs DSMC {ab} (SE {asd})"
    );
    // The first Sonine values: zeta per actual collision 0.063103, a2 = -0.01456; the
    // second Sonine approximation moves them by -0.04 % and -0.0011, so each band is the
    // statistics (3 SE) plus that truncation.
    let d = Dim::Three;
    let a2 = d.a2_vne(0.9);
    let zeta = d.zeta_eff(0.9, a2);
    for (z, se) in [(zm, zm_se), (zb, zb_se)] {
        assert!(
            (z - zeta).abs() < 3.0 * se + 3e-5,
            "zeta {z} vs first Sonine {zeta}"
        );
    }
    for (a, se) in [(am, am_se), (ab, ab_se)] {
        assert!(
            (a - a2).abs() < 3.0 * se + 1.2e-3,
            "a2 {a} vs first Sonine {a2}"
        );
    }
    // And not the lowest order (1 - alpha^2)/3 = 0.063333, 4 SE or more away.
    assert!(
        (zm - d.zeta0(0.9)).abs() > 3.0 * zm_se,
        "MD zeta {zm} is the lowest order"
    );
}

/// Two reduced 3D scenes (MD and DSMC: 3d-small-hcs to tau 6, 2 runs) in `dir`.
fn quick_scenes(dir: &std::path::Path) -> [std::path::PathBuf; 2] {
    small_hcs_pair(dir, "q3", 6.0, 2)
}

/// An MD and a DSMC scene `PREFIX-md`, `PREFIX-dsmc` of `nodes/3d-small-hcs.toml` with
/// `tau_max` and `runs`, written into `dir`.
pub fn small_hcs_pair(
    dir: &std::path::Path,
    prefix: &str,
    tau_max: f64,
    runs: u32,
) -> [std::path::PathBuf; 2] {
    let text = std::fs::read_to_string(repo("nodes/3d-small-hcs.toml")).expect("scene");
    let md = text
        .replace("tau_max = 30.0", &format!("tau_max = {tau_max:.1}"))
        .replace("runs = 10", &format!("runs = {runs}"))
        .replace(
            "name = \"3d-small-hcs\"",
            &format!("name = \"{prefix}-md\""),
        );
    let dsmc = md
        .replace(
            &format!("name = \"{prefix}-md\""),
            &format!("name = \"{prefix}-dsmc\""),
        )
        .replace("engine = \"md\"", "engine = \"dsmc\"");
    let paths = [
        dir.join(format!("{prefix}-md.toml")),
        dir.join(format!("{prefix}-dsmc.toml")),
    ];
    std::fs::write(&paths[0], md).expect("write");
    std::fs::write(&paths[1], dsmc).expect("write");
    paths
}

#[test]
fn three_d_scenes_run_end_to_end_on_the_bus_and_offline() {
    let dir = tempfile::tempdir().expect("tempdir");
    let [md, dsmc] = quick_scenes(dir.path());
    let out = dir.path().join("bus");
    let o = crate::procs::bin()
        .args(["run", md.to_str().unwrap(), dsmc.to_str().unwrap(), "--out"])
        .arg(&out)
        .output()
        .expect("run");
    let err = String::from_utf8_lossy(&o.stderr);
    let said = format!("{}{err}", String::from_utf8_lossy(&o.stdout));
    assert!(o.status.success(), "{said}");
    assert!(
        said.contains("4 completed, 0 collapsed, 0 failed"),
        "{said}"
    );
    // Every run is whole in the recording, as version 2 of the wire format.
    let info = crate::procs::bin()
        .args(["info"])
        .arg(out.join("recording.mcap"))
        .output()
        .expect("info");
    let text = String::from_utf8_lossy(&info.stdout);
    assert_eq!(text.matches("; 3D; complete").count(), 4, "{text}");
    let msgs = crate::procs::read_all(&out.join("recording.mcap"));
    let data: Vec<_> = msgs
        .iter()
        .filter(|m| m.key.starts_with("gran/data/"))
        .collect();
    assert!(data.len() >= 4 * 14, "{} data messages", data.len());
    for m in &data {
        let version = u16::from_le_bytes([m.data[4], m.data[5]]);
        assert_eq!(version, 2, "{}", m.key);
    }
    // Offline, the same scenes write their per-snapshot rows; T at tau = 6 is Haff's
    // with the first Sonine zeta (one run of 4556 spheres: sd of T about 1.2 %; 4 %).
    let off = dir.path().join("offline");
    for (engine, scene) in [("md", &md), ("dsmc", &dsmc)] {
        let o = crate::procs::bin()
            .args([
                engine,
                "--offline",
                "--scene",
                scene.to_str().unwrap(),
                "--out",
            ])
            .arg(&off)
            .output()
            .expect(engine);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let name = if engine == "md" { "q3-md" } else { "q3-dsmc" };
        let csv = std::fs::read_to_string(off.join(name).join(engine).join("run-0.csv"))
            .expect("run-0.csv");
        let last = csv.lines().last().expect("rows");
        let f: Vec<f64> = last
            .split(',')
            .map(|x| x.parse().expect("number"))
            .collect();
        let haff = (-2.0 * Dim::Three.zeta_eff(0.9, Dim::Three.a2_vne(0.9)) * f[0]).exp();
        assert!(
            (f[3] / haff - 1.0).abs() < 0.04,
            "{engine}: T {} vs {haff}",
            f[3]
        );
    }
}
