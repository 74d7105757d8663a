//! `bismarc campaign` on the small CI zone: rows, resuming without
//! duplicates, the CSV export, replaying one mission alone with its rerun
//! command, the same events in-process and as a real fleet with a kill, and
//! bad input (a foreign store, another config, an unknown flag) → exit 2.

use std::path::Path;
use std::process::Output;
use std::time::Duration;

use bismarc_tests::{bismarc, ci_config, read_json, text, wait_output, Scratch};

fn campaign(args: &[&str]) -> Output {
    let child = bismarc()
        .arg("campaign")
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("bismarc starts");
    wait_output(child, Duration::from_secs(300))
}

fn export(db: &Path, csv: &Path) -> Vec<Vec<String>> {
    let out = campaign(&["export", "--db", db.to_str().unwrap(), "--csv", csv.to_str().unwrap()]);
    assert!(out.status.success(), "export: {}", text(&out));
    let body = std::fs::read_to_string(csv).expect("the CSV was written");
    // No field of these runs holds a comma inside quotes except `fates`, which has none.
    body.lines().map(|l| l.split(',').map(str::to_owned).collect()).collect()
}

fn column<'a>(rows: &'a [Vec<String>], name: &str) -> Vec<&'a str> {
    let k = rows[0].iter().position(|c| c == name).unwrap_or_else(|| panic!("no column {name} in {:?}", rows[0]));
    rows[1..].iter().map(|r| r[k].as_str()).collect()
}

/// FNV-1a 64, as the campaign fingerprints an event log.
fn fnv(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

#[test]
fn a_campaign_resumes_exports_and_replays() {
    let s = Scratch::new("campaign");
    let config = ci_config();
    let config = config.to_str().unwrap();
    let db = s.path("c.sqlite");
    let out = s.path("c");
    let (db_s, out_s) = (db.to_str().unwrap(), out.to_str().unwrap());
    let args = |n: &'static str| {
        vec!["--config", config, "--missions", n, "--jobs", "2", "--seed", "3", "--db", db_s, "--out", out_s]
    };

    let first = campaign(&args("2"));
    assert!(first.status.success(), "{}", text(&first));
    let two = export(&db, &s.path("two.csv"));
    assert_eq!(two.len(), 3, "a header and two missions: {two:?}");
    assert_eq!(column(&two, "idx"), ["0", "1"]);
    let table = read_json(&out.join("table.json"));
    assert_eq!(table["missions"], 2);
    assert_eq!(table["caches_total"], 4);
    for f in ["table.md", "paths.png", "sols.png", "causes.png"] {
        let bytes = std::fs::read(out.join(f)).unwrap_or_else(|_| panic!("{f} is missing"));
        assert!(bytes.len() > 100, "{f} is nearly empty");
    }
    assert!(std::fs::read(out.join("paths.png")).unwrap().starts_with(b"\x89PNG"));

    // An interrupted campaign is one with fewer missions done: extending it
    // runs only the missing one and leaves the first two rows as they were.
    let second = campaign(&args("3"));
    assert!(second.status.success(), "{}", text(&second));
    let three = export(&db, &s.path("three.csv"));
    assert_eq!(column(&three, "idx"), ["0", "1", "2"]);
    let fixed = two[0].iter().position(|c| c == "fates").expect("a fates column") + 1;
    for i in 1..3 {
        assert_eq!(three[i][..fixed], two[i][..fixed], "finished mission {} was rerun or changed", i - 1);
    }
    let again = campaign(&args("3"));
    assert!(again.status.success(), "{}", text(&again));
    assert!(String::from_utf8_lossy(&again.stderr).contains("0 to run"), "{}", text(&again));
    assert_eq!(export(&db, &s.path("again.csv")), three, "a re-run changed the store");
    let seeds = column(&three, "seed");
    assert!(seeds[0] != seeds[1] && seeds[1] != seeds[2], "missions share a seed: {seeds:?}");

    // Mission 1 alone, with the command its row gives, makes the same events.
    let rerun = column(&three, "rerun")[1].to_owned();
    assert!(rerun.ends_with(&format!("--seed {}", seeds[1])), "the seed column is the rerun's seed: {rerun}");
    let words: Vec<&str> = rerun.split_whitespace().collect();
    assert_eq!(words[..2], ["bismarc", "run"]);
    let replay = s.path("replay");
    let alone = bismarc()
        .args(&words[1..])
        .args(["--in-process", "--out", replay.to_str().unwrap()])
        .output()
        .expect("bismarc run starts");
    assert!(alone.status.success(), "{rerun}: {}", text(&alone));
    let log = std::fs::read(replay.join("events.jsonl")).expect("events.jsonl");
    assert_eq!(fnv(&log), column(&three, "events_fnv")[1], "`{rerun}` gave other events than the campaign");

    // This build replays the store: it may resume it.
    let verified = campaign(&["verify", "--db", db_s, "--missions", "2", "--jobs", "2"]);
    assert!(verified.status.success(), "{}", text(&verified));
    let said = String::from_utf8_lossy(&verified.stdout);
    assert_eq!(said.matches("same events").count(), 2, "{said}");
    assert!(said.contains(&format!("mission 2 (seed {}): same events", seeds[2])), "{said}");

    // Bad input: nothing is overwritten, the file and the difference are named.
    let other = campaign(&[
        "--config",
        config,
        "--missions",
        "3",
        "--seed",
        "3",
        "--db",
        db_s,
        "--out",
        out_s,
        "--max-sim-time",
        "1h",
    ]);
    assert_eq!(other.status.code(), Some(2), "{}", text(&other));
    let err = String::from_utf8_lossy(&other.stderr);
    assert!(err.contains("c.sqlite") && err.contains("mission.max_sim_time"), "{err}");
    let reseeded = campaign(&["--config", config, "--missions", "3", "--seed", "4", "--db", db_s, "--out", out_s]);
    assert_eq!(reseeded.status.code(), Some(2), "{}", text(&reseeded));
    assert_eq!(export(&db, &s.path("after.csv")), three, "a refused command changed the store");
    let foreign = s.path("notes.sqlite");
    std::fs::write(&foreign, "not a database at all, just notes\n").unwrap();
    let refused = campaign(&["--config", config, "--missions", "1", "--db", foreign.to_str().unwrap(), "--out", out_s]);
    assert_eq!(refused.status.code(), Some(2), "{}", text(&refused));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("notes.sqlite"), "{}", text(&refused));
    let unverifiable = campaign(&["verify", "--db", foreign.to_str().unwrap()]);
    assert_eq!(unverifiable.status.code(), Some(2), "{}", text(&unverifiable));
    assert!(String::from_utf8_lossy(&unverifiable.stderr).contains("notes.sqlite"), "{}", text(&unverifiable));
    assert_eq!(std::fs::read_to_string(&foreign).unwrap(), "not a database at all, just notes\n");
    let unknown = campaign(&["--missions", "1", "--no-such-flag"]);
    assert_eq!(unknown.status.code(), Some(2), "{}", text(&unknown));
}

#[test]
fn a_killed_scout_gives_the_same_events_in_process_and_as_a_fleet() {
    let s = Scratch::new("campaign-kill");
    let config = ci_config();
    let config = config.to_str().unwrap();
    let mut fingerprints = Vec::new();
    for (name, extra) in [("ip", &[][..]), ("mp", &["--multi-process"][..])] {
        let db = s.path(&format!("{name}.sqlite"));
        let dir = s.path(name);
        let mut args = vec!["--config", config, "--missions", "1", "--seed", "9", "--kill", "scout@random:20s..40s"];
        args.extend_from_slice(&["--db", db.to_str().unwrap(), "--out", dir.to_str().unwrap()]);
        args.extend_from_slice(extra);
        let out = campaign(&args);
        assert!(out.status.success(), "{name}: {}", text(&out));
        let rows = export(&db, &s.path(&format!("{name}.csv")));
        let faults = column(&rows, "faults")[0].to_owned();
        assert!(faults.starts_with("kill:scout@"), "{name}: {faults}");
        assert!(column(&rows, "fates")[0].contains("scout:dead:killed"), "{name}: {:?}", column(&rows, "fates"));
        let mode = if name == "ip" { "in-process" } else { "multi-process" };
        assert_eq!(column(&rows, "mode")[0], mode);
        fingerprints.push((faults, column(&rows, "events_fnv")[0].to_owned()));
    }
    assert_eq!(fingerprints[0], fingerprints[1], "in-process and multi-process missions differ");
}
