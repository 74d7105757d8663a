//! Same seed, same config ⇒ the same event log, byte for byte: two
//! multi-process runs, the in-process twin, and the zenoh transport.

use bismarc_tests::{ci_config, text, Scratch};

#[test]
fn multi_process_in_process_and_zenoh_logs_are_identical() {
    let config = ci_config();
    let config = config.to_str().expect("utf-8 path");
    for seed in ["1", "2", "3"] {
        let mut s = Scratch::new(&format!("determinism-{seed}"));
        let runs: [(&str, &[&str]); 4] =
            [("mp1", &[]), ("mp2", &[]), ("ip", &["--in-process"]), ("zenoh", &["--transport", "zenoh"])];
        let mut logs = Vec::new();
        for (name, extra) in runs {
            let mut args = vec!["--seed", seed, "--config", config];
            args.extend_from_slice(extra);
            let out = s.run(name, &args);
            assert!(out.status.success(), "seed {seed} {name}: {}", text(&out));
            let log = std::fs::read(s.path(name).join("events.jsonl")).expect("events.jsonl");
            assert!(log.len() > 100, "seed {seed} {name}: the event log is nearly empty");
            logs.push((name, log));
        }
        for (name, log) in &logs[1..] {
            assert!(*log == logs[0].1, "seed {seed}: events.jsonl of {name} differs from the first multi-process run");
        }
    }
}

#[test]
fn different_seeds_give_different_missions() {
    let config = ci_config();
    let config = config.to_str().expect("utf-8 path");
    let mut s = Scratch::new("seeds");
    for seed in ["4", "5"] {
        let out = s.run(seed, &["--seed", seed, "--config", config, "--in-process"]);
        assert!(out.status.success(), "{}", text(&out));
    }
    let a = std::fs::read(s.path("4").join("events.jsonl")).expect("log");
    let b = std::fs::read(s.path("5").join("events.jsonl")).expect("log");
    assert_ne!(a, b);
}
