//! The zenoh radio mirror seen from outside: a Python client using
//! eclipse-zenoh (not bismarc's code) subscribes before tick 0
//! (`--wait-subscribers 1`) and counts, from the stamps alone, what every
//! sender put on the air and its peak bits in any 1 s of simulated time; it
//! must equal the report.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

use bismarc_tests::{ci_config, read_json, text, wait_output, Scratch};

#[test]
fn an_outside_subscriber_counts_what_the_report_counts() {
    let mut s = Scratch::new("mirror");
    let run = s.path("m");
    std::fs::create_dir_all(&run).expect("run folder");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/observe_radio.py");
    let observer = Command::new("python3")
        .arg(&script)
        .arg(&run)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python3 runs (the CI installs eclipse-zenoh with pip)");
    let config = ci_config();
    let out = s.run("m", &["--config", config.to_str().expect("utf-8"), "--wait-subscribers", "1"]);
    assert!(out.status.success(), "{}", text(&out));
    let seen = wait_output(observer, Duration::from_secs(90));
    assert!(seen.status.success(), "observer: {}", text(&seen));
    let counted: serde_json::Value = serde_json::from_slice(&seen.stdout).expect("the observer prints JSON");
    let report = read_json(&run.join("report.json"));
    let radio = report["radio"].as_object().expect("radio");
    for (sender, r) in radio {
        let on_air = r["payload_bytes"].as_u64().unwrap_or(0) + r["overhead_bytes"].as_u64().unwrap_or(0);
        assert!(on_air > 0, "{sender} sent nothing");
        assert_eq!(counted[sender]["on_air_bytes"].as_u64(), Some(on_air), "{sender}: mirror and report disagree");
        assert_eq!(counted[sender]["frames"].as_u64(), r["frames"].as_u64(), "{sender}");
        assert_eq!(
            counted[sender]["attached_bytes"].as_u64(),
            r["payload_bytes"].as_u64(),
            "{sender}: the attachment is the frame's bytes"
        );
        assert_eq!(
            counted[sender]["peak_bits_per_s"].as_u64(),
            r["peak_bits_per_s"].as_u64(),
            "{sender}: peak bits per 1-s window recomputed from the stamps"
        );
        assert!(r["peak_bits_per_s"].as_u64().unwrap_or(u64::MAX) <= 1_000_000, "{sender}");
        assert_eq!(counted[sender]["lost"].as_u64(), Some(0), "{sender}: the default channel loses nothing");
    }
}
