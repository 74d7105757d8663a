//! A multi-process mission runs as five processes and leaves the run folder
//! the README describes.

use std::collections::BTreeSet;

use bismarc_tests::{ci_config, read_json, text, Scratch};

#[test]
fn a_mission_writes_the_whole_run_folder() {
    let mut s = Scratch::new("folder");
    let config = ci_config();
    let out = s.run("m", &["--seed", "1", "--config", config.to_str().expect("utf-8")]);
    assert!(out.status.success(), "{}", text(&out));
    let dir = s.path("m");
    let report = read_json(&dir.join("report.json"));
    for key in [
        "schema_version",
        "mission_id",
        "seed",
        "config",
        "outcome",
        "caches_total",
        "caches_returned",
        "sim_seconds",
        "wall_seconds",
        "ticks",
        "processes",
        "rovers",
        "radio",
    ] {
        assert!(report.get(key).is_some(), "report.json lacks {key}");
    }
    assert_eq!(report["outcome"], "success", "the ci mission returns every cache");
    assert_eq!(report["caches_returned"], report["caches_total"]);
    let processes = report["processes"].as_array().expect("processes");
    let pids: BTreeSet<i64> = processes.iter().filter_map(|p| p["pid"].as_i64()).collect();
    assert_eq!(pids.len(), 5, "lander, world and three rovers, each its own pid");
    let names: BTreeSet<&str> = processes.iter().filter_map(|p| p["name"].as_str()).collect();
    assert_eq!(names, BTreeSet::from(["lander", "world", "scout", "retrieval-1", "retrieval-2"]));
    for p in processes {
        assert_eq!(p["exit"], serde_json::json!({"code": 0}), "{p}");
        assert!(p["peak_rss_bytes"].as_u64().unwrap_or(0) > 1 << 20, "{p}");
    }
    let radio = report["radio"].as_object().expect("radio");
    for sender in ["scout", "retrieval-1", "retrieval-2", "lander"] {
        let r = &radio[sender];
        assert!(r["frames"].as_u64().unwrap_or(0) > 0, "{sender} sent nothing");
        assert!(r["peak_bits_per_s"].as_u64().unwrap_or(u64::MAX) <= 1_000_000);
        assert!(r["by_class"]["beacon"]["frames"].as_u64().is_some());
    }
    for f in ["events.jsonl", "map.png", "config.json", "pids.json", "zenoh.json"] {
        assert!(dir.join(f).exists(), "run folder lacks {f}");
    }
    for name in names {
        let log = dir.join("logs").join(format!("{name}.jsonl"));
        let text = std::fs::read_to_string(&log).expect("a log per process");
        let first: serde_json::Value = serde_json::from_str(text.lines().next().expect("a line")).expect("JSON lines");
        assert!(first.get("level").is_some());
    }
    let zenoh = read_json(&dir.join("zenoh.json"));
    assert!(zenoh["locators"]
        .as_array()
        .expect("locators")
        .iter()
        .all(|l| l.as_str().unwrap_or("").starts_with("tcp/127.0.0.1:")));
    let png = std::fs::read(dir.join("map.png")).expect("map");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    // Events are ordered (tick, source, seq) and carry no wall-clock time.
    let events = std::fs::read_to_string(dir.join("events.jsonl")).expect("events");
    let keys: Vec<(u64, String, u64)> = events
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).expect("a JSON line");
            assert!(v.get("timestamp").is_none());
            (
                v["tick"].as_u64().expect("tick"),
                v["source"].as_str().expect("source").to_owned(),
                v["seq"].as_u64().expect("seq"),
            )
        })
        .collect();
    let mut sorted = keys.clone();
    sorted.sort();
    assert_eq!(keys, sorted);
}
