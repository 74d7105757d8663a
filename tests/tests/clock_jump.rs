//! The night clock jump changes nothing but the wall time: a mission that
//! runs into the night, sleeps through it and finishes after sunrise logs
//! the same events with the jump on and off, in one process or many.

use bismarc_tests::{ci_config, read_json, text, Scratch};

/// The CI mission, started a few minutes before sunset at the Pathfinder
/// site on its second sol, so sunset falls in the middle of the search.
fn night_config(clock_jump: bool) -> String {
    let ci = std::fs::read_to_string(ci_config()).expect("ci.toml");
    let mut out = String::new();
    for line in ci.lines() {
        if line.starts_with("start_utc") {
            out.push_str("start_utc = \"1997-07-05T08:42:00Z\"\n");
        } else if line.starts_with("max_sim_time") {
            out.push_str("max_sim_time = \"16h\"\n");
        } else {
            out.push_str(line);
            out.push('\n');
        }
        if line == "[mission]" {
            out.push_str(if clock_jump { "clock_jump = true\n" } else { "clock_jump = false\n" });
        }
    }
    out
}

#[test]
fn jumping_the_night_gives_the_same_events_as_stepping_it() {
    let mut s = Scratch::new("clock-jump");
    let mut logs = Vec::new();
    for (name, jump, extra) in
        [("on", true, &["--in-process"][..]), ("off", false, &["--in-process"]), ("mp", true, &[])]
    {
        let config = s.path(&format!("{name}.toml"));
        std::fs::write(&config, night_config(jump)).expect("config written");
        let mut args = vec!["--seed", "1", "--config", config.to_str().expect("utf-8 path")];
        args.extend_from_slice(extra);
        let out = s.run(name, &args);
        assert!(out.status.success(), "{name}: {}", text(&out));
        logs.push((name, std::fs::read_to_string(s.path(name).join("events.jsonl")).expect("events.jsonl")));
    }
    let on = &logs[0].1;
    let sunset = on.lines().position(|l| l.contains("\"sunset\"")).expect("the mission sees a sunset");
    let sunrise = on.lines().position(|l| l.contains("\"sunrise\"")).expect("and the next sunrise");
    let ended = on.lines().position(|l| l.contains("\"mission_ended\"")).expect("and ends");
    assert!(sunset < sunrise && sunrise < ended, "sunset, sunrise, end in that order:\n{on}");
    for (name, log) in &logs[1..] {
        assert!(log == on, "events.jsonl with the jump on differs from {name}");
    }
    let report = read_json(&s.path("on").join("report.json"));
    assert!(report["caches_returned"].as_u64() > Some(0), "the mission still returns caches after the night");
}
