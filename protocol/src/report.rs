//! What the world hands the lander when a mission ends (`world.json` in the
//! run folder): the facts only the world knows. The lander adds what only it
//! knows (processes, exits, memory) and writes `report.json`.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::event::{DeathCause, Outcome};
use crate::link::LinkReport;
use crate::names::Role;

/// One rover's fate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoverFate {
    pub name: String,
    pub role: Role,
    /// `alive` or `dead`.
    pub fate: String,
    pub cause: Option<DeathCause>,
    pub died_at_s: Option<f64>,
    pub distance_m: f64,
    /// Times its process was restarted (`fleet.on_rover_death = "restart"`).
    #[serde(default)]
    pub restarts: u32,
}

/// The world's account of a mission.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorldSummary {
    pub outcome: Outcome,
    pub caches_total: u32,
    pub caches_returned: u32,
    pub ticks: u64,
    pub sim_seconds: f64,
    /// Wall-clock seconds of the lockstep loop (not part of the event log).
    pub lockstep_wall_seconds: f64,
    pub rovers: Vec<RoverFate>,
    /// Per sender name.
    pub radio: BTreeMap<String, LinkReport>,
}
