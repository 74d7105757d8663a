//! Injected faults: a kill falls on the same tick in every process layout,
//! is a real SIGKILL in the multi-process run, and is recorded.

use bismarc_tests::{ci_config, read_json, text, Scratch};

#[test]
fn a_killed_scout_dies_at_the_same_tick_in_both_layouts() {
    let mut s = Scratch::new("kill");
    let config = ci_config();
    let config = config.to_str().expect("utf-8");
    let args = ["--config", config, "--kill", "scout@90s", "--max-sim-time", "20min"];
    let out = s.run("mp", &args);
    assert!(out.status.success(), "{}", text(&out));
    let mut ip_args = args.to_vec();
    ip_args.push("--in-process");
    let out = s.run("ip", &ip_args);
    assert!(out.status.success(), "{}", text(&out));
    let mp = std::fs::read_to_string(s.path("mp").join("events.jsonl")).expect("log");
    let ip = std::fs::read_to_string(s.path("ip").join("events.jsonl")).expect("log");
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
