//! Bad input is one clear line and exit code 2, never a panic.

use bismarc_tests::{bismarc, text, Scratch};

fn run_with_config(s: &Scratch, name: &str, toml: &str) -> (i32, String) {
    let path = s.path(&format!("{name}.toml"));
    std::fs::write(&path, toml).expect("write config");
    let out =
        bismarc().args(["run", "--config"]).arg(&path).arg("--out").arg(s.path(name)).output().expect("bismarc runs");
    (out.status.code().unwrap_or(-1), text(&out))
}

#[test]
fn unknown_flags_and_bad_values_are_clap_errors() {
    for args in [
        &["run", "--no-such-flag"][..],
        &["run", "--pace", "fast"],
        &["run", "--max-sim-time", "3 weeks"],
        &["run", "--transport", "carrier-pigeon"],
        &["frobnicate"],
    ] {
        let out = bismarc().args(args).output().expect("bismarc runs");
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", text(&out));
        assert!(!text(&out).contains("panicked"));
    }
}

#[test]
fn config_errors_name_the_file_the_field_and_the_place() {
    let s = Scratch::new("badcfg");
    let cases = [
        ("unknown", "[fleet]\nscouts = 1\nno_such_key = 3\n", "no_such_key"),
        ("toplevel", "no_such_key = 3\n", "no_such_key"),
        ("malformed", "[fleet\nscouts = 1\n", "unknown.toml"),
        ("type", "[fleet]\nscouts = \"one\"\n", "scouts"),
        ("zero", "[fleet]\nscouts = 0\nretrievals = 0\n", "0 rovers"),
        ("role", "[fleet]\npilots = 2\n", "pilots"),
    ];
    for (name, toml, needle) in cases {
        let (code, out) = run_with_config(&s, name, toml);
        assert_eq!(code, 2, "{name}: {out}");
        let needle = if name == "malformed" { format!("{name}.toml") } else { needle.to_owned() };
        assert!(out.contains(&needle), "{name}: message does not name `{needle}`: {out}");
        assert!(out.contains(&format!("{name}.toml")), "{name}: message does not name the file: {out}");
        assert!(!out.contains("panicked") && !out.contains("backtrace"), "{name}: {out}");
        assert_eq!(out.trim().lines().count(), 1, "{name}: one line, found: {out}");
    }
    let (code, out) = run_with_config(&s, "where", "[fleet]\nscouts = 1\n\n[mission]\ncaches = 2\nbogus = true\n");
    assert_eq!(code, 2);
    assert!(out.contains("where.toml:6:"), "line of the bad key: {out}");
}

#[test]
fn a_missing_config_file_is_named() {
    let out = bismarc().args(["run", "--config", "/nonexistent/fleet.toml"]).output().expect("bismarc runs");
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out).contains("/nonexistent/fleet.toml"), "{}", text(&out));
}
