//! The radio ether: the world knows every modem, queues each frame a
//! participant put on the air in that sender's [`Modem`], and hands it to
//! every other participant in the tick after its last bit went out, ordered
//! (tick, sender, seq). Radio rides the lockstep, so delivery is
//! deterministic by construction, and no rover can exceed its rate.
//!
//! Per receiver, the [`Channel`] decides whether a frame arrives: range,
//! terrain line of sight between the antennas (cached per pair until either
//! end moves a metre) and a seeded loss draw. By default it is the paper's
//! ideal channel: everyone in range, nothing lost. A lost frame still took
//! its airtime and is still counted and mirrored.

use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

use protocol::config::RadioSection;
use protocol::link::{frame_crc, Channel, Completed, LinkReport, Modem, Offered, QueueLimits, Spot};
use protocol::messages::MessageClass;
use protocol::wire::{LinkStatus, RadioFrame};

use crate::terrain::Terrain;

/// Ground height under a point, for the line of sight.
pub type HeightFn = Arc<dyn Fn(f64, f64) -> f64 + Send + Sync>;

/// Metres either end of a pair may move before its line of sight is checked again.
const SIGHT_RECHECK_M: f64 = 1.0;

/// A frame on the air, stamped by the world.
#[derive(Debug, Clone, PartialEq)]
pub struct AirFrame {
    pub sender: u8,
    pub seq: u32,
    pub class: MessageClass,
    pub air_tick: u64,
    pub delivery_tick: u64,
    pub on_air_bytes: usize,
    /// Bits sent in `air_tick`; the rest at `bits_per_tick` (see [`protocol::link::split_bits`]).
    pub first_tick_bits: u64,
    pub bits_per_tick: u64,
    /// Bit r: participant r receives it (never the sender's own bit).
    pub heard_by: u32,
    /// Sent but received by no one (range, terrain or loss).
    pub lost: bool,
    pub crc: u32,
    pub payload: Vec<u8>,
}

impl AirFrame {
    /// Participants other than the sender who did not receive it, of `n`.
    pub fn missed_by(&self, n: usize) -> impl Iterator<Item = u8> + '_ {
        (0..n as u8).filter(move |r| *r != self.sender && self.heard_by & bit(*r) == 0)
    }
}

/// Participant `r`'s bit in a reception mask (the config allows at most 13).
fn bit(r: u8) -> u32 {
    1u32.checked_shl(u32::from(r)).unwrap_or(0)
}

/// The line of sight between one pair, as last checked.
#[derive(Debug, Clone, Copy)]
struct Sight {
    a: Spot,
    b: Spot,
    clear: bool,
}

pub struct Ether {
    modems: Vec<Modem>,
    /// Payloads queued in a modem or on the air, by (sender, frame id).
    waiting: HashMap<(u8, u64), (MessageClass, Vec<u8>)>,
    /// Frames sent, keyed (delivery tick, sender, seq).
    in_flight: BTreeMap<(u64, u8, u64), AirFrame>,
    /// Frames arriving this tick, in key order.
    due: Vec<AirFrame>,
    /// Every frame whose last bit went out this tick, for the mirror.
    sent: Vec<AirFrame>,
    mirror: bool,
    completed: Vec<Completed>,
    dropped: Vec<u64>,
    channel: Channel,
    height: Option<HeightFn>,
    /// Where each participant's antenna stands.
    spots: Vec<Spot>,
    /// Per pair (sender × n + receiver), the line of sight last checked.
    sight: Vec<Option<Sight>>,
    /// Frames lost to at least one receiver, and receptions lost, over the mission.
    lost_frames: u64,
    lost_receptions: u64,
}

impl Ether {
    pub fn new(participants: usize, radio: &RadioSection, seed: u64, mirror: bool) -> Self {
        Self {
            modems: (0..participants).map(|_| Modem::new(radio.bit_rate_bps, QueueLimits::default())).collect(),
            waiting: HashMap::new(),
            in_flight: BTreeMap::new(),
            due: Vec::new(),
            sent: Vec::new(),
            mirror,
            completed: Vec::new(),
            dropped: Vec::new(),
            channel: Channel::new(radio, seed),
            height: None,
            spots: vec![Spot::default(); participants],
            sight: vec![None; participants * participants],
            lost_frames: 0,
            lost_receptions: 0,
        }
    }

    /// The ether over `terrain`, for the line of sight (ground height, rocks
    /// left out), with every antenna first at the lander.
    #[must_use]
    pub fn on_terrain(mut self, terrain: Arc<Terrain>, lander: (f64, f64)) -> Self {
        self.spots.fill(Spot { x_m: lander.0, y_m: lander.1 });
        self.with_height(Arc::new(move |x, y| terrain.ground_height_m(x, y)))
    }

    #[must_use]
    pub fn with_height(mut self, height: HeightFn) -> Self {
        self.height = Some(height);
        self
    }

    /// Where participant `p`'s antenna stands this tick.
    pub fn place(&mut self, p: u8, (x_m, y_m): (f64, f64)) {
        if let Some(s) = self.spots.get_mut(usize::from(p)) {
            *s = Spot { x_m, y_m };
        }
    }

    /// Where every antenna stands this tick, by participant; `None` (the
    /// lander's station) stays where it was.
    pub fn place_all(&mut self, spots: impl Iterator<Item = Option<(f64, f64)>>) {
        for (p, spot) in spots.enumerate() {
            if let Some(xy) = spot {
                self.place(p as u8, xy);
            }
        }
    }

    /// Nothing queued, on the air or due: the night may be skipped without
    /// changing what anyone receives.
    pub fn quiet(&self) -> bool {
        self.in_flight.is_empty() && self.due.is_empty() && self.modems.iter().all(|m| m.queued_bytes() == 0)
    }

    /// Moves the frames delivered at `tick` to the due list.
    pub fn begin_tick(&mut self, tick: u64) {
        self.due.clear();
        self.sent.clear();
        while let Some(entry) = self.in_flight.first_entry() {
            if entry.key().0 > tick {
                break;
            }
            self.due.push(entry.remove());
        }
    }

    /// The frames `receiver` hears this tick: everything due that reached it.
    pub fn frames_for(&self, receiver: u8) -> impl Iterator<Item = RadioFrame<'_>> {
        self.due.iter().filter(move |f| f.sender != receiver && f.heard_by & bit(receiver) != 0).map(|f| RadioFrame {
            sender: f.sender,
            seq: f.seq,
            class: f.class,
            crc: f.crc,
            payload: &f.payload,
        })
    }

    /// What participant `p`'s modem tells it.
    pub fn status(&self, p: u8) -> LinkStatus {
        let m = &self.modems[usize::from(p)];
        LinkStatus { hold_back: m.hold_back(), queued_bytes: m.queued_bytes() as u32 }
    }

    /// Offers `frame` of participant `sender` to its modem. The world, not
    /// the sender, stamps sender, seq and CRC.
    pub fn offer(&mut self, sender: u8, frame: &RadioFrame<'_>) -> Offered {
        let bytes = frame.payload.len();
        let class = frame.class.as_str();
        let offered = self.modems[usize::from(sender)].offer(frame.class, bytes, None);
        match offered {
            Offered::Queued { id } | Offered::QueuedDropping { id, .. } => {
                self.waiting.insert((sender, id), (frame.class, frame.payload.to_vec()));
            }
            Offered::Refused => tracing::debug!(sender, class, bytes, "ether: refused (hold back ignored)"),
            Offered::Oversized => tracing::debug!(sender, class, bytes, "ether: dropped an oversized frame"),
        }
        offered
    }

    /// Runs every modem for tick `tick`: frames whose last bit goes out are
    /// put in flight for the next tick, heard by those the channel reaches.
    pub fn run_tick(&mut self, tick: u64) {
        for s in 0..self.modems.len() {
            let sender = s as u8;
            let modem = &mut self.modems[s];
            modem.take_dropped(&mut self.dropped);
            for id in self.dropped.drain(..) {
                if let Some((class, payload)) = self.waiting.remove(&(sender, id)) {
                    tracing::debug!(tick, sender, class = class.as_str(), bytes = payload.len(), "ether: dropped");
                }
            }
            modem.run_tick(tick, &mut self.completed);
            let bits_per_tick = modem.bits_per_tick();
            let mut completed = std::mem::take(&mut self.completed);
            for c in completed.drain(..) {
                let (_, payload) = self.waiting.remove(&(sender, c.id)).unwrap_or((c.class, Vec::new()));
                let heard_by = self.reach(sender, c.id);
                let frame = AirFrame {
                    sender,
                    seq: c.id as u32,
                    class: c.class,
                    air_tick: c.air_tick,
                    delivery_tick: c.delivery_tick,
                    on_air_bytes: c.on_air_bytes,
                    first_tick_bits: c.first_tick_bits,
                    bits_per_tick,
                    heard_by,
                    lost: heard_by == 0 && self.modems.len() > 1,
                    crc: frame_crc(&payload),
                    payload,
                };
                tracing::debug!(
                    tick,
                    sender,
                    class = c.class.as_str(),
                    bytes = c.on_air_bytes,
                    heard_by,
                    "ether: sent"
                );
                if self.mirror {
                    self.sent.push(frame.clone());
                }
                self.in_flight.insert((c.delivery_tick, sender, c.id), frame);
            }
            self.completed = completed;
        }
    }

    /// The receivers frame `id` of `sender` reaches, as a bit mask.
    fn reach(&mut self, sender: u8, id: u64) -> u32 {
        let n = self.modems.len();
        let everyone = (0..n as u8).map(bit).fold(0, |m, b| m | b) & !bit(sender);
        if self.channel.ideal() {
            return everyone;
        }
        let mut heard = 0;
        for r in 0..n as u8 {
            if r == sender {
                continue;
            }
            let (a, b) = (self.spots[usize::from(sender)], self.spots[usize::from(r)]);
            let reached = self.channel.in_range(a, b) && self.sight(sender, r) && !self.channel.lost(sender, id, r);
            if reached {
                heard |= bit(r);
            } else {
                self.lost_receptions += 1;
            }
        }
        if heard != everyone {
            self.lost_frames += 1;
        }
        heard
    }

    /// Whether the terrain leaves the line between `s` and `r` clear.
    fn sight(&mut self, s: u8, r: u8) -> bool {
        let Some(height) = self.height.as_ref().filter(|_| self.channel.line_of_sight) else {
            return true;
        };
        let (lo, hi) = (s.min(r), s.max(r));
        let (a, b) = (self.spots[usize::from(lo)], self.spots[usize::from(hi)]);
        let slot = &mut self.sight[usize::from(lo) * self.modems.len() + usize::from(hi)];
        if let Some(cached) = slot {
            if cached.a.distance_m(a) < SIGHT_RECHECK_M && cached.b.distance_m(b) < SIGHT_RECHECK_M {
                return cached.clear;
            }
        }
        let clear = self.channel.clear_sight(a, b, |x, y| height(x, y));
        *slot = Some(Sight { a, b, clear });
        clear
    }

    /// Frames whose last bit went out this tick (only kept when mirroring).
    pub fn sent_this_tick(&self) -> &[AirFrame] {
        &self.sent
    }

    /// Bits per class on the air, per span of `SERIES_TICKS` ticks.
    pub fn series(&self, sender: u8) -> &[[u32; 4]] {
        self.modems[usize::from(sender)].series()
    }

    /// Sender `sender`'s figures; the mission's summary at info when the last sender's is asked for.
    pub fn report(&self, sender: u8) -> LinkReport {
        let r = self.modems[usize::from(sender)].report();
        tracing::info!(
            sender,
            frames = r.frames,
            payload_bytes = r.payload_bytes,
            overhead_bytes = r.overhead_bytes,
            dropped = r.dropped,
            refused = r.refused,
            peak_bits_per_s = r.peak_bits_per_s,
            "ether: link summary"
        );
        if usize::from(sender) + 1 == self.modems.len() {
            tracing::info!(
                lost_frames = self.lost_frames,
                lost_receptions = self.lost_receptions,
                "ether: channel summary"
            );
        }
        r
    }
}

#[cfg(test)]
mod tests;
