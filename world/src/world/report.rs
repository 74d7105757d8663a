//! The world's account of a mission, for `world.json` and the report.

use protocol::clock::tick_to_seconds;
use protocol::event::Outcome;
use protocol::report::{RoverFate, WorldSummary};

use super::World;

impl World {
    /// The world's account of the mission so far.
    pub fn summary(&self, lockstep_wall_seconds: f64) -> WorldSummary {
        let ticks = self.tick + 1;
        let rovers = self
            .participants
            .iter()
            .zip(&self.bodies)
            .zip(&self.restarts)
            .filter_map(|((p, b), r)| b.as_ref().map(|b| (p, b, *r)))
            .map(|(p, b, restarts)| RoverFate {
                name: p.name.clone(),
                role: p.role,
                fate: if b.alive() { "alive" } else { "dead" }.to_owned(),
                cause: b.death.map(|(_, c)| c),
                died_at_s: b.death.map(|(t, _)| tick_to_seconds(t)),
                distance_m: b.distance_m,
                restarts,
            })
            .collect();
        WorldSummary {
            outcome: self.ended.unwrap_or(Outcome::Interrupted),
            caches_total: self.zone.caches.len() as u32,
            caches_returned: self.returned(),
            ticks,
            sim_seconds: tick_to_seconds(ticks),
            lockstep_wall_seconds,
            rovers,
            radio: self
                .participants
                .iter()
                .enumerate()
                .map(|(i, p)| (p.name.clone(), self.ether.report(i as u8)))
                .collect(),
        }
    }
}
