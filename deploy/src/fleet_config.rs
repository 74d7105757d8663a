//! The mission configuration as the CLI uses it: the file (or the shipped
//! paper fleet), its DEM path made relative to the file, then the command
//! line's overrides.

use std::path::Path;

use protocol::config::{ConfigError, MissionConfig};

use crate::cli::RunArgs;

/// The paper's fleet, shipped inside the binary so `cargo install` needs no files.
pub const PAPER_TOML: &str = include_str!("../fleets/paper.toml");

/// Reads `file` (or the paper fleet); a relative `[terrain] dem` is taken
/// relative to the config file's folder, as a reader of the file expects.
pub fn load_file(file: Option<&Path>) -> Result<(MissionConfig, String), ConfigError> {
    Ok(match file {
        Some(path) => {
            let mut config = MissionConfig::from_file(path)?;
            if let (Some(dem), Some(dir)) = (&config.terrain.dem, path.parent()) {
                if dem.is_relative() {
                    config.terrain.dem = Some(dir.join(dem));
                }
            }
            (config, path.display().to_string())
        }
        None => {
            (MissionConfig::from_toml(PAPER_TOML, "deploy/fleets/paper.toml")?, "deploy/fleets/paper.toml".to_owned())
        }
    })
}

/// The config of `file` and a world of mission `seed` on it, for the
/// commands that only look (`terrain`, `view`); bad input is printed and
/// becomes exit code 2.
pub fn world_for(file: Option<&Path>, seed: u64) -> Result<(MissionConfig, world::World), std::process::ExitCode> {
    let bad = |e: &dyn std::fmt::Display| {
        eprintln!("bismarc: {e}");
        std::process::ExitCode::from(2)
    };
    let (config, _) = load_file(file).map_err(|e| bad(&e))?;
    let options = world::WorldOptions { seed, ..world::WorldOptions::default() };
    // A bad DEM or an out-of-range field is bad input too, named.
    let world = world::World::new(&config, config.participants(), options).map_err(|e| bad(&e))?;
    Ok((config, world))
}

pub fn load(args: &RunArgs) -> Result<MissionConfig, ConfigError> {
    let (mut config, file) = load_file(args.config.as_deref())?;
    if let Some(n) = args.scouts {
        config.fleet.scouts = n;
    }
    if let Some(n) = args.retrievals {
        config.fleet.retrievals = n;
    }
    if let Some(m) = &args.model {
        // Absolute, because the rover processes read it from the run folder's config.json.
        config.brain.model = Some(std::path::absolute(m).unwrap_or_else(|_| m.clone()));
    }
    if let Some(policy) = args.on_rover_death {
        config.fleet.on_rover_death = policy;
    }
    if let Some(d) = args.max_sim_time {
        config.mission.max_sim_time = format!("{}s", d.seconds);
    }
    config.validate(&format!("{file} (with command-line overrides)"))?;
    Ok(config)
}
