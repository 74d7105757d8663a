//! Stopping and cleaning up: SIGINT stops the whole fleet and leaves an
//! `interrupted` report; what a SIGKILLed fleet leaves in shared memory is
//! cleaned by the next run; two runs at once do not disturb each other.

use std::time::{Duration, Instant};

use bismarc_tests::{alive, ci_config, pids_in, read_json, text, Scratch};
use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;
use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;

/// Waits (bounded) until the run folder `sub` lists its fleet.
fn fleet_pids(s: &Scratch, sub: &str) -> Vec<i32> {
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        let pids = pids_in(&s.dir).into_iter().collect::<Vec<_>>();
        if s.path(sub).join("pids.json").exists() && !pids.is_empty() {
            return pids;
        }
        assert!(Instant::now() < deadline, "the fleet did not come up in 60 s");
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn sigint_stops_every_process_and_reports_interrupted() {
    let mut s = Scratch::new("sigint");
    let config = ci_config();
    let pid = s.start("m", &["--config", config.to_str().expect("utf-8"), "--pace", "1"]);
    let fleet = fleet_pids(&s, "m");
    assert_eq!(fleet.len(), 5);
    std::thread::sleep(Duration::from_millis(500));
    kill(Pid::from_raw(pid as i32), Signal::SIGINT).expect("signal bismarc");
    let status = s.wait(pid, Duration::from_secs(10)).expect("bismarc run ends after SIGINT");
    assert_eq!(status.code(), Some(130));
    for p in fleet {
        assert!(!alive(p), "process {p} outlived bismarc run");
    }
    let report = read_json(&s.path("m").join("report.json"));
    assert_eq!(report["outcome"], "interrupted");
}

/// Dead iceoryx2 nodes made by one of `pids`. Only those: the other tests
/// of this file run fleets at the same time, and on a loaded machine one of
/// their rovers may be SIGKILLed at its stop and lie dead for a moment
/// until its own `bismarc run` sweeps it.
fn dead_nodes_of(pids: &[i32]) -> usize {
    let mut dead = 0;
    let _ = Node::<ipc::Service>::list(Config::global_config(), |state| {
        if let NodeState::Dead(view) = state {
            let pid = view.id().pid::<ipc::Service>().map(|p| p.value());
            if pid.is_ok_and(|p| pids.contains(&p)) {
                dead += 1;
            }
        }
        CallbackProgression::Continue
    });
    dead
}

#[test]
fn leftovers_of_a_killed_fleet_are_cleaned_by_the_next_run() {
    let mut s = Scratch::new("leftovers");
    let config = ci_config();
    let config = config.to_str().expect("utf-8");
    let pid = s.start("killed", &["--config", config, "--pace", "1"]);
    let fleet = fleet_pids(&s, "killed");
    std::thread::sleep(Duration::from_millis(500));
    // SIGKILL the whole fleet and bismarc itself: nobody gets to clean up.
    kill(Pid::from_raw(pid as i32), Signal::SIGKILL).expect("kill bismarc");
    for p in &fleet {
        let _ = kill(Pid::from_raw(*p), Signal::SIGKILL);
    }
    let _ = s.wait(pid, Duration::from_secs(10));
    let deadline = Instant::now() + Duration::from_secs(10);
    while fleet.iter().any(|p| alive(*p)) && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
    // Another test's fresh node may already have swept them; usually they are there.
    if dead_nodes_of(&fleet) == 0 {
        eprintln!("note: the killed fleet's nodes were already cleaned by a concurrent run");
    }
    let out = s.run("next", &["--config", config]);
    assert!(out.status.success(), "{}", text(&out));
    assert_eq!(dead_nodes_of(&fleet), 0, "the next run cleans what the killed fleet left");
}

#[test]
fn two_runs_at_once_do_not_interfere() {
    let mut s = Scratch::new("parallel");
    let config = ci_config();
    let config = config.to_str().expect("utf-8");
    let a = s.start("a", &["--config", config, "--seed", "11"]);
    let b = s.start("b", &["--config", config, "--seed", "12"]);
    for pid in [a, b] {
        let status = s.wait(pid, Duration::from_secs(120)).expect("both runs end");
        assert!(status.success());
    }
    // Each gives the same log as the same seed alone, in one process.
    for (sub, seed) in [("a", "11"), ("b", "12")] {
        let out = s.run(&format!("{sub}-alone"), &["--config", config, "--seed", seed, "--in-process"]);
        assert!(out.status.success(), "{}", text(&out));
        let together = std::fs::read(s.path(sub).join("events.jsonl")).expect("log");
        let alone = std::fs::read(s.path(&format!("{sub}-alone")).join("events.jsonl")).expect("log");
        assert!(together == alone, "run {sub} was disturbed by the other");
        assert_eq!(read_json(&s.path(sub).join("report.json"))["outcome"], "success");
    }
}
