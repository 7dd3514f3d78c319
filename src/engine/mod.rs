//! The simulation engines and what they share.
//!
//! Owns: the [`Observer`] trait through which an engine reports every collision and
//! every snapshot, and the record types it reports ([`CollisionRecord`], [`Snapshot`]).
//! Must not touch: transport, files, TOML, clocks. Engines are pure computation driven
//! by their typed params; nodes decide what to do with what they report.

pub mod dsmc;
pub mod md;
mod observer;

pub use observer::{CollisionRecord, Control, Observer, Snapshot};

use glam::DVec2;
use rand::RngExt;
use rand_distr::StandardNormal;

/// `n` velocities drawn from a 2D Maxwellian, shifted to zero total momentum and scaled
/// to kinetic energy exactly 1 per particle (T(0) = 1, m = 1): the start of every run.
pub fn maxwellian(rng: &mut rand_xoshiro::Xoshiro256PlusPlus, n: usize) -> Vec<DVec2> {
    let mut vel: Vec<DVec2> = (0..n)
        .map(|_| DVec2::new(rng.sample(StandardNormal), rng.sample(StandardNormal)))
        .collect();
    let mean = vel.iter().copied().sum::<DVec2>() / n as f64;
    vel.iter_mut().for_each(|v| *v -= mean);
    let ke: f64 = vel.iter().map(|v| 0.5 * v.length_squared()).sum();
    let k = (n as f64 / ke).sqrt();
    vel.iter_mut().for_each(|v| *v *= k);
    vel
}
