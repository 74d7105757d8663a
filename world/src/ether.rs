//! The radio ether: the world knows every modem, applies the link model to
//! each frame a participant put on the air, and hands it to every other
//! participant in the tick its last bit arrives, ordered (tick, sender, seq).
//! Radio rides the lockstep, so delivery is deterministic by construction.
//!
//! The channel here is ideal (everyone in range, no loss); range, line of
//! sight and seeded loss come with the radio issue.

use std::collections::BTreeMap;

use protocol::link::{LinkReport, Modem, Scheduled};
use protocol::messages::MessageClass;
use protocol::wire::RadioFrame;

/// A frame on the air, stamped by the world.
#[derive(Debug, Clone, PartialEq)]
pub struct AirFrame {
    pub sender: u8,
    pub seq: u32,
    pub class: MessageClass,
    pub air_tick: u64,
    pub delivery_tick: u64,
    pub on_air_bytes: usize,
    /// Not delivered: the modem's backlog was full or the frame too large.
    pub lost: bool,
    pub payload: Vec<u8>,
}

pub struct Ether {
    modems: Vec<Modem>,
    next_seq: Vec<u32>,
    /// Frames on the air, keyed (delivery tick, sender, seq).
    in_flight: BTreeMap<(u64, u8, u32), AirFrame>,
    /// Frames arriving this tick, in key order.
    due: Vec<AirFrame>,
    /// Every frame put on the air this tick (lost ones too), for the mirror.
    sent: Vec<AirFrame>,
    mirror: bool,
}

impl Ether {
    pub fn new(participants: usize, bit_rate_bps: u64, max_backlog_s: f64, mirror: bool) -> Self {
        Self {
            modems: (0..participants).map(|_| Modem::new(bit_rate_bps, max_backlog_s)).collect(),
            next_seq: vec![0; participants],
            in_flight: BTreeMap::new(),
            due: Vec::new(),
            sent: Vec::new(),
            mirror,
        }
    }

    /// Moves the frames whose last bit arrives at `tick` to the due list.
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
        self.due.iter().filter(move |f| f.sender != receiver).map(|f| RadioFrame {
            sender: f.sender,
            seq: f.seq,
            class: f.class,
            payload: &f.payload,
        })
    }

    /// Puts `frame` of participant `sender` on the air at `tick`. The world,
    /// not the sender, stamps sender and seq.
    pub fn transmit(&mut self, tick: u64, sender: u8, frame: &RadioFrame<'_>) -> Scheduled {
        let s = usize::from(sender);
        let seq = self.next_seq[s];
        self.next_seq[s] += 1;
        let scheduled = self.modems[s].send(tick, frame.class, frame.payload.len());
        let mut air = AirFrame {
            sender,
            seq,
            class: frame.class,
            air_tick: tick,
            delivery_tick: tick,
            on_air_bytes: frame.payload.len() + protocol::link::FRAME_OVERHEAD,
            lost: true,
            payload: frame.payload.to_vec(),
        };
        if let Scheduled::OnAir { air_tick, delivery_tick, on_air_bytes } = scheduled {
            air.air_tick = air_tick;
            air.delivery_tick = delivery_tick;
            air.on_air_bytes = on_air_bytes;
            air.lost = false;
        }
        if self.mirror {
            self.sent.push(air.clone());
        }
        if !air.lost {
            self.in_flight.insert((air.delivery_tick, sender, seq), air);
        }
        scheduled
    }

    /// Frames put on the air this tick (only kept when mirroring).
    pub fn sent_this_tick(&self) -> &[AirFrame] {
        &self.sent
    }

    pub fn end_tick(&mut self, tick: u64) {
        for m in &mut self.modems {
            m.finish_tick(tick);
        }
    }

    pub fn report(&self, sender: u8) -> LinkReport {
        self.modems[usize::from(sender)].report()
    }
}
