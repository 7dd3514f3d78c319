//! The Slurm commands `gran-node submit` runs, and what it reads back from them.
//!
//! Owns: `sbatch --parsable` (the job id; every directive on its command line),
//! `scontrol show job -o` (one record per array task, or one for a range of pending
//! tasks), `sacct` (what accounting remembers of a task Slurm's controller has
//! forgotten: `MinJobAge`, 300 s by default, after it ended), `scancel`, and what each
//! Slurm state means to a submission. Slurm's own words are kept: a task's state is
//! Slurm's `JobState`.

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

/// What a task's state means to a submission.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Waiting or running (or being requeued): follow it.
    Active,
    /// Ended in a state after which Slurm itself may requeue it (NODE_FAIL, PREEMPTED,
    /// ...): wait for that a while before resubmitting.
    MayRequeue,
    /// Over, whatever the bus says of its run.
    Over,
}

impl Task {
    /// What its state means (an unknown state counts as over).
    pub fn phase(&self) -> Phase {
        match self.state.as_str() {
            "PENDING" | "RUNNING" | "CONFIGURING" | "COMPLETING" | "SUSPENDED" | "REQUEUED"
            | "RESIZING" | "SIGNALING" | "STAGE_OUT" | "STOPPED" | "RESV_DEL_HOLD" => Phase::Active,
            "NODE_FAIL" | "PREEMPTED" | "BOOT_FAIL" | "REQUEUE_HOLD" | "REQUEUE_FED" => {
                Phase::MayRequeue
            }
            _ => Phase::Over,
        }
    }

    /// Slurm's own view that it ended well: exit 0, or 3 (inelastic collapse: Slurm
    /// records a batch script that exits 3 as FAILED with `3:0`).
    pub fn exited(&self) -> Option<u8> {
        match (self.state.as_str(), self.exit.as_str()) {
            ("COMPLETED", "0:0") => Some(0),
            ("COMPLETED" | "FAILED", "3:0") => Some(3),
            _ => None,
        }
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

/// Submits `script` with the options `directives`; the job id.
pub fn sbatch(script: &Path, directives: &[String]) -> anyhow::Result<u64> {
    let mut c = Command::new("sbatch");
    c.arg("--parsable").args(directives);
    let out = run(c.arg(script), &format!("sbatch {}", script.display()))?;
    let id = out.trim().split(';').next().unwrap_or("");
    id.parse()
        .with_context(|| format!("sbatch {}: unexpected answer {out:?}", script.display()))
}

/// `sbatch --test-only`: whether Slurm would accept `script` with `directives`.
pub fn test_only(script: &Path, directives: &[String]) -> anyhow::Result<()> {
    let mut c = Command::new("sbatch");
    c.arg("--test-only").args(directives).arg(script);
    run(&mut c, &format!("sbatch --test-only {}", script.display())).map(|_| ())
}

/// What Slurm knows of the tasks of array job `id`: `None` when its controller has
/// forgotten the job (purged after `MinJobAge`; then see [`accounted`]).
pub fn tasks(id: u64) -> anyhow::Result<Option<Vec<Task>>> {
    let o = Command::new("scontrol")
        .args(["show", "job", "-o", &id.to_string()])
        .output()
        .context("running scontrol (is Slurm installed?)")?;
    if !o.status.success() {
        let err = String::from_utf8_lossy(&o.stderr);
        if err.contains("Invalid job id") {
            return Ok(None);
        }
        bail!("scontrol show job {id}: {}", err.trim());
    }
    let out = String::from_utf8_lossy(&o.stdout);
    Ok(Some(out.lines().flat_map(parse_record).collect()))
}

/// What accounting remembers of task `index` of job `id`, if accounting is kept.
pub fn accounted(id: u64, index: u32) -> Option<Task> {
    let o = Command::new("sacct")
        .args(["-n", "-P", "-X", "-o", "JobID,State,ExitCode", "-j"])
        .arg(format!("{id}_{index}"))
        .output()
        .ok()?;
    if !o.status.success() {
        return None;
    }
    let text = String::from_utf8_lossy(&o.stdout);
    let line = text
        .lines()
        .find(|l| l.starts_with(&format!("{id}_{index}|")))?;
    let mut f = line.split('|');
    let (_, state, exit) = (f.next()?, f.next()?, f.next()?);
    // "CANCELLED by 0": the state is the first word.
    let state = state.split_whitespace().next()?.to_string();
    Some(Task {
        index,
        state,
        exit: exit.to_string(),
        log: String::new(),
    })
}

/// Cancels the given jobs or tasks (`12` or `12_3`); a failure is an error naming them.
pub fn scancel(ids: &[String]) -> anyhow::Result<()> {
    if ids.is_empty() {
        return Ok(());
    }
    run(
        Command::new("scancel").args(ids),
        &format!("scancel {}", ids.join(" ")),
    )
    .map(|_| ())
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

/// A task of index 0 in `state` with `exit`, for tests.
#[cfg(test)]
pub(super) fn task(state: &str, exit: &str) -> Task {
    Task {
        index: 0,
        state: state.into(),
        exit: exit.into(),
        log: "/logs/x-1_0.out".into(),
    }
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
        assert_eq!(t[0].phase(), Phase::Active);
    }

    #[test]
    fn states_mean_what_slurm_does_with_them() {
        assert_eq!(task("COMPLETED", "0:0").exited(), Some(0));
        // A batch task exiting 3 is FAILED to Slurm; to gran-node a collapse.
        assert_eq!(task("FAILED", "3:0").exited(), Some(3));
        assert_eq!(task("FAILED", "1:0").exited(), None);
        assert_eq!(task("NODE_FAIL", "0:0").phase(), Phase::MayRequeue);
        assert_eq!(task("PREEMPTED", "0:15").phase(), Phase::MayRequeue);
        assert_eq!(task("REQUEUED", "0:0").phase(), Phase::Active);
        assert_eq!(task("CANCELLED", "0:15").phase(), Phase::Over);
        assert_eq!(task("SOMETHING_NEW", "0:0").phase(), Phase::Over);
    }
}
