//! gran-node: freely cooling granular gases, simulated by event-driven molecular dynamics
//! (and, later, DSMC), to test kinetic theory against the study of Brey & Ruiz-Montero.
//!
//! Data flows one way:
//!
//! ```text
//! nodes/*.toml ─▶ config ┄┄▶ engine::md ─(Observer)─▶ node (summary, progress)
//!                                  ▲
//!                 theory ──────────┘ (reference values; pure functions)
//! ```
//!
//! - [`config`] reads scene files once and validates them into typed params.
//! - [`engine`] holds the engines; they report through [`engine::Observer`] and know
//!   nothing of files or transport.
//! - [`theory`] holds kinetic-theory reference values as pure functions.
//! - [`protocol`] is the versioned wire format and the key layout (transport comes next).
//! - [`record`] writes and reads MCAP recordings of wire messages.
//! - [`cli`] is the clap front end; [`node`] wires config, engines and outputs.
#![warn(missing_docs)]

pub mod analysis;
pub mod cli;
pub mod config;
pub mod engine;
pub mod figures;
pub mod node;
pub mod protocol;
pub mod record;
pub mod theory;
pub mod transport;
