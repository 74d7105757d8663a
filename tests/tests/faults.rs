//! Injected faults: a kill falls on the same tick in every process layout,
//! is a real SIGKILL in the multi-process run, and is recorded.

use bismarc_tests::{ci_config, read_json, text, Scratch};

#[test]
fn a_killed_scout_dies_at_the_same_tick_in_both_layouts() {
    let mut s = Scratch::new("kill");
    let config = ci_config();
    let config = config.to_str().expect("utf-8");
    let args = ["--config", config, "--kill", "scout@90s", "--max-sim-time", "20min"];
    let (mp, ip) = s.run_in_both_layouts(&args);
    assert!(mp == ip, "the kill must fall on the same tick in both layouts");
    let died = mp
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).expect("JSON"))
        .find(|e| e["event"] == "rover_died")
        .expect("the lander records the death");
    assert_eq!(
        (died["rover"].as_str(), died["cause"].as_str(), died["tick"].as_u64()),
        (Some("scout"), Some("killed"), Some(900))
    );
    let report = read_json(&s.path("mp").join("report.json"));
    let scout = report["processes"]
        .as_array()
        .expect("processes")
        .iter()
        .find(|p| p["name"] == "scout")
        .expect("scout")
        .clone();
    assert_eq!(scout["exit"], serde_json::json!({"signal": 9}), "a real SIGKILL");
    let fate =
        report["rovers"].as_array().expect("rovers").iter().find(|r| r["name"] == "scout").expect("scout").clone();
    assert_eq!((fate["fate"].as_str(), fate["cause"].as_str()), (Some("dead"), Some("killed")));
    assert!((fate["died_at_s"].as_f64().unwrap_or(0.0) - 90.0).abs() < 1e-9);
}

#[test]
fn faults_naming_no_rover_are_bad_input() {
    let config = ci_config();
    for fault in [&["--kill", "pilot@1h"][..], &["--fault", "flood:lander@1h"], &["--fault", "zap:scout@1h"]] {
        let out = bismarc_tests::bismarc()
            .args(["run", "--config", config.to_str().expect("utf-8")])
            .args(fault)
            .output()
            .expect("bismarc runs");
        assert_eq!(out.status.code(), Some(2), "{fault:?}: {}", text(&out));
    }
}

/// A config like ci.toml whose hang limit is short, so a test sees `hung` in seconds.
fn quick_hang_config(s: &Scratch) -> std::path::PathBuf {
    let text = std::fs::read_to_string(ci_config()).expect("ci.toml");
    let text = text.replace("hang_timeout_s = 10.0", "hang_timeout_s = 1.5");
    let path = s.path("quick-hang.toml");
    std::fs::write(&path, text).expect("write config");
    path
}

#[test]
fn a_hung_rover_is_killed_and_recorded_as_hung() {
    let mut s = Scratch::new("hang");
    let config = quick_hang_config(&s);
    let args =
        ["--config", config.to_str().expect("utf-8"), "--fault", "hang:retrieval-2@20s", "--max-sim-time", "20min"];
    let out = s.run("m", &args);
    assert!(out.status.success(), "{}", text(&out));
    let report = read_json(&s.path("m").join("report.json"));
    let fate = report["rovers"]
        .as_array()
        .expect("rovers")
        .iter()
        .find(|r| r["name"] == "retrieval-2")
        .expect("rover")
        .clone();
    assert_eq!((fate["fate"].as_str(), fate["cause"].as_str()), (Some("dead"), Some("hung")), "{fate}");
    let proc_ = report["processes"]
        .as_array()
        .expect("processes")
        .iter()
        .find(|p| p["name"] == "retrieval-2")
        .expect("process")
        .clone();
    assert_eq!(proc_["exit"], serde_json::json!({"signal": 9}), "the lander kills a hung rover");
    for p in bismarc_tests::pids_in(&s.dir) {
        assert!(!bismarc_tests::alive(p), "process {p} left behind");
    }
}

#[test]
fn an_external_kill_9_of_the_scout_is_seen_and_the_search_taken_over() {
    let mut s = Scratch::new("extkill");
    let config = ci_config();
    // Slow enough (60× real time) that the kill lands before the scout finds anything; the
    // brain's 1 cm/s approach to a cache makes the mission take most of an hour.
    let pid = s.start("m", &["--config", config.to_str().expect("utf-8"), "--pace", "60", "--max-sim-time", "2h"]);
    let pids = s.path("m").join("pids.json");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while !pids.exists() {
        assert!(std::time::Instant::now() < deadline, "no pids.json in 60 s");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    let listed = read_json(&pids);
    let scout =
        listed["processes"].as_array().expect("processes").iter().find(|p| p["name"] == "scout").expect("scout")["pid"]
            .as_i64()
            .expect("pid");
    nix::sys::signal::kill(nix::unistd::Pid::from_raw(scout as i32), nix::sys::signal::Signal::SIGKILL)
        .expect("kill -9");
    let status = s.wait(pid, std::time::Duration::from_secs(240)).expect("the mission ends");
    assert!(status.success());
    let report = read_json(&s.path("m").join("report.json"));
    let fate =
        report["rovers"].as_array().expect("rovers").iter().find(|r| r["name"] == "scout").expect("scout").clone();
    assert_eq!((fate["fate"].as_str(), fate["cause"].as_str()), (Some("dead"), Some("killed")), "{fate}");
    let events = std::fs::read_to_string(s.path("m").join("events.jsonl")).expect("events");
    assert!(events.contains("\"event\":\"takeover\""), "a retrieval rover takes the search over");
    assert!(
        report["caches_returned"].as_u64().unwrap_or(0) >= 1,
        "the takeover still brings caches home: {}",
        report["caches_returned"]
    );
    for p in bismarc_tests::pids_in(&s.dir) {
        assert!(!bismarc_tests::alive(p), "process {p} left behind");
    }
}
