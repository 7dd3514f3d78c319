//! The child processes of `gran-node run`, and the promise that none outlives it.
//!
//! Owns: starting a child of this same binary with its log file, and [`Children`], the
//! guard that holds every child started: on drop (a normal end, an error, a panic
//! unwinding, a signal turned into a stop request) each one still running gets SIGINT
//! (the recorder closes its file, the analyzer writes its outputs), then SIGKILL if it
//! has not exited within the grace time. Where the guard never runs (`kill -9`, the OOM
//! killer) each child gets SIGINT from the kernel as its parent dies
//! ([`crate::node::signal::stop_with_parent`]); children must be started from the main
//! thread for that.

use anyhow::Context;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// How long a child has to exit after SIGINT before it is killed.
pub const GRACE: Duration = Duration::from_secs(60);

/// The binary to start children from. `/proc/self/exe` is this very binary even when
/// the file on disk was replaced or removed mid-suite (a rebuild); elsewhere the path.
pub fn exe() -> anyhow::Result<PathBuf> {
    let proc_exe = PathBuf::from("/proc/self/exe");
    if proc_exe.exists() {
        return Ok(proc_exe);
    }
    std::env::current_exe().context("locating the gran-node binary")
}

/// Sends SIGINT to a child.
pub fn interrupt(c: &Child) {
    // SAFETY: kill(2) on a child's pid with a valid signal number has no memory effects.
    unsafe {
        libc::kill(c.id() as libc::pid_t, libc::SIGINT);
    }
}

/// Every child started and not yet reaped.
#[derive(Default)]
pub struct Children {
    exe: Option<PathBuf>,
    live: Vec<(String, Child)>,
}

impl Children {
    /// Starts `gran-node ARGS` with stderr (and stdout unless captured) into `log`;
    /// returns its id among the children.
    pub fn start(
        &mut self,
        args: &[&str],
        log: &Path,
        capture_stdout: bool,
    ) -> anyhow::Result<u32> {
        let exe = match &self.exe {
            Some(e) => e.clone(),
            None => self.exe.insert(exe()?).clone(),
        };
        let what = format!("gran-node {}", args.join(" "));
        let err = File::create(log)
            .with_context(|| format!("starting {what}: creating {}", log.display()))?;
        let out = if capture_stdout {
            Stdio::piped()
        } else {
            Stdio::from(err.try_clone()?)
        };
        let mut cmd = Command::new(exe);
        cmd.args(args)
            .stdin(Stdio::null())
            .stdout(out)
            .stderr(Stdio::from(err));
        crate::node::signal::stop_with_parent(&mut cmd);
        let child = cmd.spawn().with_context(|| format!("starting {what}"))?;
        let id = child.id();
        self.live.push((what, child));
        Ok(id)
    }

    /// The child of id `id`, if it is still held.
    pub fn get(&self, id: u32) -> Option<&Child> {
        self.live.iter().find(|(_, c)| c.id() == id).map(|(_, c)| c)
    }

    /// If child `id` has exited: its status and captured stdout, and it is let go.
    pub fn reap(&mut self, id: u32) -> anyhow::Result<Option<(ExitStatus, String)>> {
        let Some(at) = self.live.iter().position(|(_, c)| c.id() == id) else {
            return Ok(None);
        };
        let Some(status) = self.live[at].1.try_wait()? else {
            return Ok(None);
        };
        let (_, mut c) = self.live.swap_remove(at);
        let mut text = String::new();
        if let Some(mut out) = c.stdout.take() {
            use std::io::Read;
            out.read_to_string(&mut text).ok();
        }
        Ok(Some((status, text)))
    }

    /// Waits for child `id` until `deadline`; then SIGINT, then SIGKILL after [`GRACE`].
    pub fn wait(&mut self, id: u32, deadline: Instant) -> anyhow::Result<Option<ExitStatus>> {
        let mut asked = None::<Instant>;
        loop {
            if let Some((status, _)) = self.reap(id)? {
                return Ok(Some(status));
            }
            let Some(c) = self.get(id) else {
                return Ok(None);
            };
            match asked {
                None if Instant::now() >= deadline => {
                    interrupt(c);
                    asked = Some(Instant::now());
                }
                Some(t) if t.elapsed() >= GRACE => {
                    self.kill(id);
                }
                _ => {}
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn kill(&mut self, id: u32) {
        if let Some(at) = self.live.iter().position(|(_, c)| c.id() == id) {
            let (what, mut c) = self.live.swap_remove(at);
            let _ = c.kill();
            let _ = c.wait();
            eprintln!("gran-node run: killed {what}: it did not exit within {GRACE:?} of SIGINT");
        }
    }

    /// SIGINT to every child still running, then SIGKILL to those left after [`GRACE`].
    pub fn stop_all(&mut self) {
        self.live.iter().for_each(|(_, c)| interrupt(c));
        let end = Instant::now() + GRACE;
        while Instant::now() < end {
            self.live
                .retain_mut(|(_, c)| !matches!(c.try_wait(), Ok(Some(_)) | Err(_)));
            if self.live.is_empty() {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        for id in self.live.iter().map(|(_, c)| c.id()).collect::<Vec<_>>() {
            self.kill(id);
        }
    }
}

impl Drop for Children {
    fn drop(&mut self) {
        self.stop_all();
    }
}
