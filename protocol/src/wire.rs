//! The lockstep envelopes and their one encode and one decode entry point.
//!
//! Every envelope is `version: u16 (LE)` followed by a postcard body. Decode
//! rejects another version and trailing bytes with a typed error: a bad
//! payload is a counted rejection, never a crash.

use serde::{Deserialize, Serialize};

use crate::event::{DeathCause, EventKind, Outcome};
use crate::messages::{MessageClass, Pose};
use crate::PROTOCOL_VERSION;

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum WireError {
    #[error("payload of {0} bytes is too short for a version header")]
    Short(usize),
    #[error("protocol version {found}, this build speaks {PROTOCOL_VERSION}")]
    Version { found: u16 },
    #[error("malformed payload: {0}")]
    Malformed(String),
    #[error("{0} trailing bytes after the payload")]
    Trailing(usize),
}

/// Encodes `value` into `buf` (cleared first). Reusing `buf` keeps the tick path allocation-free.
pub fn encode_vec<T: Serialize>(value: &T, buf: &mut Vec<u8>) -> Result<(), WireError> {
    buf.clear();
    buf.extend_from_slice(&PROTOCOL_VERSION.to_le_bytes());
    let body = std::mem::take(buf);
    *buf = postcard::to_extend(value, body).map_err(|e| WireError::Malformed(e.to_string()))?;
    Ok(())
}

/// Bytes `value` takes on the wire, version included.
pub fn encoded_len<T: Serialize>(value: &T) -> Result<usize, WireError> {
    postcard::experimental::serialized_size(value).map(|n| n + 2).map_err(|e| WireError::Malformed(e.to_string()))
}

/// Encodes `value` into exactly `buf` (sized with [`encoded_len`]), e.g. a loaned shared-memory slot.
pub fn encode_slice<T: Serialize>(value: &T, buf: &mut [u8]) -> Result<(), WireError> {
    if buf.len() < 2 {
        return Err(WireError::Short(buf.len()));
    }
    let (head, body) = buf.split_at_mut(2);
    head.copy_from_slice(&PROTOCOL_VERSION.to_le_bytes());
    let used = postcard::to_slice(value, body).map_err(|e| WireError::Malformed(e.to_string()))?.len();
    if used != body.len() {
        return Err(WireError::Trailing(body.len() - used));
    }
    Ok(())
}

/// Decodes one envelope, borrowing byte payloads from `bytes`.
pub fn decode<'a, T: Deserialize<'a>>(bytes: &'a [u8]) -> Result<T, WireError> {
    let (version, body) = match bytes {
        [a, b, body @ ..] => (u16::from_le_bytes([*a, *b]), body),
        _ => return Err(WireError::Short(bytes.len())),
    };
    if version != PROTOCOL_VERSION {
        return Err(WireError::Version { found: version });
    }
    let (value, rest) = postcard::take_from_bytes(body).map_err(|e| WireError::Malformed(e.to_string()))?;
    if !rest.is_empty() {
        return Err(WireError::Trailing(rest.len()));
    }
    Ok(value)
}

/// One frame a modem put on the air (payload = an encoded
/// [`RadioMessage`](crate::messages::RadioMessage), or junk from a faulty rover).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RadioFrame<'a> {
    /// Lockstep index of the sender.
    pub sender: u8,
    /// Per-sender sequence number.
    pub seq: u32,
    pub class: MessageClass,
    /// CRC-32 of the payload, stamped by the world; receivers check it.
    pub crc: u32,
    #[serde(borrow, with = "serde_bytes")]
    pub payload: &'a [u8],
}

/// A cache the goal camera sees, relative to the rover.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GoalSighting {
    pub cache: u8,
    pub range_m: f32,
    /// Bearing relative to the rover's heading, clockwise positive.
    pub bearing_rad: f32,
}

/// A deployed beacon as the rover's receiver measures it (within 200 m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BeaconFix {
    /// The cache the beacon marks.
    pub beacon: u8,
    pub range_m: f32,
    /// Relative to the rover's heading, clockwise positive.
    pub bearing_rad: f32,
}

/// Everything a rover's sensors tell it this tick.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SensorFrame {
    /// PLACEHOLDER: replaced by "Rover brain" localization — the true pose,
    /// until the brain localizes from `odometry`, the sun sensor and landmarks.
    pub pose: Pose,
    /// Wheel odometry's pose estimate: drifts with slip and encoder noise.
    pub odometry: Pose,
    /// Accelerometer, body frame (x forward, y left, z up), m/s² (gravity included).
    pub accel_mps2: [f32; 3],
    /// Gyro yaw rate, clockwise positive.
    pub yaw_rate_radps: f32,
    /// Heading from the sun sensor, when the sun is up.
    pub sun_heading_rad: Option<f32>,
    /// Beacons heard, nearest first.
    pub beacons: [Option<BeaconFix>; 4],
    /// Where the lander stands (known from landing).
    pub lander: Pose,
    pub speed_mps: f32,
    /// State of charge 0–1.
    pub battery: f32,
    /// Electronics-box temperature, °C.
    pub internal_temp_c: f32,
    pub carrying: Option<u8>,
    pub goal: Option<GoalSighting>,
    /// The bumper: the last move ran into a rock too tall to drive over.
    pub blocked: bool,
    pub daylight: bool,
}

/// Camera images, when the rover asked for them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Images<'a> {
    pub width: u16,
    pub height: u16,
    /// Left then right image, 8-bit gray, row-major.
    #[serde(borrow, with = "serde_bytes")]
    pub stereo: &'a [u8],
    pub goal_width: u16,
    pub goal_height: u16,
    /// The 20° goal camera, 8-bit gray, row-major (empty when not rendered).
    #[serde(borrow, with = "serde_bytes")]
    pub goal: &'a [u8],
}

/// A note from the world about the lockstep itself: to the lander's station,
/// and `Resumed` also to the participant that comes back.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Notice {
    /// Participant `participant` sent no command in time and is out of the lockstep.
    Hung { participant: u8 },
    /// Under `fleet.on_rover_death = "restart"`: participant `participant`,
    /// gone since `died_at`, is taken back into the lockstep at `rejoin_at`;
    /// start a process for it.
    Restart { participant: u8, died_at: u64, rejoin_at: u64 },
    /// Participant `participant`, gone since `died_at`, is back in the
    /// lockstep from this tick: it carries on from its last checkpoint taken
    /// before `died_at`.
    Resumed { participant: u8, died_at: u64 },
}

/// The circle a cache is known to lie in.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CacheHint {
    pub cache: u8,
    pub x_m: f32,
    pub y_m: f32,
    pub radius_m: f32,
}

/// The crude map handed to the rovers at landing: 4-bit terrain labels
/// (0 smooth and flat … 15 impassable) on a grid from the zone's south-west
/// corner, two cells a byte, the even cell in the low nibble.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CrudeBrief {
    pub cols: u16,
    pub rows: u16,
    pub cell_m: f32,
    #[serde(with = "serde_bytes")]
    pub labels: Vec<u8>,
}

impl CrudeBrief {
    /// The label of the cell holding the point (outside: the nearest edge cell; no map: 0).
    pub fn label(&self, x_m: f32, y_m: f32) -> u8 {
        if self.cols == 0 || self.rows == 0 || self.cell_m.is_nan() || self.cell_m <= 0.0 {
            return 0;
        }
        let cell = |v: f32, n: u16| ((v / self.cell_m).floor().max(0.0) as usize).min(usize::from(n) - 1);
        let c = cell(y_m, self.rows) * usize::from(self.cols) + cell(x_m, self.cols);
        self.labels.get(c / 2).map_or(0, |b| (b >> (4 * (c % 2))) & 0x0f)
    }
}

/// What every participant is handed at landing: sent with tick 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Brief {
    pub zone_m: f32,
    pub lander: Pose,
    pub hints: Vec<CacheHint>,
    pub top_speed_mps: f32,
    pub beacon_period_ticks: u32,
    pub crude: CrudeBrief,
    /// How the radios acknowledge reliable messages (`[radio]` of the config).
    pub ack: crate::link::AckParams,
}

/// What a participant's modem tells it each tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct LinkStatus {
    /// The beacon-class queue (acquisition, return) is full: send nothing more of it until this clears.
    pub hold_back: bool,
    /// Bytes waiting in the modem's queues.
    pub queued_bytes: u32,
}

/// World → participant, once a tick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tick<'a> {
    pub tick: u64,
    /// Only on tick 0.
    pub brief: Option<Brief>,
    pub sensors: SensorFrame,
    #[serde(borrow)]
    pub images: Option<Images<'a>>,
    /// Frames whose last bit arrives this tick, ordered (tick, sender, seq).
    #[serde(borrow)]
    pub radio_in: Vec<RadioFrame<'a>>,
    pub link: LinkStatus,
    pub notices: Vec<Notice>,
}

/// How a rover wants to move: unicycle speeds.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct DriveCommand {
    pub speed_mps: f32,
    /// Turn rate, clockwise positive.
    pub turn_rate_radps: f32,
}

/// What the rover's arm or beacon dispenser does this tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ArmAction {
    #[default]
    None,
    PickUp,
    Drop,
    DeployBeacon,
}

/// Participant → world, once a tick.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Command<'a> {
    pub tick: u64,
    pub participant: u8,
    pub drive: DriveCommand,
    pub arm: ArmAction,
    /// Render the stereo pair for the next tick.
    pub want_images: bool,
    /// With the stereo pair, also the goal camera's image. Rovers steer by
    /// the goal sighting in the sensor frame and do not read the image, so
    /// they do not ask for it: it was 78 µs of world CPU a look
    /// (`bismarc bench`, `goal_render_us`).
    pub want_goal_image: bool,
    #[serde(borrow)]
    pub radio_out: Vec<RadioFrame<'a>>,
    /// Mission events this participant saw this tick; the world stamps them.
    pub events: Vec<EventKind>,
    /// The participant has nothing left to do.
    pub done: bool,
    /// Asleep: until this tick, or until sunrise if sooner, this participant
    /// would answer every tick in which it hears nothing with this same
    /// command and keep its state — so the world may jump the clock over
    /// those ticks without changing the outcome (`mission.clock_jump`).
    pub asleep_until: Option<u64>,
    /// Lander station only: participants to take out of the lockstep now,
    /// with why (an injected kill), so the death falls on the same tick in
    /// every layout of the processes.
    pub retire: Vec<(u8, DeathCause)>,
}

/// Everything that flows to the world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Upstream<'a> {
    /// A participant is connected and waits for tick 0.
    Hello { participant: u8 },
    #[serde(borrow)]
    Command(Command<'a>),
    /// The lander saw a participant's process end.
    Gone { participant: u8, cause: DeathCause },
    /// The lander asks the world to stop the mission now.
    Stop,
}

/// Everything that flows from the world to a participant.
// A Tick is decoded in place once a tick; boxing it would allocate on the hot path.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Downstream<'a> {
    #[serde(borrow)]
    Tick(Tick<'a>),
    /// The mission is over; leave the lockstep.
    End { tick: u64, outcome: Outcome },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelopes_round_trip_and_borrow() {
        let image = vec![7u8; 1000];
        let frame_bytes = [1u8, 2, 3];
        let down = Downstream::Tick(Tick {
            tick: 42,
            brief: None,
            sensors: SensorFrame::default(),
            images: Some(Images { width: 10, height: 50, stereo: &image, goal_width: 0, goal_height: 0, goal: &[] }),
            radio_in: vec![RadioFrame {
                sender: 1,
                seq: 9,
                class: MessageClass::Beacon,
                crc: 0,
                payload: &frame_bytes,
            }],
            link: LinkStatus::default(),
            notices: vec![],
        });
        let mut buf = Vec::new();
        encode_vec(&down, &mut buf).unwrap();
        let back: Downstream = decode(&buf).unwrap();
        assert_eq!(back, down);
        // The image is borrowed from the buffer, not copied.
        if let Downstream::Tick(t) = back {
            let img = t.images.unwrap().stereo;
            assert!(buf.as_ptr_range().contains(&img.as_ptr()));
        }
    }

    #[test]
    fn wrong_version_and_trailing_bytes_are_typed_errors() {
        let mut buf = Vec::new();
        encode_vec(&Upstream::Stop, &mut buf).unwrap();
        let mut other = buf.clone();
        other[0] ^= 0xff;
        assert!(matches!(decode::<Upstream>(&other), Err(WireError::Version { .. })));
        buf.push(0);
        assert_eq!(decode::<Upstream>(&buf), Err(WireError::Trailing(1)));
        assert_eq!(decode::<Upstream>(&[1]), Err(WireError::Short(1)));
    }
}
