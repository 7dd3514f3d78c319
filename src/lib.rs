//! gran-node: freely cooling granular gases, simulated by event-driven molecular dynamics
//! and by DSMC of the inelastic Boltzmann equation, to test kinetic theory against the
//! study of Brey & Ruiz-Montero.
//!
//! Data flows one way:
//!
//! ```text
//! nodes/*.toml ─▶ config ┄┄▶ engine::{md,dsmc} ─(Observer)─▶ protocol::stream ─▶ node
//!                                                              (wire messages)   │
//!           bus (Zenoh) / record (MCAP) ◀────────────────────────────────────────┘
//!                 │
//!                 ▼
//!             analysis ─▶ figures, CSV, summary.json      theory: reference values
//! ```
//!
//! - [`config`] reads scene files once and validates them into typed params.
//! - [`engine`] holds the engines; they report through [`engine::Observer`] and know
//!   nothing of files or transport.
//! - [`theory`] holds kinetic-theory reference values as pure functions.
//! - [`protocol`] is the versioned wire format, the key layout and the run stream.
//! - [`bus`] is everything Zenoh (sessions, publishers, listeners, liveliness);
//!   [`record`] writes and reads MCAP recordings.
//! - [`analysis`] turns wire messages into the paper's observables; [`figures`] draws
//!   them.
//! - [`cli`] is the clap front end; [`node`] wires config, engines, bus and outputs.
#![warn(missing_docs)]

pub mod analysis;
pub mod bus;
pub mod cli;
pub mod config;
pub mod engine;
pub mod export;
pub mod figures;
pub mod node;
pub mod protocol;
pub mod record;
pub mod theory;
