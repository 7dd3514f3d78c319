//! Integration tests: one binary, one module per area.
mod analysis;
mod analyze_cli;
mod bus;
mod bus_faults;
mod cli;
mod config_files;
mod dsmc_physics;
mod md_physics;
mod procs;
mod recordings;
mod run_cli;
mod two_hosts;
mod util;
mod wire;
