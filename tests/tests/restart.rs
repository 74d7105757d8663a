//! The restart policy (`[fleet] on_rover_death`, DESIGN §8): under
//! `restart` a killed scout comes back from its last checkpoint at the same
//! tick in both layouts and goes on working; by default it stays dead.

use bismarc_tests::{alive, ci_config, pids_in, read_json, text, Scratch};

/// ci.toml with `[fleet] on_rover_death = "<policy>"`.
fn config_with_policy(s: &Scratch, policy: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(ci_config()).expect("ci.toml");
    let text = text.replace("retrievals = 2\n", &format!("retrievals = 2\non_rover_death = \"{policy}\"\n"));
    assert!(text.contains("on_rover_death"), "ci.toml has a [fleet] table with retrievals = 2");
    let path = s.path(&format!("{policy}.toml"));
    std::fs::write(&path, text).expect("write config");
    path
}

fn events(path: &std::path::Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(path)
        .expect("events.jsonl")
        .lines()
        .map(|l| serde_json::from_str(l).expect("JSON line"))
        .collect()
}

fn named<'a>(report: &'a serde_json::Value, list: &str, name: &str) -> &'a serde_json::Value {
    report[list].as_array().expect(list).iter().find(|p| p["name"] == name).expect(name)
}

#[test]
fn a_killed_scout_is_restarted_from_its_checkpoint_in_both_layouts() {
    let mut s = Scratch::new("restart");
    let config = config_with_policy(&s, "restart");
    let args = ["--config", config.to_str().expect("utf-8"), "--kill", "scout@90s", "--max-sim-time", "20min"];
    let (mp, ip) = s.run_in_both_layouts(&args);
    assert!(mp == ip, "the restart falls on the same tick, from the same checkpoint, in both layouts");

    let log = events(&s.path("mp").join("events.jsonl"));
    let died = log.iter().find(|e| e["event"] == "rover_died").expect("the death is recorded");
    assert_eq!(
        (died["rover"].as_str(), died["cause"].as_str(), died["tick"].as_u64()),
        (Some("scout"), Some("killed"), Some(900))
    );
    let restarted = log.iter().find(|e| e["event"] == "restarted").expect("a restarted event");
    assert_eq!((restarted["rover"].as_str(), restarted["died_tick"].as_u64()), (Some("scout"), Some(900)));
    // 60 s of sim time later (fleet.restart_delay_s), from a checkpoint taken before the death.
    assert_eq!(restarted["tick"].as_u64(), Some(1500));
    let checkpoint = restarted["checkpoint_tick"].as_u64().expect("it had a checkpoint");
    assert!(checkpoint < 900, "checkpoint {checkpoint} is from before the death");
    // Working again: the scout reports or moves on after its restart.
    let working = log.iter().any(|e| {
        e["source"] == "scout"
            && e["tick"].as_u64() > Some(1500)
            && matches!(e["event"].as_str(), Some("cache_sighted" | "beacon_deployed" | "activity_changed"))
    });
    assert!(working, "the restarted scout carries on with its search");

    let report = read_json(&s.path("mp").join("report.json"));
    let process = named(&report, "processes", "scout");
    assert_eq!(process["restarts"], 1, "{process}");
    assert_eq!(process["exit"], serde_json::json!({"code": 0}), "the new process ends with the mission");
    let fate = named(&report, "rovers", "scout");
    assert_eq!((fate["fate"].as_str(), fate["restarts"].as_u64()), (Some("alive"), Some(1)), "{fate}");
    assert!(
        s.path("mp").join("checkpoints").join("scout.a.bin").exists()
            || s.path("mp").join("checkpoints").join("scout.b.bin").exists()
    );
    for p in pids_in(&s.dir) {
        assert!(!alive(p), "process {p} left behind");
    }
}

#[test]
fn by_default_a_killed_scout_stays_dead() {
    let mut s = Scratch::new("leave-dead");
    let config = ci_config();
    let args = ["--config", config.to_str().expect("utf-8"), "--kill", "scout@90s", "--max-sim-time", "10min"];
    let out = s.run("m", &args);
    assert!(out.status.success(), "{}", text(&out));
    let log = events(&s.path("m").join("events.jsonl"));
    assert!(log.iter().any(|e| e["event"] == "rover_died" && e["rover"] == "scout"), "the death is recorded");
    assert!(!log.iter().any(|e| e["event"] == "restarted"), "nothing restarts under leave-dead");
    assert!(!log.iter().any(|e| e["source"] == "scout" && e["tick"].as_u64() > Some(900)), "a dead scout says nothing");
    let report = read_json(&s.path("m").join("report.json"));
    assert_eq!(named(&report, "processes", "scout")["restarts"], 0);
    assert_eq!(named(&report, "processes", "scout")["exit"], serde_json::json!({"signal": 9}));
    assert_eq!(named(&report, "rovers", "scout")["fate"], "dead");
    assert!(!s.path("m").join("checkpoints").exists(), "no checkpoints without the restart policy");
}

#[test]
fn a_bad_policy_is_bad_input_naming_the_key() {
    let s = Scratch::new("bad-policy");
    let config = config_with_policy(&s, "revive");
    let out = bismarc_tests::bismarc()
        .args(["run", "--config", config.to_str().expect("utf-8")])
        .output()
        .expect("bismarc runs");
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("fleet.on_rover_death") && err.contains("leave-dead"), "{err}");
    let out = bismarc_tests::bismarc()
        .args(["run", "--config", ci_config().to_str().expect("utf-8"), "--on-rover-death", "revive"])
        .output()
        .expect("bismarc runs");
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
}
