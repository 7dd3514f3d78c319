//! Progress bars for long runs (drawn only when stderr is a terminal).

use indicatif::{ProgressBar, ProgressStyle};

/// A bar over the snapshots of one run, showing tau and the collision rate.
pub fn run_bar(label: &str, snapshots: u64) -> ProgressBar {
    let bar = ProgressBar::new(snapshots);
    let style = ProgressStyle::with_template(
        "{prefix} [{elapsed_precise}] {bar:30} {pos}/{len} snapshots {msg}",
    )
    .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style);
    bar.set_prefix(label.to_string());
    bar
}
