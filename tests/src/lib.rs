//! The fixture of the end-to-end tests: the built binaries, a scratch run
//! folder per test, bounded waits, and a `Drop` that kills whatever a test
//! left running and dumps the logs when it failed.
//!
//! Build the workspace first (`cargo build --release --workspace`): the
//! tests drive `target/<profile>/bismarc` like a user would.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Output, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;

/// The `ci.toml` fleet that finishes in a few simulated minutes.
pub fn ci_config() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../deploy/fleets/ci.toml")
}

/// Where cargo put the binaries of the profile this test was built with.
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("the test knows its own path");
    // target/<profile>/deps/<test> → target/<profile>
    exe.parent().and_then(Path::parent).expect("tests live in target/<profile>/deps").to_path_buf()
}

pub fn bismarc() -> Command {
    let bin = bin_dir().join("bismarc");
    assert!(bin.exists(), "{} is missing: run `cargo build --release --workspace` before the tests", bin.display());
    let mut c = Command::new(bin);
    c.stdin(Stdio::null());
    c
}

/// A run folder of its own, removed when the test passes, kept and dumped when it fails.
pub struct Scratch {
    pub dir: PathBuf,
    children: Vec<Child>,
}

impl Scratch {
    pub fn new(name: &str) -> Self {
        static N: AtomicU32 = AtomicU32::new(0);
        let dir = std::env::temp_dir().join(format!(
            "bismarc-test-{name}-{}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir is writable");
        Self { dir, children: Vec::new() }
    }

    pub fn path(&self, sub: &str) -> PathBuf {
        self.dir.join(sub)
    }

    /// Runs `bismarc run <args> --out <dir>/<sub>` to its end (bounded at 5 minutes).
    pub fn run(&mut self, sub: &str, args: &[&str]) -> Output {
        let out = self.path(sub);
        let child = bismarc()
            .arg("run")
            .args(args)
            .arg("--out")
            .arg(&out)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("bismarc starts");
        wait_output(child, Duration::from_secs(300))
    }

    /// Runs the same mission as a real fleet (`<dir>/mp`) and in-process (`<dir>/ip`), each to a
    /// successful end, and returns both `events.jsonl`, multi-process first.
    pub fn run_in_both_layouts(&mut self, args: &[&str]) -> (String, String) {
        let out = self.run("mp", args);
        assert!(out.status.success(), "{}", text(&out));
        let mut ip_args = args.to_vec();
        ip_args.push("--in-process");
        let out = self.run("ip", &ip_args);
        assert!(out.status.success(), "{}", text(&out));
        let log = |sub: &str| std::fs::read_to_string(self.path(sub).join("events.jsonl")).expect("events.jsonl");
        (log("mp"), log("ip"))
    }

    /// Starts `bismarc run` and leaves it running; the scratch kills it on drop.
    pub fn start(&mut self, sub: &str, args: &[&str]) -> u32 {
        let child = bismarc()
            .arg("run")
            .args(args)
            .arg("--out")
            .arg(self.path(sub))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("bismarc starts");
        let pid = child.id();
        self.children.push(child);
        pid
    }

    /// Waits (bounded) for a started run to end.
    pub fn wait(&mut self, pid: u32, bound: Duration) -> Option<ExitStatus> {
        let child = self.children.iter_mut().find(|c| c.id() == pid)?;
        let deadline = Instant::now() + bound;
        while Instant::now() < deadline {
            if let Ok(Some(status)) = child.try_wait() {
                return Some(status);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        None
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        for c in &mut self.children {
            let _ = c.kill();
            let _ = c.wait();
        }
        // Whatever a run folder says is still ours dies too.
        for pid in pids_in(&self.dir) {
            let _ = kill(Pid::from_raw(pid), Signal::SIGKILL);
        }
        if std::thread::panicking() {
            eprintln!("test failed; run folders kept in {}", self.dir.display());
            dump_logs(&self.dir);
        } else {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

/// Every pid that a `pids.json` below `dir` names.
pub fn pids_in(dir: &Path) -> Vec<i32> {
    let mut pids = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return pids;
    };
    for e in entries.flatten() {
        if let Ok(text) = std::fs::read_to_string(e.path().join("pids.json")) {
            if let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) {
                for p in v["processes"].as_array().into_iter().flatten() {
                    if let Some(pid) = p["pid"].as_i64() {
                        pids.push(pid as i32);
                    }
                }
            }
        }
    }
    pids
}

fn dump_logs(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let logs = e.path().join("logs");
        for f in std::fs::read_dir(&logs).into_iter().flatten().flatten() {
            if let Ok(text) = std::fs::read_to_string(f.path()) {
                let tail: Vec<&str> = text.lines().rev().take(15).collect();
                eprintln!("--- {} (last lines)", f.path().display());
                for l in tail.iter().rev() {
                    eprintln!("{l}");
                }
            }
        }
    }
}

/// Waits for `child` with a bound; kills it past the bound.
pub fn wait_output(mut child: Child, bound: Duration) -> Output {
    let deadline = Instant::now() + bound;
    while Instant::now() < deadline {
        if let Ok(Some(_)) = child.try_wait() {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    child.wait_with_output().expect("output of bismarc")
}

/// Whether a process is alive (and not a zombie).
pub fn alive(pid: i32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => !stat.rsplit(')').next().is_some_and(|rest| rest.trim_start().starts_with('Z')),
        Err(_) => false,
    }
}

pub fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

pub fn text(out: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr))
}
