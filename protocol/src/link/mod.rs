//! The radio link model, pure and on the simulated clock (DESIGN §3, §9).
//!
//! Each modem sends at most `bit_rate_bps` bits per second of simulated time
//! ([`Modem`]): frames wait in bounded per-class queues and go on the air
//! highest class first, one tick's worth of bits per tick, so any window of
//! 10 consecutive ticks holds at most `bit_rate_bps` bits of one sender. A
//! frame is CCSDS Proximity-1 style: 12 octets of overhead (3 sync, 5 header,
//! 4 CRC-32) and at most 2,043 data octets; longer messages are fragmented
//! by the sender's [`Transmitter`] and put back together by a [`Reassembler`].
//!
//! The world applies this model as the ether, so no rover can exceed its rate,
//! and decides per receiver, through the [`Channel`], whether a frame arrives
//! (range, terrain line of sight, seeded loss). Each participant talks
//! through a [`Radio`], which acknowledges and retransmits the messages whose
//! loss would stall the mission.

mod channel;
mod modem;
mod radio;
mod reassembly;
mod transmitter;

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

pub use channel::{Channel, Spot, SIGHT_STEP_M};
pub use modem::{split_bits, Completed, Modem, Offered, QueueLimits, SERIES_TICKS};
pub use radio::{Radio, RadioCounts};
pub use reassembly::Reassembler;
pub use transmitter::Transmitter;

use crate::clock::TICK_SECONDS;
use crate::config::RadioSection;

/// Octets of framing per frame: 3 sync + 5 header + 4 CRC-32 (CCSDS Proximity-1 style).
pub const FRAME_OVERHEAD: usize = 12;
/// Most data octets one frame carries.
pub const MAX_FRAME_DATA: usize = 2043;

/// The CRC-32 a frame carries over its data octets.
pub fn frame_crc(payload: &[u8]) -> u32 {
    crc32fast::hash(payload)
}

/// Byte and frame counts of one sender, or one class of one sender.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LinkCounts {
    pub frames: u64,
    pub payload_bytes: u64,
    pub overhead_bytes: u64,
    /// Frames dropped from a full queue (images: oldest first), replaced by a
    /// newer one (path/map coalescing), or too large.
    pub dropped: u64,
}

/// What one sender's modem did over a whole mission.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LinkReport {
    pub frames: u64,
    pub payload_bytes: u64,
    pub overhead_bytes: u64,
    pub dropped: u64,
    /// Frames the modem refused because the sender ignored "hold back" (never dropped silently).
    #[serde(default)]
    pub refused: u64,
    /// Most bits on the air in any 10 consecutive ticks (1 s), overhead included.
    pub peak_bits_per_s: u64,
    /// Bits on the air ÷ (ticks × bits per tick).
    pub mean_utilization: f64,
    pub by_class: BTreeMap<String, LinkCounts>,
}

/// How every participant's [`Radio`] acknowledges: handed out in the brief.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct AckParams {
    /// Ticks a sender waits for an acknowledgement before it resends.
    pub timeout_ticks: u32,
    /// Resends before it gives the message up.
    pub max_retries: u32,
}

impl Default for AckParams {
    fn default() -> Self {
        Self::new(&RadioSection::default())
    }
}

impl AckParams {
    pub fn new(radio: &RadioSection) -> Self {
        Self {
            timeout_ticks: (radio.ack_timeout_s / TICK_SECONDS).round().max(2.0) as u32,
            max_retries: radio.max_retries,
        }
    }
}
