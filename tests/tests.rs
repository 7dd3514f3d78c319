//! Integration tests: one binary, one module per area.
mod config_files;
mod smoke;
