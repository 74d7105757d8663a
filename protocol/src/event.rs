//! The mission event log: one JSON object a line, ordered by
//! (tick, source, seq), and nothing in it that depends on the wall clock or on
//! how the processes were laid out. Same seed and config ⇒ same bytes.

use serde::{Deserialize, Serialize};

use crate::clock::tick_to_seconds;

/// How a mission ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Every cache returned.
    Success,
    /// Some caches returned.
    Partial,
    /// None returned.
    Failed,
    /// Stopped by the user (SIGINT/SIGTERM).
    Interrupted,
    /// The simulated time limit was reached first.
    Timeout,
}

impl Outcome {
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::Success => "success",
            Outcome::Partial => "partial",
            Outcome::Failed => "failed",
            Outcome::Interrupted => "interrupted",
            Outcome::Timeout => "timeout",
        }
    }

    /// The outcome of a mission that ran to its end with these counts.
    pub fn from_counts(returned: u32, total: u32) -> Self {
        if returned == total {
            Outcome::Success
        } else if returned > 0 {
            Outcome::Partial
        } else {
            Outcome::Failed
        }
    }
}

/// Why a rover is gone.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DeathCause {
    Killed,
    Hung,
    Fell,
    Tipped,
    Battery,
    Stuck,
    Timeout,
}

impl DeathCause {
    pub fn as_str(self) -> &'static str {
        match self {
            DeathCause::Killed => "killed",
            DeathCause::Hung => "hung",
            DeathCause::Fell => "fell",
            DeathCause::Tipped => "tipped",
            DeathCause::Battery => "battery",
            DeathCause::Stuck => "stuck",
            DeathCause::Timeout => "timeout",
        }
    }
}

/// What happened. The world stamps tick, source and seq.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum EventKind {
    MissionStarted { seed: u64, zone_m: f64, caches: u32, participants: Vec<String> },
    CachePlaced { cache: u8, x_m: f64, y_m: f64, hint_x_m: f64, hint_y_m: f64, hint_radius_m: f64 },
    ActivityChanged { activity: crate::messages::RoverActivity },
    CacheSighted { cache: u8, x_m: f32, y_m: f32 },
    BeaconDeployed { cache: u8, x_m: f64, y_m: f64 },
    Dispatched { rover: String, cache: Option<u8> },
    CachePicked { cache: u8, rover: String },
    CacheReturned { cache: u8, rover: String },
    RoverDied { rover: String, cause: DeathCause },
    RadioRejected { sender: String, reason: String },
    MissionEnded { outcome: Outcome, caches_returned: u32, caches_total: u32 },
}

/// One line of `events.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissionEvent {
    pub tick: u64,
    pub t_s: f64,
    pub source: String,
    pub seq: u32,
    #[serde(flatten)]
    pub kind: EventKind,
}

impl MissionEvent {
    pub fn new(tick: u64, source: &str, seq: u32, kind: EventKind) -> Self {
        // Rounded so the text of t_s is a pure function of the tick.
        let t_s = (tick_to_seconds(tick) * 10.0).round() / 10.0;
        Self { tick, t_s, source: source.to_owned(), seq, kind }
    }

    /// Orders a batch of one tick by (tick, source, seq).
    pub fn sort(batch: &mut [MissionEvent]) {
        batch.sort_by(|a, b| (a.tick, &a.source, a.seq).cmp(&(b.tick, &b.source, b.seq)));
    }
}
