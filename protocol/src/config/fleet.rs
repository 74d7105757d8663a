//! `[fleet]`: how many rovers of each role, and what the lander does when a
//! rover's process dies (DESIGN §8).

use serde::{Deserialize, Serialize};

use crate::event::DeathCause;

/// What the lander does when a rover's *process* dies (`killed`, `hung`).
/// A rover whose body died (`fell`, `battery`, …) stays dead either way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OnRoverDeath {
    /// Left dead, as a lost rover on Mars; the others adapt (impatience).
    #[default]
    LeaveDead,
    /// Restarted from its last checkpoint; its body waits where it stood.
    Restart,
}

impl OnRoverDeath {
    pub fn as_str(self) -> &'static str {
        match self {
            OnRoverDeath::LeaveDead => "leave-dead",
            OnRoverDeath::Restart => "restart",
        }
    }

    /// Whether a rover gone for `cause` comes back under this policy.
    pub fn restarts(self, cause: DeathCause) -> bool {
        self == OnRoverDeath::Restart && matches!(cause, DeathCause::Killed | DeathCause::Hung)
    }
}

impl std::str::FromStr for OnRoverDeath {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "leave-dead" => Ok(OnRoverDeath::LeaveDead),
            "restart" => Ok(OnRoverDeath::Restart),
            other => Err(format!("`{other}` is not a rover-death policy: use `leave-dead` or `restart`")),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FleetSection {
    pub scouts: u32,
    pub retrievals: u32,
    /// `leave-dead` (default) or `restart`.
    pub on_rover_death: OnRoverDeath,
    /// Simulated seconds from a rover's death to its restart (its body stands still meanwhile).
    pub restart_delay_s: f64,
    /// Restarts allowed per rover; one more process death and it stays dead.
    pub max_restarts: u32,
    /// Under `restart`, a rover checkpoints at least this often (simulated
    /// seconds of daylight), and whenever its activity changes.
    pub checkpoint_period_s: f64,
}

impl Default for FleetSection {
    fn default() -> Self {
        Self {
            scouts: 1,
            retrievals: 2,
            on_rover_death: OnRoverDeath::LeaveDead,
            restart_delay_s: 60.0,
            max_restarts: 3,
            checkpoint_period_s: 300.0,
        }
    }
}

impl FleetSection {
    /// Simulated ticks from a death to the restart (at least one).
    pub fn restart_delay_ticks(&self) -> u64 {
        crate::clock::seconds_to_ticks(self.restart_delay_s).max(1)
    }

    /// Simulated ticks between two periodic checkpoints (at least one).
    pub fn checkpoint_period_ticks(&self) -> u64 {
        crate::clock::seconds_to_ticks(self.checkpoint_period_s).max(1)
    }

    /// The checks serde cannot make; `Err((key, what is wrong))`.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub(super) fn validate(&self) -> Result<(), (&'static str, String)> {
        if !(self.restart_delay_s > 0.0 && self.restart_delay_s <= 86_400.0) {
            return Err((
                "fleet.restart_delay_s",
                format!("must be in (0, 86400] simulated seconds, not {}", self.restart_delay_s),
            ));
        }
        if !(self.checkpoint_period_s >= 1.0 && self.checkpoint_period_s <= 86_400.0) {
            return Err((
                "fleet.checkpoint_period_s",
                format!("must be in [1, 86400] simulated seconds, not {}", self.checkpoint_period_s),
            ));
        }
        if self.max_restarts > 100 {
            return Err(("fleet.max_restarts", format!("must be at most 100, not {}", self.max_restarts)));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::config::MissionConfig;

    #[test]
    fn the_default_leaves_a_dead_rover_dead() {
        let c = MissionConfig::from_toml("", "f.toml").unwrap();
        assert_eq!(c.fleet.on_rover_death, super::OnRoverDeath::LeaveDead);
        let c = MissionConfig::from_toml("[fleet]\non_rover_death = \"restart\"\n", "f.toml").unwrap();
        assert_eq!(c.fleet.on_rover_death, super::OnRoverDeath::Restart);
        assert!(c.fleet.on_rover_death.restarts(crate::event::DeathCause::Killed));
        assert!(!c.fleet.on_rover_death.restarts(crate::event::DeathCause::Fell));
    }

    #[test]
    fn a_bad_policy_is_named_with_the_choices() {
        let e = MissionConfig::from_toml("[fleet]\non_rover_death = \"revive\"\n", "f.toml").unwrap_err().to_string();
        assert!(e.starts_with("f.toml:2:"), "{e}");
        assert!(e.contains("fleet.on_rover_death") && e.contains("leave-dead") && e.contains("restart"), "{e}");
        for (toml, key) in [
            ("restart_delay_s = 0.0", "fleet.restart_delay_s"),
            ("checkpoint_period_s = nan", "fleet.checkpoint_period_s"),
        ] {
            let e = MissionConfig::from_toml(&format!("[fleet]\n{toml}\n"), "f.toml").unwrap_err().to_string();
            assert!(e.contains(key), "{toml}: {e}");
        }
    }
}
