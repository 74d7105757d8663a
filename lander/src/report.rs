//! `report.json`: the mission's figures for people and scripts. Field names
//! are a contract (see README): add freely, rename never.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use protocol::config::MissionConfig;
use protocol::event::Outcome;
use protocol::link::LinkReport;
use protocol::report::{RoverFate, WorldSummary};

use crate::station::MissionRecord;

pub const SCHEMA_VERSION: u32 = 1;

/// How a process ended: `{"code": n}` or `{"signal": n}`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ExitEntry {
    Code(i32),
    Signal(i32),
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProcessEntry {
    pub role: String,
    pub name: String,
    pub pid: i32,
    /// `null` while alive.
    pub exit: Option<ExitEntry>,
    pub peak_rss_bytes: u64,
    /// Times the lander started this process anew (`fleet.on_rover_death = "restart"`).
    #[serde(default)]
    pub restarts: u32,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    pub schema_version: u32,
    pub mission_id: String,
    pub seed: u64,
    pub transport: String,
    pub config: MissionConfig,
    pub outcome: Outcome,
    pub caches_total: u32,
    pub caches_returned: u32,
    pub sim_seconds: f64,
    pub wall_seconds: f64,
    pub ticks: u64,
    pub processes: Vec<ProcessEntry>,
    pub rovers: Vec<RoverFate>,
    pub radio: BTreeMap<String, LinkReport>,
    /// What the lander's station heard: found, acquired and returned caches.
    pub record: MissionRecord,
}

impl Report {
    /// Puts the world's account and the lander's together. Without a world
    /// summary (the world died) the counts are the record's.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        mission_id: &str,
        seed: u64,
        transport: &str,
        config: &MissionConfig,
        world: Option<WorldSummary>,
        record: MissionRecord,
        processes: Vec<ProcessEntry>,
        wall_seconds: f64,
        interrupted: bool,
    ) -> Self {
        let caches_total = config.mission.caches;
        let returned = record.returned.len() as u32;
        let (outcome, caches_returned, sim_seconds, ticks, rovers, radio) = world.map_or_else(
            || (Outcome::from_counts(returned, caches_total), returned, 0.0, 0, Vec::new(), BTreeMap::new()),
            |w| (w.outcome, w.caches_returned, w.sim_seconds, w.ticks, w.rovers, w.radio),
        );
        Self {
            schema_version: SCHEMA_VERSION,
            mission_id: mission_id.to_owned(),
            seed,
            transport: transport.to_owned(),
            config: config.clone(),
            outcome: if interrupted { Outcome::Interrupted } else { outcome },
            caches_total,
            caches_returned,
            sim_seconds,
            wall_seconds,
            ticks,
            processes,
            rovers,
            radio,
            record,
        }
    }

    /// Writes atomically (temp file + rename) so a reader never sees half a report.
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        write_json_atomic(path, self)
    }
}

/// Writes `value` as pretty JSON to `path` via a temp file and rename.
pub fn write_json_atomic<T: Serialize>(path: &Path, value: &T) -> std::io::Result<()> {
    let tmp = path.with_extension("json.tmp");
    let text = serde_json::to_vec_pretty(value).map_err(std::io::Error::from)?;
    std::fs::write(&tmp, text)?;
    std::fs::rename(tmp, path)
}
