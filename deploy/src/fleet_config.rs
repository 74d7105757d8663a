//! The mission configuration as `bismarc run` uses it: the file (or the
//! shipped paper fleet), then the command line's overrides.

use protocol::config::{ConfigError, MissionConfig};

use crate::cli::RunArgs;

/// The paper's fleet, shipped inside the binary so `cargo install` needs no files.
pub const PAPER_TOML: &str = include_str!("../fleets/paper.toml");

pub fn load(args: &RunArgs) -> Result<MissionConfig, ConfigError> {
    let (mut config, file) = match &args.config {
        Some(path) => (MissionConfig::from_file(path)?, path.display().to_string()),
        None => {
            (MissionConfig::from_toml(PAPER_TOML, "deploy/fleets/paper.toml")?, "deploy/fleets/paper.toml".to_owned())
        }
    };
    if let Some(n) = args.scouts {
        config.fleet.scouts = n;
    }
    if let Some(n) = args.retrievals {
        config.fleet.retrievals = n;
    }
    if let Some(d) = args.max_sim_time {
        config.mission.max_sim_time = format!("{}s", d.seconds);
    }
    config.validate(&format!("{file} (with command-line overrides)"))?;
    Ok(config)
}
