//! The `bismarc` command line: subcommands, flags and their help.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

use protocol::clock::SimDuration;

#[derive(Debug, Parser)]
#[command(
    name = "bismarc",
    version,
    about = "BISMARC: multi-rover planetary cache retrieval, every rover its own process",
    after_help = "Examples:\n  bismarc run --seed 1                       # the paper's mission on localhost\n  bismarc run --config deploy/fleets/ci.toml  # a small mission in seconds\n  bismarc run --in-process --seed 1           # the same mission in one process\n  bismarc bench --json                        # lockstep and IPC figures"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run one mission: a lander, a world and one process per rover.
    #[command(
        after_help = "Examples:\n  bismarc run --seed 7 --max-sim-time 20min\n  bismarc run --transport zenoh --out /tmp/m1\n  bismarc run --pace 1.0            # real time, for demos\n  bismarc run --scouts 1 --retrievals 3\n  bismarc run --kill scout@2h        # SIGKILL the scout two sim hours in\n  bismarc run --fault cut:retrieval-1@10min..20min\n\nThe run folder (default runs/<mission-id>/) holds report.json, events.jsonl,\nlogs/<process>.jsonl, map.png, and while running pids.json and zenoh.json."
    )]
    Run(RunArgs),
    /// Measure IPC round trips and lockstep ticks (multi-process, in-process, zenoh).
    #[command(after_help = "Examples:\n  bismarc bench\n  bismarc bench --json --ticks 20000")]
    Bench(BenchArgs),
    /// Internal: a subscriber process of the raw iceoryx2 fan-out benchmark.
    #[command(hide = true)]
    BenchEcho(BenchEchoArgs),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TransportChoice {
    Iceoryx2,
    Zenoh,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// Mission seed: varies starts, cache sites and sensor noise (the terrain has its own [terrain] seed).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Fleet config (TOML). Default: the paper's settings (deploy/fleets/paper.toml).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Run folder. Default: runs/<mission-id>/.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Wire the same crates in one process over the in-memory transport.
    #[arg(long)]
    pub in_process: bool,
    /// Backend of the lockstep between processes.
    #[arg(long, value_enum, default_value = "iceoryx2")]
    pub transport: TransportChoice,
    /// Simulated seconds per wall second (1.0 = real time). Default: as fast as possible.
    #[arg(long, value_parser = parse_pace)]
    pub pace: Option<f64>,
    /// End the mission after this much simulated time: 90s, 10min, 2h, 3sol, 1.5sol.
    #[arg(long)]
    pub max_sim_time: Option<SimDuration>,
    /// Number of scouts (overrides the config).
    #[arg(long)]
    pub scouts: Option<u32>,
    /// Number of retrieval rovers (overrides the config).
    #[arg(long)]
    pub retrievals: Option<u32>,
    /// Inject a fault, KIND:NAME@TIME[..TIME] (repeatable): kill (SIGKILL), hang (SIGSTOP),
    /// cut (modem silent), flood (modem saturates its link with junk). NAME: a process or a role.
    #[arg(long = "fault", value_name = "KIND:NAME@TIME[..TIME]")]
    pub faults: Vec<protocol::fault::Fault>,
    /// Shorthand for --fault kill:NAME@TIME (repeatable).
    #[arg(long = "kill", value_name = "NAME@TIME", value_parser = parse_kill)]
    pub kills: Vec<protocol::fault::Fault>,
}

impl RunArgs {
    /// Every fault of the run, `--kill` ones included.
    pub fn all_faults(&self) -> Vec<protocol::fault::Fault> {
        self.faults.iter().chain(&self.kills).cloned().collect()
    }
}

fn parse_kill(s: &str) -> Result<protocol::fault::Fault, String> {
    format!("kill:{s}").parse().map_err(|e: protocol::fault::FaultParseError| e.to_string())
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Lockstep ticks per measurement.
    #[arg(long, default_value_t = 10_000)]
    pub ticks: u64,
    /// Round trips of the raw fan-out measurement.
    #[arg(long, default_value_t = 10_000)]
    pub round_trips: u64,
    /// Bytes of the frame each tick carries to each rover (a stereo pair is 64 KiB).
    #[arg(long, default_value_t = 65_536)]
    pub frame_bytes: usize,
}

#[derive(Debug, Args)]
pub struct BenchEchoArgs {
    #[arg(long)]
    pub service: String,
}

fn parse_pace(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("pace must be a positive factor, found {s}"))
    }
}
