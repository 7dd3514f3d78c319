//! Tests of the collisional averages: each estimator against its exact value on
//! constructed records, and against the elastic theory on sampled ones.

use super::*;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;

/// K collisions of an elastic gas at T = 1 drawn from the collision kernel
/// (pair rate proportional to |g|, sin chi uniform), and the real time they take
/// for N disks at density n with contact value g0: dt = K / (N nu / 2),
/// nu = 2 n sigma g0 sqrt(pi T).
fn kernel(k: usize, n: f64, density: f64, g0: f64, seed: u64) -> (Vec<WireRecord>, f64) {
    let mut r = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
    let v0 = 2f64.sqrt();
    let mut out = Vec::with_capacity(k);
    while out.len() < k {
        let vi = [r.sample::<f64, _>(StandardNormal), r.sample(StandardNormal)];
        let vj = [r.sample::<f64, _>(StandardNormal), r.sample(StandardNormal)];
        let g = [vi[0] - vj[0], vi[1] - vj[1]];
        let gl = g[0].hypot(g[1]);
        if r.random::<f64>() * 12.0 > gl {
            continue; // rejection: rate proportional to |g| (|g| > 12 has weight ~1e-16)
        }
        let sin = 2.0 * r.random::<f64>() - 1.0;
        let cos = (1.0 - sin * sin).sqrt();
        let (gx, gy) = (g[0] / gl, g[1] / gl);
        // sigma_hat from j to i, against g: g . s = -|g| cos chi.
        let s = [-(cos * gx - sin * gy), -(cos * gy + sin * gx)];
        out.push(WireRecord {
            i: 0,
            j: 1,
            ci: [(vi[0] / v0) as f32, (vi[1] / v0) as f32],
            cj: [(vj[0] / v0) as f32, (vj[1] / v0) as f32],
            angle: s[1].atan2(s[0]) as f32,
            v0: v0 as f32,
            dt: 0.0,
            restitution: 1.0,
        });
    }
    let nu = 2.0 * density * g0 * PI.sqrt();
    (out, k as f64 / (n * nu / 2.0))
}

#[test]
fn the_elastic_kernel_gives_the_theory_values() {
    let k = 200_000;
    let (n, density, g0) = (16000.0, 0.05, 1.064807);
    let (recs, dt) = kernel(k, n, density, g0, 5);
    let mut sums = IntervalSums::default();
    recs.iter().for_each(|r| sums.add(r, 1.0));
    let s = sums.finish(n, density, dt);
    // <phi>/pi: per-collision sd 0.20 (in units of pi) -> SE 0.00045; 4 SE.
    assert!(
        (s.phi_mean_over_pi - 0.595167).abs() < 0.0018,
        "phi {}",
        s.phi_mean_over_pi
    );
    // Gamma: per-collision sd 0.662 -> SE 0.0015; 4 SE.
    assert!(s.gamma.abs() < 0.006, "Gamma {}", s.gamma);
    // |b| uniform: chi-square with 19 dof stays below 43.8 with probability 0.999.
    assert!(s.b_chi2 < 43.8, "b chi2 {}", s.b_chi2);
    // Eq. (g): relative SE sqrt((ln K + 1.2)/(pi K)) = 0.46 % (theory.md §3); 4 SE.
    assert!((s.g_contact / g0 - 1.0).abs() < 0.0185, "g {}", s.g_contact);
    // P(phi) in the bin [90, 95) degrees: ~5900 collisions there, SE 1.3 % of 0.34
    // = 0.0045 per rad, and the bin average sits ~0.005 above P_el(90 deg) = 0.3376
    // (slope 0.116 per rad over half a bin); 0.02 is that offset plus 3 SE.
    assert!(
        (s.p_phi[PHI_BINS / 2] - 0.3376).abs() < 0.02,
        "{:?}",
        s.p_phi
    );
}

#[test]
fn subsampled_records_are_reweighted() {
    let (recs, dt) = kernel(40_000, 1000.0, 0.05, 1.0, 6);
    let mut all = IntervalSums::default();
    let mut half = IntervalSums::default();
    for (k, r) in recs.iter().enumerate() {
        all.add(r, 1.0);
        if k % 2 == 0 {
            half.add(r, 0.5);
        }
    }
    let (a, h) = (all.finish(1000.0, 0.05, dt), half.finish(1000.0, 0.05, dt));
    // The half sample's Eq. (g) deviates from the full one by about its own relative SE,
    // sqrt((ln K + 1.2)/(pi K)) = 1.3 % for K = 20000 (theory.md §3); 5 % is ~4 SE.
    assert!(
        (h.g_contact / a.g_contact - 1.0).abs() < 0.05,
        "{} vs {}",
        h.g_contact,
        a.g_contact
    );
    assert!((half.weight - all.weight).abs() <= 1.0);
}

#[test]
fn g_contact_at_alpha_below_one_and_with_tc_elastic_collisions_mixed_in() {
    // Pre-collision pairs at the rate of an approaching-pair contact value g_c = g0.
    // Approaching pairs spend delta/w in the contact shell, separating ones
    // delta/(alpha w) (theory.md §3), so Eq. (g) must return g0 (1 + alpha)/(2 alpha)
    // per collision's own alpha: 1.0556 g0 at alpha = 0.9, and for half of the
    // collisions made elastic by the TC model the mean of that and 1, 1.0278 g0. Each
    // wrong alternative (the scene's alpha for all, or 2 for all) is 2.8 % away; the
    // relative SE with K = 200000 is sqrt((ln K + 1.2)/(pi K)) = 0.46 %; 4 SE = 1.85 %.
    let (n, density, g0) = (16000.0, 0.05, 1.064807);
    let (recs, dt) = kernel(200_000, n, density, g0, 9);
    let alpha = 0.9f32;
    for (tc_every, factor) in [(0usize, 1.0556), (2, 0.5 * (1.0556 + 1.0))] {
        let mut sums = IntervalSums::default();
        for (k, r) in recs.iter().enumerate() {
            let elastic = tc_every > 0 && k % tc_every == 0;
            let restitution = if elastic { 1.0 } else { alpha };
            sums.add(&WireRecord { restitution, ..*r }, 1.0);
        }
        let want = g0 * factor;
        let g = sums.finish(n, density, dt).g_contact;
        assert!(
            (g / want - 1.0).abs() < 0.0185,
            "TC every {tc_every}: g {g}, want {want}"
        );
    }
}

/// K collisions of pairs whose velocity components are correlated with coefficient
/// `rho` (T = 1), drawn with rate proportional to |g|.
fn correlated_kernel(k: usize, rho: f64, seed: u64) -> Vec<WireRecord> {
    let mut r = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
    let v0 = 2f64.sqrt();
    let mut out = Vec::with_capacity(k);
    let mate = (1.0 - rho * rho).sqrt();
    while out.len() < k {
        let vi = [r.sample::<f64, _>(StandardNormal), r.sample(StandardNormal)];
        let vj = [
            rho * vi[0] + mate * r.sample::<f64, _>(StandardNormal),
            rho * vi[1] + mate * r.sample::<f64, _>(StandardNormal),
        ];
        let gl = (vi[0] - vj[0]).hypot(vi[1] - vj[1]);
        if r.random::<f64>() * 12.0 > gl {
            continue;
        }
        let sin = 2.0 * r.random::<f64>() - 1.0;
        out.push(WireRecord {
            i: 0,
            j: 1,
            ci: [(vi[0] / v0) as f32, (vi[1] / v0) as f32],
            cj: [(vj[0] / v0) as f32, (vj[1] / v0) as f32],
            angle: sin.asin() as f32,
            v0: v0 as f32,
            dt: 0.0,
            restitution: 1.0,
        });
    }
    out
}

#[test]
fn gamma_of_a_correlated_collision_stream_is_its_known_value() {
    // Gamma = <c_i.c_j>/<|c_ij|> over collisions (theory.md §5: the weight |g|
    // cancels). With component correlation rho and c = v/v0, var(c_x) = 1/2:
    // <c_i.c_j> = rho over pairs, and |c_ij| is Rayleigh with sigma^2 = 1 - rho, so
    // Gamma = rho / sqrt((1 - rho) pi / 2): 0.0841 for rho = 0.1, 0 for rho = 0.
    for (rho, seed) in [(0.1, 10), (0.0, 11)] {
        let recs = correlated_kernel(100_000, rho, seed);
        let mut sums = IntervalSums::default();
        recs.iter().for_each(|r| sums.add(r, 1.0));
        let gamma = sums.finish(16000.0, 0.05, 1.0).gamma;
        let want = rho / ((1.0 - rho) * PI / 2.0).sqrt();
        // The SE from the sample itself: sd of c_i.c_j/|c_ij| over sqrt(K) (about
        // 0.66/316 = 0.0021); 4 SE.
        let each: Vec<f64> = recs
            .iter()
            .map(|r| {
                let (ci, cj) = (r.ci.map(f64::from), r.cj.map(f64::from));
                (ci[0] * cj[0] + ci[1] * cj[1]) / (ci[0] - cj[0]).hypot(ci[1] - cj[1])
            })
            .collect();
        let m = each.iter().sum::<f64>() / each.len() as f64;
        let sd = (each.iter().map(|x| (x - m).powi(2)).sum::<f64>() / each.len() as f64).sqrt();
        let se = sd / (each.len() as f64).sqrt();
        assert!(
            (gamma - want).abs() < 4.0 * se,
            "rho {rho}: Gamma {gamma}, want {want} +- {se}"
        );
    }
}

#[test]
fn the_b_chi_square_is_on_counts_whatever_the_keep_probability() {
    // 32000 records of a uniform |b| kept with p = 1/16 (the paper DSMC's): the
    // chi-square against uniform has B_BINS - 1 = 19 degrees of freedom, mean 19, and
    // stays below 43.8 with probability 0.999. Weighting counts by 1/p made it 16
    // times larger (about 300).
    let (recs, dt) = kernel(32_000, 1000.0, 0.05, 1.0, 8);
    let mut sums = IntervalSums::default();
    recs.iter().for_each(|r| sums.add(r, 1.0 / 16.0));
    let s = sums.finish(1000.0, 0.05, dt);
    assert!(s.b_chi2 < 43.8, "b chi2 {}", s.b_chi2);
    // P(b) stays a density: uniform is 2 per unit |b| in every bin, +-4 SE.
    assert!(
        s.p_b
            .iter()
            .all(|p| (p - 2.0).abs() < 4.0 * 2.0 * (20.0f64 / 32_000.0).sqrt()),
        "{:?}",
        s.p_b
    );
}

/// K collisions of an elastic gas of spheres at T = 1 from the collision kernel (pair
/// rate proportional to |g|, sigma_hat over the hemisphere facing g with weight
/// cos chi: sin^2 chi uniform, azimuth uniform), and the real time they take for N
/// spheres at density n with contact value g0: dt = K / (N nu / 2),
/// nu = 4 n sigma^2 g0 sqrt(pi T).
fn kernel3(k: usize, n: f64, density: f64, g0: f64, seed: u64) -> (Vec<WireRecord3>, f64) {
    use glam::DVec3;
    let mut r = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
    let v0 = 2f64.sqrt();
    let gauss = |r: &mut rand_xoshiro::Xoshiro256PlusPlus| {
        DVec3::new(
            r.sample(StandardNormal),
            r.sample(StandardNormal),
            r.sample(StandardNormal),
        )
    };
    let mut out = Vec::with_capacity(k);
    while out.len() < k {
        let (vi, vj) = (gauss(&mut r), gauss(&mut r));
        let g = vi - vj;
        if r.random::<f64>() * 14.0 > g.length() {
            continue; // rate proportional to |g| (|g| > 14 has weight ~1e-20)
        }
        let gh = g.normalize();
        let sin = r.random::<f64>().sqrt();
        let cos = (1.0 - sin * sin).sqrt();
        let e1 = gh.any_orthonormal_vector();
        let e2 = gh.cross(e1);
        let az = 2.0 * PI * r.random::<f64>();
        let perp = e1 * az.cos() + e2 * az.sin();
        // sigma_hat from j to i, against g: g . s = -|g| cos chi.
        let s = -(gh * cos + perp * sin);
        // The engine's record (velocities over v0), in its wire form.
        let c = crate::engine::CollisionRecord {
            ci: vi / v0,
            cj: vj / v0,
            sigma_hat: s,
            v0,
            restitution: 1.0,
            i: 0,
            j: 1,
            time: 0.0,
            tau: 0.0,
        };
        out.push(WireRecord3::from_engine(&c, 0.0));
    }
    let nu = Dim::Three.boltzmann_collision_frequency(density, 1.0) * g0;
    (out, k as f64 / (n * nu / 2.0))
}

#[test]
fn the_elastic_kernel_of_spheres_gives_the_3d_theory_values() {
    let k = 200_000;
    let dim = Dim::Three;
    let density = 0.05;
    let (n, g0) = (4556.0, dim.g0(density));
    let (recs, dt) = kernel3(k, n, density, g0, 12);
    let mut sums = IntervalSums::new(dim);
    recs.iter().for_each(|r| sums.add3(r, 1.0));
    let s = sums.finish(n, density, dt);
    // <phi>/pi = 0.560660 (theory.md §10.5); per-collision sd about 0.2 (units of pi),
    // SE 0.00045 with K = 200000; 4 SE.
    let want = dim.phi_mean_elastic_over_pi();
    assert!((want - 0.560660).abs() < 1e-6, "{want}");
    assert!(
        (s.phi_mean_over_pi - want).abs() < 0.0018,
        "phi {}",
        s.phi_mean_over_pi
    );
    // Gamma: elastic and uncorrelated, 0; per-collision sd below 0.7, SE 0.0016; 4 SE.
    assert!(s.gamma.abs() < 0.0064, "Gamma {}", s.gamma);
    // |b| with density 8|b|: chi-square with 19 dof below 43.8 with probability 0.999.
    assert!(s.b_chi2 < 43.8, "b chi2 {}", s.b_chi2);
    // P(b) per bin against the law at the bin centre (linear: exact on average), 4 SE
    // of the bin's count.
    for (j, p) in s.p_b.iter().enumerate() {
        let b = (j as f64 + 0.5) / (2.0 * B_BINS as f64);
        let law = dim.p_b_elastic(b);
        let count = k as f64 * law / (2.0 * B_BINS as f64);
        assert!(
            (p - law).abs() < 4.0 * law / count.sqrt(),
            "bin {j}: P(b) {p}, law {law}"
        );
    }
    // Eq. (g) over the sphere's shell: 1/w has a logarithmic variance as in 2D (cos chi
    // has density 2 cos chi, 1/w^2 weighs it by 1/cos^2); relative SE about
    // sqrt((ln K + 1.2)/(2 pi K)) = 0.33 %, 2 % is ample and 6 times below the 2D
    // denominator's error (a factor 2).
    assert!(
        (s.g_contact / g0 - 1.0).abs() < 0.02,
        "g {} want {g0}",
        s.g_contact
    );
    // P(phi) at [90, 95) degrees: P_el(92.5 deg) of spheres, about 0.52; SE about
    // 1.2 % of it; the bin average differs from the centre value by the curvature
    // only. 4 SE.
    let centre = (PHI_BINS as f64 / 2.0 + 0.5) * PI / PHI_BINS as f64;
    let p_el = dim.p_phi_elastic(centre);
    assert!(
        (s.p_phi[PHI_BINS / 2] / p_el - 1.0).abs() < 0.05,
        "P(phi) {} want {p_el}",
        s.p_phi[PHI_BINS / 2]
    );
}
