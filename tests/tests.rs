//! Integration tests: one binary, one module per area.
mod bus;
mod cli;
mod config_files;
mod md_physics;
mod recordings;
mod two_hosts;
mod util;
mod wire;
