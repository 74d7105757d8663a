//! `bismarc-lander`: the lander process. `bismarc run` starts it; it starts the rest.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;

use lander::fleet::{run_lander, LanderOptions};
use protocol::process::{shutdown_flag, CommonArgs};

/// The lander: deploys the world and the rovers, supervises them, writes report.json.
#[derive(Debug, Parser)]
#[command(name = "bismarc-lander", version)]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// Mission seed: starts, cache sites, sensor noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Simulated seconds per wall second (default: as fast as possible).
    #[arg(long)]
    pace: Option<f64>,
    /// Folder holding bismarc-world and bismarc-rover (default: beside this executable).
    #[arg(long)]
    bin_dir: Option<PathBuf>,
    /// Injected fault KIND:NAME@TIME[..TIME] (repeatable).
    #[arg(long = "fault")]
    faults: Vec<protocol::fault::Fault>,
    /// Outside subscribers to the radio mirror to wait for before tick 0.
    #[arg(long, default_value_t = 0)]
    wait_subscribers: usize,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let config = match args.common.start("bismarc-lander", "lander") {
        Ok(c) => c,
        Err(code) => return code,
    };
    let shutdown = match shutdown_flag() {
        Ok(f) => f,
        Err(e) => {
            eprintln!("bismarc-lander: {e}");
            return ExitCode::FAILURE;
        }
    };
    let bin_dir =
        args.bin_dir.clone().or_else(|| std::env::current_exe().ok()?.parent().map(PathBuf::from)).unwrap_or_default();
    let span = tracing::info_span!("lander", mission = %args.common.mission_id, rover = "lander", role = "lander");
    let _enter = span.enter();
    let options = LanderOptions {
        common: args.common,
        seed: args.seed,
        pace: args.pace,
        bin_dir,
        faults: args.faults,
        wait_subscribers: args.wait_subscribers,
    };
    match run_lander(&options, &config, &shutdown) {
        Ok(report) => {
            tracing::info!(outcome = report.outcome.as_str(), "mission over");
            ExitCode::SUCCESS
        }
        Err(e) => {
            tracing::error!(error = format!("{e:#}"), "mission failed");
            eprintln!("bismarc-lander: {e:#}");
            ExitCode::FAILURE
        }
    }
}
