//! `bismarc run`: one mission as real processes. This process becomes the
//! child subreaper, starts the lander (which starts the world and the rovers)
//! in its own process group, forwards SIGINT/SIGTERM, and makes sure nothing
//! outlives it: no process, no shared memory.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use anyhow::Context;
use nix::sys::signal::{kill, killpg, Signal};
use nix::sys::wait::{waitpid, WaitPidFlag, WaitStatus};
use nix::unistd::Pid;
use std::os::unix::process::CommandExt;

use lander::report::{write_json_atomic, ExitEntry, ProcessEntry, Report};
use lander::station::MissionRecord;
use protocol::config::MissionConfig;
use protocol::process::CONFIG_FILE;
use protocol::transport::iceoryx;

use crate::cli::{RunArgs, TransportChoice};

/// After SIGTERM the lander has this long before its whole group is killed.
const LANDER_GRACE: Duration = Duration::from_millis(4000);

/// The folder beside this executable, where the other binaries are.
pub fn bin_dir() -> PathBuf {
    std::env::current_exe().ok().and_then(|p| p.parent().map(Path::to_path_buf)).unwrap_or_default()
}

/// Creates the run folder and writes the configuration as used.
pub fn prepare_run_dir(dir: &Path, config: &MissionConfig) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir.join("logs")).with_context(|| format!("cannot create {}", dir.display()))?;
    write_json_atomic(&dir.join(CONFIG_FILE), config)
        .with_context(|| format!("cannot write {}", dir.join(CONFIG_FILE).display()))
}

pub struct Finished {
    pub report: Report,
    pub interrupted: bool,
}

pub fn run_processes(
    args: &RunArgs,
    config: &MissionConfig,
    mission_id: &str,
    run_dir: &Path,
) -> anyhow::Result<Finished> {
    let started = Instant::now();
    nix::sys::prctl::set_child_subreaper(true).context("cannot become the child subreaper")?;
    let shutdown = protocol::process::shutdown_flag()?;
    prepare_run_dir(run_dir, config)?;
    let transport = match args.transport {
        TransportChoice::Iceoryx2 => "iceoryx2",
        TransportChoice::Zenoh => "zenoh",
    };
    let mut lander_args = vec![
        "--run-dir".to_owned(),
        run_dir.display().to_string(),
        "--mission-id".to_owned(),
        mission_id.to_owned(),
        "--transport".to_owned(),
        transport.to_owned(),
        "--seed".to_owned(),
        args.seed.to_string(),
    ];
    if let Some(p) = args.pace {
        lander_args.extend(["--pace".to_owned(), p.to_string()]);
    }
    for f in args.all_faults() {
        lander_args.extend(["--fault".to_owned(), f.to_string()]);
    }
    if args.wait_subscribers > 0 {
        lander_args.extend(["--wait-subscribers".to_owned(), args.wait_subscribers.to_string()]);
        eprintln!("bismarc: waiting for {} zenoh subscriber(s) to bismarc/{mission_id}/radio/** before tick 0 (locators in {})", args.wait_subscribers, run_dir.join("zenoh.json").display());
    }
    let stderr = std::fs::File::create(run_dir.join("logs").join("lander.stderr"))?;
    let lander_bin = bin_dir().join("bismarc-lander");
    let child = Command::new(&lander_bin)
        .args(&lander_args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(stderr)
        // Its own group: the terminal's Ctrl-C reaches only us, and we can kill the whole fleet at once.
        .process_group(0)
        .spawn()
        .with_context(|| format!("cannot start {}", lander_bin.display()))?;
    let lander = Pid::from_raw(child.id() as i32);
    eprintln!("bismarc: mission {mission_id} started (lander pid {lander}); run folder {}", run_dir.display());

    let mut lander_exit: Option<ExitEntry> = None;
    let mut lander_rss = 0;
    let mut forwarded: Option<Instant> = None;
    let mut announced = false;
    while lander_exit.is_none() {
        if shutdown.load(Ordering::Relaxed) && forwarded.is_none() {
            let _ = kill(lander, Signal::SIGTERM);
            forwarded = Some(Instant::now());
        }
        if forwarded.is_some_and(|t| t.elapsed() > LANDER_GRACE) {
            let _ = killpg(lander, Signal::SIGKILL);
        }
        if let Some(rss) = lander::supervisor::peak_rss_bytes(lander.as_raw()) {
            lander_rss = lander_rss.max(rss);
        }
        if !announced {
            announced = announce(run_dir);
        }
        lander_exit = reap(lander);
        std::thread::sleep(Duration::from_millis(20));
    }
    // Whatever the lander left (it was killed, say) dies with its group; as
    // subreaper we reap it.
    let _ = killpg(lander, Signal::SIGKILL);
    let deadline = Instant::now() + Duration::from_secs(2);
    while Instant::now() < deadline {
        match waitpid(Pid::from_raw(-1), Some(WaitPidFlag::WNOHANG)) {
            Ok(WaitStatus::StillAlive) => std::thread::sleep(Duration::from_millis(10)),
            Ok(_) => {}
            Err(_) => break,
        }
    }
    iceoryx::cleanup_dead_nodes();
    iceoryx::release_domain_if_idle();

    let interrupted = shutdown.load(Ordering::Relaxed);
    let report_path = run_dir.join("report.json");
    let mut report: Report =
        match std::fs::read_to_string(&report_path).ok().and_then(|t| serde_json::from_str(&t).ok()) {
            Some(r) => r,
            None => Report::new(
                mission_id,
                args.seed,
                transport,
                config,
                None,
                MissionRecord::default(),
                vec![ProcessEntry {
                    role: "lander".into(),
                    name: "lander".into(),
                    pid: lander.as_raw(),
                    exit: None,
                    peak_rss_bytes: 0,
                    restarts: 0,
                }],
                0.0,
                interrupted,
            ),
        };
    for p in &mut report.processes {
        if p.role == "lander" {
            p.exit = lander_exit;
            p.peak_rss_bytes = p.peak_rss_bytes.max(lander_rss);
        }
    }
    report.wall_seconds = started.elapsed().as_secs_f64();
    if interrupted {
        report.outcome = protocol::event::Outcome::Interrupted;
    }
    report.write(&report_path)?;
    Ok(Finished { report, interrupted })
}

fn reap(pid: Pid) -> Option<ExitEntry> {
    match waitpid(pid, Some(WaitPidFlag::WNOHANG)) {
        Ok(WaitStatus::Exited(_, code)) => Some(ExitEntry::Code(code)),
        Ok(WaitStatus::Signaled(_, sig, _)) => Some(ExitEntry::Signal(sig as i32)),
        Err(_) => Some(ExitEntry::Code(-1)),
        _ => None,
    }
}

/// Prints the fleet's pids once pids.json appears.
fn announce(run_dir: &Path) -> bool {
    let Ok(text) = std::fs::read_to_string(run_dir.join("pids.json")) else {
        return false;
    };
    let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) else {
        return false;
    };
    let list: Vec<String> = v["processes"]
        .as_array()
        .map(|a| a.iter().map(|p| format!("{} {}", p["name"].as_str().unwrap_or("?"), p["pid"])).collect())
        .unwrap_or_default();
    eprintln!("bismarc: fleet up: {}", list.join(", "));
    true
}
