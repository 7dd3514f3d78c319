//! Unit tests of the d = 3 (hard-sphere) theory against the "d3" part of
//! `tests/data/theory_values.json`, with independent checks (limits, identities, formulas
//! recomputed from physical units, Monte Carlo), and the `Dim::Two` = d = 2 API equivalence.

use super::quadrature::{elastic_norm, integrate, phi_norm};
use super::structure::{carnahan_starling_z, henderson_z};
use super::tests::{ALPHA, BOX_MFP, REL, assert_abs, assert_rel, value};
use super::*;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::{PI, SQRT_2};

const D3: Dim = Dim::Three;
/// The densities (σ⁻³) of the d3 json entries.
const DENSITIES: [(f64, &str); 2] = [(0.02, "n0.02"), (0.1, "n0.1")];

/// Compares with the number under `d3/<key>`.
fn check3(key: &str, actual: f64) {
    let path = format!("d3/{key}");
    assert_rel(&path, actual, value(&path), REL);
}

/// Three components drawn from N(0, 1/2): c = v/v₀ of a Maxwellian.
fn scaled_velocity(rng: &mut Xoshiro256PlusPlus) -> [f64; 3] {
    let mut c = [0.0; 3];
    for x in &mut c {
        let z: f64 = rng.sample(StandardNormal);
        *x = z * 0.5f64.sqrt();
    }
    c
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[test]
fn dimension() {
    assert_eq!(Dim::from_d(2), Some(Dim::Two));
    assert_eq!(Dim::from_d(3), Some(Dim::Three));
    assert_eq!(Dim::from_d(1), None);
    assert_eq!((Dim::Two.d(), D3.d()), (2, 3));
    assert_eq!(Dim::from_d(D3.d() as usize), Some(D3));
}

#[test]
fn box_geometry() {
    for (n, tag) in DENSITIES {
        check3(&format!("lambdaH_{tag}"), D3.lambda_h(n));
        check3(&format!("L_{tag}"), D3.box_side(n, BOX_MFP));
        let expected = value(&format!("d3/N_L80_{tag}"));
        assert_eq!(D3.particles_for(n, BOX_MFP) as f64, expected, "N at {tag}");
        // N = n L³ = box_mfp³/(2√2 π³ n²).
        let formula = BOX_MFP.powi(3) / (2.0 * SQRT_2 * PI.powi(3) * n * n);
        assert_abs(
            "N formula",
            D3.particles_for(n, BOX_MFP) as f64,
            formula,
            0.5,
        );
        // λ_H = ⟨|v|⟩/ν_B, ⟨|v|⟩ = √(8T/(πm)) for the Maxwell speed distribution, any T.
        let t = 1.7;
        let mfp = (8.0 * t / PI).sqrt() / D3.boltzmann_collision_frequency(n, t);
        assert_rel("<|v|>/nu_B = lambda_H", mfp, D3.lambda_h(n), 1e-14);
    }
}

#[test]
fn structure() {
    assert_eq!(g0_carnahan_starling(0.0), 1.0);
    assert_abs("phi_cp spheres", D3.close_packing(), 0.7405, 5e-5);
    assert_abs("phi_cp disks", Dim::Two.close_packing(), 0.9069, 5e-5);
    for (n, tag) in DENSITIES {
        let phi = D3.packing_fraction(n);
        check3(&format!("phi_{tag}"), phi);
        check3(&format!("g0_{tag}"), D3.g0(n));
        check3(&format!("gHCS_{tag}"), D3.g_hcs(n, ALPHA));
        check3(&format!("S0_{tag}"), D3.structure_factor_s0(n));
        assert_eq!(D3.g0(n), g0_carnahan_starling(phi));
        // CS EOS: Z = 1 + 4φg₀ (3D virial route, 4φ = 2πnσ³/3), and S(0) = 1/(Z + φZ′) by a
        // central difference of Z.
        let z = 1.0 + 4.0 * phi * D3.g0(n);
        assert_rel("Z = 1 + 4 phi g0", D3.compressibility_factor(n), z, 1e-14);
        assert_eq!(D3.compressibility_factor(n), carnahan_starling_z(phi));
        let h = 1e-6;
        let dz = (carnahan_starling_z(phi + h) - carnahan_starling_z(phi - h)) / (2.0 * h);
        let s0 = 1.0 / (carnahan_starling_z(phi) + phi * dz);
        assert_rel("S0 = 1/(Z + phi Z')", D3.structure_factor_s0(n), s0, 1e-9);
    }
    // Second virial coefficient: g₀ = 1 + 5φ/2 + O(φ²).
    let phi = 1e-5;
    assert_rel(
        "dg0/dphi",
        (g0_carnahan_starling(phi) - 1.0) / phi,
        2.5,
        1e-4,
    );
}

#[test]
fn collision_frequency_and_haff() {
    for (n, tag) in DENSITIES {
        check3(
            &format!("nuE_T1_{tag}"),
            D3.enskog_collision_frequency(n, 1.0),
        );
        check3(&format!("t0_Haff_T1_{tag}"), D3.haff_t0(n, ALPHA, D3.g0(n)));
        // ν_B = nπσ²⟨|g|⟩ with ⟨|g|⟩ = 4√(T/(πm)) (Maxwell speed of g, variance 2T/m each).
        let t = 0.3;
        let nu = n * PI * 4.0 * (t / PI).sqrt();
        assert_rel("nu_B", D3.boltzmann_collision_frequency(n, t), nu, 1e-14);
        let ratio = D3.enskog_collision_frequency(n, t) / D3.boltzmann_collision_frequency(n, t);
        assert_rel("nu_E/nu_B = g0", ratio, D3.g0(n), 1e-14);
        let rate = D3.binary_collision_rate(n, t, 1000);
        assert_rel(
            "dK/dt = N nu/2",
            rate,
            500.0 * D3.enskog_collision_frequency(n, t),
            1e-14,
        );
        // Near t = 0, dτ/dt = ν_E(T₀)/2, and T(t(τ)) = e^{−2ζτ}.
        let (z, t0) = (D3.zeta0(ALPHA), D3.haff_t0(n, ALPHA, D3.g0(n)));
        let h = 1e-6;
        let slope = haff_tau_of_time(h, t0, z) / h;
        assert_rel(
            "dtau/dt",
            slope,
            D3.enskog_collision_frequency(n, 1.0) / 2.0,
            1e-6,
        );
        let t = haff_time_of_tau(20.0, t0, z);
        let lhs = haff_temperature_of_time(t, t0);
        assert_rel("T(t) = T(tau)", lhs, haff_temperature(20.0, z), 1e-12);
    }
}

#[test]
fn cooling_rate_and_kurtosis() {
    for dim in [Dim::Two, D3] {
        assert_eq!(dim.a2_vne(1.0), 0.0);
        assert_eq!(dim.a2_alt(1.0), 0.0);
        assert_eq!(dim.zeta0(1.0), 0.0);
        let a2 = dim.a2_vne(ALPHA);
        assert_rel(
            "alt = vNE/(1+vNE)",
            dim.a2_alt(ALPHA),
            a2 / (1.0 + a2),
            1e-12,
        );
        let conv = dim.zeta0_bdks(ALPHA) * dim.nu0_over_nu_b();
        assert_rel(
            "zeta_tau = nu0/nu_B zeta_bdks",
            dim.zeta0(ALPHA),
            conv,
            1e-14,
        );
    }
    // The a₂ = −0.0146 at α = 0.9, to the printed digits.
    assert_abs("a2 vNE printed", D3.a2_vne(ALPHA), -0.0146, 5e-5);
    // Energy balance: ΔE = −(1−α²)T per collision, E = N·(3/2)T, so dT/dτ = −(2/3)(1−α²)T.
    assert_rel("zeta0 3D", D3.zeta0(ALPHA), 0.19 / 3.0, 1e-14);
    assert_rel(
        "zeta0_bdks 3D",
        D3.zeta0_bdks(ALPHA),
        5.0 * 0.19 / 12.0,
        1e-14,
    );
    // ν₀ = nT/η₀ with η₀ = (5/(16σ²))√(mT/π): ν₀/ν_B = (16/5)/4.
    let nu0 = 1.0 / (5.0 / (16.0 * PI.sqrt()));
    assert_rel(
        "nu0/nu_B",
        D3.nu0_over_nu_b(),
        nu0 / (4.0 * PI.sqrt()),
        1e-14,
    );
    let a2 = D3.a2_vne(ALPHA);
    check3("a2_vNE", a2);
    check3("a2_alt", D3.a2_alt(ALPHA));
    check3("zeta0_tau", D3.zeta0(ALPHA));
    check3("zeta0_bdks", D3.zeta0_bdks(ALPHA));
    check3("zeta_sonine_tau_vNE", D3.zeta_sonine(ALPHA, a2));
    check3("zeta_sonine_bdks_vNE", D3.zeta_sonine_bdks(ALPHA, a2));
    check3("zeta_eff_per_actual_collision_vNE", D3.zeta_eff(ALPHA, a2));
    check3("nu_over_nuM_vNE", collision_frequency_hcs_factor(a2));
    // The linearizations agree with the root of the full quadratic to 2%.
    assert_rel("a2 quadratic", a2, value("d3/a2_quadratic"), 0.02);
}

#[test]
fn viscosity_critical_length_and_shear_rate() {
    let a2 = D3.a2_vne(ALPHA);
    for dim in [Dim::Two, D3] {
        assert_rel("elastic eta*", dim.eta_star(1.0, 0.0), 1.0, 1e-14);
        assert_eq!(dim.eta_star_enskog(0.0, ALPHA, a2), dim.eta_star(ALPHA, a2));
        let lc = dim.lc_over_lambda_h_enskog(0.0, ALPHA, a2);
        assert_rel("L_c Enskog n=0", lc, dim.lc_over_lambda_h(ALPHA, a2), 1e-15);
    }
    check3("eta_star_vNE", D3.eta_star(ALPHA, a2));
    check3("eta_star_lowest", D3.eta_star(ALPHA, 0.0));
    check3("Lc_over_lambdaH_vNE", D3.lc_over_lambda_h(ALPHA, a2));
    check3("Lc_over_lambdaH_lowest", D3.lc_over_lambda_h(ALPHA, 0.0));
    check3("lc_prefactor", D3.lc_prefactor());
    check3("kstar_L80", D3.kstar(BOX_MFP));
    check3("s_perp_vNE", D3.s_perp(ALPHA, a2, BOX_MFP));
    check3("s_perp_lowest", D3.s_perp(ALPHA, 0.0, BOX_MFP));
    let per_coll = D3.s_perp(ALPHA, a2, BOX_MFP) / collision_frequency_hcs_factor(a2);
    check3("s_perp_vNE_per_actual_collision", per_coll);
    assert_rel(
        "nu_eta* 3D",
        D3.nu_eta_star(ALPHA, 0.0),
        2.1 * 1.9 / 4.0,
        1e-14,
    );
    // Eq. (lc)'s prefactor C_d(2+d)Γ(d/2)/(2π^{(d−3)/2}) with C₃ = π√2, Γ(3/2) = √π/2.
    let pre = PI * SQRT_2 * 5.0 * (PI.sqrt() / 2.0) / 2.0;
    assert_rel("Eq. (lc) prefactor", D3.lc_prefactor(), pre, 1e-14);
    for (n, tag) in DENSITIES {
        for (a2, lab) in [(a2, "vNE"), (0.0, "lowest")] {
            check3(
                &format!("eta_star_{lab}_{tag}"),
                D3.eta_star_enskog(n, ALPHA, a2),
            );
            let lc = D3.lc_over_lambda_h_enskog(n, ALPHA, a2);
            check3(&format!("Lc_over_lambdaH_{lab}_{tag}"), lc);
            let s = D3.s_perp_enskog(n, ALPHA, a2, BOX_MFP);
            check3(&format!("s_perp_{lab}_{tag}"), s);
            assert_abs(
                "s_perp_enskog(L_c)",
                D3.s_perp_enskog(n, ALPHA, a2, lc),
                0.0,
                1e-15,
            );
        }
        // Elastic Enskog viscosity, Chapman & Cowling (first Sonine):
        // η/η₀ = 1/χ + (4/5)bρ + (4/25)(1 + 12/π)(bρ)²χ with bρ = 4φ.
        let (phi, chi) = (D3.packing_fraction(n), D3.g0(n));
        let br = 4.0 * phi;
        let cc = 1.0 / chi + 0.8 * br + 4.0 / 25.0 * (1.0 + 12.0 / PI) * br * br * chi;
        assert_rel(
            "Chapman-Cowling",
            D3.eta_star_enskog(n, 1.0, 0.0),
            cc,
            1e-13,
        );
        // Disks (Gass 1971): η/η₀ = 1/χ + 2η + (1 + 8/π)η²χ.
        let (eta2, chi2) = (Dim::Two.packing_fraction(n), Dim::Two.g0(n));
        let gass = 1.0 / chi2 + 2.0 * eta2 + (1.0 + 8.0 / PI) * eta2 * eta2 * chi2;
        assert_rel("Gass", Dim::Two.eta_star_enskog(n, 1.0, 0.0), gass, 1e-13);
    }
    let lc = D3.lc_over_lambda_h(ALPHA, a2);
    assert_abs("s_perp(L_c)", D3.s_perp(ALPHA, a2, lc), 0.0, 1e-15);
}

/// L_c and s⊥ recomputed in physical units from linearized Navier–Stokes: the scaled shear
/// mode grows at ζ/2 − ηk²/(mn) per unit time, and dτ/dt = ν_B/2 (dilute gas).
#[test]
fn shear_mode_from_physical_units() {
    let (n, t): (f64, f64) = (0.02, 0.7);
    let a2 = D3.a2_vne(ALPHA);
    let eta0 = 5.0 / (16.0 * PI.sqrt()) * t.sqrt();
    let nu0 = n * t / eta0;
    let zeta = D3.zeta_sonine_bdks(ALPHA, a2) * nu0;
    let eta = D3.eta_star(ALPHA, a2) * eta0;
    let kc = (zeta * n / (2.0 * eta)).sqrt();
    let lc = 2.0 * PI / kc / D3.lambda_h(n);
    assert_rel("L_c physical", D3.lc_over_lambda_h(ALPHA, a2), lc, 1e-13);
    let k = 2.0 * PI / D3.box_side(n, BOX_MFP);
    let rate = zeta / 2.0 - eta * k * k / n;
    let per_tau = rate / (D3.boltzmann_collision_frequency(n, t) / 2.0);
    assert_rel(
        "s_perp physical",
        D3.s_perp(ALPHA, a2, BOX_MFP),
        per_tau,
        1e-12,
    );
    let cooling = zeta / (D3.boltzmann_collision_frequency(n, t) / 2.0) / 2.0;
    assert_rel("zeta per tau", D3.zeta_sonine(ALPHA, a2), cooling, 1e-13);
}

#[test]
fn collision_angle() {
    check3("phi_norm_el", elastic_norm(D3));
    check3("phi_mean_el_over_pi", D3.phi_mean_elastic_over_pi());
    check3("phi_mean_el_deg", D3.phi_mean_elastic_over_pi() * 180.0);
    let a2 = D3.a2_vne(ALPHA);
    check3("phi_mean_HCS_over_pi", D3.phi_mean_over_pi(a2));
    let slope = (D3.phi_mean_over_pi(0.01) - D3.phi_mean_elastic_over_pi()) / 0.01;
    check3("dphi_da2_over_pi", slope);
    for deg in [30, 60, 90, 120, 150] {
        let key = format!("P_phi_el_table_per_rad/{deg}");
        check3(&key, D3.p_phi_elastic(f64::from(deg).to_radians()));
    }
    assert_abs("P(0)", D3.p_phi_elastic(0.0), 0.0, 1e-15);
    assert_abs("P(pi)", D3.p_phi_elastic(PI), 0.0, 1e-15);
    assert_eq!(D3.p_phi_elastic(3.2), 0.0);
    let total = integrate(&|p| D3.p_phi_elastic(p), 0.0, PI, 1e-10);
    assert_rel("int P_el dphi", total, 1.0, 1e-9);
    // The a₂ weight integrates to the HCS collision-frequency factor 1 − a₂/16.
    let ratio = phi_norm(D3, a2) / phi_norm(D3, 0.0);
    assert_rel(
        "Z(a2)/Z(0)",
        ratio,
        collision_frequency_hcs_factor(a2),
        1e-9,
    );
}

/// Monte Carlo of collision-weighted Maxwellian pairs (rate ∝ |g|): ⟨φ⟩ and P(φ) against the
/// quadrature; the flux through a uniform contact direction: ⟨|b|⟩ and ⟨b²⟩.
#[test]
fn collision_angle_monte_carlo() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2024);
    let samples = 1_000_000;
    let (mut w_sum, mut w_phi, mut w_phi2, mut w_hi) = (0.0, 0.0, 0.0, 0.0);
    for _ in 0..samples {
        let (c1, c2) = (scaled_velocity(&mut rng), scaled_velocity(&mut rng));
        let w = dot(sub(c1, c2), sub(c1, c2)).sqrt();
        let cos = dot(c1, c2) / (dot(c1, c1) * dot(c2, c2)).sqrt();
        let phi = cos.clamp(-1.0, 1.0).acos();
        w_sum += w;
        w_phi += w * phi;
        w_phi2 += w * phi * phi;
        if phi > PI / 2.0 {
            w_hi += w;
        }
    }
    let mean = w_phi / w_sum;
    let sd = (w_phi2 / w_sum - mean * mean).sqrt();
    // Weights |g| of relative spread ~0.4 enlarge the error of a plain mean by < 20%.
    let se = 1.2 * sd / f64::from(samples).sqrt();
    let quad = D3.phi_mean_elastic_over_pi() * PI;
    assert_abs("MC <phi>", mean, quad, 4.0 * se);
    let upper = integrate(&|p| D3.p_phi_elastic(p), PI / 2.0, PI, 1e-10);
    assert_abs("MC P(phi > pi/2)", w_hi / w_sum, upper, 0.002);

    // Contact direction uniform on the sphere, weighted by the incoming flux max(0, ĝ·σ̂).
    let (mut f_sum, mut f_b, mut f_b2) = (0.0, 0.0, 0.0);
    for _ in 0..samples {
        let s = scaled_velocity(&mut rng);
        let cos_chi = s[2] / dot(s, s).sqrt();
        if cos_chi <= 0.0 {
            continue;
        }
        let b = 0.5 * (1.0 - cos_chi * cos_chi).sqrt();
        f_sum += cos_chi;
        f_b += cos_chi * b;
        f_b2 += cos_chi * b * b;
    }
    assert_abs("MC <|b|>", f_b / f_sum, D3.b_mean_elastic(), 1e-3);
    assert_abs("MC <b^2>", f_b2 / f_sum, D3.b2_mean_elastic(), 1e-3);
}

#[test]
fn impact_parameter_and_gamma() {
    for dim in [Dim::Two, D3] {
        let p = |b| dim.p_b_elastic(b);
        assert_rel("int P(b)", integrate(&p, 0.0, 0.5, 1e-12), 1.0, 1e-12);
        let m1 = integrate(&|b| b * p(b), 0.0, 0.5, 1e-12);
        assert_rel("<|b|>", m1, dim.b_mean_elastic(), 1e-12);
        let m2 = integrate(&|b| b * b * p(b), 0.0, 0.5, 1e-12);
        assert_rel("<b^2>", m2, dim.b2_mean_elastic(), 1e-12);
        assert_eq!(dim.p_b_elastic(0.6), 0.0);
    }
    check3("Gamma_finiteN_coefficient", D3.gamma_finite_n(2));
    // −⟨c²⟩/((N−1)⟨|c₁₂|⟩) with ⟨c²⟩ = 3/2 and the Maxwell mean √(8/π) of |c₁₂|.
    let expected = -1.5 / (8.0 / PI).sqrt() / 999.0;
    assert_rel("Gamma_N formula", D3.gamma_finite_n(1000), expected, 1e-14);
    // Monte Carlo: N Maxwellian velocities with Σv = 0, c = v/v₀ with the sample's own T;
    // Γ = Σ_pairs |g|(c_i·c_j/|g|)/Σ_pairs |g| over every pair.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let (n_part, reps) = (400, 40);
    let mut gammas = Vec::new();
    for _ in 0..reps {
        let mut c: Vec<[f64; 3]> = (0..n_part).map(|_| scaled_velocity(&mut rng)).collect();
        let mean = c
            .iter()
            .fold([0.0; 3], |m, v| [m[0] + v[0], m[1] + v[1], m[2] + v[2]]);
        let mean = mean.map(|x| x / n_part as f64);
        c.iter_mut().for_each(|v| *v = sub(*v, mean));
        let t = c.iter().map(|v| dot(*v, *v)).sum::<f64>() / (1.5 * n_part as f64);
        c.iter_mut().for_each(|v| *v = v.map(|x| x / t.sqrt()));
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..n_part {
            for j in i + 1..n_part {
                num += dot(c[i], c[j]);
                den += dot(sub(c[i], c[j]), sub(c[i], c[j])).sqrt();
            }
        }
        gammas.push(num / den);
    }
    let mean = gammas.iter().sum::<f64>() / f64::from(reps);
    let var = gammas.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / f64::from(reps - 1);
    let se = (var / f64::from(reps)).sqrt();
    // Σv = 0 widens |g| by √(N/(N−1)): a 1/N² effect, far below the error here.
    let theory = D3.gamma_finite_n(n_part);
    assert_abs("MC Gamma_N", mean, theory, 4.0 * se + 1e-3 * theory.abs());
}

/// Every d = 2 free function is the `Dim::Two` method, bit for bit.
#[test]
fn two_dimensional_api_is_dim_two() {
    let d2 = Dim::Two;
    for i in 0..=40 {
        let (a, n, a2) = (
            0.5 + 0.0125 * f64::from(i),
            0.001 + 0.004 * f64::from(i),
            -0.03,
        );
        let b = 10.0 + 3.0 * f64::from(i);
        let same = |x: f64, y: f64, what: &str| assert_eq!(x.to_bits(), y.to_bits(), "{what}");
        same(lambda_h(n), d2.lambda_h(n), "lambda_h");
        same(box_side(n, b), d2.box_side(n, b), "box_side");
        assert_eq!(particles_for(n, b), d2.particles_for(n, b));
        same(zeta0(a), d2.zeta0(a), "zeta0");
        same(zeta0(a), d2.zeta0_bdks(a), "zeta0 = bdks in 2D");
        same(a2_vne(a), d2.a2_vne(a), "a2_vne");
        same(a2_alt(a), d2.a2_alt(a), "a2_alt");
        same(
            zeta_sonine(a, a2),
            d2.zeta_sonine_bdks(a, a2),
            "zeta_sonine",
        );
        same(zeta_eff(a, a2), d2.zeta_eff(a, a2), "zeta_eff");
        same(eta_star(a, a2), d2.eta_star(a, a2), "eta_star");
        same(lc_over_lambda_h(a, a2), d2.lc_over_lambda_h(a, a2), "lc");
        same(s_perp(a, a2, b), d2.s_perp(a, a2, b), "s_perp");
        same(g0_henderson(n), d2.g0(n), "g0");
        same(structure_factor_s0(n), d2.structure_factor_s0(n), "S0");
        same(haff_t0(n, a, 1.1), d2.haff_t0(n, a, 1.1), "t0");
        same(
            gamma_finite_n(17 + i as usize),
            d2.gamma_finite_n(17 + i as usize),
            "Gamma",
        );
        let z = 1.0 + 2.0 * d2.packing_fraction(n) * d2.g0(n);
        assert_rel("Henderson Z", henderson_z(d2.packing_fraction(n)), z, 1e-14);
    }
}
