//! The image codec of the scout's pictures of route and cache site: a
//! wavelet transform and an embedded bit-plane coder, cut to a byte budget.
//!
//! **Transform.** The CDF 9/7 wavelet by lifting in f32 ([`dwt`]), the
//! transform of lossy JPEG 2000 and CCSDS 122, five levels on a 256 × 128
//! rover image (fewer on small ones), scaled to be near-orthonormal so that a
//! bit plane is worth the same in every band.
//!
//! **Coder.** Neither CCSDS 122's block coder nor SPIHT's sorted lists, but
//! a context-modelled bit-plane coder in the manner of JPEG 2000's EBCOT
//! tier 1 ([`bitplane`]): per plane a significance pass, a refinement pass
//! and a cleanup pass, each binary decision coded by an adaptive range coder
//! ([`range`]) under a context from the neighbours' significance and, as in
//! SPIHT, the parent's. Unlike JPEG 2000 the whole image is one code block
//! and the passes run across all bands, coarse to fine, so the stream is
//! embedded at the level of single decisions: it is cut exactly at the byte
//! budget with no rate–distortion search, and any prefix decodes to a coarser
//! image. Why this and not plain SPIHT: at 0.5–1 bit per pixel SPIHT without
//! arithmetic coding trails JPEG 2000 by a few tenths of a dB; context
//! modelling is what closes that gap, and with one code block there is none
//! of JPEG 2000's per-block and packet overhead, which counts on a 4 KiB image.
//!
//! **Stream.** An 11-byte header (version, width, height, levels, planes,
//! number of decisions coded), then the range coder's bytes. The decision
//! count lets the decoder stop exactly where the encoder did; a stream cut
//! shorter still decodes, to the decisions its bytes carry.

mod bands;
mod bitplane;
mod dwt;
mod range;

#[cfg(test)]
mod tests;

use bitplane::{BitCoder, Planes, Stop, NONE};
use range::{Context, Decoder, Encoder};

/// The first byte of every stream.
pub const CODEC_VERSION: u8 = 1;
/// Bytes of header before the coded decisions.
pub const HEADER_LEN: usize = 11;
/// The largest image either end accepts (a garbage header must not allocate gigabytes).
pub const MAX_PIXELS: usize = 1 << 22;
const MAX_LEVELS: u8 = 6;
const MAX_PLANES: u8 = 31;
/// Coefficients are coded as integers in units of 1/SCALE: the lowest plane
/// is finer than 8-bit pixels need, so a large budget is near lossless.
const SCALE: f32 = 4.0;
/// Where in the interval still unknown a decoded magnitude is put (0.5 is the
/// middle; wavelet coefficients cluster toward zero, so a little less).
const RECONSTRUCTION_POINT: f32 = 0.4;

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CodecError {
    #[error("image of {width}x{height} needs {expected} pixels, found {found}")]
    SizeMismatch { width: u16, height: u16, expected: usize, found: usize },
    #[error("image of {width}x{height} is empty or larger than {MAX_PIXELS} pixels")]
    BadSize { width: u16, height: u16 },
    #[error("a budget of {budget} bytes cannot hold the {HEADER_LEN}-byte header")]
    BudgetTooSmall { budget: usize },
    #[error("stream of {found} bytes is shorter than the {HEADER_LEN}-byte header")]
    TruncatedHeader { found: usize },
    #[error("stream version {found}, this decoder reads version {CODEC_VERSION}")]
    UnsupportedVersion { found: u8 },
    #[error("header says {levels} levels and {planes} planes (at most {MAX_LEVELS} and {MAX_PLANES})")]
    BadHeader { levels: u8, planes: u8 },
}

/// A decoded 8-bit gray image, row-major.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DecodedImage {
    pub width: u16,
    pub height: u16,
    pub pixels: Vec<u8>,
}

/// Levels for an image: as many as keep the low band at least 4 pixels on a side.
fn levels_for(width: usize, height: usize) -> u8 {
    let mut levels = 0;
    while levels < MAX_LEVELS {
        let (w, h) = dwt::level_size(width, height, usize::from(levels) + 1);
        if w.min(h) < 4 {
            break;
        }
        levels += 1;
    }
    levels
}

fn check_size(width: u16, height: u16) -> Result<(usize, usize), CodecError> {
    let (w, h) = (usize::from(width), usize::from(height));
    if w == 0 || h == 0 || w * h > MAX_PIXELS {
        return Err(CodecError::BadSize { width, height });
    }
    Ok((w, h))
}

/// Stops when one more decision could overrun the budget.
struct BudgetEncoder {
    encoder: Encoder,
    limit: usize,
    decisions: u32,
}

impl BitCoder for BudgetEncoder {
    fn code(&mut self, ctx: &mut Context, truth: impl FnOnce() -> bool) -> Result<bool, Stop> {
        if self.encoder.finished_len() + Encoder::MAX_GROWTH_PER_BIT > self.limit || self.decisions == u32::MAX {
            return Err(Stop);
        }
        let bit = truth();
        self.encoder.encode(ctx, bit);
        self.decisions += 1;
        Ok(bit)
    }
}

/// Stops after the decisions the header announced, or where the bytes run out.
struct CountedDecoder<'a> {
    decoder: Decoder<'a>,
    remaining: u32,
}

impl BitCoder for CountedDecoder<'_> {
    fn code(&mut self, ctx: &mut Context, _truth: impl FnOnce() -> bool) -> Result<bool, Stop> {
        if self.remaining == 0 || self.decoder.overrun() {
            return Err(Stop);
        }
        self.remaining -= 1;
        Ok(self.decoder.decode(ctx))
    }
}

/// Compresses an 8-bit gray image (row-major `width × height`) into at most `budget_bytes`.
pub fn encode(pixels: &[u8], width: u16, height: u16, budget_bytes: usize) -> Result<Vec<u8>, CodecError> {
    let (w, h) = check_size(width, height)?;
    if pixels.len() != w * h {
        return Err(CodecError::SizeMismatch { width, height, expected: w * h, found: pixels.len() });
    }
    if budget_bytes < HEADER_LEN {
        return Err(CodecError::BudgetTooSmall { budget: budget_bytes });
    }
    let levels = levels_for(w, h);
    let mut data: Vec<f32> = pixels.iter().map(|&p| f32::from(p) - 128.0).collect();
    dwt::forward(&mut data, w, h, usize::from(levels));
    let magnitude: Vec<u32> = data.iter().map(|c| (c.abs() * SCALE).round() as u32).collect();
    let negative: Vec<bool> = data.iter().map(|c| *c < 0.0).collect();
    let planes = magnitude.iter().max().map_or(0, |m| 32 - m.leading_zeros()) as u8;
    let mut state = Planes::new(w, magnitude, negative, bands::bands(w, h, usize::from(levels)));
    let mut coder = BudgetEncoder { encoder: Encoder::new(), limit: budget_bytes - HEADER_LEN, decisions: 0 };
    state.walk(planes, &mut coder);
    let mut out = Vec::with_capacity(budget_bytes);
    out.push(CODEC_VERSION);
    out.extend_from_slice(&width.to_le_bytes());
    out.extend_from_slice(&height.to_le_bytes());
    out.push(levels);
    out.push(planes);
    out.extend_from_slice(&coder.decisions.to_le_bytes());
    if coder.decisions > 0 {
        out.extend_from_slice(&coder.encoder.finish());
    }
    debug_assert!(out.len() <= budget_bytes);
    Ok(out)
}

/// Decodes a stream of [`encode`], or any prefix of one longer than the header.
pub fn decode(bytes: &[u8]) -> Result<DecodedImage, CodecError> {
    let Some(header) = bytes.get(..HEADER_LEN) else {
        return Err(CodecError::TruncatedHeader { found: bytes.len() });
    };
    if header[0] != CODEC_VERSION {
        return Err(CodecError::UnsupportedVersion { found: header[0] });
    }
    let width = u16::from_le_bytes([header[1], header[2]]);
    let height = u16::from_le_bytes([header[3], header[4]]);
    let (levels, planes) = (header[5], header[6]);
    let decisions = u32::from_le_bytes([header[7], header[8], header[9], header[10]]);
    let (w, h) = check_size(width, height)?;
    if levels > MAX_LEVELS || planes > MAX_PLANES {
        return Err(CodecError::BadHeader { levels, planes });
    }
    let levels = usize::from(levels);
    let mut state = Planes::new(w, vec![0; w * h], vec![false; w * h], bands::bands(w, h, levels));
    if decisions > 0 {
        let mut coder = CountedDecoder { decoder: Decoder::new(&bytes[HEADER_LEN..]), remaining: decisions };
        state.walk(planes, &mut coder);
    }
    let mut data: Vec<f32> = (0..w * h)
        .map(|i| {
            if state.significant_at[i] == NONE {
                return 0.0;
            }
            let unknown = 2f32.powi(i32::from(state.known_to[i])) * RECONSTRUCTION_POINT;
            let m = (state.magnitude[i] as f32 + unknown - RECONSTRUCTION_POINT).max(0.0) / SCALE;
            if state.negative[i] {
                -m
            } else {
                m
            }
        })
        .collect();
    dwt::inverse(&mut data, w, h, levels);
    let pixels = data.iter().map(|v| (v + 128.0).round().clamp(0.0, 255.0) as u8).collect();
    Ok(DecodedImage { width, height, pixels })
}

/// Peak signal-to-noise ratio of `b` against `a` for 8-bit pixels, in dB (infinite when equal).
pub fn psnr(a: &[u8], b: &[u8]) -> f64 {
    let n = a.len().min(b.len()).max(1) as f64;
    let se: f64 = a.iter().zip(b).map(|(x, y)| (f64::from(*x) - f64::from(*y)).powi(2)).sum();
    if se == 0.0 {
        return f64::INFINITY;
    }
    10.0 * (255.0f64 * 255.0 / (se / n)).log10()
}
