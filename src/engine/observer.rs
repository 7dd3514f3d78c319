//! The observer interface: what an engine tells the outside world, and nothing more.
//!
//! An engine calls [`Observer::on_collision`] once per binary collision (in order) and
//! [`Observer::on_snapshot`] at every snapshot boundary `tau = k * snapshot_every`,
//! warm-up included (`tau < 0`, flagged elastic). `()` is the no-op observer used by
//! benches and tests that only need the engine's own report. Every type is generic over
//! the vector of the dimension ([`Vector`]); the default is 2D (`DVec2`).

use super::space::Vector;
use glam::DVec2;

/// One binary collision, as the engine saw it just before applying the collision rule.
///
/// Velocities are given in units of the instantaneous thermal speed `v0 = sqrt(2T/m)`
/// of the whole system (global temperature at the moment of the collision), so that
/// records stay O(1) while the gas cools by many orders of magnitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollisionRecord<V: Vector = DVec2> {
    /// Particle ids of the pair (stable for the whole run).
    pub i: u32,
    /// Second particle of the pair.
    pub j: u32,
    /// Pre-collision velocity of `i` divided by `v0`.
    pub ci: V,
    /// Pre-collision velocity of `j` divided by `v0`.
    pub cj: V,
    /// Instantaneous thermal speed `v0 = sqrt(2T/m)` in real units (sigma per unit time).
    pub v0: f64,
    /// Unit vector `(r_i - r_j)/|r_i - r_j|` at contact (so `(ci - cj) . sigma_hat < 0`).
    pub sigma_hat: V,
    /// Real time since the start of the run (start of the warm-up), in units of
    /// `sigma sqrt(m / T(0))`.
    pub time: f64,
    /// `tau` of this collision: (binary collisions so far, this one included, minus the
    /// warm-up collisions) / N. Negative during the warm-up.
    pub tau: f64,
    /// Restitution actually applied: 1 during the warm-up and for TC-elastic collisions.
    pub restitution: f64,
}

impl<V: Vector> CollisionRecord<V> {
    /// Normal relative speed `w = |sigma_hat . g|` in real units.
    pub fn normal_speed(&self) -> f64 {
        ((self.ci - self.cj).dot(self.sigma_hat) * self.v0).abs()
    }

    /// Kinetic energy this collision removed, `(1 - alpha^2) m w^2 / 4`, in real units.
    pub fn energy_loss(&self) -> f64 {
        let w = self.normal_speed();
        (1.0 - self.restitution * self.restitution) * w * w / 4.0
    }
}

/// The state of the whole system at a snapshot boundary.
///
/// Velocities are stored in the engine's scaled units: real velocity =
/// `velocity_scale * vel[k]`, real kinetic energy = `energy_scale * (scaled energy)`.
#[derive(Debug, Clone, Copy)]
pub struct Snapshot<'a, V: Vector = DVec2> {
    /// `tau` of the snapshot (exactly `k * snapshot_every` in collision counts).
    pub tau: f64,
    /// Index `k` of the snapshot: `tau = k * snapshot_every` (negative in the warm-up).
    pub index: i64,
    /// Real time since the start of the run.
    pub time: f64,
    /// Binary collisions since the start of the run.
    pub collisions: u64,
    /// True while the gas is elastic (`tau <= 0`: the warm-up and its last snapshot).
    pub elastic: bool,
    /// Factor from scaled to real velocities.
    pub velocity_scale: f64,
    /// Factor from scaled to real energies (`velocity_scale^2`).
    pub energy_scale: f64,
    /// Box side `L` in sigma.
    pub box_side: f64,
    /// Positions in `[0, L)^d`, sigma, indexed by particle id.
    pub pos: &'a [V],
    /// Scaled velocities, indexed by particle id.
    pub vel: &'a [V],
}

impl<V: Vector> Snapshot<'_, V> {
    /// Real kinetic energy per particle `<v^2>/2` (m = 1).
    pub fn kinetic_energy_per_particle(&self) -> f64 {
        let s: f64 = self.vel.iter().map(|v| v.length_squared()).sum();
        0.5 * s * self.energy_scale / self.vel.len() as f64
    }

    /// Real granular temperature `T = m <v^2> / d`.
    pub fn temperature(&self) -> f64 {
        2.0 * self.kinetic_energy_per_particle() / V::D as f64
    }

    /// Kurtosis coefficient `a2 = d <v^4> / ((d + 2) <v^2>^2) - 1` (lab frame; in 2D
    /// `<v^4> / (2 <v^2>^2) - 1`).
    pub fn a2(&self) -> f64 {
        let (mut s2, mut s4) = (0.0, 0.0);
        for v in self.vel {
            let v2 = v.length_squared();
            s2 += v2;
            s4 += v2 * v2;
        }
        let n = self.vel.len() as f64;
        let (m2, m4) = (s2 / n, s4 / n);
        // <v^4> = d(d+2)/d^2 <v^2>^2 (1 + a2) in d dimensions.
        let d = V::D as f64;
        d * m4 / ((d + 2.0) * m2 * m2) - 1.0
    }
}

/// What an observer asks the engine to do after a snapshot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    /// Keep going.
    Continue,
    /// Stop at this snapshot (the run ends as `Stopped`).
    Stop,
}

/// Receives what an engine reports. Both methods have no-op defaults.
pub trait Observer<V: Vector = DVec2> {
    /// Called once per binary collision, in order, before the collision rule is applied.
    fn on_collision(&mut self, _c: &CollisionRecord<V>) {}
    /// Called at every snapshot boundary; the engine's state is borrowed, not copied.
    fn on_snapshot(&mut self, _s: &Snapshot<'_, V>) -> Control {
        Control::Continue
    }
    /// Whether this observer looks at collisions at all (lets the engine skip building
    /// records). Default: true.
    fn wants_collisions(&self) -> bool {
        true
    }
}

impl<V: Vector> Observer<V> for () {
    fn wants_collisions(&self) -> bool {
        false
    }
}

impl<V: Vector, O: Observer<V> + ?Sized> Observer<V> for &mut O {
    fn on_collision(&mut self, c: &CollisionRecord<V>) {
        (**self).on_collision(c)
    }
    fn on_snapshot(&mut self, s: &Snapshot<'_, V>) -> Control {
        (**self).on_snapshot(s)
    }
    fn wants_collisions(&self) -> bool {
        (**self).wants_collisions()
    }
}
