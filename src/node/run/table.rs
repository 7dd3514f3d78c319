//! The table of one scene in `index.html`: this run's numbers beside the paper's and
//! theory's, with units, and a short reading of them.
//!
//! Owns: the paper's reference values (Brey & Ruiz-Montero, as quoted in
//! docs/theory/theory.md §7) and how an absent number is shown: a dash and the reason the
//! analysis gave for it ([`Summary::absent`]), never a guess here.

use super::report::html;
use crate::analysis::stats::Est;
use crate::analysis::summary::{Absent, Summary};
use crate::config::{EngineKind, Scene};
use crate::theory;
use std::fmt::Write as _;

/// The paper's numbers for a scene: (tau_st, tau*, s_n), by engine and density; only
/// for the paper's geometry (alpha = 0.9, L = 80 lambda_H).
fn paper(s: &Scene) -> Option<[f64; 3]> {
    let disks = s.dimension == theory::Dim::Two;
    if !disks || (s.restitution - 0.9).abs() > 1e-9 || (s.box_mfp - 80.0).abs() > 1e-6 {
        return None;
    }
    match s.engine {
        EngineKind::Dsmc => Some([50.0, 70.0, 0.167]),
        EngineKind::Md if (s.density - 0.05).abs() < 1e-9 => Some([15.0, 40.0, 0.13]),
        EngineKind::Md if (s.density - 0.0125).abs() < 1e-9 => Some([30.0, 50.0, 0.163]),
        EngineKind::Md => None,
    }
}

/// A number of a summary: `x ± e`, `x` alone when its error is unknown (one run), or a
/// dash with the reason the analysis gave.
fn num(value: Option<Est>, why: Option<Absent>) -> String {
    match value.map(|e| (e.value, e.known_err())) {
        Some((x, Some(e))) => {
            // Two significant digits of the error, at least four decimals.
            let d = if e > 0.0 {
                (1.0 - e.log10().floor()).clamp(4.0, 9.0) as usize
            } else {
                4
            };
            format!("{x:.d$} ± {e:.d$}")
        }
        Some((x, None)) => format!("{x:.4} (error unknown: one run)"),
        None => match why {
            Some(why) => format!("— ({})", why.words()),
            None => "— (not computed)".into(),
        },
    }
}

/// One row: quantity, unit, this run, paper, theory.
fn row(out: &mut String, what: &str, unit: &str, ours: &str, paper: &str, theory: &str) {
    let _ = writeln!(
        out,
        "<tr><td>{what}</td><td>{unit}</td><td>{}</td><td>{paper}</td><td>{theory}</td></tr>",
        html(ours)
    );
}

const TAU: &str = "τ (collisions / N)";
const ONE: &str = "1 (ratio)";

/// The table of one scene, with its reading above it; theory in the scene's dimension
/// (the paper's column is for its 2D scenes only).
pub fn table(out: &mut String, s: &Scene, v: &Summary) {
    let (n, r) = (&v.numbers, &v.absent);
    let (a, dim) = (s.restitution, s.dimension);
    let a2 = dim.a2_vne(a);
    let lc = dim.lc_over_lambda_h(a, a2);
    let p = paper(s).map(|p| p.map(|x| format!("∼{x}")));
    let pick = |k: usize| p.as_ref().map_or("—".to_string(), |p| p[k].clone());
    let _ = writeln!(
        out,
        "<h2>{} ({})</h2><p>{}</p><p class=\"reading\">{}</p><table><tr><th>quantity</th>\
         <th>unit</th><th>this run</th><th>paper</th><th>theory</th></tr>",
        html(&s.name),
        s.engine,
        html(&super::model_statement(s)),
        html(&reading(s, v, lc))
    );
    row(out, "runs", "", &v.runs.to_string(), "", "");
    row(out, "τ_st", TAU, &num(n.tau_st, r.tau_st), &pick(0), "");
    row(out, "τ*", TAU, &num(n.tau_star, r.tau_star), &pick(1), "");
    let s_perp = dim.s_perp(a, a2, s.box_mfp);
    row(
        out,
        "s_n (the paper's fit)",
        "1 / τ",
        &num(n.s_n, r.s_n),
        &pick(2),
        "",
    );
    let two_s = format!("2 s⊥ = {:.4}", 2.0 * s_perp);
    row(
        out,
        "s_n, noise-corrected",
        "1 / τ",
        &num(n.s_n_corrected, r.s_n_corrected),
        "",
        &two_s,
    );
    let at_most = if p.is_some() { "≤ 1.3" } else { "—" };
    let t_star = num(n.t_over_haff_at_tau_star, r.t_over_haff_at_tau_star);
    row(out, "T/T_Haff at τ*", ONE, &t_star, at_most, "");
    let zeta = (
        match dim {
            theory::Dim::Two => format!("{:.4} (Haff line)", dim.zeta0(a)),
            theory::Dim::Three => String::new(),
        },
        format!("ζ_eff = {:.4}", dim.zeta_eff(a, a2)),
    );
    let z = num(n.zeta_star_measured, r.zeta_star_measured);
    row(out, "ζ* (HCS plateau)", "1 / τ", &z, &zeta.0, &zeta.1);
    let sonine = format!("{a2:.4} (first Sonine)");
    row(
        out,
        "a2 (HCS plateau)",
        "1",
        &num(n.a2_hcs, r.a2_hcs),
        "",
        &sonine,
    );
    if s.engine == EngineKind::Md {
        let g = format!("g_HCS = {:.4}", dim.g_hcs(s.density, a));
        row(
            out,
            "g(σ⁺) HCS",
            "1",
            &num(n.g_contact_hcs, r.g_contact_hcs),
            "",
            &g,
        );
        let g0 = format!("g0 = {:.4}", dim.g0(s.density));
        row(
            out,
            "g(σ⁺) elastic",
            "1",
            &num(n.g_contact_elastic, r.g_contact_elastic),
            "",
            &g0,
        );
    }
    let phi = format!("{:.4}", dim.phi_mean_elastic_over_pi());
    let phi_el = num(n.phi_mean_elastic_over_pi, r.phi_mean_elastic_over_pi);
    let paper_phi = if dim == theory::Dim::Two {
        "0.59 (107°)"
    } else {
        ""
    };
    row(out, "⟨φ⟩_el / π", ONE, &phi_el, paper_phi, &phi);
    let rate = num(
        n.collision_rate_elastic_over_theory,
        r.collision_rate_elastic_over_theory,
    );
    row(out, "elastic collision rate / theory", ONE, &rate, "", "1");
    let l = format!("{:.2}", s.box_mfp / lc);
    row(out, "L / L_c", ONE, &l, "", &format!("L_c = {lc:.2} λ_H"));
    row(out, "complete", "", &v.complete.to_string(), "", "");
    out.push_str("</table>\n");
}

/// A few sentences saying what the numbers of one scene show, from the numbers alone.
pub fn reading(s: &Scene, v: &Summary, lc: f64) -> String {
    let n = &v.numbers;
    let a2 = s.dimension.a2_vne(s.restitution);
    let mut text = format!(
        "Reading: L = {:.1} λ_H is {} L_c = {lc:.1} λ_H, so the homogeneous state is {}.",
        s.box_mfp,
        if s.box_mfp < lc { "below" } else { "above" },
        if s.box_mfp < lc { "stable" } else { "unstable" }
    );
    if let Some(z) = n.zeta_star_measured {
        let zeta_eff = s.dimension.zeta_eff(s.restitution, a2);
        let _ = write!(
            text,
            " Cooling: ζ* = {:.4} against ζ_eff = {zeta_eff:.4}{}.",
            z.value,
            sigmas(z, zeta_eff)
        );
    }
    match (n.tau_st, n.tau_star) {
        (Some(st), Some(star)) => {
            let _ = write!(
                text,
                " Clusters: the plateau ends at τ_st = {:.1} and a2 peaks at τ* = {:.1}.",
                st.value, star.value
            );
        }
        (None, _) => {
            if let Some(why) = v.absent.tau_st {
                let _ = write!(text, " No τ_st: {}.", why.words());
            }
        }
        _ => {}
    }
    if !v.complete {
        text += " Some runs arrived incomplete: see the list above.";
    }
    text
}

/// `, within k SE` or `, k SE away` of a value from a reference, when its error is known.
fn sigmas(e: Est, reference: f64) -> String {
    match e.known_err() {
        Some(err) if err > 0.0 => {
            let k = (e.value - reference).abs() / err;
            if k <= 3.0 {
                format!(" (within {k:.1} SE)")
            } else {
                format!(" ({k:.1} SE away)")
            }
        }
        _ => String::new(),
    }
}
