//! A binary adaptive range coder (carry-less byte output with a pending
//! carry run, 32-bit range, 16-bit probabilities) and its context model.
//!
//! Each context adapts fast at first (a step of 1/2, then 1/4, …) and settles
//! to a step of 1/64: a 256 × 128 image has too few symbols per context for a
//! fixed slow rate to learn before the budget runs out.

const PROB_BITS: u32 = 16;
const ONE: u32 = 1 << PROB_BITS;
const TOP: u32 = 1 << 24;
const SLOWEST_SHIFT: u8 = 6;

/// The probability that the next bit of one context is 0, and how settled it is.
#[derive(Debug, Clone, Copy)]
pub struct Context {
    p0: u16,
    seen: u8,
}

impl Default for Context {
    fn default() -> Self {
        Self { p0: (ONE / 2) as u16, seen: 0 }
    }
}

impl Context {
    fn shift(self) -> u8 {
        // 1, 2, 2, 3, 3, 3, 3, 4, … up to the slowest step.
        ((u32::from(self.seen) + 1).ilog2() as u8 + 1).min(SLOWEST_SHIFT)
    }

    fn update(&mut self, bit: bool) {
        let s = self.shift();
        let p = u32::from(self.p0);
        // p0 stays in 1..ONE: the step never reaches the ends.
        self.p0 = if bit { p - (p >> s) } else { p + ((ONE - p) >> s) } as u16;
        self.seen = self.seen.saturating_add(1);
    }
}

/// Writes bits under contexts into bytes.
#[derive(Debug)]
pub struct Encoder {
    low: u64,
    range: u32,
    cache: u8,
    pending: u64,
    out: Vec<u8>,
}

impl Default for Encoder {
    fn default() -> Self {
        Self::new()
    }
}

impl Encoder {
    pub fn new() -> Self {
        Self { low: 0, range: u32::MAX, cache: 0, pending: 1, out: Vec::new() }
    }

    pub fn encode(&mut self, ctx: &mut Context, bit: bool) {
        let bound = (self.range >> PROB_BITS) * u32::from(ctx.p0);
        if bit {
            self.low += u64::from(bound);
            self.range -= bound;
        } else {
            self.range = bound;
        }
        ctx.update(bit);
        while self.range < TOP {
            self.range <<= 8;
            self.shift_low();
        }
    }

    fn shift_low(&mut self) {
        if self.low < 0xFF00_0000 || self.low >= 1 << 32 {
            let carry = (self.low >> 32) as u8;
            let mut byte = self.cache;
            while self.pending > 0 {
                self.out.push(byte.wrapping_add(carry));
                byte = 0xFF;
                self.pending -= 1;
            }
            self.cache = (self.low >> 24) as u8;
        }
        self.pending += 1;
        self.low = (self.low & 0x00FF_FFFF) << 8;
    }

    /// The length [`Encoder::finish`] would return now.
    pub fn finished_len(&self) -> usize {
        // Everything out or pending, plus the four bytes of `low`, less the leading zero.
        self.out.len() + self.pending as usize + 3
    }

    /// The most one more [`Encoder::encode`] can add to [`Encoder::finished_len`].
    pub const MAX_GROWTH_PER_BIT: usize = 2;

    pub fn finish(mut self) -> Vec<u8> {
        for _ in 0..5 {
            self.shift_low();
        }
        // The first byte is always the initial cache, zero: not worth sending.
        self.out.remove(0);
        self.out
    }
}

/// Reads bits under the same contexts back from bytes; past the end it reads
/// zeros and says so, and a reader stops there.
#[derive(Debug)]
pub struct Decoder<'a> {
    code: u32,
    range: u32,
    bytes: &'a [u8],
    pos: usize,
    overrun: bool,
}

impl<'a> Decoder<'a> {
    pub fn new(bytes: &'a [u8]) -> Self {
        let mut d = Self { code: 0, range: u32::MAX, bytes, pos: 0, overrun: false };
        for _ in 0..4 {
            d.code = (d.code << 8) | u32::from(d.next_byte());
        }
        d
    }

    fn next_byte(&mut self) -> u8 {
        if let Some(b) = self.bytes.get(self.pos) {
            self.pos += 1;
            *b
        } else {
            self.overrun = true;
            0
        }
    }

    /// True once a bit needed a byte the stream does not have: bits from here on are guesses.
    pub fn overrun(&self) -> bool {
        self.overrun
    }

    pub fn decode(&mut self, ctx: &mut Context) -> bool {
        let bound = (self.range >> PROB_BITS) * u32::from(ctx.p0);
        let bit = if self.code < bound {
            self.range = bound;
            false
        } else {
            self.code -= bound;
            self.range -= bound;
            true
        };
        ctx.update(bit);
        while self.range < TOP {
            self.range <<= 8;
            self.code = (self.code << 8) | u32::from(self.next_byte());
        }
        bit
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bits(n: usize, seed: u64, one_in: u64) -> Vec<(usize, bool)> {
        let mut s = seed | 1;
        (0..n)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                ((s >> 8) as usize % 3, s.is_multiple_of(one_in))
            })
            .collect()
    }

    #[test]
    fn decodes_what_was_encoded_and_compresses_skewed_bits() {
        for (seed, one_in) in [(1, 2), (2, 10), (3, 200)] {
            let input = bits(20_000, seed, one_in);
            let mut ctx = [Context::default(); 3];
            let mut enc = Encoder::new();
            for (c, b) in &input {
                enc.encode(&mut ctx[*c], *b);
            }
            let predicted = enc.finished_len();
            let bytes = enc.finish();
            assert_eq!(bytes.len(), predicted);
            let mut ctx = [Context::default(); 3];
            let mut dec = Decoder::new(&bytes);
            for (k, (c, b)) in input.iter().enumerate() {
                assert_eq!(dec.decode(&mut ctx[*c]), *b, "bit {k}");
            }
            assert!(!dec.overrun(), "a whole stream is read to its end, not past it");
            // Entropy bound: p = 1/one_in per bit, plus a little for learning.
            let p = 1.0 / one_in as f64;
            let h = -(p * p.log2() + (1.0 - p) * (1.0 - p).log2());
            let limit = (h * 20_000.0 / 8.0 * 1.08 + 16.0) as usize;
            assert!(bytes.len() <= limit, "{} bytes for entropy {h:.3} (limit {limit})", bytes.len());
        }
    }
}
