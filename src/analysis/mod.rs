//! Analysis: the paper's observables from wire messages (live or recorded alike).
//!
//! Owns: the estimators ([`fields`] per snapshot, [`collisions`] per Delta tau interval).
//! Must not touch: transport or files; it sees decoded messages only, so that the live
//! path and the recording path run the same code. (In progress: run grouping, derived
//! numbers and outputs come with the rest of the analyze issue.)

pub mod collisions;
pub mod fields;
