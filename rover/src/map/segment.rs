//! The wire form of a stretch of a rover's landmark chain, carried in the
//! `landmarks` bytes of `RadioMessage::Path` and `RadioMessage::MapDelta`.
//!
//! A segment (all integers little-endian):
//!
//! | bytes | field |
//! |---|---|
//! | 1 | format, [`SEGMENT_FORMAT`] |
//! | 2 | `first_seq`: the sender's sequence number of the first landmark |
//! | 2 | `count` ≥ 1 |
//! | 2 + 2 | anchor x, y (i16 dm): the odometry position the first link starts from |
//! | then `count` records | |
//!
//! A record is a tag byte (`'O'` obstacle, `'C'` cache), the odometry link
//! dx, dy (i16 dm each) from the previous landmark (the anchor for the first),
//! then the payload: 4 bytes for an obstacle, 12 for a cache. The link and the
//! tag sit *beside* the paper's 4 B / 12 B payloads, so a segment is
//! `9 + 9·obstacles + 17·caches` bytes ([`segment_len`]).
//!
//! The anchor costs 4 bytes per segment and buys loss tolerance: a receiver
//! that missed an earlier delta still places this one correctly. Several
//! segments may be concatenated in one message.

use super::{CacheSweep, Landmark, LandmarkId, LandmarkMap, MapError, Obstacle, Payload};

/// Format byte of a segment; anything else is rejected.
pub const SEGMENT_FORMAT: u8 = 0xB1;
pub const SEGMENT_HEADER_BYTES: usize = 9;
pub const RECORD_TAG_BYTES: usize = 1;
/// dx, dy as i16 decimetres.
pub const LINK_BYTES: usize = 4;
const TAG_OBSTACLE: u8 = b'O';
const TAG_CACHE: u8 = b'C';

/// Bytes of one segment holding `obstacles` obstacle and `caches` cache landmarks.
pub const fn segment_len(obstacles: usize, caches: usize) -> usize {
    SEGMENT_HEADER_BYTES
        + obstacles * (RECORD_TAG_BYTES + LINK_BYTES + Obstacle::BYTES)
        + caches * (RECORD_TAG_BYTES + LINK_BYTES + CacheSweep::BYTES)
}

/// A cursor over untrusted bytes that never indexes out of range.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], MapError> {
        let have = self.bytes.len() - self.at;
        if have < n {
            return Err(MapError::Truncated { at: self.at, need: n, have });
        }
        let s = &self.bytes[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }

    fn u8(&mut self) -> Result<u8, MapError> {
        Ok(self.take(1)?[0])
    }

    fn u16(&mut self) -> Result<u16, MapError> {
        let b = self.take(2)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }

    fn i16(&mut self) -> Result<i16, MapError> {
        let b = self.take(2)?;
        Ok(i16::from_le_bytes([b[0], b[1]]))
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], MapError> {
        let mut a = [0; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }

    fn done(&self) -> bool {
        self.at == self.bytes.len()
    }
}

/// Decodes one segment from the reader into landmarks placed in the sender's
/// frame, or fails without side effects.
fn decode_segment(r: &mut Reader<'_>, from_rover: u8, out: &mut Vec<Landmark>) -> Result<(), MapError> {
    let format = r.u8()?;
    if format != SEGMENT_FORMAT {
        return Err(MapError::BadFormat(format));
    }
    let first = r.u16()?;
    let count = r.u16()?;
    if count == 0 {
        return Err(MapError::EmptySegment);
    }
    if u32::from(first) + u32::from(count) - 1 > u32::from(u16::MAX) {
        return Err(MapError::SeqOverflow { first, count });
    }
    let (mut x, mut y) = (r.i16()?, r.i16()?);
    for i in 0..count {
        let tag = r.u8()?;
        // Wrapping on both ends: exact modulo 2^16, and every true position fits i16.
        x = x.wrapping_add(r.i16()?);
        y = y.wrapping_add(r.i16()?);
        let payload = match tag {
            TAG_OBSTACLE => Payload::Obstacle(Obstacle::from_bytes(r.array()?)?),
            TAG_CACHE => Payload::Cache(CacheSweep::from_bytes(r.array()?)?),
            other => return Err(MapError::BadTag(other)),
        };
        out.push(Landmark { id: LandmarkId { rover: from_rover, seq: first + i }, x_dm: x, y_dm: y, payload });
    }
    Ok(())
}

impl LandmarkMap {
    /// The segment of this rover's own landmarks with sequence number ≥ `seq`,
    /// for a Path or MapDelta message; empty when there is nothing new.
    pub fn segment_since(&self, seq: u16) -> Vec<u8> {
        let mut buf = Vec::new();
        self.segment_since_into(seq, &mut buf);
        buf
    }

    /// As [`LandmarkMap::segment_since`], appending to `buf` (reusable buffer).
    pub fn segment_since_into(&self, seq: u16, buf: &mut Vec<u8>) {
        let start = usize::from(seq);
        let Some(chain) = self.own.get(start..).filter(|c| !c.is_empty()) else {
            return;
        };
        let (mut px, mut py) = match start.checked_sub(1) {
            Some(prev) => {
                let lm = &self.landmarks[self.own[prev]];
                (lm.x_dm, lm.y_dm)
            }
            None => self.origin_dm,
        };
        buf.push(SEGMENT_FORMAT);
        buf.extend_from_slice(&seq.to_le_bytes());
        // `own.len()` never exceeds 65536 and `chain` is non-empty.
        buf.extend_from_slice(&(chain.len().min(usize::from(u16::MAX)) as u16).to_le_bytes());
        buf.extend_from_slice(&px.to_le_bytes());
        buf.extend_from_slice(&py.to_le_bytes());
        for &i in chain.iter().take(usize::from(u16::MAX)) {
            let lm = &self.landmarks[i];
            buf.push(match lm.payload {
                Payload::Obstacle(_) => TAG_OBSTACLE,
                Payload::Cache(_) => TAG_CACHE,
            });
            // A link wider than i16 (over 3.2 km) wraps; the receiver's
            // wrapping sum undoes it exactly.
            buf.extend_from_slice(&lm.x_dm.wrapping_sub(px).to_le_bytes());
            buf.extend_from_slice(&lm.y_dm.wrapping_sub(py).to_le_bytes());
            match lm.payload {
                Payload::Obstacle(o) => buf.extend_from_slice(&o.to_bytes()),
                Payload::Cache(c) => buf.extend_from_slice(&c.to_bytes()),
            }
            (px, py) = (lm.x_dm, lm.y_dm);
        }
    }

    /// Merges the segment(s) `bytes` received from rover `from_rover`.
    ///
    /// All-or-nothing: on any decoding error the map is unchanged. Landmarks
    /// already held (the same rover and sequence number, e.g. a repeated
    /// delta) are skipped; returns how many were new. Positions are taken in
    /// the sender's zone frame as sent.
    pub fn merge(&mut self, bytes: &[u8], from_rover: u8) -> Result<usize, MapError> {
        if from_rover == self.rover {
            return Err(MapError::OwnRover(from_rover));
        }
        let mut r = Reader { bytes, at: 0 };
        let mut decoded = Vec::with_capacity(bytes.len() / segment_len(1, 0));
        while !r.done() {
            decode_segment(&mut r, from_rover, &mut decoded)?;
        }
        let mut added = 0;
        for lm in decoded {
            if !self.by_id.contains_key(&lm.id) {
                self.insert(lm);
                added += 1;
            }
        }
        Ok(added)
    }
}
