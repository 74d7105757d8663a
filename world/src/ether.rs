//! The radio ether: the world knows every modem, queues each frame a
//! participant put on the air in that sender's [`Modem`], and hands it to
//! every other participant in the tick after its last bit went out, ordered
//! (tick, sender, seq). Radio rides the lockstep, so delivery is
//! deterministic by construction, and no rover can exceed its rate.
//!
//! The channel here is ideal (everyone in range, no loss); range, line of
//! sight and seeded loss come with the radio issue.

use std::collections::{BTreeMap, HashMap};

use protocol::link::{frame_crc, Completed, LinkReport, Modem, Offered, QueueLimits};
use protocol::messages::MessageClass;
use protocol::wire::{LinkStatus, RadioFrame};

/// A frame on the air, stamped by the world.
#[derive(Debug, Clone, PartialEq)]
pub struct AirFrame {
    pub sender: u8,
    pub seq: u32,
    pub class: MessageClass,
    pub air_tick: u64,
    pub delivery_tick: u64,
    pub on_air_bytes: usize,
    /// Sent but not received by anyone (channel loss).
    pub lost: bool,
    pub crc: u32,
    pub payload: Vec<u8>,
}

pub struct Ether {
    modems: Vec<Modem>,
    /// Payloads queued in a modem or on the air, by (sender, frame id).
    waiting: HashMap<(u8, u64), Vec<u8>>,
    /// Frames sent, keyed (delivery tick, sender, seq).
    in_flight: BTreeMap<(u64, u8, u64), AirFrame>,
    /// Frames arriving this tick, in key order.
    due: Vec<AirFrame>,
    /// Every frame whose last bit went out this tick, for the mirror.
    sent: Vec<AirFrame>,
    mirror: bool,
    completed: Vec<Completed>,
    dropped: Vec<u64>,
}

impl Ether {
    pub fn new(participants: usize, bit_rate_bps: u64, mirror: bool) -> Self {
        Self {
            modems: (0..participants).map(|_| Modem::new(bit_rate_bps, QueueLimits::default())).collect(),
            waiting: HashMap::new(),
            in_flight: BTreeMap::new(),
            due: Vec::new(),
            sent: Vec::new(),
            mirror,
            completed: Vec::new(),
            dropped: Vec::new(),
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

    /// The frames `receiver` hears this tick: everything due but its own.
    pub fn frames_for(&self, receiver: u8) -> impl Iterator<Item = RadioFrame<'_>> {
        self.due.iter().filter(move |f| f.sender != receiver && !f.lost).map(|f| RadioFrame {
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
        let offered = self.modems[usize::from(sender)].offer(frame.class, frame.payload.len(), None);
        if let Offered::Queued { id } | Offered::QueuedDropping { id, .. } = offered {
            self.waiting.insert((sender, id), frame.payload.to_vec());
        }
        offered
    }

    /// Runs every modem for tick `tick`: frames whose last bit goes out are
    /// put in flight for the next tick.
    pub fn run_tick(&mut self, tick: u64) {
        for (s, modem) in self.modems.iter_mut().enumerate() {
            let sender = s as u8;
            modem.take_dropped(&mut self.dropped);
            for id in self.dropped.drain(..) {
                self.waiting.remove(&(sender, id));
            }
            modem.run_tick(tick, &mut self.completed);
            for c in self.completed.drain(..) {
                let payload = self.waiting.remove(&(sender, c.id)).unwrap_or_default();
                let frame = AirFrame {
                    sender,
                    seq: c.id as u32,
                    class: c.class,
                    air_tick: c.air_tick,
                    delivery_tick: c.delivery_tick,
                    on_air_bytes: c.on_air_bytes,
                    lost: false,
                    crc: frame_crc(&payload),
                    payload,
                };
                if self.mirror {
                    self.sent.push(frame.clone());
                }
                self.in_flight.insert((c.delivery_tick, sender, c.id), frame);
            }
        }
    }

    /// Frames whose last bit went out this tick (only kept when mirroring).
    pub fn sent_this_tick(&self) -> &[AirFrame] {
        &self.sent
    }

    /// Bits per class on the air, per span of `SERIES_TICKS` ticks.
    pub fn series(&self, sender: u8) -> &[[u32; 4]] {
        self.modems[usize::from(sender)].series()
    }

    pub fn report(&self, sender: u8) -> LinkReport {
        self.modems[usize::from(sender)].report()
    }
}
