//! A landmark map as a plain value for a rover's checkpoint: every landmark
//! in its compact form (the same 4 or 12 bytes as on the radio), in the
//! order it was learnt, and which of them are the rover's own chain.

use serde::{Deserialize, Serialize};

use super::{CacheSweep, Landmark, LandmarkId, LandmarkMap, MapError, Obstacle, Payload};

/// One landmark: recorder, sequence number, zone position (dm) and payload bytes.
type Stored = (u8, u16, i16, i16, Vec<u8>);

/// A [`LandmarkMap`] without its indexes (they are rebuilt on restore).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapSnapshot {
    rover: u8,
    origin_dm: (i16, i16),
    landmarks: Vec<Stored>,
    /// Positions in `landmarks` of the rover's own chain, by seq.
    own: Vec<u32>,
}

impl LandmarkMap {
    pub fn snapshot(&self) -> MapSnapshot {
        let landmarks = self
            .landmarks
            .iter()
            .map(|lm| {
                let bytes = match lm.payload {
                    Payload::Obstacle(o) => o.to_bytes().to_vec(),
                    Payload::Cache(c) => c.to_bytes().to_vec(),
                };
                (lm.id.rover, lm.id.seq, lm.x_dm, lm.y_dm, bytes)
            })
            .collect();
        MapSnapshot {
            rover: self.rover,
            origin_dm: self.origin_dm,
            landmarks,
            own: self.own.iter().map(|&i| i as u32).collect(),
        }
    }

    /// The map `snapshot` was taken of (default re-localization settings).
    pub fn from_snapshot(snapshot: &MapSnapshot) -> Result<Self, MapError> {
        let mut map = LandmarkMap::new(snapshot.rover, protocol::messages::Pose::default());
        map.origin_dm = snapshot.origin_dm;
        for (rover, seq, x_dm, y_dm, bytes) in &snapshot.landmarks {
            let payload = if let Ok(b) = <[u8; 4]>::try_from(bytes.as_slice()) {
                Payload::Obstacle(Obstacle::from_bytes(b)?)
            } else if let Ok(b) = <[u8; 12]>::try_from(bytes.as_slice()) {
                Payload::Cache(CacheSweep::from_bytes(b)?)
            } else {
                return Err(MapError::Truncated { at: 0, need: 12, have: bytes.len() });
            };
            map.insert(Landmark { id: LandmarkId { rover: *rover, seq: *seq }, x_dm: *x_dm, y_dm: *y_dm, payload });
        }
        for &at in &snapshot.own {
            if at as usize >= map.landmarks.len() {
                return Err(MapError::Truncated { at: at as usize, need: 1, have: map.landmarks.len() });
            }
            map.own.push(at as usize);
        }
        Ok(map)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::{Action, CacheReading, ObstacleReading};
    use protocol::messages::Pose;

    #[test]
    fn a_map_comes_back_from_its_snapshot() {
        let mut map = LandmarkMap::new(0, Pose::default());
        let reading = ObstacleReading {
            relative_height_m: 0.2,
            before: Action::Forward,
            after: Action::TurnLeft,
            speed_before_mps: 0.3,
            speed_after_mps: 0.03,
            heading_rad: 1.0,
            pitch_rad: 0.0,
            roll_rad: 0.0,
        };
        map.record_obstacle(Pose { x_m: 3.0, y_m: 4.0, heading_rad: 0.0 }, &reading).unwrap();
        let cache = CacheReading { cache: Some(1), range_m: [2.0; 16], classes: [Action::Goal; 8] };
        map.record_cache(Pose { x_m: 5.0, y_m: 6.0, heading_rad: 0.0 }, &cache).unwrap();
        let back = LandmarkMap::from_snapshot(&map.snapshot()).unwrap();
        assert_eq!(back.landmarks(), map.landmarks());
        assert_eq!(back.next_seq(), map.next_seq());
        assert_eq!(back.segment_since(0), map.segment_since(0));
    }
}
