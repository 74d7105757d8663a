//! The receiving side: checks each frame's CRC and puts fragmented messages
//! back together. Garbage is a counted rejection, never a panic.

use std::collections::BTreeMap;

use crate::messages::RadioMessage;
use crate::wire::{RadioFrame, WireError};

use super::{frame_crc, MAX_FRAME_DATA};

/// Partial messages older than this many fragments' worth are forgotten.
const MAX_PARTIAL: usize = 64;

/// The fragments of one message received so far: its count, and each part once it came.
type Partial = (u16, Vec<Option<Vec<u8>>>);

#[derive(Debug, Default)]
pub struct Reassembler {
    partial: BTreeMap<(u8, u16), Partial>,
    /// Frames rejected: oversized, bad CRC, malformed payload, wrong version.
    pub rejected: u64,
}

impl Reassembler {
    /// Takes one received frame; returns the whole message it completes, if any.
    pub fn accept(&mut self, frame: &RadioFrame<'_>) -> Option<RadioMessage> {
        if frame.payload.len() > MAX_FRAME_DATA {
            self.rejected += 1;
            tracing::debug!(sender = frame.sender, seq = frame.seq, bytes = frame.payload.len(), "rejected: oversized");
            return None;
        }
        if frame_crc(frame.payload) != frame.crc {
            self.rejected += 1;
            tracing::debug!(sender = frame.sender, seq = frame.seq, "rejected a frame: bad CRC");
            return None;
        }
        match RadioMessage::decode(frame.payload) {
            Ok(RadioMessage::Fragment { message, index, count, data, .. }) => {
                self.fragment(frame.sender, message, index, count, data)
            }
            Ok(m) => Some(m),
            Err(e) => self.reject(frame, &e),
        }
    }

    fn reject(&mut self, frame: &RadioFrame<'_>, e: &WireError) -> Option<RadioMessage> {
        self.rejected += 1;
        tracing::debug!(sender = frame.sender, seq = frame.seq, error = %e, "rejected a frame");
        None
    }

    fn fragment(&mut self, sender: u8, message: u16, index: u16, count: u16, data: Vec<u8>) -> Option<RadioMessage> {
        if count == 0 || index >= count {
            self.rejected += 1;
            return None;
        }
        let entry = self.partial.entry((sender, message)).or_insert_with(|| (count, vec![None; usize::from(count)]));
        if entry.0 != count {
            *entry = (count, vec![None; usize::from(count)]);
        }
        entry.1[usize::from(index)] = Some(data);
        if entry.1.iter().any(Option::is_none) {
            if self.partial.len() > MAX_PARTIAL {
                self.partial.pop_first();
            }
            return None;
        }
        let (_, parts) = self.partial.remove(&(sender, message))?;
        let whole: Vec<u8> = parts.into_iter().flatten().flatten().collect();
        match RadioMessage::decode(&whole) {
            Ok(m) => Some(m),
            Err(_) => {
                self.rejected += 1;
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::Transmitter;

    fn deliver(frames: &[RadioFrame<'_>]) -> (Vec<RadioMessage>, u64) {
        let mut r = Reassembler::default();
        let mut out = Vec::new();
        for f in frames {
            let mut f = f.clone();
            f.crc = frame_crc(f.payload);
            out.extend(r.accept(&f));
        }
        (out, r.rejected)
    }

    #[test]
    fn large_messages_are_fragmented_and_reassembled() {
        let mut t = Transmitter::default();
        let image =
            RadioMessage::Image { view: 3, chunk: 0, chunks: 1, data: (0..10_000u32).map(|i| (i * 7) as u8).collect() };
        t.queue(&image).unwrap();
        t.queue(&RadioMessage::Return { cache: 1 }).unwrap();
        let frames = t.frames(2);
        assert!(frames.len() >= 6, "10 kB needs several frames");
        assert!(frames.iter().all(|f| f.payload.len() <= super::super::MAX_FRAME_DATA));
        let (messages, rejected) = deliver(&frames);
        assert_eq!(rejected, 0);
        assert_eq!(messages, [image, RadioMessage::Return { cache: 1 }]);
    }

    #[test]
    fn a_bad_crc_or_garbage_is_rejected() {
        let mut r = Reassembler::default();
        let payload = [1u8, 0, 9, 9, 9];
        let frame =
            RadioFrame { sender: 0, seq: 0, class: crate::messages::MessageClass::Beacon, crc: 0, payload: &payload };
        assert!(r.accept(&frame).is_none());
        let frame = RadioFrame { crc: frame_crc(&payload), ..frame };
        assert!(r.accept(&frame).is_none());
        assert_eq!(r.rejected, 2);
    }
}
