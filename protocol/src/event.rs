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
///
/// Externally tagged on the wire (postcard cannot read internally tagged
/// enums); [`MissionEvent`] flattens it to `"event": "<kind>"` in the log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    Sunrise,
    Sunset,
    MissionStarted {
        seed: u64,
        zone_m: f64,
        caches: u32,
        participants: Vec<String>,
    },
    CachePlaced {
        cache: u8,
        x_m: f64,
        y_m: f64,
        hint_x_m: f64,
        hint_y_m: f64,
        hint_radius_m: f64,
    },
    ActivityChanged {
        activity: crate::messages::RoverActivity,
    },
    CacheSighted {
        cache: u8,
        x_m: f64,
        y_m: f64,
    },
    /// A rover gave up the cache it was sent for (see `RadioMessage::Unreachable`).
    CacheAbandoned {
        cache: u8,
    },
    BeaconDeployed {
        cache: u8,
        x_m: f64,
        y_m: f64,
    },
    Dispatched {
        rover: String,
        cache: Option<u8>,
    },
    CachePicked {
        cache: u8,
        rover: String,
    },
    CacheReturned {
        cache: u8,
        rover: String,
    },
    RoverDied {
        rover: String,
        cause: DeathCause,
    },
    /// A rover's process, dead since `died_tick`, is back from the checkpoint
    /// it took at `checkpoint_tick` (none: it had none and stays idle).
    Restarted {
        rover: String,
        died_tick: u64,
        checkpoint_tick: Option<u64>,
    },
    RadioRejected {
        sender: String,
        reason: String,
    },
    FaultInjected {
        kind: String,
        target: String,
    },
    /// A rover took over a teammate's task by impatience (ALLIANCE).
    Takeover {
        task: String,
    },
    MissionEnded {
        outcome: Outcome,
        caches_returned: u32,
        caches_total: u32,
    },
}

/// One line of `events.jsonl`:
/// `{"tick":…,"t_s":…,"source":…,"seq":…,"event":"<kind>",<fields of the kind>}`.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionEvent {
    pub tick: u64,
    pub t_s: f64,
    pub source: String,
    pub seq: u32,
    pub kind: EventKind,
}

impl Serialize for MissionEvent {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::{Error, SerializeMap};
        let kind = serde_json::to_value(&self.kind).map_err(S::Error::custom)?;
        let (name, fields) = match kind {
            serde_json::Value::Object(m) if m.len() == 1 => {
                m.into_iter().next().ok_or_else(|| S::Error::custom("empty event"))?
            }
            serde_json::Value::String(name) => (name, serde_json::Value::Null),
            other => return Err(S::Error::custom(format!("unexpected event shape {other}"))),
        };
        let mut map = serializer.serialize_map(None)?;
        map.serialize_entry("tick", &self.tick)?;
        map.serialize_entry("t_s", &self.t_s)?;
        map.serialize_entry("source", &self.source)?;
        map.serialize_entry("seq", &self.seq)?;
        map.serialize_entry("event", &name)?;
        if let serde_json::Value::Object(fields) = fields {
            for (k, v) in fields {
                map.serialize_entry(&k, &v)?;
            }
        }
        map.end()
    }
}

impl<'de> Deserialize<'de> for MissionEvent {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let mut m = serde_json::Map::<String, serde_json::Value>::deserialize(deserializer)?;
        let mut take = |k: &str| m.remove(k).ok_or_else(|| D::Error::missing_field_owned(k));
        let tick = take("tick")?.as_u64().ok_or_else(|| D::Error::custom("tick"))?;
        let t_s = take("t_s")?.as_f64().ok_or_else(|| D::Error::custom("t_s"))?;
        let source = take("source")?.as_str().map(str::to_owned).ok_or_else(|| D::Error::custom("source"))?;
        let seq = take("seq")?.as_u64().ok_or_else(|| D::Error::custom("seq"))? as u32;
        let name = take("event")?;
        let name = name.as_str().unwrap_or_default().to_owned();
        let kind_value = if m.is_empty() {
            serde_json::Value::String(name)
        } else {
            serde_json::json!({ name: serde_json::Value::Object(m) })
        };
        let kind = serde_json::from_value(kind_value).map_err(D::Error::custom)?;
        Ok(Self { tick, t_s, source, seq, kind })
    }
}

trait MissingOwned {
    fn missing_field_owned(field: &str) -> Self;
}

impl<E: serde::de::Error> MissingOwned for E {
    fn missing_field_owned(field: &str) -> Self {
        E::custom(format!("missing field `{field}`"))
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_lines_are_flat_and_read_back() {
        let e = MissionEvent::new(12, "world", 3, EventKind::CachePicked { cache: 1, rover: "retrieval-1".into() });
        let line = serde_json::to_string(&e).unwrap();
        assert_eq!(
            line,
            r#"{"tick":12,"t_s":1.2,"source":"world","seq":3,"event":"cache_picked","cache":1,"rover":"retrieval-1"}"#
        );
        let back: MissionEvent = serde_json::from_str(&line).unwrap();
        assert_eq!(back, e);
    }

    #[test]
    fn kinds_cross_the_wire() {
        let mut buf = Vec::new();
        let kinds = vec![EventKind::RoverDied { rover: "scout".into(), cause: DeathCause::Killed }];
        crate::wire::encode_vec(&kinds, &mut buf).unwrap();
        assert_eq!(crate::wire::decode::<Vec<EventKind>>(&buf).unwrap(), kinds);
    }
}
