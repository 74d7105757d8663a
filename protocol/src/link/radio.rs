//! One participant's radio: the [`Transmitter`] and [`Reassembler`] plus
//! acknowledgements. A message whose loss would stall the mission
//! ([`RadioMessage::reliable`]) goes out wrapped with a per-sender id and is
//! resent every `timeout_ticks` until its destination acknowledges it (or
//! `max_retries` resends went unanswered); the destination answers every copy
//! it hears with an [`RadioMessage::Ack`] and hands the message up only once.
//!
//! Destinations: a dispatch order is for its rover, everything else reliable
//! for mission control (the lander's station). Others that overhear a
//! reliable message use it too, once, but do not answer.

use std::collections::VecDeque;

use crate::messages::RadioMessage;
use crate::names::Role;
use crate::wire::{RadioFrame, Tick, WireError};

use super::{AckParams, Reassembler, Transmitter};

/// Reliable ids remembered per sender, to drop the copies of a resend.
const SEEN_PER_SENDER: usize = 64;
/// Ids a resumed radio skips: more than a dead one could have sent between
/// its checkpoint and its death (reliable messages are a handful a minute).
const RESUME_ID_GAP: u16 = 4096;

/// What a radio's acknowledgement machinery did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RadioCounts {
    /// Reliable messages sent (first copies).
    pub reliable_sent: u64,
    /// Copies resent for want of an acknowledgement.
    pub resent: u64,
    /// Reliable messages acknowledged.
    pub acknowledged: u64,
    /// Reliable messages given up after `max_retries` resends.
    pub given_up: u64,
    /// Copies of a reliable message heard again and not handed up.
    pub duplicates: u64,
    /// Acknowledgements sent.
    pub acks_sent: u64,
}

#[derive(Debug)]
struct Pending {
    id: u16,
    /// The wrapped message, as sent.
    message: RadioMessage,
    due_tick: u64,
    resends: u32,
}

#[derive(Debug)]
pub struct Radio {
    me: u8,
    station: bool,
    tx: Transmitter,
    rx: Reassembler,
    params: AckParams,
    tick: u64,
    hold_back: bool,
    next_id: u16,
    pending: Vec<Pending>,
    /// Per sender index: the reliable ids heard lately.
    seen: Vec<VecDeque<u16>>,
    pub counts: RadioCounts,
}

impl Radio {
    /// The radio of participant `me`; the lander's (`role == Lander`) is mission control's.
    pub fn new(me: u8, role: Role) -> Self {
        Self {
            me,
            station: role == Role::Lander,
            tx: Transmitter::default(),
            rx: Reassembler::default(),
            params: AckParams::default(),
            tick: 0,
            hold_back: false,
            next_id: 0,
            pending: Vec::new(),
            seen: Vec::new(),
            counts: RadioCounts::default(),
        }
    }

    /// Starts a tick: a new batch of frames; the brief's acknowledgement
    /// timing on tick 0; the modem's "hold back" holds resends too.
    pub fn begin(&mut self, tick: &Tick<'_>) {
        self.tx.clear();
        self.tick = tick.tick;
        self.hold_back = tick.link.hold_back;
        if let Some(brief) = &tick.brief {
            self.params = brief.ack;
        }
    }

    /// What a restarted radio must not reuse: the next reliable id and the
    /// next fragmented message's id (see [`Radio::resume`]).
    pub fn ids(&self) -> (u16, u16) {
        (self.next_id, self.tx.next_message())
    }

    /// A radio that replaces a dead one of the same participant: its
    /// acknowledgement timing, and ids past those the dead one may have used
    /// after `ids` were taken (so that nobody drops its messages as copies).
    pub fn resume(&mut self, ack: AckParams, ids: (u16, u16)) {
        self.params = ack;
        self.next_id = ids.0.wrapping_add(RESUME_ID_GAP);
        self.tx.skip_messages(ids.1.wrapping_add(RESUME_ID_GAP));
    }

    /// Frames rejected so far (bad CRC, malformed, wrong version).
    pub fn rejected(&self) -> u64 {
        self.rx.rejected
    }

    /// Reliable messages still waiting for their acknowledgement.
    pub fn unacknowledged(&self) -> usize {
        self.pending.len()
    }

    /// Queues `message` for this tick; a reliable one is wrapped and remembered for resending.
    pub fn queue(&mut self, message: &RadioMessage) -> Result<(), WireError> {
        if !message.reliable() {
            tracing::debug!(tick = self.tick, class = message.class().as_str(), "radio: queued");
            return self.tx.queue(message);
        }
        let mut data = Vec::with_capacity(32);
        message.encode_into(&mut data)?;
        let id = self.next_id;
        self.next_id = self.next_id.wrapping_add(1);
        let wrapped = RadioMessage::Reliable { id, data };
        self.tx.queue(&wrapped)?;
        tracing::debug!(tick = self.tick, id, class = message.class().as_str(), "radio: queued a reliable message");
        self.counts.reliable_sent += 1;
        let due_tick = self.tick + u64::from(self.params.timeout_ticks);
        self.pending.push(Pending { id, message: wrapped, due_tick, resends: 0 });
        Ok(())
    }

    /// Takes one received frame; returns the message it completes, if any,
    /// once per reliable message. Acknowledgements are consumed here.
    pub fn accept(&mut self, frame: &RadioFrame<'_>) -> Option<RadioMessage> {
        let message = self.rx.accept(frame)?;
        tracing::debug!(
            tick = self.tick,
            sender = frame.sender,
            class = frame.class.as_str(),
            bytes = frame.payload.len(),
            "radio: delivered"
        );
        match message {
            RadioMessage::Ack { to, id } => {
                if to == self.me {
                    if let Some(k) = self.pending.iter().position(|p| p.id == id) {
                        self.pending.swap_remove(k);
                        self.counts.acknowledged += 1;
                    }
                }
                None
            }
            RadioMessage::Reliable { id, data } => self.reliable(frame.sender, id, &data),
            m => Some(m),
        }
    }

    fn reliable(&mut self, sender: u8, id: u16, data: &[u8]) -> Option<RadioMessage> {
        let inner = match RadioMessage::decode(data) {
            Ok(m) if m.reliable() => m,
            _ => {
                self.rx.rejected += 1;
                tracing::debug!(tick = self.tick, sender, id, "radio: rejected a malformed reliable message");
                return None;
            }
        };
        let mine = match inner {
            RadioMessage::Dispatch { to, .. } => to == self.me,
            _ => self.station,
        };
        if mine {
            let ack = RadioMessage::Ack { to: sender, id };
            if let Err(e) = self.tx.queue(&ack) {
                tracing::error!(error = %e, "radio: cannot queue an acknowledgement");
            } else {
                self.counts.acks_sent += 1;
            }
        }
        let s = usize::from(sender);
        if self.seen.len() <= s {
            self.seen.resize_with(s + 1, || VecDeque::with_capacity(SEEN_PER_SENDER));
        }
        let seen = &mut self.seen[s];
        if seen.contains(&id) {
            self.counts.duplicates += 1;
            tracing::debug!(tick = self.tick, sender, id, "radio: dropped a duplicate");
            return None;
        }
        if seen.len() == SEEN_PER_SENDER {
            seen.pop_front();
        }
        seen.push_back(id);
        Some(inner)
    }

    /// This tick's frames: resends that fell due, then everything queued.
    pub fn frames(&mut self, sender: u8) -> Vec<RadioFrame<'_>> {
        if !self.hold_back {
            self.resend_due();
        }
        self.tx.frames(sender)
    }

    fn resend_due(&mut self) {
        let (tick, timeout, max) = (self.tick, u64::from(self.params.timeout_ticks), self.params.max_retries);
        let mut k = 0;
        while k < self.pending.len() {
            let p = &mut self.pending[k];
            if p.due_tick > tick {
                k += 1;
                continue;
            }
            if p.resends >= max {
                tracing::debug!(tick, id = p.id, "radio: gave up on a reliable message");
                self.pending.swap_remove(k);
                self.counts.given_up += 1;
                continue;
            }
            p.resends += 1;
            p.due_tick = tick + timeout;
            self.counts.resent += 1;
            tracing::debug!(tick, id = p.id, resends = p.resends, "radio: resent a reliable message");
            if let Err(e) = self.tx.queue(&p.message) {
                tracing::error!(error = %e, "radio: cannot resend");
            }
            k += 1;
        }
    }
}

impl Drop for Radio {
    /// The summary counts, once, when the participant's radio goes (at the mission's end).
    fn drop(&mut self) {
        let c = self.counts;
        tracing::info!(
            participant = self.me,
            rejected = self.rx.rejected,
            reliable_sent = c.reliable_sent,
            resent = c.resent,
            acknowledged = c.acknowledged,
            given_up = c.given_up,
            unacknowledged = self.pending.len(),
            duplicates = c.duplicates,
            acks_sent = c.acks_sent,
            "radio: summary"
        );
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;
    use crate::link::frame_crc;
    use crate::messages::{DispatchOrder, MessageClass, Pose};
    use crate::wire::{Brief, LinkStatus, SensorFrame};

    type Air = Vec<(u8, MessageClass, Vec<u8>)>;

    fn tick(t: u64, ack: Option<AckParams>) -> Tick<'static> {
        let brief = ack.map(|ack| Brief {
            zone_m: 1000.0,
            lander: Pose::default(),
            hints: vec![],
            top_speed_mps: 0.3,
            beacon_period_ticks: 100,
            ack,
            crude: crate::wire::CrudeBrief::default(),
        });
        Tick {
            tick: t,
            brief,
            sensors: SensorFrame::default(),
            images: None,
            radio_in: vec![],
            link: LinkStatus::default(),
            notices: vec![],
        }
    }

    /// Runs `radios` (index = participant) for `ticks` ticks: `say(t, p)` is
    /// what p queues at tick t, `lose(t, from, to, k)` whether the k-th frame
    /// of the tick is lost. Returns what each one handed up.
    fn run(
        radios: &mut [Radio],
        ticks: u64,
        ack: AckParams,
        say: impl Fn(u64, usize) -> Vec<RadioMessage>,
        lose: impl Fn(u64, usize, usize, usize) -> bool,
    ) -> Vec<Vec<RadioMessage>> {
        let mut heard = vec![Vec::new(); radios.len()];
        let mut air: Air = Vec::new();
        for t in 0..ticks {
            let mut next: Air = Vec::new();
            for (p, r) in radios.iter_mut().enumerate() {
                r.begin(&tick(t, (t == 0).then_some(ack)));
                for (k, (from, class, payload)) in air.iter().enumerate() {
                    if usize::from(*from) == p || lose(t, usize::from(*from), p, k) {
                        continue;
                    }
                    let f = RadioFrame { sender: *from, seq: 0, class: *class, crc: frame_crc(payload), payload };
                    heard[p].extend(r.accept(&f));
                }
                for m in say(t, p) {
                    r.queue(&m).unwrap();
                }
                next.extend(r.frames(p as u8).iter().map(|f| (f.sender, f.class, f.payload.to_vec())));
            }
            air = next;
        }
        heard
    }

    const ACK: AckParams = AckParams { timeout_ticks: 5, max_retries: 8 };

    fn fleet() -> Vec<Radio> {
        vec![Radio::new(0, Role::Scout), Radio::new(1, Role::Retrieval), Radio::new(2, Role::Lander)]
    }

    #[test]
    fn a_clear_link_needs_no_resend() {
        let mut r = fleet();
        let found = RadioMessage::CacheFound { cache: 1, x_m: 3.0, y_m: 4.0 };
        let f = found.clone();
        let heard =
            run(&mut r, 20, ACK, |t, p| if t == 1 && p == 0 { vec![f.clone()] } else { vec![] }, |_, _, _, _| false);
        assert_eq!(heard[2], std::slice::from_ref(&found));
        assert_eq!(heard[1], [found], "the other rover overhears it once");
        assert_eq!((r[0].counts.resent, r[0].counts.acknowledged, r[0].unacknowledged()), (0, 1, 0));
        assert_eq!((r[1].counts.acks_sent, r[2].counts.acks_sent), (0, 1), "only mission control answers");
    }

    #[test]
    fn lost_copies_and_lost_acks_are_resent_and_handed_up_once() {
        let mut r = fleet();
        let back = RadioMessage::Return { cache: 2 };
        let b = back.clone();
        // The first two copies never reach the lander, nor its first answer the scout.
        let lose = |t: u64, from, to, _| (from == 0 && to == 2 && t < 8) || (from == 2 && t < 14);
        let heard = run(&mut r, 60, ACK, |t, p| if t == 0 && p == 0 { vec![b.clone()] } else { vec![] }, lose);
        assert_eq!(heard[2], [back]);
        assert!(r[0].counts.resent >= 3, "{:?}", r[0].counts);
        assert_eq!((r[0].counts.acknowledged, r[0].unacknowledged()), (1, 0));
        assert!(r[2].counts.duplicates >= 1 && r[2].counts.acks_sent >= 2, "{:?}", r[2].counts);
    }

    #[test]
    fn a_dispatch_is_answered_by_its_rover_and_an_unheard_one_given_up() {
        let mut r = fleet();
        let go = RadioMessage::Dispatch { to: 1, order: DispatchOrder::GoHome };
        let g = go.clone();
        let heard =
            run(&mut r, 20, ACK, |t, p| if t == 0 && p == 2 { vec![g.clone()] } else { vec![] }, |_, _, _, _| false);
        assert_eq!(heard[1], [go]);
        assert_eq!((r[0].counts.acks_sent, r[1].counts.acks_sent, r[2].counts.acknowledged), (0, 1, 1));
        let mut r = fleet();
        let a = RadioMessage::Acquisition { cache: 0, pose: Pose::default() };
        run(&mut r, 100, ACK, |t, p| if t == 0 && p == 1 { vec![a.clone()] } else { vec![] }, |_, _, to, _| to == 2);
        assert_eq!((r[1].counts.resent, r[1].counts.given_up, r[1].unacknowledged()), (8, 1, 0));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        /// Under any seeded loss below certainty and enough retries, each
        /// reliable message reaches mission control exactly once, in full.
        #[test]
        fn every_reliable_message_arrives_once(seed in any::<u64>(), loss in 0.0f64..0.6, n in 1usize..12) {
            let c = crate::link::Channel {
                range_m: None, line_of_sight: false, antenna_height_m: 1.0, loss_probability: loss, seed,
            };
            let ack = AckParams { timeout_ticks: 4, max_retries: 200 };
            let sent: Vec<_> = (0..n).map(|k| RadioMessage::Acquisition {
                cache: k as u8, pose: Pose { x_m: k as f32, ..Pose::default() },
            }).collect();
            let mut r = fleet();
            let s = sent.clone();
            let say = |t: u64, p: usize| {
                let mut out = vec![RadioMessage::Heartbeat {
                    role: Role::Scout, activity: crate::messages::RoverActivity::Searching,
                }];
                if p == 0 && (t as usize) < s.len() { out.push(s[t as usize].clone()); }
                out
            };
            let lose = |t: u64, from: usize, to: usize, k: usize| c.lost(from as u8, t * 64 + k as u64, to as u8);
            let heard = run(&mut r, 1500, ack, say, lose);
            let got: Vec<_> = heard[2].iter().filter(|m| m.reliable()).cloned().collect();
            let mut got_sorted = got.clone();
            got_sorted.sort_by_key(|m| if let RadioMessage::Acquisition { cache, .. } = m { *cache } else { 0 });
            prop_assert_eq!(got_sorted, sent);
            prop_assert_eq!(r[0].unacknowledged(), 0);
        }
    }
}
