//! The Slurm commands `gran-node submit` runs, and what it reads back from them.
//!
//! Owns: `sbatch --parsable` (the job id), `scontrol show job -o` (one record per array
//! task, or one for a range of pending tasks: task ids, state, exit code, log path) and
//! `scancel`. Slurm's own words are kept: a task's state is Slurm's `JobState`.

use anyhow::{Context, bail};
use std::path::Path;
use std::process::Command;

/// One array task as Slurm reports it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Task {
    /// Array index (the run).
    pub index: u32,
    /// Slurm's JobState (PENDING, RUNNING, COMPLETED, FAILED, TIMEOUT, ...).
    pub state: String,
    /// Slurm's ExitCode (`code:signal`).
    pub exit: String,
    /// Its log file.
    pub log: String,
}

impl Task {
    /// Whether Slurm is done with it.
    pub fn finished(&self) -> bool {
        !matches!(
            self.state.as_str(),
            "PENDING"
                | "RUNNING"
                | "CONFIGURING"
                | "COMPLETING"
                | "SUSPENDED"
                | "REQUEUED"
                | "RESIZING"
        )
    }

    /// Whether it ended well: COMPLETED with exit 0, or 3 (inelastic collapse, a result).
    pub fn succeeded(&self) -> bool {
        self.state == "COMPLETED" && matches!(self.exit.as_str(), "0:0" | "3:0")
    }
}

fn run(cmd: &mut Command, what: &str) -> anyhow::Result<String> {
    let o = cmd
        .output()
        .with_context(|| format!("running {what} (is Slurm installed?)"))?;
    if !o.status.success() {
        bail!("{what}: {}", String::from_utf8_lossy(&o.stderr).trim());
    }
    Ok(String::from_utf8_lossy(&o.stdout).into_owned())
}

/// Submits `script` (optionally only `array` indices); the job id.
pub fn sbatch(script: &Path, array: Option<&str>) -> anyhow::Result<u64> {
    let mut c = Command::new("sbatch");
    c.arg("--parsable");
    if let Some(a) = array {
        c.arg(format!("--array={a}"));
    }
    let out = run(c.arg(script), &format!("sbatch {}", script.display()))?;
    let id = out.trim().split(';').next().unwrap_or("");
    id.parse()
        .with_context(|| format!("sbatch {}: unexpected answer {out:?}", script.display()))
}

/// `sbatch --test-only`: whether Slurm would accept `script`.
pub fn test_only(script: &Path) -> anyhow::Result<()> {
    let mut c = Command::new("sbatch");
    run(
        c.arg("--test-only").arg(script),
        &format!("sbatch --test-only {}", script.display()),
    )
    .map(|_| ())
}

/// The tasks of array job `id`.
pub fn tasks(id: u64) -> anyhow::Result<Vec<Task>> {
    let out = run(
        Command::new("scontrol").args(["show", "job", "-o", &id.to_string()]),
        &format!("scontrol show job {id}"),
    )?;
    Ok(out.lines().flat_map(parse_record).collect())
}

/// Cancels jobs.
pub fn scancel(ids: &[u64]) {
    if ids.is_empty() {
        return;
    }
    let _ = Command::new("scancel")
        .args(ids.iter().map(u64::to_string))
        .output();
}

/// The tasks of one `scontrol -o` record: `ArrayTaskId` is one index, or for pending
/// tasks a list of indices and ranges (`0-3,5`, with an optional `%limit`).
fn parse_record(line: &str) -> Vec<Task> {
    let field = |k: &str| {
        line.split_whitespace()
            .find_map(|w| w.strip_prefix(k).and_then(|r| r.strip_prefix('=')))
            .unwrap_or("")
            .to_string()
    };
    let (ids, state, exit, log) = (
        field("ArrayTaskId"),
        field("JobState"),
        field("ExitCode"),
        field("StdOut"),
    );
    let ids = ids.split('%').next().unwrap_or("");
    let mut out = Vec::new();
    for part in ids.split(',').filter(|p| !p.is_empty()) {
        let (a, b) = part.split_once('-').unwrap_or((part, part));
        let (Ok(a), Ok(b)) = (a.parse::<u32>(), b.parse::<u32>()) else {
            continue;
        };
        // Bounded: an array is at most the runs of one scene.
        for index in a..=b.min(a.saturating_add(100_000)) {
            out.push(Task {
                index,
                state: state.clone(),
                exit: exit.clone(),
                log: log.clone(),
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_of_finished_and_pending_tasks_parse() {
        let done = "JobId=4 ArrayJobId=2 ArrayTaskId=1 JobName=x JobState=TIMEOUT Reason=None \
                    ExitCode=0:15 StdOut=/d/logs/x-2_1.out";
        assert_eq!(
            parse_record(done),
            vec![Task {
                index: 1,
                state: "TIMEOUT".into(),
                exit: "0:15".into(),
                log: "/d/logs/x-2_1.out".into()
            }]
        );
        let pending = "JobId=2 ArrayJobId=2 ArrayTaskId=0-2,5%4 JobState=PENDING ExitCode=0:0";
        let t = parse_record(pending);
        assert_eq!(t.iter().map(|t| t.index).collect::<Vec<_>>(), [0, 1, 2, 5]);
        assert!(!t[0].finished() && !t[0].succeeded());
        let ok = Task {
            index: 0,
            state: "COMPLETED".into(),
            exit: "0:0".into(),
            log: String::new(),
        };
        assert!(ok.finished() && ok.succeeded());
    }
}
