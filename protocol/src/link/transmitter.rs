//! The sending side of a modem inside a participant: this tick's messages,
//! encoded into buffers reused from tick to tick, large ones fragmented.

use crate::messages::{MessageClass, RadioMessage};
use crate::wire::{RadioFrame, WireError};

use super::MAX_FRAME_DATA;

/// Room left in a frame for a fragment's data after its own envelope.
const FRAGMENT_DATA: usize = MAX_FRAME_DATA - 32;

#[derive(Debug, Default)]
pub struct Transmitter {
    payloads: Vec<Vec<u8>>,
    classes: Vec<MessageClass>,
    used: usize,
    seq: u32,
    next_message: u16,
    scratch: Vec<u8>,
}

impl Transmitter {
    /// The id the next fragmented message gets.
    pub fn next_message(&self) -> u16 {
        self.next_message
    }

    /// Continues fragment ids from `next` (a restarted radio).
    pub fn skip_messages(&mut self, next: u16) {
        self.next_message = next;
    }

    /// Starts a new tick's batch.
    pub fn clear(&mut self) {
        self.used = 0;
    }

    fn slot(&mut self, class: MessageClass) -> &mut Vec<u8> {
        if self.used == self.payloads.len() {
            self.payloads.push(Vec::with_capacity(64));
            self.classes.push(class);
        }
        self.classes[self.used] = class;
        self.used += 1;
        &mut self.payloads[self.used - 1]
    }

    /// Queues `message` for this tick, in as many frames as it needs.
    pub fn queue(&mut self, message: &RadioMessage) -> Result<(), WireError> {
        let class = message.class();
        let mut encoded = std::mem::take(&mut self.scratch);
        message.encode_into(&mut encoded)?;
        let result = if encoded.len() <= MAX_FRAME_DATA {
            let slot = self.slot(class);
            slot.clear();
            slot.extend_from_slice(&encoded);
            Ok(())
        } else {
            self.fragment(class, &encoded)
        };
        self.scratch = encoded;
        result
    }

    fn fragment(&mut self, class: MessageClass, encoded: &[u8]) -> Result<(), WireError> {
        let chunks = encoded.len().div_ceil(FRAGMENT_DATA);
        let count = u16::try_from(chunks)
            .map_err(|_| WireError::Malformed(format!("{} bytes is too long to fragment", encoded.len())))?;
        let message = self.next_message;
        self.next_message = self.next_message.wrapping_add(1);
        for (index, data) in encoded.chunks(FRAGMENT_DATA).enumerate() {
            let fragment = RadioMessage::Fragment { class, message, index: index as u16, count, data: data.to_vec() };
            let slot = self.slot(class);
            fragment.encode_into(slot)?;
        }
        Ok(())
    }

    /// This tick's frames of participant `sender`.
    pub fn frames(&mut self, sender: u8) -> Vec<RadioFrame<'_>> {
        let mut out = Vec::with_capacity(self.used);
        for (payload, class) in self.payloads.iter().zip(&self.classes).take(self.used) {
            out.push(RadioFrame { sender, seq: self.seq, class: *class, crc: 0, payload });
            self.seq = self.seq.wrapping_add(1);
        }
        out
    }
}
