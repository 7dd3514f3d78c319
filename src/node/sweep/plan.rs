//! The sweeps: which variants of which shipped scene each one runs.
//!
//! Owns: the parameter grids. `hcs` (the stable box): DSMC over Δt and particles,
//! MD over the number of runs and over density and N, against a converged DSMC
//! reference. `unstable` (the paper's box, L = 80 λ_H): DSMC over cell size, Δt and
//! particles, and MD over density (N = 800/n), against a converged DSMC reference.
//! `stability`: MD over α and density with and without the TC model, and DSMC over Δt
//! and cell size on the paper's box. `density`: MD and DSMC side by side at six
//! densities in the paper's box ([`DENSITIES`]). `onset`: MD and DSMC in 2D and 3D over
//! box sizes around the critical length ([`super::onset::grid`]). `--quick` keeps a corner
//! of each grid, with fewer particles and runs, for the tests.

use super::Variant;
use crate::config::{EngineKind, Scene};
use crate::engine::dsmc::Model;
use crate::theory;

/// Which sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Sweep {
    /// Stable homogeneous cooling: errors of zeta, a2 and the collision rate.
    Hcs,
    /// The unstable paper box: errors of tau*, s_n and the clustering curve.
    Unstable,
    /// Where the methods fail: MD collapse map, DSMC time step and cell size map.
    Stability,
    /// The paper's question as a curve: MD minus DSMC against density, n -> 0.
    Density,
    /// Shear growth and clustering against the box size around L_c, 2D and 3D.
    Onset,
}

impl Sweep {
    /// Its name (output folder).
    pub fn name(self) -> &'static str {
        match self {
            Sweep::Hcs => "hcs",
            Sweep::Unstable => "unstable",
            Sweep::Stability => "stability",
            Sweep::Density => "density",
            Sweep::Onset => "onset",
        }
    }
}

/// The shipped scenes the sweeps start from.
#[derive(Debug, Clone)]
pub struct Bases {
    /// `nodes/small-hcs.toml` (MD, stable box, n = 0.0125, N = 1000).
    pub md_hcs: Scene,
    /// `nodes/small-dsmc-hcs.toml` (the same box by DSMC).
    pub dsmc_hcs: Scene,
    /// `nodes/unstable-dsmc.toml` (the paper's box by DSMC, 2·10⁵ particles).
    pub unstable: Scene,
    /// `nodes/paper-md-n0.05.toml` (the paper's MD scene).
    pub paper_md: Scene,
    /// `nodes/collapse.toml` (α = 0.3, n = 0.5, N = 2000).
    pub collapse: Scene,
    /// `nodes/3d-small-hcs.toml` (MD spheres, L = 10 λ_H, n = 0.05).
    pub md3: Scene,
    /// `nodes/3d-dsmc-unstable.toml` (DSMC spheres, spatial model, cells λ_H/2).
    pub dsmc3: Scene,
}

/// A variant of `s` named `name`.
pub(super) fn named(s: &Scene, name: String) -> Scene {
    let mut s = s.clone();
    s.name = name;
    s
}

pub(super) fn variant(group: &str, label: String, x: f64, y: f64, scene: Scene) -> Variant {
    Variant {
        group: group.into(),
        label,
        x,
        y,
        scene,
    }
}

/// `s` with DSMC knobs set.
fn dsmc(s: &Scene, particles: usize, cell: f64, dt: f64, runs: u32) -> Scene {
    let mut s = named(s, format!("{}-p{particles}-c{cell}-dt{dt}", s.name));
    s.dsmc.particles = particles;
    s.dsmc.cell_size = cell;
    s.dsmc.dt = dt;
    s.runs = runs;
    // Reduced snapshots (exact per-cell sums; the same fields, T and a2): the analysis
    // of full dumps of 10^5 to 10^6 particles would cost as much as the run.
    s.full_every = 1000;
    s
}

/// `s` at density `n` with `n_disks` disks (box side √(N/n)).
fn md_at(s: &Scene, n: f64, n_disks: usize, runs: u32) -> Scene {
    let mut s = named(s, format!("{}-n{n}-N{n_disks}", s.name));
    s.density = n;
    s.particles = n_disks;
    s.box_side = (n_disks as f64 / n).sqrt();
    s.box_mfp = s.box_side / theory::lambda_h(n);
    s.runs = runs;
    s.md.cell_size = None;
    s
}

/// The variants of `sweep`; the first is the reference where the sweep has one.
pub fn variants(sweep: Sweep, b: &Bases, quick: bool) -> Vec<Variant> {
    match sweep {
        Sweep::Hcs => hcs(b, quick),
        Sweep::Unstable => unstable(b, quick),
        Sweep::Stability => stability(b, quick),
        Sweep::Density => density(b, quick),
        Sweep::Onset => super::onset::grid(b, quick),
    }
}

/// The densities of the density sweep (N = 800/n in the paper's box).
pub const DENSITIES: [f64; 6] = [0.2, 0.1, 0.05, 0.025, 0.0125, 0.00625];

/// MD in the paper's box (L = 80 lambda_H, alpha = 0.9, TC 1e-5, tau to 200) at each
/// density, each followed by DSMC of the same scene with as many simulated particles
/// (the same noise per cell, the Boltzmann limit); 10 runs each (`--quick`: the two
/// densest, 3 runs).
fn density(b: &Bases, quick: bool) -> Vec<Variant> {
    let (dens, runs): (&[f64], u32) = if quick {
        (&DENSITIES[..2], 3)
    } else {
        (&DENSITIES, 10)
    };
    let mut v = Vec::new();
    for &n in dens {
        let mut s = b.paper_md.clone();
        s.tau_max = 200.0;
        let big_n = theory::particles_for(n, s.box_mfp);
        let mut md = md_at(&s, n, big_n, runs);
        md.full_every = 1000;
        let mut d = named(&md, format!("{}-dsmc", md.name));
        d.engine = EngineKind::Dsmc;
        d.dsmc = b.unstable.dsmc;
        d.dsmc.particles = big_n;
        let label = format!("n = {n}, N = {big_n}");
        v.push(variant("MD", label.clone(), n, big_n as f64, md));
        v.push(variant("DSMC", label, n, big_n as f64, d));
    }
    v
}

fn hcs(b: &Bases, quick: bool) -> Vec<Variant> {
    let mut base = b.dsmc_hcs.clone();
    base.dsmc.model = Model::Homogeneous;
    let mut v = Vec::new();
    let (rp, rdt, rr) = if quick {
        (30_000, 0.05, 2)
    } else {
        (400_000, 0.025, 3)
    };
    let r = dsmc(&base, rp, 0.2, rdt, rr);
    v.push(variant(
        "reference",
        format!("DSMC {rp} particles, dt {rdt}"),
        rdt,
        rp as f64,
        r,
    ));
    let (dts, np): (&[f64], usize) = if quick {
        (&[0.1, 0.8], 10_000)
    } else {
        (&[0.05, 0.1, 0.2, 0.4, 0.8], 100_000)
    };
    for &dt in dts {
        let s = dsmc(&base, np, 0.2, dt, if quick { 2 } else { 3 });
        v.push(variant("DSMC dt", format!("dt = {dt}"), dt, np as f64, s));
    }
    let ns: &[usize] = if quick {
        &[1_000]
    } else {
        &[1_000, 10_000, 100_000]
    };
    for &n in ns {
        let runs = (300_000 / n).clamp(3, 20) as u32;
        let s = dsmc(&base, n, 0.2, 0.1, if quick { 2 } else { runs });
        v.push(variant(
            "DSMC particles",
            format!("{n} particles"),
            0.1,
            n as f64,
            s,
        ));
    }
    let md = &b.md_hcs;
    let runs: &[u32] = if quick { &[2] } else { &[2, 5, 10, 20] };
    for &r in runs {
        let s = md_at(md, md.density, md.particles, r);
        v.push(variant(
            "MD runs",
            format!("{r} runs"),
            f64::from(r),
            md.density,
            s,
        ));
    }
    let dens: &[(f64, usize)] = if quick {
        &[(0.2, 100)]
    } else {
        &[
            (0.0125, 3000),
            (0.05, 250),
            (0.05, 800),
            (0.2, 100),
            (0.2, 250),
        ]
    };
    for &(n, big_n) in dens {
        let runs = (20_000 / big_n).clamp(4, 40) as u32;
        let s = md_at(md, n, big_n, if quick { 2 } else { runs });
        v.push(variant(
            &format!("MD n = {n}"),
            format!("N = {big_n}"),
            big_n as f64,
            n,
            s,
        ));
    }
    v
}

fn unstable(b: &Bases, quick: bool) -> Vec<Variant> {
    let base = &b.unstable;
    let (np, runs) = (base.dsmc.particles, base.runs);
    let mut v = Vec::new();
    let r = if quick {
        dsmc(base, 100_000, 0.5, 0.15, 3)
    } else {
        dsmc(base, 1_000_000, 0.25, 0.075, 3)
    };
    let label = format!(
        "DSMC {} particles, cells {} λ, dt {}",
        r.dsmc.particles, r.dsmc.cell_size, r.dsmc.dt
    );
    v.push(variant("reference", label, r.dsmc.dt, r.dsmc.cell_size, r));
    let (cells, dts, ps): (&[f64], &[f64], &[usize]) = if quick {
        (&[4.0], &[], &[])
    } else {
        (
            &[0.25, 0.5, 1.0, 2.0, 4.0],
            &[0.05, 0.5, 1.0],
            &[50_000, 200_000, 800_000],
        )
    };
    let (qp, qr) = if quick { (100_000, 2) } else { (np, runs) };
    for &c in cells {
        let s = dsmc(base, qp, c, base.dsmc.dt, qr);
        v.push(variant(
            "DSMC cell size",
            format!("cells {c} λ"),
            c,
            qp as f64,
            s,
        ));
    }
    for &dt in dts {
        let s = dsmc(base, np, base.dsmc.cell_size, dt, runs);
        v.push(variant("DSMC dt", format!("dt = {dt}"), dt, np as f64, s));
    }
    for &p in ps {
        let s = dsmc(base, p, base.dsmc.cell_size, base.dsmc.dt, runs);
        v.push(variant(
            "DSMC particles",
            format!("{p} particles"),
            p as f64,
            np as f64,
            s,
        ));
    }
    let md_dens: &[f64] = if quick {
        &[0.2]
    } else {
        &[0.2, 0.1, 0.05, 0.025, 0.0125]
    };
    for &n in md_dens {
        let mut s = b.paper_md.clone();
        s.tau_max = base.tau_max;
        s.full_every = 1;
        let big_n = theory::particles_for(n, s.box_mfp);
        let s = md_at(&s, n, big_n, if quick { 2 } else { 3 });
        v.push(variant(
            "MD",
            format!("n = {n}, N = {big_n}"),
            n,
            big_n as f64,
            s,
        ));
    }
    v
}

fn stability(b: &Bases, quick: bool) -> Vec<Variant> {
    let mut v = Vec::new();
    let (alphas, dens): (&[f64], &[f64]) = if quick {
        (&[0.3, 0.9], &[0.5])
    } else {
        (&[0.3, 0.5, 0.7, 0.8, 0.9, 0.95], &[0.05, 0.2, 0.5])
    };
    for tc in [None, Some(1e-3)] {
        for &n in dens {
            for &a in alphas {
                let mut s = md_at(&b.collapse, n, b.collapse.particles, 1);
                s.name = format!("stab-md-a{a}-n{n}-tc{}", tc.map_or(0.0, |t| t));
                s.restitution = a;
                s.tau_max = if quick { 30.0 } else { 100.0 };
                s.md.tc = tc;
                let group = if tc.is_some() {
                    "MD, TC t_c = 1e-3"
                } else {
                    "MD, no TC"
                };
                v.push(variant(group, format!("α = {a}, n = {n}"), a, n, s));
            }
        }
    }
    let (dts, cells, p, runs): (&[f64], &[f64], usize, u32) = if quick {
        (&[0.15, 2.0], &[4.0], 30_000, 1)
    } else {
        (
            &[0.15, 0.5, 1.0, 2.0],
            &[0.5, 1.0, 2.0, 4.0],
            b.unstable.dsmc.particles,
            2,
        )
    };
    for &c in cells {
        for &dt in dts {
            let mut s = dsmc(&b.unstable, p, c, dt, runs);
            s.engine = EngineKind::Dsmc;
            if quick {
                s.tau_max = 60.0;
            }
            v.push(variant("DSMC", format!("dt = {dt}, cells {c} λ"), dt, c, s));
        }
    }
    v
}
