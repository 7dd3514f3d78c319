//! Bird's DSMC for the inelastic Boltzmann equation of smooth hard disks (2D) and
//! spheres (3D), written once over the dimension's vector type ([`Vector`]):
//! [`Dsmc`] = `DsmcCore<DVec2>`, [`Dsmc3`] = `DsmcCore<DVec3>`.
//!
//! Owns: the time-stepping loop (stream and sort, collide per cell in parallel
//! (`pass`), rescale), the exact scaling for the cooling, the warm-up, snapshots and
//! collision reports through [`Observer`], and the guards for where DSMC fails
//! ([`guards`]). What changes with the dimension is in `dim` ([`Dimension`]).
//!
//! - **Units.** sigma = 1, m = 1, T(0) = 1 (kinetic energy d/2 per particle). A
//!   simulated particle stands for F_N = n L^d / N_sim real ones; the collision
//!   cross-section is 2 sigma for a disk, pi sigma^2 for a sphere.
//! - **Scaling.** Velocities are kept at a scaled temperature of 1: after each step the
//!   energy the collisions removed (known exactly) gives the factor that brings T back
//!   to 1, applied in the next streaming pass; the real velocity scale accumulates it.
//!   The Boltzmann equation of hard disks or spheres is invariant under v -> c v,
//!   t -> t / c, so this is exact, and g_max stays stationary in scaled units.
//! - **Time.** dt is `knobs.dt` mean free times at the current temperature; real time
//!   accumulates dt / (velocity scale). tau counts binary collisions / N_sim, as in MD.
//!   Snapshots fall at the first step end at or after tau = k * snapshot_every (their
//!   exact tau is reported).
//! - **Determinism.** Each chunk of cells draws from its own stream, seeded by the run
//!   seed, the step and the chunk; chunk results are combined in chunk order. Output
//!   depends on the seed only, not on the number of threads. For d = 2 the generic code
//!   does the float operations and random draws of the 2D-only engine it replaced, in
//!   the same order (a test pins its output bit for bit).

mod collide;
mod dim;
pub mod guards;
mod params;
mod pass;
mod state;

pub use dim::Dimension;
pub use guards::Warning;
pub use params::{DsmcKnobs, DsmcParams, Model};

use super::{CollisionRecord, Control, Observer, Snapshot, Vector};
use glam::{DVec2, DVec3};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use state::State;

/// DSMC of hard disks (2D).
pub type Dsmc = DsmcCore<DVec2>;
/// DSMC of hard spheres (3D).
pub type Dsmc3 = DsmcCore<DVec3>;

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Reached `tau_max`.
    Completed,
    /// The observer asked to stop.
    Stopped,
}

/// What a finished run reports.
#[derive(Debug, Clone, PartialEq)]
pub struct DsmcReport {
    /// How it ended.
    pub outcome: Outcome,
    /// The model used and why.
    pub model: (Model, String),
    /// Cells per side (1 for the homogeneous model).
    pub cells_per_side: usize,
    /// Binary collisions.
    pub collisions: u64,
    /// Time steps.
    pub steps: u64,
    /// Tau reached.
    pub tau: f64,
    /// Real time at the end.
    pub time: f64,
    /// Real temperature at the end.
    pub temperature: f64,
    /// Collisions of a pair whose members had last collided with each other.
    pub recollisions: u64,
    /// Guard warnings (each kind once, with the tau it first fired at).
    pub warnings: Vec<guards::Warning>,
}

/// One DSMC run in the dimension of `V` (`DVec2` disks, `DVec3` spheres).
pub struct DsmcCore<V: Vector> {
    p: DsmcParams,
    dim: Dimension,
    model: (Model, String),
    st: State<V>,
    gmax: Vec<f64>,
    carry: Vec<f64>,
    n: f64,
    /// Scaled kinetic energy at scaled T = 1, N d / 2.
    e1: f64,
    /// Real velocity = vscale * scaled velocity.
    vscale: f64,
    /// Factor still to apply to the scaled velocities.
    pending: f64,
    time: f64,
    collisions: u64,
    switch: Option<u64>,
    steps: u64,
    recollisions: u64,
    guards: guards::Guards,
}

/// Uniform fixed-point positions (units of L / 2^32), axis by axis per particle.
fn uniform_positions<V: Vector>(rng: &mut Xoshiro256PlusPlus, n: usize) -> Vec<V::Fixed> {
    (0..n)
        .map(|_| {
            let mut x = V::Fixed::default();
            for c in x.as_mut() {
                *c = (rng.next_u64() >> 32) as u32;
            }
            x
        })
        .collect()
}

impl<V: Vector> DsmcCore<V> {
    /// A run from a random start: uniform positions, Maxwellian velocities at T = 1.
    pub fn new(p: DsmcParams) -> Self {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(p.seed);
        let n = p.knobs.particles;
        let pos = uniform_positions::<V>(&mut rng, n);
        let vel = super::maxwellian::<V>(&mut rng, n);
        Self::from_state(p, &pos, &vel)
    }

    /// A run from uniform random positions and the given velocities (scaled to T = 1,
    /// kinetic energy d/2 per particle; their number sets N).
    pub fn with_velocities(p: DsmcParams, vel: &[V]) -> Self {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(p.seed);
        let pos = uniform_positions::<V>(&mut rng, vel.len());
        let e: f64 = vel.iter().map(|v| 0.5 * v.length_squared()).sum::<f64>() / vel.len() as f64;
        let t = e / half_d::<V>();
        let vel: Vec<V> = vel.iter().map(|v| *v / t.sqrt()).collect();
        let p = DsmcParams {
            knobs: DsmcKnobs {
                particles: vel.len(),
                ..p.knobs
            },
            ..p
        };
        Self::from_state(p, &pos, &vel)
    }

    fn from_state(p: DsmcParams, pos: &[V::Fixed], vel: &[V]) -> Self {
        let n = pos.len();
        let dim = Dimension::of::<V>();
        let model = p.model_in(dim);
        let side = match model.0 {
            Model::Spatial => p.cells_per_side_in(dim),
            _ => 1,
        };
        let st = State::new(pos, vel, side, p.box_side);
        let cells = st.cells.count();
        Self {
            guards: guards::Guards::new(&p, dim, side),
            p,
            dim,
            model,
            st,
            gmax: vec![6.0; cells],
            carry: vec![0.0; cells],
            n: n as f64,
            e1: n as f64 * half_d::<V>(),
            vscale: 1.0,
            pending: 1.0,
            time: 0.0,
            collisions: 0,
            switch: if p.warmup_tau > 0.0 { None } else { Some(0) },
            steps: 0,
            recollisions: 0,
        }
    }

    /// The model used and why.
    pub fn model(&self) -> &(Model, String) {
        &self.model
    }

    /// The dimension of the run.
    pub fn dimension(&self) -> Dimension {
        self.dim
    }

    /// Scaled time step: `knobs.dt` mean free times at scaled T = 1.
    fn dt(&self) -> f64 {
        self.p.knobs.dt / self.dim.nu(self.p.density)
    }

    /// Tau now: collisions since the switch (or, in the warm-up, relative to the planned
    /// switch) over N.
    fn tau(&self) -> f64 {
        match self.switch {
            Some(c) => (self.collisions - c) as f64 / self.n,
            None => self.collisions as f64 / self.n - self.p.warmup_tau,
        }
    }

    /// Runs to `tau_max` (or until the observer stops it).
    pub fn run(&mut self, obs: &mut impl Observer<V>) -> DsmcReport {
        let every = self.p.snapshot_every;
        let mut next = -(self.p.warmup_tau / every).round() as i64;
        let end = (self.p.tau_max / every).round() as i64;
        loop {
            while self.tau() >= next as f64 * every - 1e-12 && next <= end {
                if self.snapshot(next, obs) == Control::Stop {
                    return self.report(Outcome::Stopped);
                }
                next += 1;
            }
            if next > end {
                return self.report(Outcome::Completed);
            }
            self.step(obs);
        }
    }

    fn step(&mut self, obs: &mut impl Observer<V>) {
        let dt = self.dt();
        let alpha = if self.switch.is_some() {
            self.p.restitution
        } else {
            1.0
        };
        let spatial = self.model.0 == Model::Spatial;
        let (outs, counts, ranges) = self.collide_and_stream(dt, alpha, obs.wants_collisions());
        let t_mid = self.time + 0.5 * dt / self.vscale;
        let mut loss = 0.0;
        for out in &outs {
            for h in &out.hits {
                self.collisions += 1;
                obs.on_collision(&self.record(h, t_mid, alpha));
            }
            if out.hits.is_empty() {
                self.collisions += out.collisions;
            }
            loss += out.loss;
            self.recollisions += out.recollisions;
        }
        self.time += dt / self.vscale;
        self.steps += 1;
        // Scaled T was 1 at the step start: rescale back to 1 while sorting (or at once,
        // for the homogeneous model).
        let t_s = 1.0 - loss / self.e1;
        let f = 1.0 / t_s.sqrt();
        self.vscale *= t_s.sqrt();
        if spatial {
            self.st.scatter(counts, &ranges, f);
        } else {
            self.st.scale_velocities(f);
        }
        if self.switch.is_none() && self.tau() >= 0.0 {
            self.switch = Some(self.collisions);
        }
    }

    /// Collides every cell and (spatial model) streams every particle ([`pass::run`]).
    fn collide_and_stream(&mut self, dt: f64, alpha: f64, record: bool) -> pass::Pass<V> {
        let volume = (self.p.box_side / self.st.cells.side as f64).powi(V::D as i32);
        let f_n = self.dim.times_power(self.p.density, self.p.box_side) / self.n;
        let k = pass::PassConst {
            coef: 0.5 * f_n * self.dim.cross_section() * dt / volume,
            alpha,
            seed: self.p.seed,
            step: self.steps,
            record,
            spatial: self.model.0 == Model::Spatial,
            units: dt * self.st.cells.units(),
        };
        pass::run(&mut self.st, &mut self.gmax, &mut self.carry, k)
    }

    fn record(&self, h: &collide::Hit<V>, time: f64, alpha: f64) -> CollisionRecord<V> {
        // v0 = sqrt(2 T) with scaled T = 2 KE / (d N) = 1.
        let v0s = std::f64::consts::SQRT_2;
        CollisionRecord {
            i: h.i,
            j: h.j,
            ci: h.vi / v0s,
            cj: h.vj / v0s,
            v0: self.vscale * v0s,
            sigma_hat: h.s,
            time,
            tau: self.tau(),
            restitution: alpha,
        }
    }

    fn snapshot(&mut self, index: i64, obs: &mut impl Observer<V>) -> Control {
        // Renormalise the stored velocities to scaled T = 1 exactly (this also removes
        // the roundoff drift of the per-step bookkeeping); the real scale absorbs it.
        let t_stored = 0.5 * self.st.sum_v2() / self.n / half_d::<V>();
        self.st.scale_velocities(1.0 / t_stored.sqrt());
        self.vscale *= self.pending * t_stored.sqrt();
        self.pending = 1.0;
        let tau = self.tau();
        self.guards.check(&self.st, self.dt(), tau);
        let (pos, vel) = self.st.by_id();
        let snap = Snapshot {
            tau,
            index,
            time: self.time,
            collisions: self.collisions,
            elastic: index <= 0,
            velocity_scale: self.vscale,
            energy_scale: self.vscale * self.vscale,
            box_side: self.p.box_side,
            pos: &pos,
            vel: &vel,
        };
        obs.on_snapshot(&snap)
    }

    fn report(&self, outcome: Outcome) -> DsmcReport {
        let t_s = 0.5 * self.st.sum_v2() / self.n / half_d::<V>() * self.pending * self.pending;
        DsmcReport {
            outcome,
            model: self.model.clone(),
            cells_per_side: self.st.cells.side,
            collisions: self.collisions,
            steps: self.steps,
            tau: self.tau(),
            time: self.time,
            temperature: t_s * self.vscale * self.vscale,
            recollisions: self.recollisions,
            warnings: self.guards.warnings(),
        }
    }

    /// Total real momentum (conserved to roundoff).
    pub fn momentum(&self) -> V {
        self.st.momentum() * self.vscale * self.pending
    }
}

/// d / 2: kinetic energy per particle at T = 1 (exactly 1 in 2D).
#[inline]
fn half_d<V: Vector>() -> f64 {
    V::D as f64 / 2.0
}

#[cfg(test)]
mod tests;
