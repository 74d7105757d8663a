//! One modem's airtime: bounded per-class queues, strict priority, no
//! preemption of a frame already on the air.

use std::collections::VecDeque;

use super::{LinkCounts, LinkReport, FRAME_OVERHEAD, MAX_FRAME_DATA};
use crate::clock::TICKS_PER_SECOND;
use crate::messages::MessageClass;

/// Bytes each class may have queued.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QueueLimits {
    /// Per class, in [`MessageClass`] order. Beyond it: control and images
    /// drop their oldest frame, path/map too (after coalescing), and the
    /// beacon class (acquisition, return) asks the sender to hold back.
    pub bytes: [usize; 4],
    /// Beacon-class bytes past which the modem refuses new frames outright.
    pub beacon_hard_bytes: usize,
}

impl Default for QueueLimits {
    fn default() -> Self {
        Self { bytes: [4 * 1024, 16 * 1024, 32 * 1024, 64 * 1024], beacon_hard_bytes: 256 * 1024 }
    }
}

/// What became of a frame offered to the modem.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Offered {
    Queued {
        id: u64,
    },
    /// Queued; the older frames listed by id were dropped to make room or coalesced away.
    QueuedDropping {
        id: u64,
        dropped: u64,
    },
    /// Not queued: the beacon-class queue is past its hard limit.
    Refused,
    /// Not queued: more than [`MAX_FRAME_DATA`] octets.
    Oversized,
}

/// A frame whose last bit went out this tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Completed {
    pub id: u64,
    pub class: MessageClass,
    /// Tick its first bit went on the air.
    pub air_tick: u64,
    /// Tick it is delivered: the tick after its last bit.
    pub delivery_tick: u64,
    pub on_air_bytes: usize,
    /// Bits sent in `air_tick`; the rest follow at the full rate, see [`split_bits`].
    pub first_tick_bits: u64,
}

/// How a frame's bits spread over the ticks it is on the air: `first_tick_bits`
/// at `air_tick` (what that tick's budget had left when the frame started),
/// then `bits_per_tick` a tick until the last, which carries the rest. A frame
/// is never preempted, so these are exactly the bits the modem counts.
pub fn split_bits(
    air_tick: u64,
    first_tick_bits: u64,
    total_bits: u64,
    bits_per_tick: u64,
) -> impl Iterator<Item = (u64, u64)> {
    let first = first_tick_bits.min(total_bits);
    let rest = total_bits - first;
    let per = bits_per_tick.max(1);
    std::iter::once((air_tick, first))
        .chain((0..rest.div_ceil(per)).map(move |k| (air_tick + 1 + k, per.min(rest - k * per))))
        .filter(|(_, b)| *b > 0)
}

#[derive(Debug, Clone, Copy)]
struct Queued {
    id: u64,
    class: MessageClass,
    payload_len: usize,
    coalesce_key: Option<u64>,
}

#[derive(Debug, Clone, Copy)]
struct OnAir {
    frame: Queued,
    air_tick: u64,
    bits_left: u64,
    first_tick_bits: u64,
}

#[derive(Debug, Clone)]
pub struct Modem {
    bits_per_tick: u64,
    limits: QueueLimits,
    queues: [VecDeque<Queued>; 4],
    queued_bytes: [usize; 4],
    on_air: Option<OnAir>,
    next_id: u64,
    /// Frames dropped from the queues since the caller last took them.
    dropped_ids: Vec<u64>,
    window: VecDeque<u64>,
    window_bits: u64,
    peak_bits_per_s: u64,
    total_bits: u64,
    ticks: u64,
    counts: [LinkCounts; 4],
    refused: u64,
    /// Bits on the air per class in each span of [`SERIES_TICKS`] ticks, for plots.
    series: Vec<[u32; 4]>,
}

/// Ticks per point of a modem's bandwidth series (10 s).
pub const SERIES_TICKS: u64 = 100;

impl Modem {
    pub fn new(bit_rate_bps: u64, limits: QueueLimits) -> Self {
        Self {
            bits_per_tick: (bit_rate_bps / TICKS_PER_SECOND).max(1),
            limits,
            queues: Default::default(),
            queued_bytes: [0; 4],
            on_air: None,
            next_id: 0,
            dropped_ids: Vec::new(),
            window: VecDeque::with_capacity(TICKS_PER_SECOND as usize + 1),
            window_bits: 0,
            peak_bits_per_s: 0,
            total_bits: 0,
            ticks: 0,
            counts: [LinkCounts::default(); 4],
            refused: 0,
            series: Vec::new(),
        }
    }

    /// Bits one tick carries.
    pub fn bits_per_tick(&self) -> u64 {
        self.bits_per_tick
    }

    /// Whether the sender should hold back beacon-class traffic (its queue is past the soft limit).
    pub fn hold_back(&self) -> bool {
        self.queued_bytes[MessageClass::Beacon as usize] > self.limits.bytes[MessageClass::Beacon as usize]
    }

    /// Bytes waiting in all queues.
    pub fn queued_bytes(&self) -> usize {
        self.queued_bytes.iter().sum()
    }

    /// Offers one frame. `coalesce_key` lets a newer path/map frame replace a queued one with the same key.
    pub fn offer(&mut self, class: MessageClass, payload_len: usize, coalesce_key: Option<u64>) -> Offered {
        let c = class as usize;
        if payload_len > MAX_FRAME_DATA {
            self.counts[c].dropped += 1;
            return Offered::Oversized;
        }
        if class == MessageClass::Beacon && self.queued_bytes[c] + payload_len > self.limits.beacon_hard_bytes {
            self.refused += 1;
            return Offered::Refused;
        }
        let id = self.next_id;
        self.next_id += 1;
        let before = self.dropped_ids.len();
        if let Some(key) = coalesce_key {
            if let Some(pos) = self.queues[c].iter().position(|q| q.coalesce_key == Some(key)) {
                if let Some(old) = self.queues[c].remove(pos) {
                    self.queued_bytes[c] -= old.payload_len;
                    self.drop_frame(old);
                }
            }
        }
        if class != MessageClass::Beacon {
            while self.queued_bytes[c] + payload_len > self.limits.bytes[c] {
                let Some(old) = self.queues[c].pop_front() else { break };
                self.queued_bytes[c] -= old.payload_len;
                self.drop_frame(old);
            }
        }
        self.queues[c].push_back(Queued { id, class, payload_len, coalesce_key });
        self.queued_bytes[c] += payload_len;
        let dropped = (self.dropped_ids.len() - before) as u64;
        if dropped == 0 {
            Offered::Queued { id }
        } else {
            Offered::QueuedDropping { id, dropped }
        }
    }

    fn drop_frame(&mut self, frame: Queued) {
        self.counts[frame.class as usize].dropped += 1;
        self.dropped_ids.push(frame.id);
    }

    /// Ids of frames dropped since the last call (their payloads can go).
    pub fn take_dropped(&mut self, out: &mut Vec<u64>) {
        out.append(&mut self.dropped_ids);
    }

    /// Puts this tick's bits on the air, highest class first; frames whose
    /// last bit goes out are appended to `done`.
    pub fn run_tick(&mut self, tick: u64, done: &mut Vec<Completed>) {
        let mut budget = self.bits_per_tick;
        let mut sent = 0;
        while budget > 0 {
            if self.on_air.is_none() {
                let Some(c) = (0..4).find(|&c| !self.queues[c].is_empty()) else { break };
                let Some(frame) = self.queues[c].pop_front() else { break };
                self.queued_bytes[c] -= frame.payload_len;
                let bits = ((frame.payload_len + FRAME_OVERHEAD) * 8) as u64;
                self.on_air = Some(OnAir { frame, air_tick: tick, bits_left: bits, first_tick_bits: 0 });
            }
            let Some(air) = self.on_air.as_mut() else { break };
            let chunk = air.bits_left.min(budget);
            if air.air_tick == tick {
                air.first_tick_bits = chunk;
            }
            let bucket = (tick / SERIES_TICKS) as usize;
            if self.series.len() <= bucket {
                self.series.resize(bucket + 1, [0; 4]);
            }
            self.series[bucket][air.frame.class as usize] += chunk as u32;
            air.bits_left -= chunk;
            budget -= chunk;
            sent += chunk;
            if air.bits_left == 0 {
                let f = air.frame;
                let on_air_bytes = f.payload_len + FRAME_OVERHEAD;
                done.push(Completed {
                    id: f.id,
                    class: f.class,
                    air_tick: air.air_tick,
                    delivery_tick: tick + 1,
                    on_air_bytes,
                    first_tick_bits: air.first_tick_bits,
                });
                let counts = &mut self.counts[f.class as usize];
                counts.frames += 1;
                counts.payload_bytes += f.payload_len as u64;
                counts.overhead_bytes += FRAME_OVERHEAD as u64;
                self.on_air = None;
            }
        }
        self.push_tick_bits(sent);
    }

    fn push_tick_bits(&mut self, bits: u64) {
        self.ticks += 1;
        self.total_bits += bits;
        self.window.push_back(bits);
        self.window_bits += bits;
        if self.window.len() > TICKS_PER_SECOND as usize {
            self.window_bits -= self.window.pop_front().unwrap_or(0);
        }
        self.peak_bits_per_s = self.peak_bits_per_s.max(self.window_bits);
    }

    /// Bits on the air per class, one entry per [`SERIES_TICKS`] ticks.
    pub fn series(&self) -> &[[u32; 4]] {
        &self.series
    }

    /// The mission's figures so far.
    pub fn report(&self) -> LinkReport {
        let sum = |f: fn(&LinkCounts) -> u64| self.counts.iter().map(f).sum::<u64>();
        LinkReport {
            frames: sum(|c| c.frames),
            payload_bytes: sum(|c| c.payload_bytes),
            overhead_bytes: sum(|c| c.overhead_bytes),
            dropped: sum(|c| c.dropped),
            refused: self.refused,
            peak_bits_per_s: self.peak_bits_per_s,
            mean_utilization: self.total_bits as f64 / (self.ticks.max(1) * self.bits_per_tick) as f64,
            by_class: MessageClass::ALL.iter().map(|c| (c.as_str().to_owned(), self.counts[*c as usize])).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(m: &mut Modem, tick: u64) -> Vec<Completed> {
        let mut done = Vec::new();
        m.run_tick(tick, &mut done);
        done
    }

    #[test]
    fn a_small_frame_arrives_next_tick() {
        let mut m = Modem::new(1_000_000, QueueLimits::default());
        assert_eq!(m.offer(MessageClass::Beacon, 20, None), Offered::Queued { id: 0 });
        let done = run(&mut m, 5);
        assert_eq!(
            done,
            [Completed {
                id: 0,
                class: MessageClass::Beacon,
                air_tick: 5,
                delivery_tick: 6,
                on_air_bytes: 32,
                first_tick_bits: 256
            }]
        );
    }

    #[test]
    fn heartbeats_overtake_a_flood_within_one_frame_time() {
        let mut m = Modem::new(1_000_000, QueueLimits::default());
        for tick in 0..50 {
            for _ in 0..20 {
                m.offer(MessageClass::Image, MAX_FRAME_DATA, None);
            }
            let hb = m.offer(MessageClass::Control, 16, None);
            let Offered::Queued { id } = hb else { panic!("a heartbeat is always queued: {hb:?}") };
            let done = run(&mut m, tick);
            // One 2,055-byte frame may be on the air already (16.4 ms); the heartbeat follows it.
            let hb_done = done.iter().find(|c| c.id == id).expect("the heartbeat goes out in its own tick");
            assert_eq!(hb_done.delivery_tick, tick + 1);
        }
        let r = m.report();
        assert!(r.peak_bits_per_s <= 1_000_000 && r.peak_bits_per_s > 990_000, "{}", r.peak_bits_per_s);
        assert!(r.by_class["image"].dropped > 0, "a bounded image queue drops its oldest under a flood");
        assert_eq!(r.by_class["control"].dropped, 0);
    }

    #[test]
    fn path_frames_coalesce_and_beacons_hold_back() {
        let mut m = Modem::new(1_000_000, QueueLimits::default());
        m.offer(MessageClass::PathMap, 100, Some(7));
        assert!(matches!(m.offer(MessageClass::PathMap, 100, Some(7)), Offered::QueuedDropping { dropped: 1, .. }));
        let mut n = 0;
        while !m.hold_back() {
            assert!(matches!(m.offer(MessageClass::Beacon, 1000, None), Offered::Queued { .. }));
            n += 1;
        }
        assert!(n > 10);
        while m.offer(MessageClass::Beacon, 1000, None) != Offered::Refused {}
        assert_eq!(m.report().by_class["beacon"].dropped, 0, "acquisition and return are never dropped");
        assert!(m.report().refused >= 1);
    }

    #[test]
    fn oversized_frames_are_refused() {
        let mut m = Modem::new(1_000_000, QueueLimits::default());
        assert_eq!(m.offer(MessageClass::Image, MAX_FRAME_DATA + 1, None), Offered::Oversized);
        assert_eq!(m.report().dropped, 1);
    }
}

#[cfg(test)]
mod props {
    use proptest::prelude::*;

    use super::*;

    proptest! {
        /// From the completed frames' stamps alone, `split_bits` gives back
        /// every tick's bits: the same peak the modem reports, and no window
        /// of 10 ticks over the rate.
        #[test]
        fn stamps_recount_the_peak(
            rate in prop_oneof![Just(1_000_000u64), 20_000u64..400_000],
            offers in proptest::collection::vec((0usize..4, 0usize..=MAX_FRAME_DATA, 0u64..3), 1..120),
        ) {
            let mut m = Modem::new(rate, QueueLimits::default());
            let mut done = Vec::new();
            let mut tick = 0;
            for (class, len, gap) in &offers {
                m.offer(MessageClass::ALL[*class], *len, None);
                for _ in 0..=*gap {
                    m.run_tick(tick, &mut done);
                    tick += 1;
                }
            }
            while m.queued_bytes() > 0 || m.on_air.is_some() {
                m.run_tick(tick, &mut done);
                tick += 1;
            }
            let mut bits = vec![0u64; tick as usize + 1];
            for c in &done {
                let total = (c.on_air_bytes * 8) as u64;
                let split: Vec<_> = split_bits(c.air_tick, c.first_tick_bits, total, m.bits_per_tick()).collect();
                prop_assert_eq!(split.iter().map(|s| s.1).sum::<u64>(), total);
                prop_assert_eq!(split.last().map(|s| s.0 + 1), Some(c.delivery_tick));
                for (t, b) in split {
                    bits[t as usize] += b;
                }
            }
            let peak = bits.windows(10).map(|w| w.iter().sum::<u64>()).chain([bits.iter().take(10).sum()]).max();
            prop_assert_eq!(peak, Some(m.report().peak_bits_per_s));
            prop_assert!(m.report().peak_bits_per_s <= rate);
            prop_assert!(bits.iter().all(|b| *b <= m.bits_per_tick()));
        }
    }
}
