//! Faults a user injects into a mission: `KIND:NAME@TIME[..TIME]`.
//!
//! `kill` and `hang` act on a rover's process (the lander sends SIGKILL or
//! SIGSTOP at that sim time); `cut` silences its modem and `flood` makes it
//! saturate its link with junk, both for an interval. NAME is a process name
//! (`scout`, `retrieval-2`) or a role (`retrieval` = the first of that role).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::clock::{SimDuration, TICKS_PER_SECOND};
use crate::config::ParticipantSpec;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FaultKind {
    Kill,
    Hang,
    Cut,
    Flood,
}

impl FaultKind {
    pub fn as_str(self) -> &'static str {
        match self {
            FaultKind::Kill => "kill",
            FaultKind::Hang => "hang",
            FaultKind::Cut => "cut",
            FaultKind::Flood => "flood",
        }
    }
}

/// One injected fault, as the user wrote it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fault {
    pub kind: FaultKind,
    pub target: String,
    pub start_s: f64,
    /// End of the interval, for `cut` and `flood` (default: to the mission's end).
    pub end_s: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{input}`: {reason} (write KIND:NAME@TIME[..TIME], KIND one of kill, hang, cut, flood; e.g. kill:scout@2h, cut:retrieval-1@10min..20min)")]
pub struct FaultParseError {
    input: String,
    reason: String,
}

impl FromStr for Fault {
    type Err = FaultParseError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let err = |reason: &str| FaultParseError { input: s.to_owned(), reason: reason.to_owned() };
        let (kind, rest) = s.split_once(':').ok_or_else(|| err("no `:` after the kind"))?;
        let kind = match kind {
            "kill" => FaultKind::Kill,
            "hang" => FaultKind::Hang,
            "cut" => FaultKind::Cut,
            "flood" => FaultKind::Flood,
            _ => return Err(err("unknown kind")),
        };
        let (target, when) = rest.split_once('@').ok_or_else(|| err("no `@TIME`"))?;
        if target.is_empty() {
            return Err(err("no NAME"));
        }
        let time = |t: &str| t.parse::<SimDuration>().map(|d| d.seconds).map_err(|e| err(&e.to_string()));
        let (start_s, end_s) = match when.split_once("..") {
            Some((a, b)) => (time(a)?, Some(time(b)?)),
            None => (time(when)?, None),
        };
        if end_s.is_some_and(|e| e <= start_s) {
            return Err(err("the interval ends before it starts"));
        }
        Ok(Fault { kind, target: target.to_owned(), start_s, end_s })
    }
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}@{}s", self.kind.as_str(), self.target, self.start_s)?;
        if let Some(e) = self.end_s {
            write!(f, "..{e}s")?;
        }
        Ok(())
    }
}

impl Fault {
    /// The lockstep index of the participant this fault hits.
    pub fn resolve(&self, participants: &[ParticipantSpec]) -> Option<u8> {
        participants
            .iter()
            .position(|p| p.name == self.target)
            .or_else(|| participants.iter().position(|p| p.role.as_str() == self.target))
            .map(|i| i as u8)
    }

    pub fn start_tick(&self) -> u64 {
        (self.start_s * TICKS_PER_SECOND as f64).round() as u64
    }

    /// Whether `tick` is the fault's first.
    pub fn tick_starts(&self, tick: u64) -> bool {
        tick == self.start_tick()
    }

    /// Whether an interval fault is in force at `tick`.
    pub fn active_at(&self, tick: u64) -> bool {
        let end = self.end_s.map_or(u64::MAX, |e| (e * TICKS_PER_SECOND as f64).round() as u64);
        (self.start_tick()..end).contains(&tick)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_parse_with_intervals_and_roles() {
        let f: Fault = "kill:scout@2h".parse().unwrap();
        assert_eq!((f.kind, f.target.as_str(), f.start_s, f.end_s), (FaultKind::Kill, "scout", 7200.0, None));
        let f: Fault = "cut:retrieval@10min..20min".parse().unwrap();
        assert_eq!((f.start_s, f.end_s), (600.0, Some(1200.0)));
        let fleet = crate::config::MissionConfig::default().participants();
        assert_eq!(f.resolve(&fleet), Some(1), "a role names its first rover");
        assert!(f.active_at(6000) && !f.active_at(12_000) && !f.active_at(5999));
        for bad in ["kill", "zap:scout@1h", "kill:@1h", "kill:scout@soon", "cut:scout@2h..1h"] {
            assert!(bad.parse::<Fault>().is_err(), "{bad}");
        }
    }
}
