//! The onset sweep: where the shear mode starts to grow and clustering sets in, against the
//! box size around the predicted critical length L_c, for MD and DSMC in 2D and 3D.
//!
//! Owns: the grid ([`grid`]: per series the box sizes, densities, particles and runs), the
//! measurement of each point (per run the shear growth rate s of [`super::shear::growth`]
//! and the clustering onset τ_cl of `sweep::onset`; per box their means over runs), the
//! fit of the measured L_c per series, `onset.csv`, `onset.json` and the reading.
//!
//! **Theory.** s⊥(L) = s∞(1 − (L_c/L)²) per unit τ, linear in 1/L². DSMC solves the
//! Boltzmann equation, so its series is compared with the dilute theory
//! (`Dim::s_perp`, `Dim::lc_over_lambda_h`); MD with Enskog's at its density
//! (`Dim::s_perp_enskog`), a2 the van Noije–Ernst value throughout.
//!
//! **Measured L_c.** Through the boxes where the mode grew (box mean of s over the runs
//! that grew, SE their spread over √runs; the regression SE of the one run when one grew),
//! the weighted least-squares line s = a + m/L² (in λ_H) gives L_c = √(−m/a); its error
//! propagates the fit's covariance of (a, m), scaled by χ²/dof when that exceeds 1. A
//! series needs two boxes with growth, a > 0 and m < 0; otherwise the reading says why.

use super::plan::{Bases, named, variant};
use super::shear::{Fit, growth};
use super::{Point, Variant};
use crate::config::{Dimension, EngineKind, Scene};
use crate::engine::dsmc::Model;
use std::fmt::Write as _;

/// The restitution of every onset scene.
pub const ALPHA: f64 = 0.9;

/// One series of the grid.
struct Spec {
    engine: EngineKind,
    dim: Dimension,
    /// Density n (σ⁻ᵈ).
    n: f64,
    /// Box sizes in units of the series' theory L_c.
    factors: &'static [f64],
    runs: u32,
    tau_max: f64,
    /// DSMC: cell side (λ_H) and simulated particles per cell.
    cell: f64,
    per_cell: f64,
}

/// The series' group name ("MD 2D", "DSMC 3D").
pub fn group(engine: EngineKind, dim: Dimension) -> String {
    format!("{} {}D", engine.as_str().to_uppercase(), dim.d())
}

/// The theory L_c/λ_H a series is compared with: Enskog at n for MD, dilute for DSMC.
pub fn lc_theory(engine: EngineKind, dim: Dimension, n: f64) -> f64 {
    let a2 = dim.a2_vne(ALPHA);
    match engine {
        EngineKind::Md => dim.lc_over_lambda_h_enskog(n, ALPHA, a2),
        EngineKind::Dsmc => dim.lc_over_lambda_h(ALPHA, a2),
    }
}

/// The theory s⊥ at L = `box_mfp` λ_H: Enskog at n for MD, dilute for DSMC.
pub fn s_theory(engine: EngineKind, dim: Dimension, n: f64, box_mfp: f64) -> f64 {
    let a2 = dim.a2_vne(ALPHA);
    match engine {
        EngineKind::Md => dim.s_perp_enskog(n, ALPHA, a2, box_mfp),
        EngineKind::Dsmc => dim.s_perp(ALPHA, a2, box_mfp),
    }
}

fn specs(quick: bool) -> Vec<Spec> {
    let spec = |engine, dim, n, factors, runs, tau_max, cell, per_cell| Spec {
        engine,
        dim,
        n,
        factors,
        runs,
        tau_max,
        cell,
        per_cell,
    };
    use {Dimension::*, EngineKind::*};
    if quick {
        return vec![
            spec(Md, Two, 0.05, &[0.8, 1.6, 2.4], 2, 100.0, 0.0, 0.0),
            spec(Dsmc, Two, 0.05, &[0.8, 1.6, 2.4], 2, 100.0, 0.5, 8.0),
            spec(Md, Three, 0.2, &[0.8, 1.4, 2.0], 1, 100.0, 0.0, 0.0),
            spec(Dsmc, Three, 0.05, &[0.8, 1.3, 1.5], 1, 100.0, 0.8, 2.0),
        ];
    }
    const F2: &[f64] = &[0.8, 1.2, 1.6, 2.4, 3.2];
    const F3: &[f64] = &[0.8, 1.2, 1.6, 2.4];
    vec![
        spec(Md, Two, 0.05, F2, 8, 150.0, 0.0, 0.0),
        spec(Dsmc, Two, 0.05, F2, 6, 150.0, 0.5, 8.0),
        spec(Md, Three, 0.2, F3, 4, 150.0, 0.0, 0.0),
        spec(Dsmc, Three, 0.05, F3, 2, 150.0, 0.8, 3.0),
    ]
}

/// The scene of one box: `base` resized to L = `box_mfp` λ_H at the spec's density.
fn scene(base: &Scene, sp: &Spec, box_mfp: f64) -> Scene {
    let group = group(sp.engine, sp.dim).replace(' ', "-").to_lowercase();
    let mut s = named(base, format!("onset-{group}-L{box_mfp:.1}"));
    s.engine = sp.engine;
    s.dimension = sp.dim;
    s.density = sp.n;
    s.box_mfp = box_mfp;
    s.box_side = sp.dim.box_side(sp.n, box_mfp);
    s.particles = sp.dim.particles_for(sp.n, box_mfp);
    s.restitution = ALPHA;
    s.runs = sp.runs;
    s.tau_max = sp.tau_max;
    s.warmup_tau = 5.0;
    s.snapshot_every = 1.0;
    s.collision_window = 5.0;
    s.md.cell_size = None;
    s.md.tc = None;
    s.full_every = 1;
    if sp.engine == EngineKind::Dsmc {
        let cells = (box_mfp / sp.cell).powi(sp.dim.d() as i32);
        s.dsmc.particles = (sp.per_cell * cells).round() as usize;
        s.dsmc.cell_size = sp.cell;
        s.dsmc.dt = 0.15;
        s.dsmc.model = Model::Spatial;
        // Reduced snapshots in 2D (per-cell sums: the analysis of full dumps would cost
        // more than the run); 3D streams cannot send them.
        if sp.dim == Dimension::Two {
            s.full_every = 1000;
        }
    }
    s
}

/// The onset sweep's variants: per series its boxes, smallest first.
pub fn grid(b: &Bases, quick: bool) -> Vec<Variant> {
    let mut v = Vec::new();
    for sp in specs(quick) {
        let base = match (sp.engine, sp.dim) {
            (EngineKind::Md, Dimension::Two) => &b.md_hcs,
            (EngineKind::Dsmc, Dimension::Two) => &b.unstable,
            (EngineKind::Md, Dimension::Three) => &b.md3,
            (EngineKind::Dsmc, Dimension::Three) => &b.dsmc3,
        };
        let lc = lc_theory(sp.engine, sp.dim, sp.n);
        for &f in sp.factors {
            let s = scene(base, &sp, f * lc);
            let n = match sp.engine {
                EngineKind::Md => s.particles,
                EngineKind::Dsmc => s.dsmc.particles,
            };
            let label = format!("L = {:.1} λ_H = {f} L_c, N = {n}", f * lc);
            v.push(variant(&group(sp.engine, sp.dim), label, f * lc, f, s));
        }
    }
    v
}

/// One box of a series: what its runs gave.
#[derive(Debug, Clone)]
pub struct Box {
    /// L/λ_H.
    pub x: f64,
    /// L over the series' theory L_c.
    pub factor: f64,
    /// Per run: the shear fit (up to its clustering onset) and its onset.
    pub runs: Vec<(Fit, Option<f64>)>,
    /// Mean s over the runs that grew, and its SE.
    pub s: Option<(f64, f64)>,
    /// Whether the runs' density contrast is measured (3D rows have none today).
    pub contrast: bool,
    /// Mean tau_cl over the runs that clustered, and its SE (0 for one run).
    pub tau_cl: Option<(f64, f64)>,
    /// Wall seconds of the box's runs.
    pub wall: f64,
    /// Per run its R(tau), rounded to 4 significant digits (for onset.json).
    pub r: Vec<Vec<(f64, f64)>>,
}

impl Box {
    /// Runs whose shear mode grew.
    pub fn grown(&self) -> usize {
        self.runs.iter().filter(|r| r.0.growth.is_some()).count()
    }
    /// Runs that clustered.
    pub fn clustered(&self) -> usize {
        self.runs.iter().filter(|r| r.1.is_some()).count()
    }
}

/// A measured L_c and how it was found.
#[derive(Debug, Clone, Copy)]
pub struct Lc {
    /// L_c/λ_H.
    pub value: f64,
    /// Its SE.
    pub err: f64,
    /// The fit's s at 1/L² = 0 (a) and slope in 1/L² (m).
    pub a: f64,
    /// The slope.
    pub m: f64,
    /// chi^2 per degree of freedom (NaN for two boxes).
    pub chi2_dof: f64,
}

/// One (engine, dimension) series.
#[derive(Debug, Clone)]
pub struct Series {
    /// "MD 2D" etc.
    pub group: String,
    /// Its engine.
    pub engine: EngineKind,
    /// Its dimension.
    pub dim: Dimension,
    /// Its density.
    pub n: f64,
    /// The boxes, smallest first.
    pub boxes: Vec<Box>,
    /// The measured L_c, or why not.
    pub lc: Result<Lc, String>,
}

impl Series {
    /// The theory L_c it is compared with.
    pub fn lc_theory(&self) -> f64 {
        lc_theory(self.engine, self.dim, self.n)
    }
}

fn mean_se(v: &[f64]) -> Option<(f64, f64)> {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    (!v.is_empty()).then(|| (m, if v.len() > 1 { sd / n.sqrt() } else { 0.0 }))
}

fn measure(p: &Point) -> Box {
    let runs: Vec<(Fit, Option<f64>)> = p
        .runs
        .iter()
        .map(|r| (growth(&r.shear, r.onset.unwrap_or(f64::INFINITY)), r.onset))
        .collect();
    let g: Vec<_> = runs.iter().filter_map(|r| r.0.growth).collect();
    let s = match g.len() {
        0 => None,
        1 => Some((g[0].s, g[0].se)),
        _ => mean_se(&g.iter().map(|g| g.s).collect::<Vec<_>>()),
    };
    let onsets: Vec<f64> = runs.iter().filter_map(|r| r.1).collect();
    Box {
        x: p.variant.x,
        factor: p.variant.y,
        s,
        contrast: p.runs.iter().any(|r| r.contrast_measured),
        tau_cl: mean_se(&onsets),
        wall: p.wall,
        runs,
        r: p.runs
            .iter()
            .map(|r| {
                let round = |v: f64| format!("{v:.4e}").parse().unwrap_or(v);
                r.shear.iter().map(|&(t, v)| (t, round(v))).collect()
            })
            .collect(),
    }
}

/// The weighted line y = a + m x through (x, y, err) with the covariance of (a, m):
/// (a, m, var a, var m, cov, chi^2, dof).
fn line(p: &[(f64, f64, f64)]) -> Option<[f64; 7]> {
    let w = |e: f64| 1.0 / (e * e);
    let (mut s, mut sx, mut sxx, mut sy, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(x, y, e) in p {
        let w = w(e);
        (s, sx, sxx, sy, sxy) = (
            s + w,
            sx + w * x,
            sxx + w * x * x,
            sy + w * y,
            sxy + w * x * y,
        );
    }
    let det = s * sxx - sx * sx;
    if p.len() < 2 || det.is_nan() || det <= 0.0 {
        return None;
    }
    let (a, m) = ((sxx * sy - sx * sxy) / det, (s * sxy - sx * sy) / det);
    let chi2: f64 = p.iter().map(|q| w(q.2) * (q.1 - a - m * q.0).powi(2)).sum();
    let dof = p.len() as f64 - 2.0;
    Some([a, m, sxx / det, s / det, -sx / det, chi2, dof])
}

/// L_c = √(−m/a) from the boxes' s (module docs).
pub fn fit_lc(boxes: &[Box]) -> Result<Lc, String> {
    let pts: Vec<(f64, f64, f64)> = boxes
        .iter()
        .filter_map(|b| b.s.filter(|s| s.1 > 0.0).map(|s| (b.x.powi(-2), s.0, s.1)))
        .collect();
    if pts.len() < 2 {
        return Err(format!(
            "{} box(es) with measured growth, 2 needed",
            pts.len()
        ));
    }
    let [a, m, va, vm, cov, chi2, dof] = line(&pts).ok_or("degenerate fit")?;
    if a <= 0.0 || m >= 0.0 {
        return Err(format!(
            "the fit s = {a:.4} + {m:.1}/L² has no positive root"
        ));
    }
    let scale = if dof > 0.0 {
        (chi2 / dof).max(1.0)
    } else {
        1.0
    };
    let l = (-m / a).sqrt();
    // L = sqrt(-m/a): dL/da = -L/(2a), dL/dm = -1/(2 a L).
    let (da, dm) = (-l / (2.0 * a), -1.0 / (2.0 * a * l));
    let var = scale * (da * da * va + dm * dm * vm + 2.0 * da * dm * cov);
    Ok(Lc {
        value: l,
        err: var.sqrt(),
        a,
        m,
        chi2_dof: if dof > 0.0 { chi2 / dof } else { f64::NAN },
    })
}

/// The series of an onset sweep's points, in grid order.
pub fn series(points: &[Point]) -> Vec<Series> {
    let mut out: Vec<Series> = Vec::new();
    for p in points {
        let b = measure(p);
        let s = &p.variant.scene;
        match out.iter_mut().find(|x| x.group == p.variant.group) {
            Some(x) => x.boxes.push(b),
            None => out.push(Series {
                group: p.variant.group.clone(),
                engine: s.engine,
                dim: s.dimension,
                n: s.density,
                boxes: vec![b],
                lc: Err(String::new()),
            }),
        }
    }
    for x in &mut out {
        x.lc = fit_lc(&x.boxes);
    }
    out
}

fn opt(v: Option<(f64, f64)>) -> String {
    v.map_or(",".into(), |(a, e)| format!("{a},{e}"))
}

/// `onset.csv`: one row per box.
pub fn csv(series: &[Series]) -> String {
    let mut s = String::from(
        "series,engine,dimension,density,box_mfp,l_over_lc_theory,runs,grown,s,s_err,\
         s_theory,clustered,contrast_measured,tau_cl,tau_cl_err,wall_s\n",
    );
    for x in series {
        for b in &x.boxes {
            let _ = writeln!(
                s,
                "{},{},{},{},{:.3},{},{},{},{},{},{},{},{},{:.1}",
                x.group,
                x.engine,
                x.dim.d(),
                x.n,
                b.x,
                b.factor,
                b.runs.len(),
                b.grown(),
                opt(b.s),
                s_theory(x.engine, x.dim, x.n, b.x),
                b.clustered(),
                b.contrast,
                opt(b.tau_cl),
                b.wall
            );
        }
    }
    s
}

/// `onset.json`: per series its theory and measured L_c and per box each run's fit.
pub fn json(series: &[Series]) -> serde_json::Value {
    let run = |(f, o): &(Fit, Option<f64>)| {
        serde_json::json!({
            "warmup_mean_r": f.warm,
            "peak_r": f.peak,
            "s": f.growth.map(|g| g.s),
            "s_regression_se": f.growth.map(|g| g.se),
            "window": f.growth.map(|g| [g.from, g.to]),
            "tau_cl": o,
        })
    };
    let one = |x: &Series| {
        let boxes: Vec<_> = x
            .boxes
            .iter()
            .map(|b| {
                serde_json::json!({
                    "box_mfp": b.x,
                    "l_over_lc_theory": b.factor,
                    "s": b.s.map(|s| s.0),
                    "s_err": b.s.map(|s| s.1),
                    "s_theory": s_theory(x.engine, x.dim, x.n, b.x),
                    "contrast_measured": b.contrast,
                    "tau_cl": b.tau_cl.map(|t| t.0),
                    "tau_cl_err": b.tau_cl.map(|t| t.1),
                    "wall_s": b.wall,
                    "runs": b.runs.iter().map(run).collect::<Vec<_>>(),
                    "r_series": b.r,
                })
            })
            .collect();
        serde_json::json!({
            "series": x.group,
            "engine": x.engine.as_str(),
            "dimension": x.dim.d(),
            "density": x.n,
            "lc_theory": x.lc_theory(),
            "lc_theory_dilute": x.dim.lc_over_lambda_h(ALPHA, x.dim.a2_vne(ALPHA)),
            "lc": x.lc.as_ref().ok().map(|l| l.value),
            "lc_err": x.lc.as_ref().ok().map(|l| l.err),
            "lc_fit_chi2_dof": x.lc.as_ref().ok().map(|l| l.chi2_dof),
            "lc_missing_because": x.lc.as_ref().err(),
            "boxes": boxes,
        })
    };
    serde_json::Value::Array(series.iter().map(one).collect())
}

/// The reading: per series its measured L_c against theory, then per box its growth and
/// clustering.
pub fn reading(points: &[Point]) -> String {
    let all = series(points);
    let mut s = String::new();
    for x in &all {
        let theory = match x.engine {
            EngineKind::Md => format!("Enskog at n = {}", x.n),
            EngineKind::Dsmc => "dilute (Boltzmann)".into(),
        };
        let wall: f64 = x.boxes.iter().map(|b| b.wall).sum();
        let measured = match &x.lc {
            Ok(l) => format!(
                "measured L_c = {:.1} ± {:.1} λ_H ({:+.1} SE from theory; fit s = {:.4} − {:.0}/(L/λ_H)²)",
                l.value,
                l.err,
                (l.value - x.lc_theory()) / l.err.max(1e-9),
                l.a,
                -l.m
            ),
            Err(why) => format!("no measured L_c: {why}"),
        };
        let _ = writeln!(
            s,
            "{}: {measured}; theory L_c = {:.2} λ_H ({theory}). {} boxes in {wall:.0} s.",
            x.group,
            x.lc_theory(),
            x.boxes.len()
        );
        for b in &x.boxes {
            let _ = writeln!(s, "{}", box_line(x, b));
        }
    }
    s
}

fn box_line(x: &Series, b: &Box) -> String {
    let st = s_theory(x.engine, x.dim, x.n, b.x);
    let grow = match b.s {
        Some((v, e)) => format!("s = {v:.4} ± {e:.4} (theory {st:.4})"),
        None => format!("no sustained growth (theory s = {st:.4})"),
    };
    let cl = if !b.contrast {
        "clustering not measured (no density contrast in these rows)".to_string()
    } else {
        match b.tau_cl {
            Some((t, e)) => format!(
                "{} of {} clustered, mean τ_cl = {t:.1} ± {e:.1}",
                b.clustered(),
                b.runs.len()
            ),
            None => format!("none of {} clustered", b.runs.len()),
        }
    };
    format!(
        "{} L = {:.1} λ_H ({} L_c): {} of {} runs grew, {grow}; {cl}.",
        x.group,
        b.x,
        b.factor,
        b.grown(),
        b.runs.len()
    )
}
