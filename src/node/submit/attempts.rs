//! One run of a submission and its attempts: what the bus and Slurm say of it, and
//! what to do next.
//!
//! Owns: the judgement of one run at each poll. The bus comes first: a run end the
//! recorder and the analyzer both acknowledged is the run's result (completed, or
//! collapsed: exit 3 as in `run`; an engine that ended the run stalled or failed is a
//! failure no retry would change), whatever Slurm's state. Slurm is asked only about a
//! run without such a result, and only about its newest attempt: a task still pending
//! or running is followed; one in a state after which Slurm may requeue it itself
//! (NODE_FAIL, PREEMPTED, ...) is waited for [`REQUEUE_GRACE`]; one that is over is
//! resubmitted while `--retries` last, its superseded attempt cancelled (a failed
//! `scancel` is named). A task Slurm's controller has forgotten (purged `MinJobAge`
//! after its end) is looked up in accounting (`sacct`) if kept, else judged by the last
//! state seen and the bus: never an error that stops the submission.

use super::slurm::{Phase, Task};
use crate::config::Scene;
use crate::node::run::RunFate;
use crate::protocol::keys::{Id, RunKey};
use std::time::{Duration, Instant};

/// How long a task in a state Slurm may requeue it from is waited for.
pub const REQUEUE_GRACE: Duration = Duration::from_secs(120);
/// How long Slurm's word that a task ended well waits for the bus to say the same.
pub const BUS_GRACE: Duration = Duration::from_secs(15);

/// One run: its scene, the job ids of its attempts, its newest task state, its fate.
pub struct Attempts {
    /// Index of its scene.
    pub scene: usize,
    /// Its run index (array index).
    pub index: u32,
    /// Job ids of its attempts, oldest first.
    pub jobs: Vec<u64>,
    /// The newest state Slurm gave of the newest attempt.
    pub last: Option<Task>,
    /// Since when the newest attempt has been in its current phase.
    since: Option<(Phase, Instant)>,
    /// The run's end, once judged.
    pub fate: Option<RunFate>,
}

/// What Slurm said of a run's newest attempt at one poll.
pub enum Slurm<'a> {
    /// The tasks of its job, as `scontrol` shows them.
    Tasks(&'a [Task]),
    /// The controller has forgotten the job; what accounting remembers of the task, if
    /// it is kept.
    Forgotten(Option<Task>),
}

/// What a poll decided for one run.
pub enum Next {
    /// Nothing to do yet.
    Wait,
    /// Submit it again (its newest attempt is over and failed).
    Resubmit,
    /// Its fate is sealed.
    Done,
}

impl Attempts {
    /// A run whose first attempt is job `job`.
    pub fn new(scene: usize, index: u32, job: u64) -> Self {
        Self {
            scene,
            index,
            jobs: vec![job],
            last: None,
            since: None,
            fate: None,
        }
    }

    /// Its run key.
    pub fn key(&self, scenes: &[Scene]) -> Option<RunKey> {
        let s = &scenes[self.scene];
        Some(RunKey {
            scene: Id::new("scene", &s.name).ok()?,
            engine: Id::new("engine", s.engine.as_str()).ok()?,
            run: self.index,
        })
    }

    /// `scene/engine/K`.
    pub fn name(&self, scenes: &[Scene]) -> String {
        let s = &scenes[self.scene];
        format!("{}/{}/{}", s.name, s.engine.as_str(), self.index)
    }

    /// The newest attempt, as Slurm names a task: `JOB_INDEX`.
    pub fn task_id(&self) -> String {
        format!("{}_{}", self.jobs.last().copied().unwrap_or(0), self.index)
    }

    /// The bus's result for this run from the outcome of its acknowledged run end.
    fn bus_fate(&self, outcome: Option<u8>) -> Option<RunFate> {
        match outcome? {
            0 => Some(RunFate::Completed),
            2 => Some(RunFate::Collapsed),
            // Stopped (a cancelled or signalled task): not a result of the run.
            1 => None,
            o => Some(RunFate::Failed(format!(
                "its engine ended the run {} (outcome {o}; see the task's log {})",
                if o == 3 { "stalled" } else { "failed" },
                self.last.as_ref().map_or("", |t| t.log.as_str())
            ))),
        }
    }

    /// Judges the run at one poll at `now`: `bus` is the outcome of its acknowledged
    /// run end if the bus has one, `slurm` what Slurm said of its newest attempt.
    pub fn judge(&mut self, bus: Option<u8>, slurm: Slurm<'_>, now: Instant) -> Next {
        if self.fate.is_some() {
            return Next::Done;
        }
        if let Some(f) = self.bus_fate(bus) {
            self.fate = Some(f);
            return Next::Done;
        }
        let seen = match slurm {
            Slurm::Tasks(ts) => ts.iter().find(|t| t.index == self.index).cloned(),
            Slurm::Forgotten(accounted) => accounted.or_else(|| self.forgotten()),
        };
        if let Some(t) = seen {
            self.last = Some(t);
        }
        let Some(t) = self.last.clone() else {
            return Next::Wait;
        };
        let phase = t.phase();
        let since = now.saturating_duration_since(match self.since {
            Some((p, at)) if p == phase => at,
            _ => self.since.insert((phase, now)).1,
        });
        match phase {
            Phase::Active => Next::Wait,
            Phase::MayRequeue if since < REQUEUE_GRACE => Next::Wait,
            Phase::MayRequeue => Next::Resubmit,
            Phase::Over => match t.exited() {
                Some(_) if since < BUS_GRACE => Next::Wait,
                Some(0) => self.seal(RunFate::Completed),
                Some(_) => self.seal(RunFate::Collapsed),
                None => Next::Resubmit,
            },
        }
    }

    /// A task gone from Slurm's controller with no accounting: its last state if that
    /// was final; else it ended unseen, without a result on the bus.
    fn forgotten(&self) -> Option<Task> {
        let last = self.last.as_ref()?;
        if last.phase() != Phase::Active {
            return Some(last.clone());
        }
        Some(Task {
            state: "ENDED".into(),
            exit: "unknown (purged from Slurm's records; no run end on the bus)".into(),
            ..last.clone()
        })
    }

    fn seal(&mut self, f: RunFate) -> Next {
        self.fate = Some(f);
        Next::Done
    }

    /// The fate of a run that failed for good: Slurm's state, exit code and log.
    pub fn failed(&mut self) {
        let why = match &self.last {
            Some(t) => format!(
                "Slurm task {} ended {} (exit {}) after {} attempt(s); log {}",
                self.task_id(),
                t.state,
                t.exit,
                self.jobs.len(),
                t.log
            ),
            None => format!("Slurm task {} never reported a state", self.task_id()),
        };
        self.fate = Some(RunFate::Failed(why));
    }

    /// Takes the job id of a new attempt.
    pub fn resubmitted(&mut self, job: u64) {
        self.jobs.push(job);
        self.last = None;
        self.since = None;
    }
}

#[cfg(test)]
mod tests {
    use super::super::slurm::task;
    use super::*;

    /// One poll of `r` at `t` seconds with Slurm showing `state`/`exit` (or nothing).
    fn poll(
        r: &mut Attempts,
        t0: Instant,
        t: u64,
        bus: Option<u8>,
        st: Option<(&str, &str)>,
    ) -> Next {
        let tasks: Vec<Task> = st.map(|(s, e)| task(s, e)).into_iter().collect();
        r.judge(bus, Slurm::Tasks(&tasks), t0 + Duration::from_secs(t))
    }

    #[test]
    fn a_task_slurm_may_requeue_is_waited_for_and_the_bus_decides() {
        let (mut r, t0) = (Attempts::new(0, 0, 1), Instant::now());
        // Seen during the moment between the node's failure and Slurm's requeue.
        assert!(matches!(
            poll(&mut r, t0, 0, None, Some(("NODE_FAIL", "0:0"))),
            Next::Wait
        ));
        assert!(matches!(
            poll(&mut r, t0, 60, None, Some(("NODE_FAIL", "0:0"))),
            Next::Wait
        ));
        // Requeued by Slurm (the same job id): pending for its begin time, then running.
        assert!(matches!(
            poll(&mut r, t0, 62, None, Some(("PENDING", "0:0"))),
            Next::Wait
        ));
        assert!(matches!(
            poll(&mut r, t0, 200, None, Some(("RUNNING", "0:0"))),
            Next::Wait
        ));
        assert!(matches!(
            poll(&mut r, t0, 230, Some(0), Some(("COMPLETED", "0:0"))),
            Next::Done
        ));
        assert_eq!(r.fate, Some(RunFate::Completed));
        assert_eq!(r.jobs, vec![1], "nothing was resubmitted");
        // Not requeued within the grace (requeueing off): then it is resubmitted.
        let mut r = Attempts::new(0, 0, 1);
        assert!(matches!(
            poll(&mut r, t0, 0, None, Some(("PREEMPTED", "0:15"))),
            Next::Wait
        ));
        assert!(matches!(
            poll(&mut r, t0, 121, None, Some(("PREEMPTED", "0:15"))),
            Next::Resubmit
        ));
    }

    #[test]
    fn the_bus_outranks_slurms_state_and_a_collapse_is_a_result() {
        let t0 = Instant::now();
        let mut r = Attempts::new(0, 0, 1);
        // Slurm's FAILED 3:0 for a task that exited 3, and the bus's collapsed run end.
        assert!(matches!(
            poll(&mut r, t0, 0, Some(2), Some(("FAILED", "3:0"))),
            Next::Done
        ));
        assert_eq!(r.fate, Some(RunFate::Collapsed));
        // A cancelled task's run end says "stopped": not a result, so Slurm decides.
        let mut r = Attempts::new(0, 0, 1);
        assert!(matches!(
            poll(&mut r, t0, 0, Some(1), Some(("CANCELLED", "0:15"))),
            Next::Resubmit
        ));
        // Slurm says COMPLETED before the acknowledgements are seen: the bus gets a grace.
        let mut r = Attempts::new(0, 0, 1);
        assert!(matches!(
            poll(&mut r, t0, 0, None, Some(("COMPLETED", "0:0"))),
            Next::Wait
        ));
        assert!(matches!(
            poll(&mut r, t0, 16, None, Some(("COMPLETED", "0:0"))),
            Next::Done
        ));
        assert_eq!(r.fate, Some(RunFate::Completed));
    }

    #[test]
    fn a_task_slurm_forgot_is_judged_by_its_last_state_never_an_error() {
        let t0 = Instant::now();
        let at = |t| t0 + Duration::from_secs(t);
        // Last seen finished well, then purged: that state stands (after the bus grace).
        let mut r = Attempts::new(0, 0, 1);
        poll(&mut r, t0, 0, None, Some(("COMPLETED", "0:0")));
        assert!(matches!(
            r.judge(None, Slurm::Forgotten(None), at(20)),
            Next::Done
        ));
        assert_eq!(r.fate, Some(RunFate::Completed));
        // Last seen running, then gone with no accounting and no run end: it ended
        // unseen, so it is retried.
        let mut r = Attempts::new(0, 0, 1);
        poll(&mut r, t0, 0, None, Some(("RUNNING", "0:0")));
        assert!(matches!(
            r.judge(None, Slurm::Forgotten(None), at(2)),
            Next::Resubmit
        ));
        assert_eq!(r.last.as_ref().map(|t| t.state.as_str()), Some("ENDED"));
        // With accounting, its word.
        let mut r = Attempts::new(0, 0, 1);
        let acct = Some(task("TIMEOUT", "0:15"));
        assert!(matches!(
            r.judge(None, Slurm::Forgotten(acct), at(0)),
            Next::Resubmit
        ));
        assert_eq!(r.last.as_ref().map(|t| t.state.as_str()), Some("TIMEOUT"));
    }
}
