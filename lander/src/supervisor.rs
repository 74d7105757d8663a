//! Child processes of the lander (and of `bismarc run`): spawning, reaping
//! without blocking, exit status, peak memory, and stopping them.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use nix::sys::signal::{kill, Signal};
use nix::sys::wait::{waitpid, WaitPidFlag, WaitStatus};
use nix::unistd::Pid;

use crate::report::{ExitEntry, ProcessEntry};

/// One supervised child.
pub struct Supervised {
    pub name: String,
    pub role: String,
    /// Lockstep index, for rovers.
    pub participant: Option<u8>,
    pub child: Child,
    pub exit: Option<ExitEntry>,
    pub peak_rss_bytes: u64,
    /// Why the lander killed it, if it did.
    pub killed_as: Option<protocol::event::DeathCause>,
    program: PathBuf,
    args: Vec<String>,
    /// Times it was started anew.
    pub restarts: u32,
}

impl Supervised {
    /// Spawns `program` with `args`; stderr goes to `logs/<name>.stderr`.
    pub fn spawn(
        program: &Path,
        args: &[String],
        name: &str,
        role: &str,
        participant: Option<u8>,
        logs: &Path,
        pipe_stdout: bool,
    ) -> std::io::Result<Self> {
        let stderr = std::fs::File::create(logs.join(format!("{name}.stderr")))?;
        let child = start(program, args, stderr, pipe_stdout)?;
        Ok(Self {
            name: name.to_owned(),
            role: role.to_owned(),
            participant,
            child,
            exit: None,
            peak_rss_bytes: 0,
            killed_as: None,
            program: program.to_owned(),
            args: args.to_vec(),
            restarts: 0,
        })
    }

    /// Starts an ended child again with `extra` flags added once; its
    /// stderr goes on in the same log.
    pub fn respawn(&mut self, logs: &Path, extra: &str) -> std::io::Result<()> {
        if !self.args.iter().any(|a| a == extra) {
            self.args.push(extra.to_owned());
        }
        let stderr =
            std::fs::OpenOptions::new().create(true).append(true).open(logs.join(format!("{}.stderr", self.name)))?;
        self.child = start(&self.program, &self.args, stderr, false)?;
        self.exit = None;
        self.killed_as = None;
        self.restarts += 1;
        Ok(())
    }

    pub fn pid(&self) -> i32 {
        self.child.id() as i32
    }

    pub fn alive(&self) -> bool {
        self.exit.is_none()
    }

    /// Samples memory and reaps the child if it ended. Returns true when it just ended.
    pub fn poll(&mut self) -> bool {
        if self.exit.is_some() {
            return false;
        }
        if let Some(rss) = peak_rss_bytes(self.pid()) {
            self.peak_rss_bytes = self.peak_rss_bytes.max(rss);
        }
        match waitpid(Pid::from_raw(self.pid()), Some(WaitPidFlag::WNOHANG)) {
            Ok(WaitStatus::Exited(_, code)) => self.exit = Some(ExitEntry::Code(code)),
            Ok(WaitStatus::Signaled(_, sig, _)) => self.exit = Some(ExitEntry::Signal(sig as i32)),
            // Reaped elsewhere (e.g. by a subreaper sweep): we only know it is gone.
            Err(nix::errno::Errno::ECHILD) => self.exit = Some(ExitEntry::Code(-1)),
            _ => return false,
        }
        true
    }

    pub fn signal(&self, signal: Signal) {
        if self.alive() {
            let _ = kill(Pid::from_raw(self.pid()), signal);
        }
    }

    pub fn entry(&self) -> ProcessEntry {
        ProcessEntry {
            role: self.role.clone(),
            name: self.name.clone(),
            pid: self.pid(),
            exit: self.exit,
            peak_rss_bytes: self.peak_rss_bytes,
            restarts: self.restarts,
        }
    }
}

fn start(program: &Path, args: &[String], stderr: std::fs::File, pipe_stdout: bool) -> std::io::Result<Child> {
    Command::new(program)
        .args(args)
        .stdin(Stdio::null())
        .stdout(if pipe_stdout { Stdio::piped() } else { Stdio::null() })
        .stderr(stderr)
        .spawn()
        .map_err(|e| std::io::Error::new(e.kind(), format!("cannot start {}: {e}", program.display())))
}

/// Peak resident memory of a live process (VmHWM), from /proc.
pub fn peak_rss_bytes(pid: i32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Asks every live child to stop (SIGTERM), waits up to `grace`, then SIGKILLs the rest and reaps them.
pub fn stop_all(children: &mut [Supervised], grace: Duration) {
    for c in children.iter() {
        c.signal(Signal::SIGTERM);
    }
    let deadline = Instant::now() + grace;
    while Instant::now() < deadline
        && children.iter_mut().any(|c| {
            c.poll();
            c.alive()
        })
    {
        std::thread::sleep(Duration::from_millis(10));
    }
    for c in children.iter() {
        c.signal(Signal::SIGKILL);
    }
    let deadline = Instant::now() + Duration::from_secs(2);
    while Instant::now() < deadline
        && children.iter_mut().any(|c| {
            c.poll();
            c.alive()
        })
    {
        std::thread::sleep(Duration::from_millis(5));
    }
}
