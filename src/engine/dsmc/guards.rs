//! Where DSMC stops being a solution of the Boltzmann equation, checked at every
//! snapshot.
//!
//! Owns the three warnings (each reported once, with the tau it first fired at):
//! - **time step**: dt above [`MAX_DT_OVER_MFT`] of the local mean free time 1 / nu_l
//!   somewhere, nu_l = 2 n_l sigma sqrt(pi T_l) (2D) or 4 n_l sigma^2 sqrt(pi T_l) (3D);
//! - **cell size**: a cell side above the local mean free path somewhere,
//!   1 / (2 sqrt 2 n_l sigma) (2D) or 1 / (sqrt 2 pi n_l sigma^2) (3D) (this happens
//!   inside clusters);
//! - **few particles**: fewer than [`MIN_PER_CELL`] simulated particles per cell on
//!   average (checked once, at the start).
//!
//! "Local" means a patch of k^d collision cells holding [`PATCH_PARTICLES`] simulated
//! particles on average: n_l is its real density and T_l its temperature about its own
//! mean velocity. Single cells would do, but their Poisson noise (a cell of 8 holds 20
//! now and then) fires the guards in a homogeneous gas.
//!
//! Immediate re-collisions of a pair are counted by the collision step.

use super::dim::Dimension;
use super::params::DsmcParams;
use super::state::State;
use crate::engine::Vector;

/// Largest safe dt over the local mean free time.
pub const MAX_DT_OVER_MFT: f64 = 0.5;
/// Fewest simulated particles per cell, on average, for a sound collision sample.
pub const MIN_PER_CELL: f64 = 5.0;
/// Simulated particles per guard patch, on average (Poisson noise 10 %).
pub const PATCH_PARTICLES: f64 = 100.0;

/// The guards of one run.
#[derive(Debug, Clone)]
pub struct Guards {
    dim: Dimension,
    density: f64,
    f_n: f64,
    cell_volume: f64,
    cell_side: f64,
    spatial: bool,
    patch: usize,
    dt: Option<(f64, f64)>,
    cell: Option<(f64, f64)>,
    few: Option<f64>,
}

impl Guards {
    /// The guards of a run of `p` in `dim` on `side`^d cells.
    pub fn new(p: &DsmcParams, dim: Dimension, side: usize) -> Self {
        let cell_side = p.box_side / side as f64;
        let per_cell = p.knobs.particles as f64 / side.pow(dim.d()) as f64;
        let patch = dim.root(PATCH_PARTICLES / per_cell).ceil() as usize;
        Self {
            dim,
            density: p.density,
            f_n: dim.times_power(p.density, p.box_side) / p.knobs.particles as f64,
            cell_volume: dim.times_power(1.0, cell_side),
            cell_side,
            spatial: side > 1,
            patch: patch.clamp(1, side),
            dt: None,
            cell: None,
            few: (side > 1 && per_cell < MIN_PER_CELL).then_some(per_cell),
        }
    }

    /// Checks the state at a snapshot (scaled dt `dt`, scaled T of 1).
    pub fn check<V: Vector>(&mut self, st: &State<V>, dt: f64, tau: f64) {
        let (worst_dt, worst_cell) = if self.spatial {
            self.worst(st, dt)
        } else {
            // One cell: the local values are the global ones.
            (dt * self.dim.nu(self.density), 0.0)
        };
        if worst_dt > MAX_DT_OVER_MFT && self.dt.is_none() {
            self.dt = Some((tau, worst_dt));
        }
        if worst_cell > 1.0 && self.cell.is_none() {
            self.cell = Some((tau, worst_cell));
        }
    }

    /// The largest dt / local mean free time and cell side / local mean free path, over
    /// the patches (in cell order, axis 0 fastest; so are the cells within a patch).
    fn worst<V: Vector>(&self, st: &State<V>, dt: f64) -> (f64, f64) {
        let (side, k) = (st.cells.side, self.patch);
        let mut worst = (0.0f64, 0.0f64);
        odometer(V::D, [0; 3], [side; 3], k, |lo| {
            let hi = lo.map(|a| (a + k).min(side));
            let (n, cells, t) = patch_moments(st, lo, hi);
            if n < 2.0 {
                return;
            }
            let nl = n * self.f_n / (cells * self.cell_volume);
            let nu = self.dim.nu_coef() * nl * (std::f64::consts::PI * t).sqrt();
            worst.0 = worst.0.max(dt * nu);
            worst.1 = worst
                .1
                .max(self.cell_side * self.dim.inv_lambda_coef() * nl);
        });
        worst
    }

    /// The warnings so far, in a fixed order (few particles, time step, cell size).
    pub fn warnings(&self) -> Vec<Warning> {
        let few = self.few.map(|per_cell| Warning::FewParticles { per_cell });
        let dt = self.dt.map(|(tau, ratio)| Warning::TimeStep { tau, ratio });
        let cell = self
            .cell
            .map(|(tau, ratio)| Warning::CellSize { tau, ratio });
        [few, dt, cell].into_iter().flatten().collect()
    }
}

/// Particles, cells and temperature (about the patch's own mean velocity, scaled units)
/// of the cells `lo..hi` (per axis).
fn patch_moments<V: Vector>(st: &State<V>, lo: [usize; 3], hi: [usize; 3]) -> (f64, f64, f64) {
    let side = st.cells.side;
    let (mut n, mut sv, mut s2, mut cells) = (0.0, V::ZERO, 0.0, 0.0);
    odometer(V::D, lo, hi, 1, |c| {
        let c = (0..V::D).rev().fold(0, |acc, a| acc * side + c[a]);
        let (a, b) = (st.cells.start[c] as usize, st.cells.start[c + 1] as usize);
        cells += 1.0;
        n += (b - a) as f64;
        for q in &st.p[a..b] {
            sv += q.v;
            s2 += q.v.length_squared();
        }
    });
    let d = V::D as f64;
    let t = ((s2 - sv.length_squared() / n) / (d * (n - 1.0))).max(0.0);
    (n, cells, t)
}

/// Calls `f` with every index tuple of the first `d` axes in `lo..hi`, stepping by
/// `step`, axis 0 fastest (unused axes stay 0).
fn odometer(d: usize, lo: [usize; 3], hi: [usize; 3], step: usize, mut f: impl FnMut([usize; 3])) {
    if (0..d).any(|a| lo[a] >= hi[a]) {
        return;
    }
    let mut i = [0; 3];
    i[..d].copy_from_slice(&lo[..d]);
    loop {
        f(i);
        let mut a = 0;
        loop {
            i[a] += step;
            if i[a] < hi[a] {
                break;
            }
            i[a] = lo[a];
            a += 1;
            if a == d {
                return;
            }
        }
    }
}

/// A guard that fired, with the tau it first fired at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Warning {
    /// Fewer than [`MIN_PER_CELL`] simulated particles per cell on average.
    FewParticles {
        /// Particles per cell.
        per_cell: f64,
    },
    /// dt above [`MAX_DT_OVER_MFT`] local mean free times.
    TimeStep {
        /// When it first fired.
        tau: f64,
        /// dt over the local mean free time then.
        ratio: f64,
    },
    /// A cell side above the local mean free path.
    CellSize {
        /// When it first fired.
        tau: f64,
        /// Cell side over the local mean free path then.
        ratio: f64,
    },
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Warning::FewParticles { per_cell } => write!(
                f,
                "few particles: {per_cell:.1} simulated particles per cell on average (below {MIN_PER_CELL}); collision statistics are poor"
            ),
            Warning::TimeStep { tau, ratio } => write!(
                f,
                "time step: from tau = {tau:.1}, dt reached {ratio:.2} local mean free times in some cell (above {MAX_DT_OVER_MFT})"
            ),
            Warning::CellSize { tau, ratio } => write!(
                f,
                "cell size: from tau = {tau:.1}, a cell side reached {ratio:.2} local mean free paths (above 1)"
            ),
        }
    }
}
