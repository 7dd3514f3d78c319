//! The `gran-node` binary: parse the command line, run it, map errors to an exit code.
use std::process::ExitCode;

fn main() -> ExitCode {
    gran_node::cli::main()
}
