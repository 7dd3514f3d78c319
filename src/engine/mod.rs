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

/// SplitMix64 output function of state `x` (Steele, Lea & Flood; as in
/// `java.util.SplittableRandom`): a bijection of u64. `splitmix64(0)` is
/// `0xE220A8397B1DCDAF`.
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}
