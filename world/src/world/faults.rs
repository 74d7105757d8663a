//! The faults the world itself carries out: a `cut` modem is silent, a
//! `flood`ing one saturates its link with junk.

use protocol::event::EventKind;
use protocol::fault::FaultKind;
use protocol::messages::MessageClass;

use super::{World, FLOOD_FRAMES_PER_TICK};

impl World {
    pub(super) fn fault_active(&self, p: u8, kind: FaultKind) -> bool {
        self.faults.iter().any(|(q, f)| *q == p && f.kind == kind && f.active_at(self.tick))
    }

    /// Puts a flooding modem's junk on the air: more than its link carries.
    pub(super) fn flood(&mut self) {
        for k in 0..self.faults.len() {
            let (p, f) = self.faults[k].clone();
            if f.tick_starts(self.tick) && matches!(f.kind, FaultKind::Cut | FaultKind::Flood) {
                let target = self.participants[usize::from(p)].name.clone();
                let kind = f.kind.as_str().to_owned();
                self.world_event(EventKind::FaultInjected { kind, target });
            }
            if f.kind == FaultKind::Flood && f.active_at(self.tick) && self.gone[usize::from(p)].is_none() {
                let junk = [0xffu8; protocol::link::MAX_FRAME_DATA];
                for _ in 0..FLOOD_FRAMES_PER_TICK {
                    let frame = protocol::wire::RadioFrame {
                        sender: p,
                        seq: 0,
                        class: MessageClass::Image,
                        crc: 0,
                        payload: &junk,
                    };
                    self.ether.offer(p, &frame);
                }
            }
        }
    }
}
