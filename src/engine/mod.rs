//! The simulation engines and what they share.
//!
//! Owns: the [`Observer`] trait through which an engine reports every collision and
//! every snapshot, and the record types it reports ([`CollisionRecord`], [`Snapshot`]).
//! Must not touch: transport, files, TOML, clocks. Engines are pure computation driven
//! by their typed params; nodes decide what to do with what they report.

pub mod md;
mod observer;

pub use observer::{CollisionRecord, Control, Observer, Snapshot};
