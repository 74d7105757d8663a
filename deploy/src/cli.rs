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
    /// Draw the study zone (hillshade, caches, hint circles, lander) or export it at full detail.
    #[command(
        after_help = "Examples:\n  bismarc terrain --out terrain.png\n  bismarc terrain --config deploy/fleets/paper-zone.toml --out zone.png --size 1024\n  bismarc terrain --export /tmp/t --region 400,400,500,500 --cell 0.05"
    )]
    Terrain(TerrainArgs),
    /// Render what a rover's stereo pair and goal camera see from a pose.
    #[command(
        after_help = "Examples:\n  bismarc view --at 500,500,90 --out view.png   # x, y in metres, heading degrees clockwise from north"
    )]
    View(ViewArgs),
    /// Run the paper's experiment: many missions on one study zone, results in SQLite, the paper's table.
    #[command(
        args_conflicts_with_subcommands = true,
        after_help = "Examples:\n  bismarc campaign --missions 500                      # the paper's experiment, in-process, all cores\n  bismarc campaign --missions 6 --jobs 2 --seed 4 --db c.sqlite --out c\n  bismarc campaign --missions 50 --multi-process       # every mission a real fleet\n  bismarc campaign --missions 100 --kill scout@random  # the scout killed at a seeded random time\n  bismarc campaign export --db c.sqlite --csv c.csv\n\nRe-running the same command resumes: finished missions are kept, the rest run.\nEach mission's rerun command (`bismarc run --seed ...`) is in its row."
    )]
    Campaign(crate::campaign::CampaignCommand),
    /// Measure IPC round trips and lockstep ticks (multi-process, in-process, zenoh).
    #[command(after_help = "Examples:\n  bismarc bench\n  bismarc bench --json --ticks 20000")]
    Bench(BenchArgs),
    /// Print a free-flow hierarchy (action selection): as Graphviz with --dot, else as a node list.
    #[command(
        after_help = "Examples:\n  bismarc ffh --dot | dot -Tsvg > find-cache.svg\n  bismarc ffh --dot --graph strategy\n  bismarc ffh --graph follow"
    )]
    Ffh(FfhArgs),
    /// Train the rover's visual brain (wavelet + FSOFM) on stereo pairs rendered from the world.
    #[command(
        after_help = "Examples:\n  bismarc train --pairs 500 --seed 11 --out m.bsom --json\n  bismarc train --out rover/models/default.bsom"
    )]
    Train(TrainArgs),
    /// Train and evaluate the visual brain at several vector lengths; writes sweep.csv and sweep.png.
    #[command(after_help = "Examples:\n  bismarc sweep-vector --out sweep/")]
    SweepVector(SweepArgs),
    /// Compare the scout's image codec with OpenJPEG on rendered rover views (PSNR at 0.25–2 bpp, times).
    #[command(
        after_help = "Examples:\n  bismarc codec-bench --out /tmp/codec   # writes codec.csv, codec_views.csv, codec.png"
    )]
    CodecBench(CodecBenchArgs),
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
    /// Hold tick 0 until N outside zenoh subscribers to bismarc/<mission-id>/radio/** are connected
    /// (see zenoh.json in the run folder), then mirror every frame losslessly.
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub wait_subscribers: usize,
    /// A trained FSOFM model for every rover's brain (`bismarc train --out`). Default: the built-in one.
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// What the lander does when a rover's process dies (overrides `[fleet] on_rover_death`):
    /// leave-dead (a lost rover, the default) or restart (from its last checkpoint).
    #[arg(long, value_name = "POLICY")]
    pub on_rover_death: Option<protocol::config::OnRoverDeath>,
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
pub struct TerrainArgs {
    /// Mission seed: where the lander and the caches are (the zone itself follows [terrain] seed).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Fleet config (TOML). Default: the paper's settings.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Write the picture here (PNG).
    #[arg(long, required_unless_present = "export")]
    pub out: Option<PathBuf>,
    /// Picture side in pixels.
    #[arg(long, default_value_t = 1024, value_parser = clap::value_parser!(u32).range(64..=8192))]
    pub size: u32,
    /// Tint the picture by the crude map handed to the rovers (green smooth → red impassable).
    #[arg(long)]
    pub crude: bool,
    /// Write height.png, height.json, rocks.csv and craters.csv of a region to this folder.
    #[arg(long)]
    pub export: Option<PathBuf>,
    /// The region to export, metres in the zone frame: X0,Y0,X1,Y1 (default: the whole zone).
    #[arg(long, value_parser = parse_region)]
    pub region: Option<[f64; 4]>,
    /// Export cell size, metres.
    #[arg(long, default_value_t = 1.0)]
    pub cell: f64,
}

fn parse_region(s: &str) -> Result<[f64; 4], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("`{s}`: write X0,Y0,X1,Y1 in metres"))?;
    match v[..] {
        [x0, y0, x1, y1] if x1 > x0 && y1 > y0 => Ok([x0, y0, x1, y1]),
        _ => Err(format!("`{s}`: write X0,Y0,X1,Y1 in metres with X1 > X0 and Y1 > Y0")),
    }
}

#[derive(Debug, Args)]
pub struct ViewArgs {
    /// Mission seed: where the caches and the lander are.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Fleet config (TOML). Default: the paper's settings.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Pose in the zone frame: X,Y in metres from the south-west corner, optional heading in degrees clockwise from north.
    #[arg(long, value_parser = parse_pose)]
    pub at: [f64; 3],
    /// Write the picture here (PNG).
    #[arg(long)]
    pub out: PathBuf,
}

fn parse_pose(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("`{s}`: write X,Y[,HEADING_DEG]"))?;
    match v[..] {
        [x, y] => Ok([x, y, 0.0]),
        [x, y, h] => Ok([x, y, h]),
        _ => Err(format!("`{s}`: write X,Y[,HEADING_DEG]")),
    }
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
    /// Measure only this part (`render`: the cameras' costs; `perception`: a
    /// rover's wavelet level and FSOFM recall); all parts when absent.
    #[arg(long, value_parser = ["render", "perception"])]
    pub only: Option<String>,
}

/// The hierarchies `bismarc ffh` can print.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FfhGraph {
    /// The scout's Find Cache (the paper's Fig. 7).
    FindCache,
    /// The retrieval rovers' follow behaviour (Mataric).
    Follow,
    /// The lander's mission strategy (the paper's §5).
    Strategy,
}

#[derive(Debug, Args)]
pub struct FfhArgs {
    /// Print a Graphviz `digraph` on stdout.
    #[arg(long)]
    pub dot: bool,
    /// Which hierarchy.
    #[arg(long, value_enum, default_value = "find-cache")]
    pub graph: FfhGraph,
}

#[derive(Debug, Args)]
pub struct CodecBenchArgs {
    /// Folder for codec.csv (means per rate), codec_views.csv (every view) and codec.png.
    #[arg(long)]
    pub out: PathBuf,
    /// Mission seed: the world the views are rendered in, and their poses.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Fleet config (TOML). Default: the paper's settings.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Number of rover views.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub views: u32,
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

#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Training pairs rendered (the held-out set is always 500 fresh pairs).
    #[arg(long, default_value_t = 500, value_parser = parse_pairs)]
    pub pairs: usize,
    /// Seed of the poses drawn (training and held-out streams) and of the training.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Write the model here.
    #[arg(long, default_value = "model.bsom")]
    pub out: PathBuf,
    /// Print one JSON object (epochs, train_recall, heldout_recall, confusion, model_path, model_bytes).
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Folder for sweep.csv and sweep.png.
    #[arg(long, default_value = ".")]
    pub out: PathBuf,
    /// Training pairs rendered.
    #[arg(long, default_value_t = 500, value_parser = parse_pairs)]
    pub pairs: usize,
    /// Seed of the poses and the training.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

fn parse_pairs(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(n) if (6..=20_000).contains(&n) => Ok(n),
        _ => Err(format!("`{s}`: write a number of pairs from 6 to 20000")),
    }
}
