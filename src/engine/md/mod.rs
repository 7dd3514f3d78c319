//! The event-driven MD engine for smooth inelastic hard disks in a periodic square box,
//! and hard spheres in a periodic cube: one core written over [`Vector`] ([`Md`] for
//! disks, [`Md3`] for spheres; "disk" below means either).
//!
//! Owns: the exact dynamics. One run is [`Md::new`] (random start) then [`Md::run`],
//! which processes events in time order until `tau_max`, a collapse, or a stop request:
//!
//! 1. pop the earliest event from the [`calendar`] (one pending event per disk: the
//!    earlier of its predicted collision and its cell exit);
//! 2. a cell exit moves the disk to the next cell of the [`cells`] grid and predicts
//!    against the 3^(d-1) cells that enter its neighbourhood (all 3^d if its stored
//!    collision candidate went stale);
//! 3. a collision whose partner changed course since the prediction is dropped and the
//!    disk re-predicted (lazy invalidation by collision counters); otherwise the pair is
//!    moved to the contact time, reported to the observer, collided
//!    ([`collide`], Eq. (1)), and both re-predicted against their 3^d blocks;
//! 4. at each snapshot boundary (`tau = k * snapshot_every`, counted in collisions) the
//!    observer gets a snapshot; the engine then checks overlaps and, when the gas has
//!    cooled enough, rescales all velocities exactly (hard-disk dynamics is scale
//!    invariant) and re-bases its clock, keeping real time and energy in two factors.
//!
//! Every `renumber_every` tau (at a snapshot) the disks' memory slots are renumbered
//! in cell order, so that neighbours in space are neighbours in memory; nothing of the
//! dynamics depends on the slots (lists keep their order, sums run in stable-id order).
//!
//! Positions are false positions (each disk carries its local time); times are epoch
//! times that restart at 0 at every rescale, so they stay small.

mod calendar;
mod cells;
mod collide;
mod epoch;
mod events;
mod init;
mod params;
mod predict;
mod report;
mod state;

pub use init::InitError;
pub use params::{MdKnobs, MdParams};
pub use report::{Collapse, EventCounts, Outcome, RunReport};

use super::{Control, Observer, Vector};
use calendar::Calendar;
use cells::Grid;
use glam::{DVec2, DVec3};
use state::Disks;

/// An MD run of hard disks.
pub type Md = MdCore<DVec2>;
/// An MD run of hard spheres.
pub type Md3 = MdCore<DVec3>;

/// One MD run in `V::D` dimensions.
pub struct MdCore<V: Vector> {
    p: MdParams,
    disks: Disks<V>,
    grid: Grid<V>,
    cal: Calendar,
    half: f64,
    /// Epoch time of the event being processed.
    now: f64,
    /// Real velocity = `scale` * scaled velocity.
    scale: f64,
    /// Real time at the start of the current epoch.
    epoch_start: f64,
    /// Scaled kinetic energy, tracked through every collision.
    ke: f64,
    /// Mean free time (epoch units), measured over the last snapshot interval.
    mft: f64,
    collisions: u64,
    /// Collision count at the last renumbering of the slots.
    renumbered_at: u64,
    warmup_collisions: u64,
    counts: EventCounts,
    tc_elastic: u64,
    max_overlap: f64,
    overlaps: u64,
    plan: epoch::SnapshotPlan,
    pos_out: Vec<V>,
    vel_out: Vec<V>,
}

impl<V: Vector> MdCore<V> {
    /// A run at its random start (positions by random sequential addition, Gaussian
    /// velocities with T(0) = 1), every disk's first event predicted.
    pub fn new(p: MdParams) -> Result<Self, InitError> {
        let (pos, vel) = init::random_start::<V>(p.particles, p.box_side, p.seed)?;
        Ok(Self::from_state(p, &pos, &vel))
    }

    /// A run from given positions (in the box, no overlaps) and velocities.
    pub fn from_state(p: MdParams, pos: &[V], vel: &[V]) -> Self {
        let n = pos.len();
        let cell = p
            .knobs
            .cell_size
            .unwrap_or_else(|| auto_cell_size(V::D, p.density_in(V::D)));
        let mut grid = Grid::new(p.box_side, cell, n);
        for (i, &r) in pos.iter().enumerate() {
            grid.insert(i as u32, grid.locate(r));
        }
        let disks = Disks::new(pos, vel);
        let ke = disks.kinetic_energy();
        let t_s = 2.0 * ke / (V::D as f64 * n as f64);
        let mut md = Self {
            p,
            disks,
            grid,
            cal: Calendar::new(n, 4 * n, 1.0),
            half: 0.5 * p.box_side,
            now: 0.0,
            scale: 1.0,
            epoch_start: 0.0,
            ke,
            mft: 1.0
                / (low_density_rate(V::D)
                    * p.density_in(V::D)
                    * (std::f64::consts::PI * t_s).sqrt()),
            collisions: 0,
            renumbered_at: 0,
            warmup_collisions: (p.warmup_tau * n as f64).round() as u64,
            counts: EventCounts::default(),
            tc_elastic: 0,
            max_overlap: 0.0,
            overlaps: 0,
            plan: epoch::SnapshotPlan::new(&p, n),
            pos_out: vec![V::ZERO; n],
            vel_out: vec![V::ZERO; n],
        };
        md.renumber();
        md.rebuild(1.0);
        md
    }

    /// Runs to the end (or a collapse, or a stop request), reporting to `obs`.
    pub fn run(&mut self, obs: &mut impl Observer<V>) -> RunReport {
        let want = obs.wants_collisions();
        if let Some(out) = self.snapshots_due(obs) {
            return self.report(out);
        }
        loop {
            let Some((i, t)) = self.cal.pop(&self.disks) else {
                return self.report(Outcome::Stalled);
            };
            self.now = t;
            let i = i as usize;
            if !self.disks.next_event(i).1 {
                self.cross(i);
                continue;
            }
            let Some(j) = self.collide_event(i, obs, want) else {
                continue;
            };
            if let Some(c) = self.collapse_check(i, j) {
                return self.report(Outcome::Collapsed(c));
            }
            if self.collisions >= self.plan.next_collisions
                && let Some(out) = self.snapshots_due(obs)
            {
                return self.report(out);
            }
        }
    }

    /// Emits every snapshot due at the current collision count; `Some` ends the run.
    fn snapshots_due(&mut self, obs: &mut impl Observer<V>) -> Option<Outcome> {
        while self.collisions >= self.plan.next_collisions {
            let control = self.snapshot(obs);
            if self.plan.advance() {
                return Some(Outcome::Completed);
            }
            if control == Control::Stop {
                return Some(Outcome::Stopped);
            }
            self.maintain();
        }
        None
    }

    /// Number of disks.
    pub fn particles(&self) -> usize {
        self.disks.len()
    }

    /// Real time now.
    pub fn time(&self) -> f64 {
        self.epoch_start + self.now / self.scale
    }

    /// Tau of the last collision.
    pub fn tau(&self) -> f64 {
        (self.collisions as f64 - self.warmup_collisions as f64) / self.disks.len() as f64
    }

    /// Real total momentum.
    pub fn momentum(&self) -> V {
        self.disks.momentum() * self.scale
    }

    /// Real total kinetic energy.
    pub fn kinetic_energy(&self) -> f64 {
        self.disks.kinetic_energy() * self.scale * self.scale
    }

    /// Cells per side of the neighbour grid.
    pub fn cells_per_side(&self) -> u32 {
        self.grid.per_side
    }

    fn report(&self, outcome: Outcome) -> RunReport {
        let n = self.disks.len() as f64;
        let d = V::D as f64;
        let mut events = self.counts;
        events.collisions = self.collisions;
        RunReport {
            outcome,
            events,
            tau: self.tau(),
            time: self.time(),
            temperature: 2.0 * self.kinetic_energy() / (d * n),
            inelastic_collisions: self.collisions.saturating_sub(self.warmup_collisions),
            tc_elastic: self.tc_elastic,
            max_overlap: self.max_overlap,
            overlaps: self.overlaps,
            bytes_per_disk: self.bytes() as f64 / n,
        }
    }

    /// Memory of the engine's per-disk state, calendar and grid, per disk.
    pub fn bytes_per_disk(&self) -> f64 {
        self.bytes() as f64 / self.disks.len() as f64
    }

    fn bytes(&self) -> usize {
        let n = self.disks.len();
        let out = 2 * n * size_of::<V>();
        n * Disks::<V>::BYTES_PER_DISK + self.grid.bytes() + self.cal.bytes() + out
    }

    /// Scaled temperature `2 K / (d N)` (m = 1).
    #[inline]
    fn temperature_scaled(&self) -> f64 {
        2.0 * self.ke / (V::D as f64 * self.disks.len() as f64)
    }
}

/// Collision frequency per particle of the dilute gas over `n sqrt(pi T)` (sigma = m
/// = 1): 2 for disks, 4 for spheres.
pub fn low_density_rate(d: usize) -> f64 {
    if d == 2 { 2.0 } else { 4.0 }
}

/// Default cell side in `d` dimensions at number density `density`: for disks about
/// 0.3 disks per cell on average (2.45 sigma at n = 0.05, 4.9 sigma at n = 0.0125);
/// for spheres [`SPHERES_PER_CELL`] a cell (1.39 sigma at n = 0.075, 2.2 sigma at
/// n = 0.0187: measured fastest, 0.16-0.29 a cell beat 0.5 by 1.3-1.5x); never below
/// one diameter.
pub fn auto_cell_size(d: usize, density: f64) -> f64 {
    if d == 2 {
        (0.3 / density).sqrt().max(1.0)
    } else {
        (SPHERES_PER_CELL / density).cbrt().max(1.0)
    }
}

/// Mean spheres per cell of the default 3D grid.
pub const SPHERES_PER_CELL: f64 = 0.2;
