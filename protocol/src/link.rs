//! The radio link model, pure and on the simulated clock.
//!
//! Each modem sends at most `bit_rate_bps` bits per second of simulated time.
//! A frame occupies the air for (payload + [`FRAME_OVERHEAD`]) × 8 bit slots
//! right after the sender's previous frame, and is delivered at the tick its
//! last bit arrives (never before the next tick). Because a modem can put at
//! most one tick's worth of bits on the air per tick, any window of 10
//! consecutive ticks holds at most `bit_rate_bps` bits of one sender.
//!
//! The world applies this model as the ether, so no rover can exceed its rate.

use std::collections::{BTreeMap, VecDeque};

use serde::{Deserialize, Serialize};

use crate::clock::TICKS_PER_SECOND;
use crate::messages::MessageClass;

/// Octets of framing per frame: 3 sync + 5 header + 4 CRC-32 (CCSDS Proximity-1 style).
pub const FRAME_OVERHEAD: usize = 12;
/// Most data octets one frame carries.
pub const MAX_FRAME_DATA: usize = 2043;

/// Byte and frame counts of one sender, or one class of one sender.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LinkCounts {
    pub frames: u64,
    pub payload_bytes: u64,
    pub overhead_bytes: u64,
    pub dropped: u64,
}

/// What one sender's modem did over a whole mission.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LinkReport {
    pub frames: u64,
    pub payload_bytes: u64,
    pub overhead_bytes: u64,
    pub dropped: u64,
    /// Most bits on the air in any 10 consecutive ticks (1 s), overhead included.
    pub peak_bits_per_s: u64,
    /// Bits on the air ÷ (ticks × bits per tick).
    pub mean_utilization: f64,
    pub by_class: BTreeMap<String, LinkCounts>,
}

/// Where one frame went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scheduled {
    /// On the air; its last bit arrives at `delivery_tick`.
    OnAir { air_tick: u64, delivery_tick: u64, on_air_bytes: usize },
    /// Not sent: the modem's backlog is full.
    Dropped,
    /// Not sent: more than [`MAX_FRAME_DATA`] octets.
    Oversized,
}

/// The airtime of one modem.
#[derive(Debug, Clone)]
pub struct Modem {
    bits_per_tick: u64,
    max_backlog_bits: u64,
    /// Absolute bit slot at which the air is free again.
    busy_until: u64,
    /// Bits on the air in ticks that are not final yet (tick → bits).
    pending: BTreeMap<u64, u64>,
    /// The last up to 10 final ticks' bits, for the 1-s window.
    window: VecDeque<u64>,
    window_bits: u64,
    peak_bits_per_s: u64,
    total_bits: u64,
    ticks_seen: u64,
    counts: LinkCounts,
    by_class: [LinkCounts; 4],
}

impl Modem {
    pub fn new(bit_rate_bps: u64, max_backlog_s: f64) -> Self {
        let bits_per_tick = (bit_rate_bps / TICKS_PER_SECOND).max(1);
        Self {
            bits_per_tick,
            max_backlog_bits: (max_backlog_s.max(0.0) * bit_rate_bps as f64) as u64,
            busy_until: 0,
            pending: BTreeMap::new(),
            window: VecDeque::with_capacity(TICKS_PER_SECOND as usize),
            window_bits: 0,
            peak_bits_per_s: 0,
            total_bits: 0,
            ticks_seen: 0,
            counts: LinkCounts::default(),
            by_class: [LinkCounts::default(); 4],
        }
    }

    /// Puts a frame of `payload_len` data octets on the air at `tick`.
    pub fn send(&mut self, tick: u64, class: MessageClass, payload_len: usize) -> Scheduled {
        let class_counts = &mut self.by_class[class as usize];
        if payload_len > MAX_FRAME_DATA {
            class_counts.dropped += 1;
            self.counts.dropped += 1;
            return Scheduled::Oversized;
        }
        let now = tick * self.bits_per_tick;
        let start = self.busy_until.max(now);
        let on_air_bytes = payload_len + FRAME_OVERHEAD;
        let bits = on_air_bytes as u64 * 8;
        if start + bits - now > self.max_backlog_bits.max(bits) {
            class_counts.dropped += 1;
            self.counts.dropped += 1;
            return Scheduled::Dropped;
        }
        let end = start + bits;
        self.busy_until = end;
        // Spread the frame's bits over the ticks it is on the air.
        let mut at = start;
        while at < end {
            let t = at / self.bits_per_tick;
            let tick_end = (t + 1) * self.bits_per_tick;
            let chunk = tick_end.min(end) - at;
            *self.pending.entry(t).or_insert(0) += chunk;
            at += chunk;
        }
        for c in [&mut self.counts, class_counts] {
            c.frames += 1;
            c.payload_bytes += payload_len as u64;
            c.overhead_bytes += FRAME_OVERHEAD as u64;
        }
        let delivery_tick = end.div_ceil(self.bits_per_tick).max(tick + 1);
        Scheduled::OnAir { air_tick: start / self.bits_per_tick, delivery_tick, on_air_bytes }
    }

    /// Tick `tick` is over: no later frame can add bits to it.
    pub fn finish_tick(&mut self, tick: u64) {
        let bits = self.pending.remove(&tick).unwrap_or(0);
        self.push_tick_bits(bits);
    }

    fn push_tick_bits(&mut self, bits: u64) {
        self.ticks_seen += 1;
        self.total_bits += bits;
        self.window.push_back(bits);
        self.window_bits += bits;
        if self.window.len() > TICKS_PER_SECOND as usize {
            self.window_bits -= self.window.pop_front().unwrap_or(0);
        }
        self.peak_bits_per_s = self.peak_bits_per_s.max(self.window_bits);
    }

    /// The whole mission's figures; frames still on the air count in full.
    pub fn report(&self) -> LinkReport {
        let mut tail = self.clone();
        let last = tail.pending.keys().next_back().copied();
        if let Some(last) = last {
            let first = tail.ticks_seen;
            for t in first..=last {
                tail.finish_tick(t);
            }
        }
        let capacity = (self.ticks_seen.max(1) * self.bits_per_tick) as f64;
        let by_class = MessageClass::ALL.iter().map(|c| (c.as_str().to_owned(), tail.by_class[*c as usize])).collect();
        LinkReport {
            frames: self.counts.frames,
            payload_bytes: self.counts.payload_bytes,
            overhead_bytes: self.counts.overhead_bytes,
            dropped: self.counts.dropped,
            peak_bits_per_s: tail.peak_bits_per_s,
            mean_utilization: tail.total_bits as f64 / capacity,
            by_class,
        }
    }
}

/// The sending side of a modem inside a participant: this tick's messages,
/// encoded into buffers that are reused from tick to tick.
#[derive(Debug, Default)]
pub struct Transmitter {
    payloads: Vec<Vec<u8>>,
    classes: Vec<MessageClass>,
    used: usize,
    seq: u32,
}

impl Transmitter {
    /// Starts a new tick's batch.
    pub fn clear(&mut self) {
        self.used = 0;
    }

    /// Queues `message` for this tick.
    pub fn queue(&mut self, message: &crate::messages::RadioMessage) -> Result<(), crate::wire::WireError> {
        if self.used == self.payloads.len() {
            self.payloads.push(Vec::with_capacity(64));
            self.classes.push(message.class());
        }
        message.encode_into(&mut self.payloads[self.used])?;
        if self.payloads[self.used].len() > MAX_FRAME_DATA {
            return Err(crate::wire::WireError::Malformed(format!(
                "{} bytes exceed one frame's {MAX_FRAME_DATA}",
                self.payloads[self.used].len()
            )));
        }
        self.classes[self.used] = message.class();
        self.used += 1;
        Ok(())
    }

    /// This tick's frames of participant `sender`.
    pub fn frames(&mut self, sender: u8) -> Vec<crate::wire::RadioFrame<'_>> {
        let mut out = Vec::with_capacity(self.used);
        for (payload, class) in self.payloads.iter().zip(&self.classes).take(self.used) {
            out.push(crate::wire::RadioFrame { sender, seq: self.seq, class: *class, payload });
            self.seq = self.seq.wrapping_add(1);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_small_frame_arrives_next_tick() {
        let mut m = Modem::new(1_000_000, 2.0);
        let s = m.send(5, MessageClass::Beacon, 20);
        assert_eq!(s, Scheduled::OnAir { air_tick: 5, delivery_tick: 6, on_air_bytes: 32 });
    }

    #[test]
    fn a_flood_never_exceeds_the_rate_in_any_second() {
        let mut m = Modem::new(1_000_000, 2.0);
        let mut delivered_late = 0;
        for tick in 0..100 {
            for _ in 0..20 {
                if let Scheduled::OnAir { delivery_tick, .. } = m.send(tick, MessageClass::Image, MAX_FRAME_DATA) {
                    delivered_late += u64::from(delivery_tick > tick + 1);
                }
            }
            m.finish_tick(tick);
        }
        let r = m.report();
        assert!(r.peak_bits_per_s <= 1_000_000, "{}", r.peak_bits_per_s);
        assert!(r.peak_bits_per_s > 990_000, "{}", r.peak_bits_per_s);
        assert!(r.dropped > 0, "a 2 s backlog must overflow under a 3x flood");
        assert!(delivered_late > 0);
        let c = r.by_class["image"];
        assert_eq!(c.frames, r.frames);
        assert_eq!(c.overhead_bytes, r.frames * FRAME_OVERHEAD as u64);
    }

    #[test]
    fn oversized_frames_are_refused() {
        let mut m = Modem::new(1_000_000, 2.0);
        assert_eq!(m.send(0, MessageClass::Image, MAX_FRAME_DATA + 1), Scheduled::Oversized);
        assert_eq!(m.report().dropped, 1);
    }
}
