//! `gran-node router`: the Zenoh router every node connects to by default.

use super::signal::Stop;
use crate::transport::{Mode, TransportArgs};
use std::process::ExitCode;
use std::time::Duration;
use zenoh::Wait;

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
    let locators: Vec<String> = session
        .info()
        .locators()
        .wait()
        .iter()
        .map(ToString::to_string)
        .collect();
    println!(
        "gran-node router {} listening on {}",
        session.zid(),
        locators.join(", ")
    );
    while !stop.requested() {
        std::thread::sleep(Duration::from_millis(100));
    }
    session.close().wait().ok();
    Ok(ExitCode::SUCCESS)
}
