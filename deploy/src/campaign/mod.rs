//! `bismarc campaign`: the paper's experiment. Many missions on one study
//! zone, each seeded from (campaign seed, index) so any one can be replayed
//! alone with `bismarc run --seed`; results in a resumable SQLite store; the
//! paper's table and pictures from the store.

use std::fmt::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use clap::{Args, Subcommand};

use protocol::clock::SimDuration;

mod events;
mod export;
mod pictures;
pub(crate) mod runner;
mod seeds;
mod store;
mod table;
mod verify;

pub use seeds::{mission_seed, KillSpec};

#[derive(Debug, Args)]
pub struct CampaignCommand {
    #[command(subcommand)]
    pub sub: Option<CampaignSub>,
    #[command(flatten)]
    pub run: CampaignArgs,
}

#[derive(Debug, Subcommand)]
pub enum CampaignSub {
    /// Write a campaign store's missions as CSV, one row per mission.
    #[command(after_help = "Examples:\n  bismarc campaign export --db c.sqlite --csv c.csv")]
    Export(ExportArgs),
    /// Replay some of a store's missions and compare their events: may this build resume it?
    #[command(after_help = "Examples:\n  bismarc campaign verify --db campaign/results.sqlite --missions 3")]
    Verify(VerifyArgs),
}

#[derive(Debug, Args)]
pub struct VerifyArgs {
    /// The campaign store to check.
    #[arg(long)]
    pub db: PathBuf,
    /// Missions replayed, spread over the store (first and last included).
    #[arg(long, default_value_t = 3)]
    pub missions: u32,
    /// Missions run at once. Default: the number of cores.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=256))]
    pub jobs: Option<u32>,
}

#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The campaign store to read.
    #[arg(long)]
    pub db: PathBuf,
    /// Write the CSV here.
    #[arg(long)]
    pub csv: PathBuf,
}

#[derive(Debug, Args)]
pub struct CampaignArgs {
    /// Fleet config (TOML). Default: the paper's settings (deploy/fleets/paper.toml), as for `bismarc run`.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Missions in the campaign (mission indices 0..N).
    #[arg(long, default_value_t = 500)]
    pub missions: u32,
    /// Campaign seed: mission i runs with the seed derived from (this, i).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Missions run at once. Default: the number of cores.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=256))]
    pub jobs: Option<u32>,
    /// Results store (SQLite). Default: DIR/results.sqlite.
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// Folder for table.md, table.json, the pictures and the missions' run folders.
    #[arg(long, default_value = "campaign", value_name = "DIR")]
    pub out: PathBuf,
    /// Run every mission as a real fleet (`bismarc run`: one process per rover) instead of in-process.
    #[arg(long)]
    pub multi_process: bool,
    /// Kill a rover in every mission: NAME@TIME, NAME@random (a seeded whole second in the first
    /// half of the time limit) or NAME@random:A..B. Repeatable.
    #[arg(long = "kill", value_name = "NAME@WHEN")]
    pub kills: Vec<KillSpec>,
    /// End each mission after this much simulated time (overrides the config, as for `bismarc run`).
    #[arg(long)]
    pub max_sim_time: Option<SimDuration>,
    /// Number of scouts (overrides the config).
    #[arg(long)]
    pub scouts: Option<u32>,
    /// Number of retrieval rovers (overrides the config).
    #[arg(long)]
    pub retrievals: Option<u32>,
    /// Keep each in-process mission's events.jsonl in DIR/missions/<index>/.
    #[arg(long)]
    pub keep_events: bool,
}

pub fn main(cmd: &CampaignCommand) -> ExitCode {
    let result = match &cmd.sub {
        Some(CampaignSub::Export(a)) => export::run(a),
        Some(CampaignSub::Verify(a)) => verify::run(a),
        None => run(&cmd.run),
    };
    match result {
        Ok(code) => code,
        Err(Failure::BadInput(e)) => {
            eprintln!("bismarc campaign: {e}");
            ExitCode::from(2)
        }
        Err(Failure::Other(e)) => {
            eprintln!("bismarc campaign: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Bad input (exit 2) or a failure of the machinery (exit 1).
pub enum Failure {
    BadInput(String),
    Other(anyhow::Error),
}

impl From<anyhow::Error> for Failure {
    fn from(e: anyhow::Error) -> Self {
        Failure::Other(e)
    }
}

fn bad(e: impl std::fmt::Display) -> Failure {
    Failure::BadInput(e.to_string())
}

/// The `bismarc run` flags that give the same config as this campaign.
fn run_args(a: &CampaignArgs) -> crate::cli::RunArgs {
    crate::cli::RunArgs {
        seed: a.seed,
        config: a.config.clone(),
        out: None,
        in_process: false,
        transport: crate::cli::TransportChoice::Iceoryx2,
        pace: None,
        max_sim_time: a.max_sim_time,
        scouts: a.scouts,
        retrievals: a.retrievals,
        faults: Vec::new(),
        wait_subscribers: 0,
        model: None,
        kills: Vec::new(),
        on_rover_death: None,
    }
}

fn rerun_prefix(a: &CampaignArgs) -> String {
    let mut s = "bismarc run".to_owned();
    if let Some(c) = &a.config {
        let _ = write!(s, " --config {}", c.display());
    }
    if let Some(d) = a.max_sim_time {
        let _ = write!(s, " --max-sim-time {}s", d.seconds);
    }
    if let Some(n) = a.scouts {
        let _ = write!(s, " --scouts {n}");
    }
    if let Some(n) = a.retrievals {
        let _ = write!(s, " --retrievals {n}");
    }
    s
}

fn run(a: &CampaignArgs) -> Result<ExitCode, Failure> {
    let started = Instant::now();
    // The config exactly as `bismarc run` makes it from the same flags.
    let config = crate::fleet_config::load(&run_args(a)).map_err(bad)?;
    let terrain = Arc::new(world::terrain::Terrain::new(&config.terrain).map_err(bad)?);
    let participants = config.participants();
    for k in &a.kills {
        let probe = k.fault(0, 0, 1.0);
        if probe
            .resolve(&participants)
            .is_none_or(|p| participants[usize::from(p)].role == protocol::names::Role::Lander)
        {
            let names: Vec<&str> = participants
                .iter()
                .filter(|p| p.role != protocol::names::Role::Lander)
                .map(|p| p.name.as_str())
                .collect();
            return Err(bad(format!(
                "--kill {k}: no rover `{}` in this fleet (rovers: {})",
                k.target,
                names.join(", ")
            )));
        }
    }
    let db = a.db.clone().unwrap_or_else(|| a.out.join("results.sqlite"));
    if let Some(dir) = db.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| bad(format!("{}: {e}", dir.display())))?;
    }
    let mut store = store::Store::open(&db).map_err(bad)?;
    let identity = store::Identity {
        seed: a.seed,
        kills: a.kills.iter().map(ToString::to_string).collect::<Vec<_>>().join(" "),
        config: serde_json::to_value(&config).context("config as JSON")?,
        config_source: a
            .config
            .as_ref()
            .map_or_else(|| "deploy/fleets/paper.toml".to_owned(), |p| p.display().to_string()),
    };
    store.ensure_campaign(&identity).map_err(bad)?;
    std::fs::create_dir_all(&a.out).map_err(|e| bad(format!("{}: {e}", a.out.display())))?;

    let max_sim_s = config.max_sim_time().seconds;
    let done = store.done().map_err(bad)?;
    let todo: Vec<runner::Mission> = (0..a.missions)
        .filter(|i| !done.contains(i))
        .map(|index| {
            let seed = mission_seed(a.seed, index);
            let faults = a.kills.iter().enumerate().map(|(n, k)| k.fault(seed, n, max_sim_s)).collect();
            runner::Mission { index, seed, faults }
        })
        .collect();
    let multi_process = if a.multi_process {
        let config_file = a.out.join("campaign-config.toml");
        let text = toml::to_string(&config).context("the config as TOML")?;
        std::fs::write(&config_file, text).with_context(|| format!("cannot write {}", config_file.display()))?;
        let exe = std::env::current_exe().context("cannot find the bismarc executable")?;
        Some(runner::MultiProcess { exe, config_file })
    } else {
        None
    };
    let setup = runner::Setup {
        config,
        terrain,
        rerun_prefix: rerun_prefix(a),
        out: a.out.clone(),
        keep_events: a.keep_events,
        multi_process,
    };
    let jobs = a.jobs.map_or_else(|| std::thread::available_parallelism().map_or(1, usize::from), |j| j as usize);
    eprintln!(
        "bismarc campaign: seed {}, {} missions ({} done, {} to run) on {} job(s), {}; store {}",
        a.seed,
        a.missions,
        a.missions as usize - todo.len(),
        todo.len(),
        jobs,
        if a.multi_process { "multi-process" } else { "in-process" },
        db.display()
    );
    let shutdown = protocol::process::shutdown_flag().context("cannot install the signal handlers")?;
    let (errors, interrupted) = run_missions(&mut store, &setup, &todo, jobs, &shutdown)?;

    let rows = table::load_rows(store.conn(), a.missions).context("reading the store")?;
    let table = table::Table::new(&rows);
    let md = table.markdown();
    print!("{md}");
    let write = |name: &str, text: &[u8]| {
        let p = a.out.join(name);
        std::fs::write(&p, text).with_context(|| format!("cannot write {}", p.display()))
    };
    write("table.md", md.as_bytes())?;
    write("table.json", &serde_json::to_vec_pretty(&table).context("table as JSON")?)?;
    let panels = pictures::choose_panels(store.conn(), a.missions).context("reading paths from the store")?;
    pictures::write(&pictures::paths_png(&setup.terrain, &panels), &a.out.join("paths.png"))?;
    pictures::write(&pictures::sols_png(&table), &a.out.join("sols.png"))?;
    pictures::write(&pictures::causes_png(&table), &a.out.join("causes.png"))?;
    eprintln!(
        "bismarc campaign: {} of {} missions in the store; {:.1} s wall this run; table and pictures in {}",
        rows.len(),
        a.missions,
        started.elapsed().as_secs_f64(),
        a.out.display()
    );
    if interrupted {
        eprintln!("bismarc campaign: interrupted; run the same command again to continue");
        return Ok(ExitCode::from(130));
    }
    if errors > 0 {
        return Err(Failure::Other(anyhow::anyhow!(
            "{errors} mission(s) could not run (see above); run the same command again to retry them"
        )));
    }
    Ok(ExitCode::SUCCESS)
}

/// Runs `todo`, storing each mission as it finishes; returns (missions that
/// failed to run, whether the campaign was interrupted).
fn run_missions(
    store: &mut store::Store,
    setup: &runner::Setup,
    todo: &[runner::Mission],
    jobs: usize,
    shutdown: &Arc<std::sync::atomic::AtomicBool>,
) -> Result<(usize, bool), Failure> {
    let bar = indicatif::ProgressBar::new(todo.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} missions  {msg}  {elapsed_precise} ETA {eta}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let (mut returned, mut total, mut errors) = (0u64, 0u64, 0usize);
    let mut store_error: Option<store::StoreError> = None;
    runner::run_pool(setup, todo, jobs, shutdown, |m, result| match result {
        Ok(f) if f.interrupted() => {}
        Ok(f) => {
            if store_error.is_some() {
                return;
            }
            if let Err(e) = store.insert(&f) {
                store_error = Some(e);
                shutdown.store(true, std::sync::atomic::Ordering::Relaxed);
                return;
            }
            returned += u64::from(f.report.caches_returned);
            total += u64::from(f.report.caches_total);
            bar.set_message(format!("caches {returned}/{total} returned"));
            bar.inc(1);
        }
        Err(e) => {
            errors += 1;
            bar.suspend(|| eprintln!("bismarc campaign: mission {} (seed {}): {e:#}", m.index, m.seed));
        }
    });
    bar.finish_and_clear();
    if let Some(e) = store_error {
        return Err(Failure::Other(anyhow::Error::new(e)));
    }
    Ok((errors, shutdown.load(std::sync::atomic::Ordering::Relaxed)))
}
