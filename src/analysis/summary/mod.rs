//! Averages over the runs of one scene and engine, and the derived numbers of the paper.
//!
//! Owns: `summary.json` and the rules behind each number (errors are standard errors
//! of the mean over runs unless said otherwise; a number that does not apply is `null`,
//! never invented). tau\*, tau_st and s_n follow the rules in [`super::derived`].
//! - **HCS plateau**: tau in [5, tau_st] (the first 5 tau relax the elastic start), or
//!   [5, end] when the gas stayed homogeneous (its contrast above the warm-up noise
//!   floor never reached [`super::derived::CONTRAST`], [`super::derived::clustered`]);
//!   when it clustered but no tau_st was found, there is
//!   no plateau, and `a2_hcs`, `zeta_star_measured`, `g_contact_hcs` are null.
//! - `a2_hcs`: per run, the mean a2 over the plateau; `zeta_star_measured`: per run, the
//!   least-squares slope of ln T against tau over the plateau, divided by -2.
//! - `t_over_haff_at_tau_star` (and `_at_tau_st`): per run, T at the snapshot nearest
//!   tau\* over exp(-2 zeta* tau) with the paper's zeta* = (2+d)/(4d)(1 - alpha^2); the
//!   `_sonine` siblings use zeta_eff (first Sonine, per actual collision); the
//!   `_granular` and `_granular_sonine` ones use the granular temperature (each cell's
//!   mean flow removed on the 30 x 30 grid) relative to its value at tau = 0.
//! - Elastic references: windows with tau < 0 (`g_contact_elastic`,
//!   `phi_mean_elastic_over_pi`, `collision_rate_elastic_over_theory` against Enskog's
//!   2 n sigma g0 sqrt(pi T) with Henderson's g0 for MD, g0 = 1 for DSMC);
//!   `g_contact_hcs`: windows inside the plateau.
//! - **3D runs** (spheres): the same numbers in their 3D forms (Haff's zeta* = (1 -
//!   alpha^2)/3 per collision, Carnahan-Starling's g0, Enskog's 4 n sigma^2 g0 sqrt(pi
//!   T), box_mfp = L / lambda_H with lambda_H = 1/(sqrt(2) pi n)); the fields behind
//!   tau\*, tau_st, s_n and the T/T_Haff at them on the cubic grid of
//!   [`super::fields::grid_side_3d`], by the same rules.

mod schema;

pub use schema::{Absent, Numbers, Reasons, Summary, Windows};

use super::run::RunAnalysis;
use super::stats::Est;
use crate::config::EngineKind;
use crate::theory;

pub use super::stats::slope;

/// `summary.json` of the runs of one scene and engine.
pub fn summary(scene: &str, engine: &str, runs: &[&RunAnalysis]) -> Summary {
    let Some((start, meta)) = runs
        .iter()
        .find_map(|r| r.start.as_ref().map(|s| (s, &r.meta)))
    else {
        return Summary {
            scene: scene.into(),
            engine: engine.into(),
            missing: vec!["run_start".into()],
            absent: Reasons::of(&Numbers::default(), |_| Absent::NoRuns),
            ..Summary::default()
        };
    };
    let (n, l, alpha) = (
        f64::from(start.particles),
        start.box_side,
        start.restitution,
    );
    let dim = theory::Dim::from_d(usize::from(start.dimension)).unwrap_or_default();
    let spheres = dim == theory::Dim::Three;
    // The scene's density: for DSMC the simulated particles per area differ from it.
    let density = meta.density().unwrap_or(if spheres {
        n / (l * l * l)
    } else {
        n / (l * l)
    });
    let dtau = start.collision_window;
    let derived = super::derived::report::derive(runs, dtau, alpha, dim);
    let tau_st = derived.times.st;
    // The plateau: [5, tau_st]; [5, end] if the gas never clustered; none at all if it
    // clustered but no tau_st was found (never an average over the clustered regime).
    let plateau_end = match tau_st {
        Some(t) => Some(t),
        None if super::derived::clustered(runs) => None,
        None => Some(f64::INFINITY),
    };
    let end = plateau_end.unwrap_or(f64::NEG_INFINITY);
    let in_plateau = |t: f64| t >= 5.0 && t <= end;
    let per_run = |f: &dyn Fn(&RunAnalysis) -> Option<f64>| -> Vec<f64> {
        runs.iter().filter_map(|r| f(r)).collect()
    };
    let a2_hcs = Est::of(&per_run(&|r| {
        let v: Vec<f64> = r
            .rows
            .values()
            .filter(|x| in_plateau(x.tau))
            .map(|x| x.stats.a2)
            .collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    }));
    let zeta = Est::of(&per_run(&|r| {
        let (t, y): (Vec<f64>, Vec<f64>) = r
            .rows
            .values()
            .filter(|x| in_plateau(x.tau))
            .map(|x| (x.tau, x.stats.temperature.ln()))
            .unzip();
        slope(&t, &y).map(|s| -0.5 * s)
    }));
    let md = EngineKind::named(engine) == Some(EngineKind::Md);
    let g0 = if md { dim.g0(density) } else { 1.0 };
    let win_mean = |pick: &dyn Fn(f64) -> bool,
                    f: &dyn Fn(&super::run::Window, &RunAnalysis) -> f64| {
        Est::of(&per_run(&|r| {
            let v: Vec<f64> = r
                .windows()
                .iter()
                .filter(|w| pick(w.tau))
                .map(|w| f(w, r))
                .collect();
            (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
        }))
    };
    let elastic = |t: f64| t < 0.0;
    let g_el = win_mean(&elastic, &|w, _| w.stats.g_contact);
    let g_hcs = win_mean(
        &|t| in_plateau(t) && in_plateau(t + start.collision_window),
        &|w, _| w.stats.g_contact,
    );
    let phi_el = win_mean(&elastic, &|w, _| w.stats.phi_mean_over_pi);
    let rate = win_mean(&elastic, &|w, r| {
        let temp = r
            .rows
            .values()
            .find(|x| x.tau >= w.tau)
            .map_or(1.0, |x| x.stats.temperature);
        // Enskog's rate: 2 n sigma g0 sqrt(pi T) (disks), 4 n sigma^2 g0 sqrt(pi T) (spheres).
        let surface = if spheres { 4.0 } else { 2.0 };
        w.rate / (surface * density * g0 * (std::f64::consts::PI * temp).sqrt())
    });
    let missing: Vec<String> = runs
        .iter()
        .filter_map(|r| {
            r.audit.verdict().err().map(|e| {
                let run = r.start.as_ref().map_or(0, |s| s.run);
                let gaps: Vec<String> = r
                    .lacking()
                    .iter()
                    .map(|(a, b)| format!("{a}..{b}"))
                    .collect();
                let e = if gaps.is_empty() {
                    e
                } else {
                    format!("{e}; lacks the snapshots at tau {}", gaps.join(", "))
                };
                match (r.lost, r.rows.values().next_back()) {
                    (true, Some(last)) => {
                        format!(
                            "run {run}: engine gone at tau {:.2} before its run end; {e}",
                            last.tau
                        )
                    }
                    (true, None) => {
                        format!("run {run}: engine gone before its first snapshot; {e}")
                    }
                    _ => format!("run {run}: {e}"),
                }
            })
        })
        .collect();
    let md_only = |e: Option<Est>| if md { e } else { None };
    let mut numbers = Numbers {
        a2_hcs,
        zeta_star_measured: zeta,
        phi_mean_elastic_over_pi: phi_el,
        g_contact_elastic: md_only(g_el),
        g_contact_hcs: md_only(g_hcs),
        collision_rate_elastic_over_theory: rate,
        ..Numbers::default()
    };
    let mut windows = Windows {
        hcs_plateau: plateau_end.map(|e| [Some(5.0), e.is_finite().then_some(e)]),
        ..Windows::default()
    };
    derived.fill(&mut numbers, &mut windows);
    let why = Why {
        clustered: super::derived::clustered(runs),
        md,
    };
    let absent = Reasons::of(&numbers, |k| why.of(k));
    Summary {
        scene: scene.into(),
        engine: engine.into(),
        particles: Some(start.particles),
        runs: runs.len(),
        alpha: Some(alpha),
        density: Some(density),
        box_mfp: Some(if spheres {
            l / dim.lambda_h(density)
        } else {
            l * 2.0 * 2f64.sqrt() * density
        }),
        numbers,
        tau_star_rise_se: derived.times.rise_se.filter(|r| r.is_finite()),
        windows,
        complete: missing.is_empty(),
        missing,
        absent,
    }
}

/// What decides why a number is absent.
struct Why {
    clustered: bool,
    md: bool,
}

impl Why {
    /// The reason number `key` of [`Numbers`] is absent.
    fn of(&self, key: &str) -> Absent {
        let of_clustering = ["tau_st", "tau_star", "a2_max", "s_n", "t_over_haff"];
        if key.starts_with("g_contact") && !self.md {
            Absent::MdOnly
        } else if of_clustering.iter().any(|p| key.starts_with(p)) {
            match self.clustered {
                false => Absent::NoClustering,
                true => Absent::NotFound,
            }
        } else {
            Absent::WindowNotReached
        }
    }
}
