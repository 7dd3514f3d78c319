//! `gran-node router`: the router of the bus that every node connects to by default.

use crate::bus::transport::{Mode, TransportArgs};
use crate::node::signal::Stop;
use std::process::ExitCode;
use std::time::Duration;

/// Arguments of `gran-node router`.
#[derive(Debug, clap::Args)]
pub struct RouterArgs {
    #[command(flatten)]
    transport: TransportArgs,
}

/// Runs the router until SIGINT or SIGTERM.
pub fn main(a: &RouterArgs) -> anyhow::Result<ExitCode> {
    let stop = Stop::install();
    let session = a.transport.open(Mode::Router)?;
    let locators = crate::bus::locators(&session);
    println!(
        "gran-node router {} listening on {}",
        crate::bus::id(&session),
        locators.join(", ")
    );
    while !stop.requested() {
        std::thread::sleep(Duration::from_millis(100));
    }
    crate::bus::close(&session);
    Ok(ExitCode::SUCCESS)
}
