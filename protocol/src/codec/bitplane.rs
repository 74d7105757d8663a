//! The embedded bit-plane coder: from the top magnitude plane down, three
//! passes per plane over every band (coarse to fine), each decision coded
//! under a context by the adaptive range coder.
//!
//! 1. Significance propagation: insignificant coefficients with a significant
//!    neighbour (the likeliest to turn significant, the most distortion saved
//!    per bit), then their signs.
//! 2. Refinement: one more magnitude bit of each coefficient already significant.
//! 3. Cleanup: the rest. A band with nothing significant yet first says with
//!    one decision whether it has anything at this plane; runs of four quiet
//!    coefficients say with one decision whether any of them turns significant.
//!
//! Contexts follow the EBCOT idea (counts of significant horizontal, vertical
//! and diagonal neighbours, read along the band's orientation) plus the
//! SPIHT idea (whether the parent in the next coarser band is significant).
//! The same walk serves the encoder and the decoder through [`BitCoder`], so
//! the two cannot drift apart; the encoder stops at its byte budget and the
//! decoder where the stream ends, so a truncated stream is a coarser image.

use super::bands::{Band, Orientation};
use super::range::Context;

/// Ends the walk: the budget is spent or the stream has ended.
#[derive(Debug)]
pub struct Stop;

/// One decision: the encoder writes `truth()`, the decoder reads the stream.
pub trait BitCoder {
    fn code(&mut self, ctx: &mut Context, truth: impl FnOnce() -> bool) -> Result<bool, Stop>;
}

/// Plane marker of a coefficient not (yet) significant or not visited.
pub const NONE: u8 = u8::MAX;
const RUN: usize = 4;

/// The state of every coefficient as both ends know it (the encoder's
/// `magnitude` holds the true values from the start).
pub struct Planes {
    pub width: usize,
    pub magnitude: Vec<u32>,
    pub negative: Vec<bool>,
    /// The plane at which a coefficient became significant, or [`NONE`].
    pub significant_at: Vec<u8>,
    /// The lowest plane of a coefficient's magnitude that was coded.
    pub known_to: Vec<u8>,
    visited_at: Vec<u8>,
    bands: Vec<Band>,
    band_live: Vec<bool>,
}

#[derive(Default)]
struct Contexts {
    significance: [[Context; 18]; 4],
    sign: [[Context; 9]; 4],
    refinement: [Context; 3],
    run: [[Context; 2]; 4],
    band: [Context; 4],
}

/// What a coefficient's neighbourhood looks like right now.
#[derive(Clone, Copy)]
struct Neighbourhood {
    horizontal: u8,
    vertical: u8,
    diagonal: u8,
    sign_h: i8,
    sign_v: i8,
    parent: bool,
}

impl Neighbourhood {
    fn quiet(self) -> bool {
        self.horizontal + self.vertical + self.diagonal == 0
    }
}

fn class(o: Orientation) -> usize {
    match o {
        Orientation::Low => 0,
        Orientation::Horizontal => 1,
        Orientation::Vertical => 2,
        Orientation::Diagonal => 3,
    }
}

/// The EBCOT significance context (0–8) from the neighbour counts.
fn significance_context(o: Orientation, n: Neighbourhood) -> usize {
    let (h, v, d) = match o {
        Orientation::Vertical => (n.vertical, n.horizontal, n.diagonal),
        _ => (n.horizontal, n.vertical, n.diagonal),
    };
    if o == Orientation::Diagonal {
        match (d, h + v) {
            (3.., _) => 8,
            (2, 1..) => 7,
            (2, 0) => 6,
            (1, 2..) => 5,
            (1, 1) => 4,
            (1, 0) => 3,
            (0, 2..) => 2,
            (0, 1) => 1,
            _ => 0,
        }
    } else {
        match (h, v, d) {
            (2.., _, _) => 8,
            (1, 1.., _) => 7,
            (1, 0, 1..) => 6,
            (1, 0, 0) => 5,
            (0, 2.., _) => 4,
            (0, 1, _) => 3,
            (0, 0, 2..) => 2,
            (0, 0, 1) => 1,
            _ => 0,
        }
    }
}

impl Planes {
    /// Fresh state for an image of `width` columns whose bands are `bands`;
    /// `magnitude` and `negative` are the true values (encoder) or zeros (decoder).
    pub fn new(width: usize, magnitude: Vec<u32>, negative: Vec<bool>, bands: Vec<Band>) -> Self {
        let n = magnitude.len();
        let band_live = vec![false; bands.len()];
        Self {
            width,
            magnitude,
            negative,
            significant_at: vec![NONE; n],
            known_to: vec![NONE; n],
            visited_at: vec![NONE; n],
            bands,
            band_live,
        }
    }

    fn neighbourhood(&self, band: &Band, x: usize, y: usize) -> Neighbourhood {
        let w = self.width;
        let mut n = Neighbourhood { horizontal: 0, vertical: 0, diagonal: 0, sign_h: 0, sign_v: 0, parent: false };
        for (dx, dy) in [(-1isize, 0isize), (1, 0), (0, -1), (0, 1), (-1, -1), (1, -1), (-1, 1), (1, 1)] {
            let (nx, ny) = (x as isize + dx, y as isize + dy);
            if !band.contains(nx, ny) {
                continue;
            }
            let j = ny as usize * w + nx as usize;
            if self.significant_at[j] == NONE {
                continue;
            }
            let s = if self.negative[j] { -1 } else { 1 };
            match (dx, dy) {
                (_, 0) => {
                    n.horizontal += 1;
                    n.sign_h += s;
                }
                (0, _) => {
                    n.vertical += 1;
                    n.sign_v += s;
                }
                _ => n.diagonal += 1,
            }
        }
        if let Some(p) = band.parent {
            let pb = &self.bands[p];
            let (rx, ry) = (x - band.x0, y - band.y0);
            let (rx, ry) = if pb.orientation == Orientation::Low { (rx, ry) } else { (rx / 2, ry / 2) };
            let (px, py) = (pb.x0 + rx.min(pb.width - 1), pb.y0 + ry.min(pb.height - 1));
            n.parent = self.significant_at[py * w + px] != NONE;
        }
        n
    }

    fn code_significance(
        &mut self,
        coder: &mut impl BitCoder,
        ctx: &mut Contexts,
        band: &Band,
        (x, y): (usize, usize),
        plane: u8,
    ) -> Result<(), Stop> {
        let i = y * self.width + x;
        let n = self.neighbourhood(band, x, y);
        let c = class(band.orientation);
        let k = significance_context(band.orientation, n) + 9 * usize::from(n.parent);
        let magnitude = self.magnitude[i];
        if !coder.code(&mut ctx.significance[c][k], || magnitude >> plane & 1 == 1)? {
            return Ok(());
        }
        let s = ((n.sign_h.signum() + 1) * 3 + n.sign_v.signum() + 1) as usize;
        let negative = self.negative[i];
        self.negative[i] = coder.code(&mut ctx.sign[c][s], || negative)?;
        self.magnitude[i] |= 1 << plane;
        self.significant_at[i] = plane;
        self.known_to[i] = plane;
        Ok(())
    }

    /// Codes planes `planes - 1` down to 0 until `coder` stops.
    pub fn walk(&mut self, planes: u8, coder: &mut impl BitCoder) {
        let mut ctx = Contexts::default();
        for plane in (0..planes).rev() {
            if self.plane(plane, coder, &mut ctx).is_err() {
                return;
            }
        }
    }

    fn plane(&mut self, plane: u8, coder: &mut impl BitCoder, ctx: &mut Contexts) -> Result<(), Stop> {
        let bands = self.bands.clone();
        let w = self.width;
        for band in &bands {
            for y in band.y0..band.y0 + band.height {
                for x in band.x0..band.x0 + band.width {
                    let i = y * w + x;
                    if self.significant_at[i] == NONE && !self.neighbourhood(band, x, y).quiet() {
                        self.visited_at[i] = plane;
                        self.code_significance(coder, ctx, band, (x, y), plane)?;
                    }
                }
            }
        }
        for band in &bands {
            for y in band.y0..band.y0 + band.height {
                for x in band.x0..band.x0 + band.width {
                    let i = y * w + x;
                    let at = self.significant_at[i];
                    if at == NONE || at <= plane {
                        continue;
                    }
                    let k = if at > plane + 1 { 2 } else { usize::from(!self.neighbourhood(band, x, y).quiet()) };
                    let magnitude = self.magnitude[i];
                    if coder.code(&mut ctx.refinement[k], || magnitude >> plane & 1 == 1)? {
                        self.magnitude[i] |= 1 << plane;
                    }
                    self.known_to[i] = plane;
                }
            }
        }
        for (b, band) in bands.iter().enumerate() {
            self.cleanup(b, band, plane, coder, ctx)?;
        }
        Ok(())
    }

    fn cleanup(
        &mut self,
        b: usize,
        band: &Band,
        plane: u8,
        coder: &mut impl BitCoder,
        ctx: &mut Contexts,
    ) -> Result<(), Stop> {
        let w = self.width;
        let c = class(band.orientation);
        if !self.band_live[b] {
            let any = || {
                (band.y0..band.y0 + band.height).any(|y| {
                    self.magnitude[y * w + band.x0..y * w + band.x0 + band.width].iter().any(|m| m >> plane != 0)
                })
            };
            if !coder.code(&mut ctx.band[c], any)? {
                return Ok(());
            }
            self.band_live[b] = true;
        }
        let pending = |s: &Self, i: usize| s.significant_at[i] == NONE && s.visited_at[i] != plane;
        for y in band.y0..band.y0 + band.height {
            let mut x = band.x0;
            let end = band.x0 + band.width;
            while x < end {
                let i = y * w + x;
                if x + RUN <= end && (x..x + RUN).all(|xx| pending(self, y * w + xx)) {
                    let hoods: [Neighbourhood; RUN] = std::array::from_fn(|k| self.neighbourhood(band, x + k, y));
                    if hoods.iter().all(|n| n.quiet()) {
                        let parent = hoods.iter().any(|n| n.parent);
                        let magnitudes = &self.magnitude[i..i + RUN];
                        let any = || magnitudes.iter().any(|m| m >> plane & 1 == 1);
                        if !coder.code(&mut ctx.run[c][usize::from(parent)], any)? {
                            x += RUN;
                            continue;
                        }
                        for xx in x..x + RUN {
                            self.code_significance(coder, ctx, band, (xx, y), plane)?;
                        }
                        x += RUN;
                        continue;
                    }
                }
                if pending(self, i) {
                    self.code_significance(coder, ctx, band, (x, y), plane)?;
                }
                x += 1;
            }
        }
        Ok(())
    }
}
