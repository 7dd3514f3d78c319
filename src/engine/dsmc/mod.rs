//! Bird's DSMC for the inelastic Boltzmann equation of smooth hard disks.
//!
//! Owns: the time-stepping loop (stream and sort, collide per cell in parallel,
//! rescale), the exact scaling for the cooling, the warm-up, snapshots and collision
//! reports through [`Observer`], and the guards for where DSMC fails ([`guards`]).
//!
//! - **Units.** sigma = 1, m = 1, T(0) = 1. A simulated particle stands for
//!   F_N = n L^2 / N_sim real disks; the collision cross-section of a disk is 2 sigma.
//! - **Scaling.** Velocities are kept at a scaled temperature of 1: after each step the
//!   energy the collisions removed (known exactly) gives the factor that brings T back
//!   to 1, applied in the next streaming pass; the real velocity scale accumulates it.
//!   The Boltzmann equation of hard disks is invariant under v -> c v, t -> t / c, so
//!   this is exact, and g_max stays stationary in scaled units.
//! - **Time.** dt is `knobs.dt` mean free times at the current temperature; real time
//!   accumulates dt / (velocity scale). tau counts binary collisions / N_sim, as in MD.
//!   Snapshots fall at the first step end at or after tau = k * snapshot_every (their
//!   exact tau is reported).
//! - **Determinism.** Each chunk of cells draws from its own stream, seeded by the run
//!   seed, the step and the chunk; chunk results are combined in chunk order. Output
//!   depends on the seed only, not on the number of threads.

mod collide;
pub mod guards;
mod params;
mod state;

pub use guards::Warning;
pub use params::{DsmcKnobs, DsmcParams, Model};

use super::{CollisionRecord, Control, Observer, Snapshot};
use collide::{Chunk, ChunkOut, StepConst};
use glam::DVec2;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use state::State;

/// Cells handled by one parallel task (fixed, so results do not depend on threads).
const CHUNK_CELLS: usize = 64;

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

/// One DSMC run.
pub struct Dsmc {
    p: DsmcParams,
    model: (Model, String),
    st: State,
    gmax: Vec<f64>,
    carry: Vec<f64>,
    n: f64,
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

impl Dsmc {
    /// A run from a random start: uniform positions, Maxwellian velocities at T = 1.
    pub fn new(p: DsmcParams) -> Self {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(p.seed);
        let n = p.knobs.particles;
        // Uniform fixed-point positions (units of L / 2^32).
        let pos: Vec<(u32, u32)> = (0..n)
            .map(|_| ((rng.next_u64() >> 32) as u32, (rng.next_u64() >> 32) as u32))
            .collect();
        let vel = super::maxwellian(&mut rng, n);
        Self::from_state(p, &pos, &vel)
    }

    /// A run from uniform random positions and the given velocities (scaled to kinetic
    /// energy 1 per particle; their number sets N).
    pub fn with_velocities(p: DsmcParams, vel: &[DVec2]) -> Self {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(p.seed);
        let pos: Vec<(u32, u32)> = vel
            .iter()
            .map(|_| ((rng.next_u64() >> 32) as u32, (rng.next_u64() >> 32) as u32))
            .collect();
        let e: f64 = vel.iter().map(|v| 0.5 * v.length_squared()).sum::<f64>() / vel.len() as f64;
        let vel: Vec<DVec2> = vel.iter().map(|v| *v / e.sqrt()).collect();
        let p = DsmcParams {
            knobs: DsmcKnobs {
                particles: vel.len(),
                ..p.knobs
            },
            ..p
        };
        Self::from_state(p, &pos, &vel)
    }

    fn from_state(p: DsmcParams, pos: &[(u32, u32)], vel: &[DVec2]) -> Self {
        let n = pos.len();
        let l = p.box_side;
        let model = p.model();
        let side = match model.0 {
            Model::Spatial => p.cells_per_side(),
            _ => 1,
        };
        let st = State::new(pos, vel, side, l);
        let cells = side * side;
        Self {
            guards: guards::Guards::new(&p, side),
            p,
            model,
            st,
            gmax: vec![6.0; cells],
            carry: vec![0.0; cells],
            n: n as f64,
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

    /// Scaled time step: `knobs.dt` mean free times at scaled T = 1.
    fn dt(&self) -> f64 {
        self.p.knobs.dt / (2.0 * self.p.density * std::f64::consts::PI.sqrt())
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
    pub fn run(&mut self, obs: &mut impl Observer) -> DsmcReport {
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

    fn step(&mut self, obs: &mut impl Observer) {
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
        let t_s = 1.0 - loss / self.n;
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

    /// Collides every cell and (spatial model) streams each chunk's particles right
    /// after, while they are in cache, counting them into their new cells. Chunks are
    /// grouped into one consecutive block per thread; the blocks return their chunks'
    /// results in order, their per-cell counts and their particle ranges.
    fn collide_and_stream(&mut self, dt: f64, alpha: f64, record: bool) -> Pass {
        let cells_n = self.gmax.len();
        let area = (self.p.box_side / self.st.cells.side as f64).powi(2);
        let f_n = self.p.density * self.p.box_side * self.p.box_side / self.n;
        let coef = 0.5 * f_n * 2.0 * dt / area;
        let (seed, step) = (self.p.seed, self.steps);
        let spatial = self.model.0 == Model::Spatial;
        let units = dt * self.st.cells.units();
        let grid = &self.st.cells;
        let chunks = chunks(&mut self.st.p, &grid.start, &mut self.gmax, &mut self.carry);
        let blocks = rayon::current_num_threads()
            .clamp(1, 64)
            .min(chunks.len().max(1));
        let per = chunks.len().div_ceil(blocks).max(1);
        let mut groups: Vec<Vec<(usize, Chunk<'_>)>> = Vec::new();
        for (k, c) in chunks.into_iter().enumerate() {
            if k % per == 0 {
                groups.push(Vec::with_capacity(per));
            }
            if let Some(g) = groups.last_mut() {
                g.push((k, c));
            }
        }
        let done: Vec<Block> = groups
            .into_par_iter()
            .map(|group| {
                let mut h = if spatial { vec![0u32; cells_n] } else { vec![] };
                let mut outs = Vec::with_capacity(group.len());
                let first = group.first().map_or(0, |(_, c)| c.offset);
                let mut end = first;
                for (k, mut c) in group {
                    let s = StepConst {
                        coef,
                        alpha,
                        seed: mix(seed, step, k as u64),
                        record,
                    };
                    outs.push(collide::collide(&mut c, s));
                    if spatial {
                        state::stream_block(c.p, &mut h, units, grid);
                    }
                    end = c.offset + c.p.len();
                }
                (outs, h, (first, end))
            })
            .collect();
        let mut outs = Vec::with_capacity(cells_n.div_ceil(CHUNK_CELLS));
        let (mut counts, mut ranges) = (Vec::new(), Vec::new());
        for (o, h, r) in done {
            outs.extend(o);
            counts.push(h);
            ranges.push(r);
        }
        (outs, counts, ranges)
    }

    fn record(&self, h: &collide::Hit, time: f64, alpha: f64) -> CollisionRecord {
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

    fn snapshot(&mut self, index: i64, obs: &mut impl Observer) -> Control {
        // Renormalise the stored velocities to scaled T = 1 exactly (this also removes
        // the roundoff drift of the per-step bookkeeping); the real scale absorbs it.
        let t_stored = 0.5 * self.st.sum_v2() / self.n;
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
        let t_s = 0.5 * self.st.sum_v2() / self.n * self.pending * self.pending;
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
    pub fn momentum(&self) -> DVec2 {
        self.st.momentum() * self.vscale * self.pending
    }
}

/// What one collision pass returns: the chunks' results in order, and the per-block
/// cell counts and particle ranges of the sort that follows.
type Pass = (Vec<ChunkOut>, Vec<Vec<u32>>, Vec<(usize, usize)>);

/// One block's results: its chunks' outputs, its per-cell counts, its particle range.
type Block = (Vec<ChunkOut>, Vec<u32>, (usize, usize));

/// The chunks of cells, each with its particle range, in order.
fn chunks<'a>(
    p: &'a mut [state::P],
    start: &[u32],
    gmax: &'a mut [f64],
    carry: &'a mut [f64],
) -> Vec<Chunk<'a>> {
    let cells = gmax.len();
    let (mut p, mut gmax, mut carry) = (p, gmax, carry);
    let mut out = Vec::with_capacity(cells.div_ceil(CHUNK_CELLS));
    for c0 in (0..cells).step_by(CHUNK_CELLS) {
        let c1 = (c0 + CHUNK_CELLS).min(cells);
        let a = start[c0] as usize;
        let (p0, p1) = std::mem::take(&mut p).split_at_mut(start[c1] as usize - a);
        let (g0, g1) = std::mem::take(&mut gmax).split_at_mut(c1 - c0);
        let (k0, k1) = std::mem::take(&mut carry).split_at_mut(c1 - c0);
        (p, gmax, carry) = (p1, g1, k1);
        out.push(Chunk {
            p: p0,
            offset: a,
            start: start[c0..=c1].iter().map(|&s| s as usize - a).collect(),
            gmax: g0,
            carry: k0,
        });
    }
    out
}

/// The seed of chunk `k` at step `step`.
fn mix(seed: u64, step: u64, k: u64) -> u64 {
    crate::engine::splitmix64(
        seed ^ crate::engine::splitmix64(step.wrapping_mul(0x9E37_79B9) ^ (k << 40)),
    )
}

#[cfg(test)]
mod tests;
