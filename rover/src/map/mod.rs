//! The landmark map (paper §3, DESIGN §5): detail only where something
//! happens — obstacles and caches — chained by odometry, and indexed by the
//! FSOFM response so "have I seen one like this?" is a lookup, not a search.
//!
//! There is no occupancy grid: 1 km² at 5 cm would be 400 MB, while a
//! landmark costs 4 B (obstacle) or 12 B (cache) plus a 4 B odometry link
//! and a 1 B tag on the radio. Positions are kept in decimetres of the zone
//! frame as the recording rover's dead reckoning saw them; a rover that
//! recognizes a landmark from someone else's map corrects its own drift
//! ([`LandmarkMap::relocalize`]).
//!
//! Pure: values in, values out; no I/O, no clock.

mod payload;
mod relocalize;
mod segment;
mod snapshot;
#[cfg(test)]
mod tests;

use std::collections::BTreeMap;

use protocol::messages::Pose;

pub use payload::{
    range_class, Action, CacheReading, CacheSweep, Obstacle, ObstacleReading, Payload, SpeedClass, CLASS_SECTORS,
    HEADING_STEPS, HEIGHT_STEP_M, RANGE_SECTORS, RANGE_UNIT_M, SLOPE_STEP_RAD, SWEEP_DISTANCE_MAX, SWEEP_REACH_M,
    UNKNOWN_CACHE,
};
pub use relocalize::{PoseCorrection, RelocalizeConfig};
pub use segment::{segment_len, LINK_BYTES, RECORD_TAG_BYTES, SEGMENT_FORMAT, SEGMENT_HEADER_BYTES};
pub use snapshot::MapSnapshot;

/// Link resolution: one decimetre. Absolute positions are quantized first and
/// links are differences of quantized positions, so rounding never accumulates
/// along a chain: every landmark is within half a decimetre per axis of where
/// its recorder believed it was.
pub const LINK_STEP_M: f32 = 0.1;

/// Why a map segment could not be read or a landmark not recorded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MapError {
    #[error("map segment truncated: {need} bytes needed at offset {at}, {have} present")]
    Truncated { at: usize, need: usize, have: usize },
    #[error("unknown map segment format {0:#04x}")]
    BadFormat(u8),
    #[error("unknown landmark tag {0:#04x}")]
    BadTag(u8),
    #[error("action code {0} is not one of the six FSOFM actions")]
    BadAction(u8),
    #[error("slope class nibble {0:#x} is reserved")]
    BadSlope(u8),
    #[error("map segment declares no landmarks")]
    EmptySegment,
    #[error("landmark sequence numbers overflow ({first} + {count})")]
    SeqOverflow { first: u16, count: u16 },
    #[error("a segment from this rover's own id {0} cannot be merged")]
    OwnRover(u8),
    #[error("the map holds the maximum of 65536 own landmarks")]
    Full,
}

/// Landmark kind, the top of the index key.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Kind {
    Obstacle,
    Cache,
}

/// Globally unique landmark name: who recorded it and its place in that
/// rover's chain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LandmarkId {
    pub rover: u8,
    pub seq: u16,
}

/// The index key derived from the FSOFM response, computable from the
/// payload alone, so a received landmark is indexed exactly like one seen.
///
/// Ordered kind → response → context, so all landmarks that drew the same
/// FSOFM response form one contiguous range of the index.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LandmarkKey {
    pub kind: Kind,
    /// The FSOFM's winning action at the landmark: the action taken after an
    /// obstacle, Goal at a cache.
    pub response: Action,
    /// Obstacle: action before × 4 + height band; cache: dominant sweep class.
    pub context: u8,
}

/// Height bands of the key: drop, drive-over, course change, wall.
fn height_band(height_q: i8) -> u8 {
    let h = f32::from(height_q) * HEIGHT_STEP_M;
    if h < -0.05 {
        0
    } else if h < 0.15 {
        1
    } else if h < 0.40 {
        2
    } else {
        3
    }
}

impl LandmarkKey {
    pub fn of(payload: &Payload) -> Self {
        match payload {
            Payload::Obstacle(o) => LandmarkKey {
                kind: Kind::Obstacle,
                response: o.after,
                context: o.before.code() * 4 + height_band(o.height_q),
            },
            Payload::Cache(c) => {
                LandmarkKey { kind: Kind::Cache, response: Action::Goal, context: c.dominant_class().code() }
            }
        }
    }
}

/// One landmark and where its recorder's odometry put it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Landmark {
    pub id: LandmarkId,
    /// Zone frame, decimetres.
    pub x_dm: i16,
    pub y_dm: i16,
    pub payload: Payload,
}

impl Landmark {
    pub fn x_m(&self) -> f32 {
        f32::from(self.x_dm) * LINK_STEP_M
    }

    pub fn y_m(&self) -> f32 {
        f32::from(self.y_dm) * LINK_STEP_M
    }

    pub fn key(&self) -> LandmarkKey {
        LandmarkKey::of(&self.payload)
    }
}

/// Quantizes metres to decimetres, saturating at the i16 range.
pub fn to_dm(m: f32) -> i16 {
    if m.is_nan() {
        return 0;
    }
    (m / LINK_STEP_M).round().clamp(f32::from(i16::MIN), f32::from(i16::MAX)) as i16
}

/// A rover's landmark map: its own chain plus whatever it merged from others.
#[derive(Debug, Clone)]
pub struct LandmarkMap {
    rover: u8,
    /// Where this rover's chain starts (its odometry origin), decimetres.
    origin_dm: (i16, i16),
    landmarks: Vec<Landmark>,
    by_id: BTreeMap<LandmarkId, usize>,
    index: BTreeMap<LandmarkKey, Vec<usize>>,
    /// Positions (into `landmarks`) of this rover's own chain, by seq.
    own: Vec<usize>,
    relocalize: RelocalizeConfig,
}

impl LandmarkMap {
    /// An empty map for rover `rover`, whose chain starts at `origin` (the
    /// pose its odometry starts from).
    pub fn new(rover: u8, origin: Pose) -> Self {
        LandmarkMap {
            rover,
            origin_dm: (to_dm(origin.x_m), to_dm(origin.y_m)),
            landmarks: Vec::new(),
            by_id: BTreeMap::new(),
            index: BTreeMap::new(),
            own: Vec::new(),
            relocalize: RelocalizeConfig::default(),
        }
    }

    pub fn with_relocalize_config(mut self, config: RelocalizeConfig) -> Self {
        self.relocalize = config;
        self
    }

    pub fn rover(&self) -> u8 {
        self.rover
    }

    /// The sequence number the next own landmark will get; pass an earlier
    /// value of this to [`LandmarkMap::segment_since`] to send what is new.
    pub fn next_seq(&self) -> u16 {
        self.own.len() as u16
    }

    pub fn len(&self) -> usize {
        self.landmarks.len()
    }

    pub fn is_empty(&self) -> bool {
        self.landmarks.is_empty()
    }

    pub fn landmarks(&self) -> &[Landmark] {
        &self.landmarks
    }

    pub fn get(&self, id: LandmarkId) -> Option<&Landmark> {
        self.by_id.get(&id).map(|&i| &self.landmarks[i])
    }

    /// Records an obstacle met at `pose` (the rover's odometry estimate).
    pub fn record_obstacle(&mut self, pose: Pose, reading: &ObstacleReading) -> Result<LandmarkId, MapError> {
        self.record(pose, Payload::Obstacle(Obstacle::quantize(reading)))
    }

    /// Records the 360° sweep taken at a cache from `pose`.
    pub fn record_cache(&mut self, pose: Pose, reading: &CacheReading) -> Result<LandmarkId, MapError> {
        self.record(pose, Payload::Cache(CacheSweep::quantize(reading)))
    }

    /// Records an already-quantized payload (own chain).
    pub fn record(&mut self, pose: Pose, payload: Payload) -> Result<LandmarkId, MapError> {
        let seq = u16::try_from(self.own.len()).map_err(|_| MapError::Full)?;
        let id = LandmarkId { rover: self.rover, seq };
        let at = self.insert(Landmark { id, x_dm: to_dm(pose.x_m), y_dm: to_dm(pose.y_m), payload });
        self.own.push(at);
        Ok(id)
    }

    /// All landmarks whose key is exactly `key`.
    pub fn lookup(&self, key: LandmarkKey) -> impl Iterator<Item = &Landmark> + '_ {
        self.index.get(&key).into_iter().flatten().map(|&i| &self.landmarks[i])
    }

    /// All landmarks of `kind` that drew FSOFM response `response`, whatever
    /// their context: one range of the ordered index.
    pub fn lookup_response(&self, kind: Kind, response: Action) -> impl Iterator<Item = &Landmark> + '_ {
        let lo = LandmarkKey { kind, response, context: 0 };
        let hi = LandmarkKey { kind, response, context: u8::MAX };
        self.index.range(lo..=hi).flat_map(|(_, v)| v.iter()).map(|&i| &self.landmarks[i])
    }

    /// Adds a landmark not yet present; returns its position in `landmarks`.
    fn insert(&mut self, lm: Landmark) -> usize {
        let at = self.landmarks.len();
        self.index.entry(lm.key()).or_default().push(at);
        self.by_id.insert(lm.id, at);
        self.landmarks.push(lm);
        at
    }
}
