//! Every iceoryx2 service and zenoh key of a mission lives under
//! `bismarc/<mission-id>/…`, so that many missions can share one machine.

use serde::{Deserialize, Serialize};

/// The root of all names.
pub const ROOT: &str = "bismarc";

/// Who a participant is in the lockstep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    Scout,
    Retrieval,
    Lander,
}

impl Role {
    pub fn as_str(self) -> &'static str {
        match self {
            Role::Scout => "scout",
            Role::Retrieval => "retrieval",
            Role::Lander => "lander",
        }
    }
}

/// A mission's namespace.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MissionNames {
    mission_id: String,
}

impl MissionNames {
    pub fn new(mission_id: &str) -> Self {
        Self { mission_id: mission_id.to_owned() }
    }

    pub fn mission_id(&self) -> &str {
        &self.mission_id
    }

    /// A topic of this mission, e.g. `bismarc/<id>/tick/scout`.
    pub fn topic(&self, suffix: &str) -> String {
        format!("{ROOT}/{}/{suffix}", self.mission_id)
    }

    /// The world's ticks to one participant.
    pub fn tick_topic(&self, participant: &str) -> String {
        self.topic(&format!("tick/{participant}"))
    }

    /// Every participant's commands (and the lander's control notes) to the world.
    pub fn command_topic(&self) -> String {
        self.topic("command")
    }

    /// The zenoh mirror of the frames one sender put on the air.
    pub fn radio_key(&self, sender: &str) -> String {
        self.topic(&format!("radio/{sender}"))
    }

    /// The liveliness token of one process.
    pub fn alive_key(&self, process: &str) -> String {
        self.topic(&format!("alive/{process}"))
    }

    /// Every liveliness token of the mission.
    pub fn alive_all(&self) -> String {
        self.topic("alive/*")
    }
}

/// The process name of the `index`-th (0-based) rover of `role` when the fleet
/// has `of_role` of them: `scout` alone, else `scout-1`, `scout-2`…;
/// retrieval rovers are always numbered.
pub fn rover_name(role: Role, index: usize, of_role: usize) -> String {
    match role {
        Role::Scout if of_role == 1 => "scout".to_owned(),
        Role::Lander => "lander".to_owned(),
        _ => format!("{}-{}", role.as_str(), index + 1),
    }
}

/// A mission id that is unique on this machine: seed, time and process id.
pub fn new_mission_id(seed: u64) -> String {
    let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap_or_default();
    format!("s{seed}-{:x}{:05x}-{}", now.as_secs(), now.subsec_micros(), std::process::id())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_the_contract() {
        assert_eq!(rover_name(Role::Scout, 0, 1), "scout");
        assert_eq!(rover_name(Role::Scout, 1, 2), "scout-2");
        assert_eq!(rover_name(Role::Retrieval, 0, 2), "retrieval-1");
        let n = MissionNames::new("m1");
        assert_eq!(n.radio_key("scout"), "bismarc/m1/radio/scout");
        assert_eq!(n.tick_topic("retrieval-2"), "bismarc/m1/tick/retrieval-2");
    }
}
