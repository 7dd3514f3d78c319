//! The simulation engines and what they share.
//!
//! Owns: the [`Observer`] trait through which an engine reports every collision and
//! every snapshot, the record types it reports ([`CollisionRecord`], [`Snapshot`]), and
//! the dimension they are written over ([`Vector`]: `DVec2` disks, `DVec3` spheres).
//! Must not touch: transport, files, TOML, clocks. Engines are pure computation driven
//! by their typed params; nodes decide what to do with what they report.

pub mod dsmc;
pub mod md;
mod observer;
pub mod space;

pub use observer::{CollisionRecord, Control, Observer, Snapshot};
use rand::RngExt;
use rand_distr::StandardNormal;
pub use space::Vector;

/// `n` velocities drawn from a Maxwellian in `V::D` dimensions, shifted to zero total
/// momentum and scaled to kinetic energy exactly `d/2` per particle (T(0) = 1, m = 1):
/// the start of every run. (In 2D that is `<v^2>/2 = 1`.)
pub fn maxwellian<V: Vector>(rng: &mut rand_xoshiro::Xoshiro256PlusPlus, n: usize) -> Vec<V> {
    let mut vel: Vec<V> = (0..n)
        .map(|_| V::from_fn(|_| rng.sample(StandardNormal)))
        .collect();
    let mean = vel.iter().copied().sum::<V>() / n as f64;
    vel.iter_mut().for_each(|v| *v -= mean);
    let ke: f64 = vel.iter().map(|v| 0.5 * v.length_squared()).sum();
    let k = (0.5 * V::D as f64 * n as f64 / ke).sqrt();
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
