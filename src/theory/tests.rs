//! Unit tests of the theory module against `tests/data/theory_values.json`.

use super::quadrature::{elastic_norm, integrate, phi_norm};
use super::structure::henderson_z;
use super::*;
use serde_json::Value;
use std::f64::consts::PI;

pub(super) const ALPHA: f64 = 0.9;
pub(super) const BOX_MFP: f64 = 80.0;
const CELLS: usize = 900;
/// Relative tolerance for every comparison with theory_values.json.
pub(super) const REL: f64 = 1e-6;

/// The reference numbers written by docs/theory/theory.py (verbatim copy).
pub(super) fn reference() -> Value {
    serde_json::from_str(include_str!("../../tests/data/theory_values.json"))
        .expect("theory_values.json parses")
}

/// Number stored under `path` (keys separated by '/').
pub(super) fn value(path: &str) -> f64 {
    let root = reference();
    let node = path.split('/').fold(&root, |v, k| &v[k]);
    node.as_f64()
        .unwrap_or_else(|| panic!("no number under {path}"))
}

pub(super) fn assert_rel(what: &str, actual: f64, expected: f64, rel: f64) {
    let err = ((actual - expected) / expected).abs();
    println!("{what}: {actual:.12} vs {expected:.12} (rel {err:.2e})");
    assert!(
        err <= rel,
        "{what}: {actual} vs {expected}, rel err {err:e}"
    );
}

pub(super) fn assert_abs(what: &str, actual: f64, expected: f64, abs: f64) {
    let err = (actual - expected).abs();
    println!("{what}: {actual:.12} vs {expected} (abs {err:.2e})");
    assert!(
        err <= abs,
        "{what}: {actual} vs {expected}, abs err {err:e}"
    );
}

pub(super) fn check(key: &str, actual: f64) {
    assert_rel(key, actual, value(key), REL);
}

#[test]
fn box_geometry() {
    check("L_n0.05", box_side(0.05, BOX_MFP));
    check("L_n0.0125", box_side(0.0125, BOX_MFP));
    check("L_n0.05", BOX_MFP * lambda_h(0.05));
    assert_rel("lambda_H(0.05)", lambda_h(0.05), 7.0711, 1e-5);
    assert_rel("lambda_H(0.0125)", lambda_h(0.0125), 28.284, 2e-5);
    assert_eq!(particles_for(0.05, BOX_MFP), 16000);
    assert_eq!(particles_for(0.0125, BOX_MFP), 64000);
    // theory.md §7: cell size 80/30 λ_H ("2.7 λ_H" in the paper).
    assert_abs("cell / lambda_H", BOX_MFP / 30.0, 2.7, 0.05);
}

#[test]
fn cooling_rate_and_kurtosis() {
    check("zeta0", zeta0(ALPHA));
    check("a2_vNE", a2_vne(ALPHA));
    check("a2_alt_BP", a2_alt(ALPHA));
    let a2 = a2_vne(ALPHA);
    assert_rel(
        "a2_alt = a2_vNE/(1+a2_vNE)",
        a2_alt(ALPHA),
        a2 / (1.0 + a2),
        1e-12,
    );
    check("zeta_sonine_vNE", zeta_sonine(ALPHA, a2));
    check("zeta_sonine_alt", zeta_sonine(ALPHA, a2_alt(ALPHA)));
    check("zeta_eff_per_actual_collision_vNE", zeta_eff(ALPHA, a2));
    // theory.md §1 table prints the factor to 6 decimals.
    assert_abs(
        "nu/nu_M",
        collision_frequency_hcs_factor(a2),
        1.001679,
        5e-7,
    );
    assert_eq!(zeta_sonine(ALPHA, 0.0), zeta0(ALPHA));
    assert_eq!(collision_frequency_hcs_factor(0.0), 1.0);
}

#[test]
fn viscosity_critical_length_and_shear_rate() {
    let a2 = a2_vne(ALPHA);
    check("eta_star_vNE", eta_star(ALPHA, a2));
    check("eta_star_lowest", eta_star(ALPHA, 0.0));
    // ν*_η has no key of its own: recover it from η* and ζ* of the same json.
    let nu_v = 1.0 / value("eta_star_vNE") + value("zeta_sonine_vNE") / 2.0;
    let nu_0 = 1.0 / value("eta_star_lowest") + value("zeta0") / 2.0;
    assert_rel("nu_eta* vNE (from json)", nu_eta_star(ALPHA, a2), nu_v, REL);
    assert_rel(
        "nu_eta* lowest (from json)",
        nu_eta_star(ALPHA, 0.0),
        nu_0,
        REL,
    );
    // theory.md §2 table, printed to 6 decimals.
    assert_abs(
        "nu_eta* lowest (table)",
        nu_eta_star(ALPHA, 0.0),
        1.021250,
        5e-7,
    );
    assert_abs(
        "nu_eta* vNE (table)",
        nu_eta_star(ALPHA, a2),
        1.022107,
        5e-7,
    );
    check("Lc_over_lambdaH_vNE", lc_over_lambda_h(ALPHA, a2));
    check("Lc_over_lambdaH_lowest", lc_over_lambda_h(ALPHA, 0.0));
    check("kstar_L80", kstar(BOX_MFP));
    assert_rel("k*^2 = pi/200", kstar(BOX_MFP).powi(2), PI / 200.0, 1e-12);
    check("s_perp_vNE", s_perp(ALPHA, a2, BOX_MFP));
    check("s_perp_lowest", s_perp(ALPHA, 0.0, BOX_MFP));
    let per_coll = s_perp(ALPHA, a2, BOX_MFP) / collision_frequency_hcs_factor(a2);
    check("s_perp_vNE_per_actual_collision", per_coll);
    // The shear mode is marginal exactly at the critical length.
    let lc = lc_over_lambda_h(ALPHA, a2);
    assert_abs("s_perp(L_c)", s_perp(ALPHA, a2, lc), 0.0, 1e-15);
}

#[test]
fn paper_numbers() {
    let a2 = a2_vne(ALPHA);
    // The paper prints L_c ≃ 23.36 and 2 s⊥ ≃ 0.173: half a unit of the last printed digit.
    let lc = value("paper/Lc_over_lambdaH");
    assert_abs("paper L_c", lc_over_lambda_h(ALPHA, a2), lc, 0.005);
    let two_s = value("paper/2s_perp");
    assert_abs(
        "paper 2 s_perp",
        2.0 * s_perp(ALPHA, a2, BOX_MFP),
        two_s,
        0.0005,
    );
    // The paper's s⊥ = 8.64e-2 is truncated (theory.md §2): one unit of the last digit.
    let s = value("paper/s_perp");
    assert_abs("paper s_perp", s_perp(ALPHA, a2, BOX_MFP), s, 1e-4);
    // ⟨φ⟩ ≃ 0.59π ∼ 107°, and the Fig. 6 g_HCS lines 1.1240 / 1.0720 (theory.md §7).
    assert_abs("paper <phi>/pi", phi_mean_elastic_over_pi(), 0.59, 0.01);
    assert_abs("paper g_HCS n=0.05", g_hcs(0.05, ALPHA), 1.1240, 5e-5);
    assert_abs("paper g_HCS n=0.0125", g_hcs(0.0125, ALPHA), 1.0720, 5e-5);
    assert_eq!(value("paper/L_over_lambdaH"), BOX_MFP);
}

#[test]
fn structure() {
    for (n, tag) in [(0.05, "n0.05"), (0.0125, "n0.0125")] {
        check(&format!("g0_{tag}"), g0_henderson(n));
        check(&format!("gHCS_{tag}"), g_hcs(n, ALPHA));
        check(&format!("S0_{tag}"), structure_factor_s0(n));
        // The paper's form of g₀ and the EOS identity Z = 1 + 2ηg₀.
        let paper = 1.0 + PI * (25.0 - 4.0 * PI * n) * n / (4.0 * (4.0 - PI * n).powi(2));
        assert_rel("g0 paper form", g0_henderson(n), paper, 1e-14);
        let eta = packing_fraction(n);
        let z = 1.0 + 2.0 * eta * g0_henderson(n);
        assert_rel("Z = 1 + 2 eta g0", henderson_z(eta), z, 1e-14);
    }
    assert_abs("packing 0.05", packing_fraction(0.05), 0.039270, 5e-7);
    assert_abs("packing 0.0125", packing_fraction(0.0125), 0.009817, 5e-7);
}

#[test]
fn collision_frequency_and_haff() {
    for (n, tag) in [(0.05, "n0.05"), (0.0125, "n0.0125")] {
        check(&format!("nuE_T1_{tag}"), enskog_collision_frequency(n, 1.0));
        check(
            &format!("t0_Haff_T1_{tag}"),
            haff_t0(n, ALPHA, g0_henderson(n)),
        );
        let ratio = enskog_collision_frequency(n, 1.0) / boltzmann_collision_frequency(n, 1.0);
        assert_rel("nu_E/nu_B = g0", ratio, g0_henderson(n), 1e-14);
        // Mean free path ⟨|v|⟩/ν_B = √(πT/2)/ν_B = λ_H, at any T.
        let mfp = (PI * 2.0 / 2.0).sqrt() / boltzmann_collision_frequency(n, 2.0);
        assert_rel("<|v|>/nu_B = lambda_H", mfp, lambda_h(n), 1e-14);
    }
    let a2 = a2_vne(ALPHA);
    // theory.md §4 prints these to 3 significant digits.
    let haff = [(15.0, 5.78e-2, 5.90e-2), (50.0, 7.49e-5, 7.98e-5)];
    for (tau, lowest, sonine) in haff {
        assert_rel(
            "Haff zeta0",
            haff_temperature(tau, zeta0(ALPHA)),
            lowest,
            1e-3,
        );
        assert_rel(
            "Haff zeta_eff",
            haff_temperature(tau, zeta_eff(ALPHA, a2)),
            sonine,
            1e-3,
        );
    }
    let (n, z) = (0.05, zeta0(ALPHA));
    let t0 = haff_t0(n, ALPHA, g0_henderson(n));
    for tau in [0.5, 5.0, 15.0, 50.0] {
        let t = haff_time_of_tau(tau, t0, z);
        assert_rel("tau(t(tau))", haff_tau_of_time(t, t0, z), tau, 1e-12);
        let via_t = haff_temperature_of_time(t, t0);
        assert_rel("T(t) = T(tau)", via_t, haff_temperature(tau, z), 1e-12);
    }
    // Near t = 0, dτ/dt = ν_E(T₀)/2.
    let h = 1e-6;
    let rate = haff_tau_of_time(h, t0, z) / h;
    assert_rel(
        "dtau/dt",
        rate,
        enskog_collision_frequency(n, 1.0) / 2.0,
        1e-6,
    );
}

#[test]
fn collision_angle() {
    // Both sides are quadratures converged far below 1e-6 (tolerances 1e-12..1e-13).
    check("phi_mean_el_over_pi", phi_mean_elastic_over_pi());
    check("phi_mean_el_deg", phi_mean_elastic_over_pi() * 180.0);
    let a2 = a2_vne(ALPHA);
    check("phi_mean_HCS_over_pi", phi_mean_over_pi(a2));
    // The script's d⟨φ⟩/da₂ is a forward difference with step 0.01, reproduced as such.
    let slope = (phi_mean_over_pi(0.01) - phi_mean_elastic_over_pi()) / 0.01;
    check("dphi_da2_over_pi", slope);
    for deg in [0, 30, 60, 90, 120, 150, 180] {
        let key = format!("P_phi_el_table_per_rad/{deg}");
        check(&key, p_phi_elastic(f64::from(deg).to_radians()));
    }
    // theory.md §5: normalization ratio Z(a₂)/Z(0) = 1 − a₂/16 (first order in a₂, exact
    // here since the weight is linear in a₂).
    let ratio = phi_norm(Dim::Two, a2) / phi_norm(Dim::Two, 0.0);
    assert_rel(
        "Z(a2)/Z(0)",
        ratio,
        collision_frequency_hcs_factor(a2),
        1e-9,
    );
    let total = integrate(&p_phi_elastic, 0.0, PI, 1e-10);
    assert_rel("int P_el dphi", total, 1.0, 1e-9);
    assert_eq!(p_phi_elastic(-0.1), 0.0);
    // theory.md §5 quotes Z = 2.961922 per radian (6 decimals).
    assert_abs("Z", elastic_norm(Dim::Two), 2.961922, 5e-7);
}

#[test]
fn finite_n_gamma_and_cell_noise() {
    let sizes = [(16000, Some(0.05)), (64000, Some(0.0125)), (2048000, None)];
    for (n_particles, density) in sizes {
        check(
            &format!("Gamma_finiteN_{n_particles}"),
            gamma_finite_n(n_particles),
        );
        let du = delta_u_elastic(n_particles, CELLS);
        check(&format!("delta_u_el_scaled_N{n_particles}"), du);
        let ideal = delta_el_ideal(n_particles, CELLS);
        check(&format!("delta_el_rel_ideal_N{n_particles}"), ideal);
        // DSMC (no density given) has no excluded volume: S(0) = 1.
        let reduced = density.map_or(ideal, |n| delta_el_finite_density(n, n_particles, CELLS));
        check(&format!("delta_el_rel_S0_N{n_particles}"), reduced);
    }
}
