//! The one-screen summary `bismarc run` prints at the end.

use std::fmt::Write;
use std::path::Path;

use lander::report::{ExitEntry, Report};

pub fn render(report: &Report, run_dir: &Path) -> String {
    let mut s = String::new();
    let speedup = if report.wall_seconds > 0.0 { report.sim_seconds / report.wall_seconds } else { 0.0 };
    let _ = writeln!(s, "mission {}  seed {}  transport {}", report.mission_id, report.seed, report.transport);
    let _ = writeln!(
        s,
        "outcome {}: {}/{} caches returned in {} of simulated time ({} ticks, {:.1} s wall, {:.0}x real time)",
        report.outcome.as_str(),
        report.caches_returned,
        report.caches_total,
        human_time(report.sim_seconds),
        report.ticks,
        report.wall_seconds,
        speedup
    );
    let _ = writeln!(s, "\n  {:<14} {:<10} {:>8} {:>10} {:>9}", "process", "role", "pid", "exit", "peak RSS");
    for p in &report.processes {
        let exit = match p.exit {
            Some(ExitEntry::Code(c)) => format!("code {c}"),
            Some(ExitEntry::Signal(n)) => format!("signal {n}"),
            None => "-".to_owned(),
        };
        let _ = writeln!(
            s,
            "  {:<14} {:<10} {:>8} {:>10} {:>6.1} MB",
            p.name,
            p.role,
            p.pid,
            exit,
            p.peak_rss_bytes as f64 / 1_048_576.0
        );
    }
    let _ = writeln!(s, "\n  {:<14} {:<10} {:<6} {:<8} {:>10}", "rover", "role", "fate", "cause", "driven");
    for r in &report.rovers {
        let cause = r.cause.map_or("-", |c| c.as_str());
        let _ =
            writeln!(s, "  {:<14} {:<10} {:<6} {:<8} {:>8.0} m", r.name, r.role.as_str(), r.fate, cause, r.distance_m);
    }
    let _ = writeln!(
        s,
        "\n  {:<14} {:>7} {:>10} {:>9} {:>8} {:>12} {:>7}",
        "radio", "frames", "payload B", "overhead", "dropped", "peak bit/s", "util"
    );
    for (name, r) in &report.radio {
        let _ = writeln!(
            s,
            "  {:<14} {:>7} {:>10} {:>9} {:>8} {:>12} {:>6.3}%",
            name,
            r.frames,
            r.payload_bytes,
            r.overhead_bytes,
            r.dropped,
            r.peak_bits_per_s,
            r.mean_utilization * 100.0
        );
    }
    let _ = writeln!(s, "\nrun folder: {}", run_dir.display());
    s
}

fn human_time(seconds: f64) -> String {
    if seconds >= protocol::clock::SOL_SECONDS {
        format!("{:.2} sol", seconds / protocol::clock::SOL_SECONDS)
    } else if seconds >= 3600.0 {
        format!("{:.2} h", seconds / 3600.0)
    } else if seconds >= 60.0 {
        format!("{:.1} min", seconds / 60.0)
    } else {
        format!("{seconds:.1} s")
    }
}
