//! The radio message set: everything a rover or the lander says over the
//! 1 Mbit/s link, in one documented place (DESIGN §5, the paper's §5).
//!
//! A message travels as the payload of one [`RadioFrame`](crate::wire::RadioFrame)
//! (at most [`MAX_FRAME_DATA`](crate::link::MAX_FRAME_DATA) octets); each
//! payload starts with the protocol version like every envelope.

use serde::{Deserialize, Serialize};

use crate::names::Role;
use crate::wire::{self, WireError};

/// Priority classes of the link, highest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MessageClass {
    /// Heartbeats, impatience and takeover: tiny, never starved.
    Control,
    /// Beacons, acquisition, return, dispatch orders.
    Beacon,
    /// Path segments and landmark-map deltas.
    PathMap,
    /// Wavelet-compressed images.
    Image,
}

impl MessageClass {
    pub const ALL: [MessageClass; 4] =
        [MessageClass::Control, MessageClass::Beacon, MessageClass::PathMap, MessageClass::Image];

    pub fn as_str(self) -> &'static str {
        match self {
            MessageClass::Control => "control",
            MessageClass::Beacon => "beacon",
            MessageClass::PathMap => "path_map",
            MessageClass::Image => "image",
        }
    }
}

/// A position estimate in the zone frame: metres from the south-west corner,
/// x east, y north; heading clockwise from north.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    pub x_m: f32,
    pub y_m: f32,
    pub heading_rad: f32,
}

/// What a rover is busy with, as it tells the others.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RoverActivity {
    Idle,
    Searching,
    Following,
    Approaching,
    Carrying,
    Homing,
    Sleeping,
    Done,
}

/// What the lander orders a rover to do.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum DispatchOrder {
    /// Fetch cache `cache` at the given position and bring it home.
    Retrieve { cache: u8, x_m: f32, y_m: f32 },
    /// Search a remaining cache site no teammate holds (a takeover of the scout's task).
    Scout,
    /// Everything known is returned: come home.
    GoHome,
    /// Follow participant `leader` (the scout) toward its next site (the paper's §5).
    Follow { leader: u8 },
}

/// One radio message.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum RadioMessage {
    /// "I am alive", sent by every participant.
    Heartbeat { role: Role, activity: RoverActivity },
    /// Position beacon: pose estimate, role, state and battery.
    Beacon { role: Role, pose: Pose, activity: RoverActivity, battery: f32 },
    /// The scout found a cache and deployed a beacon beside it.
    CacheFound { cache: u8, x_m: f32, y_m: f32 },
    /// Landmark-map segments of the sender's path (4 B per obstacle, 12 B per cache).
    Path {
        first_tick: u64,
        #[serde(with = "serde_bytes")]
        landmarks: Vec<u8>,
    },
    /// Landmarks added to the sender's map since its last delta.
    MapDelta {
        #[serde(with = "serde_bytes")]
        landmarks: Vec<u8>,
    },
    /// A wavelet-compressed image; `chunk` of `chunks` when fragmented.
    Image {
        view: u16,
        chunk: u16,
        chunks: u16,
        #[serde(with = "serde_bytes")]
        data: Vec<u8>,
    },
    /// The sender picked up cache `cache`.
    Acquisition { cache: u8, pose: Pose },
    /// The sender brought cache `cache` to the lander.
    Return { cache: u8 },
    /// The sender's patience with `task` has grown to `level` (0–1).
    Impatience { task: u8, level: f32 },
    /// The sender takes over `task` (ALLIANCE): the search of cache site
    /// `task`, so its teammates leave that site to it.
    Takeover { task: u8 },
    /// The lander's order to one participant (by its lockstep index).
    Dispatch { to: u8, order: DispatchOrder },
    /// Part `index` of `count` of a message too long for one frame; `data`
    /// is a slice of that message's encoding. Rides in the original's class.
    Fragment {
        class: MessageClass,
        message: u16,
        index: u16,
        count: u16,
        #[serde(with = "serde_bytes")]
        data: Vec<u8>,
    },
    /// A message its sender retransmits until its destination acknowledges
    /// it (see [`RadioMessage::reliable`]): `id` counts per sender, `data` is
    /// the message's own encoding. Added and removed by [`crate::link::Radio`].
    Reliable {
        id: u16,
        #[serde(with = "serde_bytes")]
        data: Vec<u8>,
    },
    /// Receipt of reliable message `id` of participant `to`.
    Ack { to: u8, id: u16 },
    /// The sender, sent for cache `cache`, gives it up: it came no nearer
    /// for hours (the paper's Mission 329, a cache "totally surrounded by
    /// rocky terrain"). The lander counts it lost and sends the rover on.
    Unreachable { cache: u8 },
}

impl RadioMessage {
    /// Whether losing this message would stall the mission, so that it is
    /// acknowledged and retransmitted: a found cache, an acquisition, a
    /// return, a cache given up (all for mission control) and a dispatch order (for its rover).
    /// Beacons and heartbeats repeat anyway; images and paths are replaced.
    pub fn reliable(&self) -> bool {
        matches!(
            self,
            RadioMessage::CacheFound { .. }
                | RadioMessage::Acquisition { .. }
                | RadioMessage::Return { .. }
                | RadioMessage::Unreachable { .. }
                | RadioMessage::Dispatch { .. }
        )
    }

    /// The link priority class this message rides in.
    pub fn class(&self) -> MessageClass {
        match self {
            RadioMessage::Heartbeat { .. }
            | RadioMessage::Impatience { .. }
            | RadioMessage::Takeover { .. }
            | RadioMessage::Ack { .. } => MessageClass::Control,
            RadioMessage::Beacon { .. }
            | RadioMessage::CacheFound { .. }
            | RadioMessage::Acquisition { .. }
            | RadioMessage::Return { .. }
            | RadioMessage::Unreachable { .. }
            | RadioMessage::Dispatch { .. }
            | RadioMessage::Reliable { .. } => MessageClass::Beacon,
            RadioMessage::Path { .. } | RadioMessage::MapDelta { .. } => MessageClass::PathMap,
            RadioMessage::Image { .. } => MessageClass::Image,
            RadioMessage::Fragment { class, .. } => *class,
        }
    }

    /// Encodes into `buf` (cleared first), version first.
    pub fn encode_into(&self, buf: &mut Vec<u8>) -> Result<(), WireError> {
        wire::encode_vec(self, buf)
    }

    /// Decodes one message; rejects other versions and trailing bytes.
    pub fn decode(bytes: &[u8]) -> Result<Self, WireError> {
        wire::decode(bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_round_trip() {
        let all = [
            RadioMessage::Heartbeat { role: Role::Scout, activity: RoverActivity::Searching },
            RadioMessage::CacheFound { cache: 2, x_m: 1.5, y_m: -3.0 },
            RadioMessage::Image { view: 1, chunk: 0, chunks: 3, data: vec![1, 2, 3] },
            RadioMessage::Dispatch { to: 1, order: DispatchOrder::Retrieve { cache: 0, x_m: 1.0, y_m: 2.0 } },
        ];
        let mut buf = Vec::new();
        for m in all {
            m.encode_into(&mut buf).unwrap();
            assert_eq!(RadioMessage::decode(&buf).unwrap(), m);
        }
    }

    #[test]
    fn garbage_is_rejected_not_panicked() {
        for bytes in [&[][..], &[1], &[1, 0, 200], &[9, 9, 9, 9]] {
            assert!(RadioMessage::decode(bytes).is_err());
        }
    }
}
