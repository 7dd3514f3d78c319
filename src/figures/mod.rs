//! The paper's nine figures, from run-averaged tables.
//!
//! Owns: the table of figure specifications ([`SPECS`]: stem, title, axes, legend corner,
//! builder), which curves each figure shows (run averages with +-1 SE bands) and the
//! reference lines drawn with them
//! (Haff's law with the paper's zeta*, the Sonine a2, g_HCS per MD density, the elastic
//! <phi> and P(phi)), in each dimension the tables have (3D runs: 3D Haff, Sonine a2,
//! g_HCS with Carnahan-Starling, elastic law of spheres; their fields 3 to 5 on the cubic
//! grid; a figure holding disks and spheres draws both sets of lines, each labelled 2D or
//! 3D). Several scenes and engines on one figure share its axes, as the paper overlays MD
//! and DSMC. Rendering is [`chart`]'s.
//!
//! | file | paper | shows |
//! |---|---|---|
//! | `fig1_energy` | Fig. 1 | T(tau) against Haff's law, log axis |
//! | `fig2a_a2_early`, `fig2b_a2` | Fig. 2 (a), (b) | a2, tau <= 30 and whole run |
//! | `fig3_delta` | Fig. 3 | delta / delta_el |
//! | `fig4_n_max` | Fig. 4 | n_M / n_H (symbols, dotted guide) |
//! | `fig5_delta_u` | Fig. 5 | delta_u / delta_u^el, log axis |
//! | `fig6_g_contact` | Fig. 6 | g(sigma+) per window (MD only), g_HCS lines |
//! | `fig7_gamma` | Fig. 7 | Gamma per window |
//! | `fig8_p_phi` | Fig. 8 | P(phi) at a few windows of the lowest-density MD |
//! | `fig9_phi_mean` | Fig. 9 | <phi> / pi per window |

mod captions;
pub mod chart;
pub mod maps;

pub use captions::caption;

/// The file stems of the figures, in the paper's order (those of [`SPECS`]).
pub const STEMS: [&str; 10] = {
    let mut out = [""; 10];
    let mut i = 0;
    while i < out.len() {
        out[i] = SPECS[i].stem;
        i += 1;
    }
    out
};

use crate::analysis::summary::Summary;
use crate::analysis::table::{Est, SnapshotRow, Table, WindowRow};
use crate::config::EngineKind;
use crate::theory;
use anyhow::Context;
use chart::{Chart, Corner, Mark, Series};
use std::path::Path;

/// Draws every figure of `groups` (each a table and its summary) into `dir`.
pub fn draw(dir: &Path, groups: &[(&Table, &Summary)]) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let tables: Vec<&Table> = groups.iter().map(|g| g.0).collect();
    let summaries: Vec<&Summary> = groups.iter().map(|g| g.1).collect();
    for (name, c) in charts(&tables, &summaries) {
        chart::render(&c, &dir.join(name))?;
    }
    Ok(())
}

/// What a figure's builder sees: every group's table and summary, and the run's
/// restitution and last tau (for the theory lines).
pub struct Ctx<'a> {
    tables: &'a [&'a Table],
    summaries: &'a [&'a Summary],
    alpha: f64,
    tau_end: f64,
    /// The dimensions of the tables, each once (first table's first): one set of theory
    /// lines each.
    dims: Vec<theory::Dim>,
}

impl Ctx<'_> {
    /// Each dimension with the suffix of its theory lines' labels ("" when there is one).
    fn dims(&self) -> impl Iterator<Item = (theory::Dim, &'static str)> + '_ {
        let many = self.dims.len() > 1;
        self.dims.iter().map(move |&d| {
            let tag = match (many, d) {
                (false, _) => "",
                (true, theory::Dim::Two) => " (2D)",
                (true, theory::Dim::Three) => " (3D)",
            };
            (d, tag)
        })
    }
}

/// A table's dimension.
fn dim_of(t: &Table) -> theory::Dim {
    t.start
        .as_ref()
        .and_then(|s| theory::Dim::from_d(usize::from(s.dimension)))
        .unwrap_or_default()
}

/// One figure: its file stem, text, axes, where the legend goes (the corner its curves
/// leave free) and the function building its curves.
pub struct Spec {
    /// File stem.
    pub stem: &'static str,
    /// Title.
    pub title: &'static str,
    /// X axis label.
    pub x: &'static str,
    /// Y axis label.
    pub y: &'static str,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// X range, if not the data's.
    pub x_range: Option<(f64, f64)>,
    /// Legend corner.
    pub legend: Corner,
    /// The curves.
    pub build: fn(&Ctx<'_>) -> Vec<Series>,
}

const TAU: &str = "τ (binary collisions / N)";

/// A figure of the paper's kind: tau on x, no x range.
const fn spec(
    stem: &'static str,
    title: &'static str,
    y: &'static str,
    log_y: bool,
    legend: Corner,
    build: fn(&Ctx<'_>) -> Vec<Series>,
) -> Spec {
    Spec {
        stem,
        title,
        x: TAU,
        y,
        log_y,
        x_range: None,
        legend,
        build,
    }
}

/// The paper's figures, in its order.
pub const SPECS: [Spec; 10] = [
    spec(
        "fig1_energy",
        "Kinetic energy per particle",
        "T / T(0)",
        true,
        Corner::UpperRight,
        energy,
    ),
    Spec {
        x_range: Some((0.0, 30.0)),
        ..spec(
            "fig2a_a2_early",
            "a2, early evolution",
            "a2",
            false,
            Corner::LowerLeft,
            a2,
        )
    },
    spec(
        "fig2b_a2",
        "a2, whole run",
        "a2",
        false,
        Corner::LowerLeft,
        a2,
    ),
    spec(
        "fig3_delta",
        "Density fluctuations",
        "delta / delta_el",
        false,
        Corner::UpperLeft,
        |c| snap(c, |r| r.delta_over_el, Mark::Band),
    ),
    spec(
        "fig4_n_max",
        "Maximum cell density",
        "n_M / n_H",
        false,
        Corner::UpperLeft,
        |c| snap(c, |r| r.n_max, Mark::Dots),
    ),
    spec(
        "fig5_delta_u",
        "Velocity-field fluctuations",
        "delta_u / delta_u^el",
        true,
        Corner::UpperLeft,
        |c| snap(c, |r| r.delta_u_over_el, Mark::Band),
    ),
    spec(
        "fig6_g_contact",
        "Pair correlation at contact",
        "g(sigma+)",
        false,
        Corner::UpperLeft,
        g_contact,
    ),
    spec(
        "fig7_gamma",
        "Velocity correlation at collision",
        "Gamma",
        false,
        Corner::UpperLeft,
        |c| windows(c.tables, |w| w.gamma),
    ),
    Spec {
        x: "phi / pi",
        ..spec(
            "fig8_p_phi",
            "P(phi) of the lowest-density MD",
            "P(phi) per radian",
            false,
            Corner::UpperLeft,
            p_phi,
        )
    },
    spec(
        "fig9_phi_mean",
        "Mean angle between colliding velocities",
        "<phi> / pi",
        false,
        Corner::LowerLeft,
        phi_mean,
    ),
];

/// The charts, by file stem.
pub fn charts(t: &[&Table], summaries: &[&Summary]) -> Vec<(&'static str, Chart)> {
    let ctx = Ctx {
        tables: t,
        summaries,
        alpha: t
            .iter()
            .find_map(|x| x.start.as_ref())
            .map_or(0.9, |s| s.restitution),
        tau_end: t
            .iter()
            .filter_map(|x| x.snapshots.last())
            .map(|r| r.tau)
            .fold(0.0, f64::max),
        dims: t.iter().fold(Vec::new(), |mut v, x| {
            if !v.contains(&dim_of(x)) {
                v.push(dim_of(x));
            }
            v
        }),
    };
    SPECS
        .iter()
        .map(|sp| {
            let chart = Chart {
                title: sp.title.into(),
                x: sp.x.into(),
                y: sp.y.into(),
                log_y: sp.log_y,
                log_x: false,
                x_range: sp.x_range,
                series: (sp.build)(&ctx),
                legend: sp.legend,
            };
            (sp.stem, chart)
        })
        .collect()
}

/// One curve per table of a per-snapshot value (tau >= 0), with its error.
fn snap(c: &Ctx<'_>, f: fn(&SnapshotRow) -> Est, mark: Mark) -> Vec<Series> {
    c.tables
        .iter()
        .enumerate()
        .map(|(k, x)| Series {
            label: label(x),
            points: x
                .snapshots
                .iter()
                .filter(|r| r.tau >= 0.0)
                .map(|r| (r.tau, f(r).value, f(r).err_or_zero()))
                .collect(),
            mark,
            color: k,
        })
        .collect()
}

/// Fig. 1: T with its band, and Haff's law with the paper's zeta*.
fn energy(c: &Ctx<'_>) -> Vec<Series> {
    let mut s = snap(c, |r| r.temperature, Mark::Band);
    for (k, (dim, tag)) in c.dims().enumerate() {
        let z = dim.zeta0(c.alpha);
        s.push(Series {
            label: format!("Haff, zeta* = {z:.4}{tag}"),
            points: (0..=100)
                .map(|i| {
                    let tau = c.tau_end * f64::from(i) / 100.0;
                    (tau, theory::haff_temperature(tau, z), 0.0)
                })
                .collect(),
            mark: Mark::Dashed,
            color: 5 + k,
        });
    }
    s
}

/// Fig. 2: a2 with its band, and the first-Sonine value.
fn a2(c: &Ctx<'_>) -> Vec<Series> {
    let mut s = snap(c, |r| r.a2, Mark::Band);
    for (dim, tag) in c.dims() {
        let v = dim.a2_vne(c.alpha);
        s.push(flat(
            &format!("Sonine a2 (van Noije-Ernst) = {v:.4}{tag}"),
            v,
            (0.0, c.tau_end),
        ));
    }
    s
}

/// The scene's density (from the run's metadata: DSMC's simulated particles per area
/// differ from it), else N / L^2.
fn density(t: &Table) -> Option<f64> {
    let s = t.start.as_ref()?;
    let l = s.box_side;
    let volume = if s.dimension == 3 { l * l * l } else { l * l };
    t.meta.density().or(Some(f64::from(s.particles) / volume))
}

/// "MD, n = 0.05": the engine and the density ("MD 3D, n = 0.05" for spheres).
fn label(t: &Table) -> String {
    let d = if dim_of(t) == theory::Dim::Three {
        " 3D"
    } else {
        ""
    };
    match density(t) {
        Some(n) => format!("{}{d}, n = {}", t.engine.to_uppercase(), short(n)),
        None => format!("{} {}", t.scene, t.engine),
    }
}

/// A number with at most four significant digits and no trailing zeros.
fn short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (3.0 - v.abs().log10().floor()).clamp(0.0, 12.0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').into()
    } else {
        s
    }
}

fn flat(label: &str, y: f64, (x0, x1): (f64, f64)) -> Series {
    Series {
        label: label.into(),
        // Many points, so that a chart clipped to part of the range still draws it.
        points: (0..=200)
            .map(|i| (x0 + (x1 - x0) * f64::from(i) / 200.0, y, 0.0))
            .collect(),
        mark: Mark::Dashed,
        color: 5,
    }
}

/// The centre tau of a window.
fn centre(t: &Table, w: &WindowRow) -> f64 {
    w.tau + t.start.as_ref().map_or(5.0, |s| s.collision_window) / 2.0
}

/// One error-dot series per table of a per-window value (inelastic windows only).
fn windows(t: &[&Table], f: fn(&WindowRow) -> Est) -> Vec<Series> {
    t.iter()
        .enumerate()
        .map(|(k, x)| Series {
            label: label(x),
            points: x
                .windows
                .iter()
                .filter(|w| w.tau >= 0.0)
                .map(|w| (centre(x, w), f(w).value, f(w).err_or_zero()))
                .collect(),
            mark: Mark::ErrorDots,
            color: k,
        })
        .collect()
}

/// Fig. 6: g(sigma+) of the MD tables, with g_HCS at each MD density.
fn g_contact(c: &Ctx<'_>) -> Vec<Series> {
    let t = c.tables;
    let md: Vec<&Table> = t
        .iter()
        .copied()
        .filter(|x| EngineKind::named(&x.engine) == Some(EngineKind::Md))
        .collect();
    let mut s = windows(&md, |w| w.g_contact);
    let end = md
        .iter()
        .filter_map(|x| x.windows.last().map(|w| centre(x, w)))
        .fold(0.0, f64::max);
    for x in &md {
        if let (Some(n), Some(st)) = (density(x), &x.start) {
            let g = theory::Dim::from_d(usize::from(st.dimension))
                .unwrap_or_default()
                .g_hcs(n, st.restitution);
            s.push(flat(
                &format!("g_HCS = {g:.4} (n = {})", short(n)),
                g,
                (0.0, end),
            ));
        }
    }
    s
}

/// Fig. 9: <phi>/pi per window, with the elastic value.
fn phi_mean(c: &Ctx<'_>) -> Vec<Series> {
    let t = c.tables;
    let mut s = windows(t, |w| w.phi_mean_over_pi);
    let end = t
        .iter()
        .filter_map(|x| x.windows.last().map(|w| centre(x, w)))
        .fold(0.0, f64::max);
    for (dim, tag) in c.dims() {
        let el = dim.phi_mean_elastic_over_pi();
        s.push(flat(&format!("elastic, {el:.4}{tag}"), el, (0.0, end)));
    }
    s
}

/// Fig. 8: P(phi) of the lowest-density MD table (or the first table) at the last
/// elastic window and at the windows holding tau_st, tau*, the middle and the end of
/// the rest of the run, with the elastic theory.
fn p_phi(c: &Ctx<'_>) -> Vec<Series> {
    let (t, summaries) = (c.tables, c.summaries);
    let pick = (0..t.len())
        .filter(|&k| EngineKind::named(&t[k].engine) == Some(EngineKind::Md))
        .min_by(|&a, &b| {
            let d = |k: usize| density(t[k]).unwrap_or(1.0);
            d(a).total_cmp(&d(b))
        })
        .or((!t.is_empty()).then_some(0));
    let mut s = Vec::new();
    if let Some(k) = pick {
        let x = t[k];
        let el = x.windows.iter().rev().find(|w| w.tau < 0.0);
        let cool: Vec<&WindowRow> = x.windows.iter().filter(|w| w.tau >= 0.0).collect();
        let mut chosen: Vec<&WindowRow> = el.into_iter().collect();
        if let (Some(first), Some(last)) = (cool.first(), cool.last()) {
            let sm = summaries.get(k);
            let star = sm.and_then(|v| v.numbers.tau_star).map(|e| e.value);
            let st = sm.and_then(|v| v.numbers.tau_st).map(|e| e.value);
            let from = star.unwrap_or(first.tau);
            let mut times: Vec<f64> = [st, star].into_iter().flatten().collect();
            times.extend([(from + last.tau) / 2.0, last.tau]);
            for tau in times {
                let w = cool.iter().rev().find(|w| w.tau <= tau).unwrap_or(first);
                if !chosen.iter().any(|c| c.tau == w.tau) {
                    chosen.push(w);
                }
            }
        }
        let dt = x.start.as_ref().map_or(5.0, |st| st.collision_window);
        for (k, w) in chosen.into_iter().enumerate() {
            let bins = w.p_phi.len() as f64;
            s.push(Series {
                label: format!("tau in [{}, {})", short(w.tau), short(w.tau + dt)),
                points: w
                    .p_phi
                    .iter()
                    .enumerate()
                    .map(|(b, &p)| ((b as f64 + 0.5) / bins, p, 0.0))
                    .collect(),
                mark: Mark::Line,
                color: k,
            });
        }
        let dim = dim_of(x);
        s.push(Series {
            label: "elastic theory".into(),
            points: (0..=100)
                .map(|i| {
                    let f = f64::from(i) / 100.0;
                    (f, dim.p_phi_elastic(f * std::f64::consts::PI), 0.0)
                })
                .collect(),
            mark: Mark::Dashed,
            color: 5,
        });
    }
    s
}
