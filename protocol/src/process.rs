//! What every bismarc process shell shares: the flags a parent passes to its
//! children, tracing to `logs/<process>.jsonl`, the shutdown flag, and the
//! transport the flags select.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use crate::config::MissionConfig;
use crate::names::MissionNames;
use crate::transport::TransportKind;

/// Flags every actor binary takes (flattened into each one's clap parser).
#[derive(Debug, Clone, clap::Args)]
pub struct CommonArgs {
    /// The mission's run folder: `config.json` is read from it, logs are written under it.
    #[arg(long)]
    pub run_dir: PathBuf,
    /// The mission id: every service and key lives under `bismarc/<mission-id>/`.
    #[arg(long)]
    pub mission_id: String,
    /// The backend that carries the lockstep.
    #[arg(long, value_enum, default_value = "iceoryx2")]
    pub transport: TransportArg,
    /// Zenoh locators to connect to (repeatable), e.g. tcp/127.0.0.1:7447.
    #[arg(long = "zenoh-connect")]
    pub zenoh_connect: Vec<String>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TransportArg {
    Iceoryx2,
    Zenoh,
}

impl From<TransportArg> for TransportKind {
    fn from(t: TransportArg) -> Self {
        match t {
            TransportArg::Iceoryx2 => TransportKind::Iceoryx2,
            TransportArg::Zenoh => TransportKind::Zenoh,
        }
    }
}

/// The file in the run folder that holds the configuration as used.
pub const CONFIG_FILE: &str = "config.json";

impl CommonArgs {
    pub fn transport_name(&self) -> &'static str {
        TransportKind::from(self.transport).as_str()
    }

    pub fn names(&self) -> MissionNames {
        MissionNames::new(&self.mission_id)
    }

    /// A child process's start: its configuration from the run folder (a bad
    /// one is exit code 2) and its log under `logs/<process>.jsonl`.
    pub fn start(&self, binary: &str, process: &str) -> Result<MissionConfig, std::process::ExitCode> {
        let config = self.load_config().map_err(|e| {
            eprintln!("{binary}: {e}");
            std::process::ExitCode::from(2)
        })?;
        init_tracing(&self.run_dir, process).map_err(|e| {
            eprintln!("{binary}: cannot open the log: {e}");
            std::process::ExitCode::FAILURE
        })?;
        Ok(config)
    }

    /// Reads the configuration the parent wrote into the run folder.
    pub fn load_config(&self) -> Result<MissionConfig, String> {
        let path = self.run_dir.join(CONFIG_FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let config: MissionConfig = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        config.validate(&path.display().to_string()).map_err(|e| e.to_string())?;
        Ok(config)
    }
}

/// Sends JSON-lines tracing to `<run_dir>/logs/<process>.jsonl`, filtered by
/// `RUST_LOG` (default `info`). Returns a guard-free setup: lines are written
/// as they come, so nothing is lost when the process is killed.
pub fn init_tracing(run_dir: &Path, process: &str) -> std::io::Result<()> {
    use tracing_subscriber::prelude::*;
    let dir = run_dir.join("logs");
    std::fs::create_dir_all(&dir)?;
    let file = std::fs::OpenOptions::new().create(true).append(true).open(dir.join(format!("{process}.jsonl")))?;
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let layer = tracing_subscriber::fmt::layer()
        .json()
        .with_current_span(true)
        .with_span_list(false)
        .with_writer(std::sync::Mutex::new(file));
    // A second init (tests calling run twice) keeps the first subscriber.
    let _ = tracing_subscriber::registry().with(filter).with(layer).try_init();
    Ok(())
}

/// A flag set by SIGINT or SIGTERM: shutdown is passed in, never discovered.
pub fn shutdown_flag() -> std::io::Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, Arc::clone(&flag))?;
    }
    Ok(flag)
}
