//! Graceful stop: SIGINT (Ctrl-C), SIGTERM and SIGHUP set a flag that the node loops
//! poll; and the parent-death signal that stops a child whose parent was killed.
//!
//! Owns: the stop flag, what a hang-up does to this process's output, and
//! [`stop_with_parent`]. SIGHUP (the terminal or ssh session went away) is a stop like
//! any other; after it the terminal is gone and a write to it fails (`println!` would
//! panic), so standard output and error, where they are a terminal, are moved onto the
//! log file named by [`Stop::hangup_log`] (else `/dev/null`) before the flag is set.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// A flag that becomes true on SIGINT, SIGTERM or SIGHUP.
#[derive(Debug, Clone)]
pub struct Stop {
    flag: Arc<AtomicBool>,
    log: Arc<Mutex<Option<PathBuf>>>,
}

impl Stop {
    /// Installs the handlers (a small thread with its own tokio runtime waits for them).
    pub fn install() -> Self {
        let stop = Self {
            flag: Arc::new(AtomicBool::new(false)),
            log: Arc::new(Mutex::new(None)),
        };
        let s = stop.clone();
        std::thread::spawn(move || s.wait());
        stop
    }

    fn wait(self) {
        use tokio::signal::unix::{SignalKind, signal};
        let Ok(rt) = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
        else {
            return;
        };
        rt.block_on(async {
            let (Ok(mut term), Ok(mut hup)) = (
                signal(SignalKind::terminate()),
                signal(SignalKind::hangup()),
            ) else {
                return;
            };
            tokio::select! {
                _ = tokio::signal::ctrl_c() => {}
                _ = term.recv() => {}
                _ = hup.recv() => self.hung_up(),
            }
            self.flag.store(true, Ordering::SeqCst);
        });
    }

    /// After a hang-up this process's terminal output goes to `log` (appended), so the
    /// end of a run is still written somewhere.
    pub fn hangup_log(&self, log: PathBuf) {
        if let Ok(mut l) = self.log.lock() {
            *l = Some(log);
        }
    }

    /// Moves standard output and error off a terminal that hung up.
    fn hung_up(&self) {
        let log = self.log.lock().ok().and_then(|l| l.clone());
        let target = log
            .and_then(|p| {
                std::fs::OpenOptions::new()
                    .create(true)
                    .append(true)
                    .open(p)
                    .ok()
            })
            .or_else(|| {
                std::fs::OpenOptions::new()
                    .write(true)
                    .open("/dev/null")
                    .ok()
            });
        let Some(file) = target else { return };
        use std::os::fd::AsRawFd;
        for fd in [libc::STDOUT_FILENO, libc::STDERR_FILENO] {
            // SAFETY: isatty and dup2 on this process's own descriptors, with a file
            // that stays open until dup2 has made its copy.
            unsafe {
                if libc::isatty(fd) == 1 {
                    libc::dup2(file.as_raw_fd(), fd);
                }
            }
        }
    }

    /// True once a stop was asked for.
    pub fn requested(&self) -> bool {
        self.flag.load(Ordering::SeqCst)
    }
}

/// Makes a child about to be started get SIGINT when this process dies, however it
/// dies (`kill -9`, the OOM killer): the recorder then closes its file, the engines
/// stop. Linux sends it when the *thread* that spawned the child ends, so children are
/// started from the main thread, which lives as long as the process.
pub fn stop_with_parent(c: &mut std::process::Command) {
    use std::os::unix::process::CommandExt;
    let parent = std::process::id() as libc::pid_t;
    // SAFETY: between fork and exec only async-signal-safe calls (prctl, getppid),
    // touching no memory of the parent.
    unsafe {
        c.pre_exec(move || {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGINT);
            // The parent may have died before prctl: then nobody would signal.
            if libc::getppid() != parent {
                return Err(std::io::Error::other(
                    "the parent exited before its child started",
                ));
            }
            Ok(())
        });
    }
}
