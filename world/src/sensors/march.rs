//! The front-to-back march of one camera's columns over the ground cache,
//! ring by ring (all columns advance one ring at a time: the ring's cache
//! row is read contiguously, and the columns are independent work), with a
//! y-buffer per column, objects drawn at their entry depth, haze down to the
//! horizon and sky above. Pixels are written column-major, then transposed.

use super::shapes::Hit;

/// One ring as the camera being drawn reads it.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Step {
    /// Cache index read for image column 0 (then this + 1, blended).
    pub index: usize,
    pub blend: f32,
    pub depth_m: f32,
    /// No ring after this one can fill a row above this one.
    pub reach_after: i32,
}

/// A ground sample's place on screen (continuous row) and its lit shade.
#[derive(Clone, Copy, Debug)]
pub(super) struct Sample {
    pub row: f32,
    pub shade: f32,
}

/// The march state of one column. Rows from `ybuf` down are drawn; a sample
/// at row r fills pixel rows from ⌈r − ½⌉, so it fills some iff r ≤ ybuf − ½ =
/// `fills_below`. Its objects are `hits[next_hit..end_hit]`, nearest first.
#[derive(Clone, Copy, Debug, Default)]
struct ColumnState {
    fills_below: f32,
    next_hit_m: f32,
    ybuf: i32,
    next_hit: usize,
    end_hit: usize,
}

impl ColumnState {
    /// A full column (`ybuf` ≤ 0) fills nothing more: NaN compares false with any row.
    fn set_ybuf(&mut self, ybuf: i32) {
        self.ybuf = ybuf;
        self.fills_below = if ybuf > 0 { ybuf as f32 - 0.5 } else { f32::NAN };
    }

    fn has_hits(&self) -> bool {
        self.next_hit < self.end_hit
    }
}

/// The march state of one camera's columns, and this ring's and the previous
/// ring's ground sample per column (as arrays, computed a ring at a time).
#[derive(Debug, Default)]
pub(super) struct Columns {
    states: Vec<ColumnState>,
    rows: Vec<f32>,
    shades: Vec<f32>,
    previous_rows: Vec<f32>,
    previous_shades: Vec<f32>,
}

impl Columns {
    pub(super) fn new(width: usize) -> Self {
        Self {
            states: vec![ColumnState::default(); width],
            rows: vec![0.0; width],
            shades: vec![0.0; width],
            previous_rows: vec![0.0; width],
            previous_shades: vec![0.0; width],
        }
    }

    /// Starts a frame of `height` rows; `hit_ends[u]` is where column u's hits end (they start at the previous end).
    pub(super) fn reset(&mut self, height: usize, hits: &[Hit], hit_ends: &[usize]) {
        self.previous_rows.fill(f32::INFINITY);
        self.previous_shades.fill(0.0);
        let mut start = 0;
        for (state, &end) in self.states.iter_mut().zip(hit_ends) {
            let next_hit_m = if start < end { hits[start].depth_m } else { f32::INFINITY };
            *state = ColumnState { fills_below: 0.0, next_hit_m, ybuf: 0, next_hit: start, end_hit: end };
            state.set_ybuf(height as i32);
            start = end;
        }
    }
}

impl Columns {
    /// Each column's first drawn row (rows above it are still open).
    pub(super) fn ybufs(&self) -> impl Iterator<Item = i32> + '_ {
        self.states.iter().map(|s| s.ybuf)
    }

    /// After [`Self::reset`]: starts column u with rows from `ybufs[u]` down drawn already, and the
    /// previous ring's samples at `rows`, `shades` (the march then goes on from a later ring).
    pub(super) fn resume(&mut self, ybufs: impl Iterator<Item = i32>, rows: &[f32], shades: &[f32]) {
        for (state, ybuf) in self.states.iter_mut().zip(ybufs) {
            state.set_ybuf(ybuf);
        }
        let width = self.states.len();
        self.previous_rows.copy_from_slice(&rows[..width]);
        self.previous_shades.copy_from_slice(&shades[..width]);
    }
}

/// The ground cache and frame values a march reads.
pub(super) struct Ground<'a> {
    /// Per ring and cache column: screen row of the ground, and its lit shade.
    pub rows: &'a [f32],
    pub shades: &'a [f32],
    pub steps: &'a [Step],
    pub horizon_row: f32,
    pub sky: &'a [u8],
}

/// Draws every column into `pixels` (column-major, top first).
pub(super) fn march(ground: &Ground<'_>, columns: &mut Columns, hits: &[Hit], pixels: &mut [u8]) {
    march_rings(ground, columns, hits, pixels);
    finish(ground, columns, hits, pixels);
}

/// Draws the rings `ground.steps` (and the objects entered on the way), stopping early once no
/// later ring can fill anything; the columns are left open for more (`finish`, `finish_objects`).
pub(super) fn march_rings(ground: &Ground<'_>, columns: &mut Columns, hits: &[Hit], pixels: &mut [u8]) {
    let width = columns.states.len();
    let height = ground.sky.len();
    for step in ground.steps {
        // This ring's samples for all columns at once (loops the compiler vectorizes).
        let r = &ground.rows[step.index..=step.index + width];
        let s = &ground.shades[step.index..=step.index + width];
        for (u, (row, shade)) in columns.rows.iter_mut().zip(columns.shades.iter_mut()).enumerate() {
            *row = r[u] + (r[u + 1] - r[u]) * step.blend;
            *shade = s[u] + (s[u + 1] - s[u]) * step.blend;
        }
        let (rows, shades) = (&columns.rows[..width], &columns.shades[..width]);
        let (near_rows, near_shades) = (&columns.previous_rows[..width], &columns.previous_shades[..width]);
        let states = &mut columns.states[..width];
        for u in 0..width {
            let state = &mut states[u];
            let row = rows[u];
            if step.depth_m >= state.next_hit_m {
                let sample = Sample { row, shade: shades[u] };
                let near = Sample { row: near_rows[u], shade: near_shades[u] };
                advance_with_objects(state, &mut pixels[u * height..][..height], sample, near, step.depth_m, hits);
            } else if row <= state.fills_below {
                // The common case: ground only.
                let pixels = &mut pixels[u * height..][..height];
                let top = first_row(row);
                if state.ybuf - top == 1 {
                    // Far away most rings add one row: interpolate at its centre only.
                    let (near_row, near_shade, shade) = (near_rows[u], near_shades[u], shades[u]);
                    // (The previous ring may lie anywhere if something nearer hid it: clamp.)
                    let w = min(1.0, max(0.0, (top as f32 + 0.5 - row) / (near_row - row)));
                    pixels[top as usize] = gray(shade + (near_shade - shade) * w);
                } else {
                    let sample = Sample { row, shade: shades[u] };
                    fill_ground(pixels, top, state.ybuf, Sample { row: near_rows[u], shade: near_shades[u] }, sample);
                }
                state.set_ybuf(top);
            }
        }
        std::mem::swap(&mut columns.rows, &mut columns.previous_rows);
        std::mem::swap(&mut columns.shades, &mut columns.previous_shades);
        // Done when no later ring can fill any column: objects still ahead
        // cannot be covered by ground any more, and `finish` draws them.
        if highest_fill(&columns.states) <= step.reach_after.max(0) as f32 - 0.5 {
            break;
        }
    }
}

/// Ends every column: the objects beyond the last ring marched, the haze down to the horizon, the sky.
pub(super) fn finish(ground: &Ground<'_>, columns: &mut Columns, hits: &[Hit], pixels: &mut [u8]) {
    let height = ground.sky.len();
    let last = columns.previous_rows.iter().zip(&columns.previous_shades);
    for ((state, (&row, &shade)), column) in columns.states.iter_mut().zip(last).zip(pixels.chunks_exact_mut(height)) {
        finish_column(ground, state, Sample { row, shade }, hits, column);
    }
}

/// Draws every column's objects not reached by the march (those beyond its last ring), nothing else.
pub(super) fn finish_objects(columns: &mut Columns, hits: &[Hit], pixels: &mut [u8]) {
    let height = pixels.len() / columns.states.len().max(1);
    for (state, column) in columns.states.iter_mut().zip(pixels.chunks_exact_mut(height)) {
        draw_remaining_objects(state, hits, column);
    }
}

fn draw_remaining_objects(state: &mut ColumnState, hits: &[Hit], pixels: &mut [u8]) {
    for hit in &hits[state.next_hit..state.end_hit] {
        state.set_ybuf(state.ybuf.min(draw_object(pixels, hit, state.ybuf)));
    }
    state.next_hit = state.end_hit;
}

/// The highest row any column still fills below (−∞ when all are full).
fn highest_fill(states: &[ColumnState]) -> f32 {
    max_by_lanes(states.iter().map(|s| s.fills_below))
}

/// The largest of some floats, ignoring NaN (−∞ for none), in eight independent running
/// maxima: one long chain of dependent `maxss` would stall on its latency.
pub(super) fn max_by_lanes(values: impl Iterator<Item = f32>) -> f32 {
    let mut lanes = [f32::NEG_INFINITY; 8];
    for (i, v) in values.enumerate() {
        lanes[i % 8] = max(lanes[i % 8], v);
    }
    lanes.into_iter().fold(f32::NEG_INFINITY, max)
}

/// The column, with an object entered before `depth_m`, meets a ring there
/// (its ground at `sample`, the previous ring's at `near`): draws the objects
/// entered before it, each after the ground in front of its base, then the
/// ground up to the ring.
fn advance_with_objects(
    state: &mut ColumnState,
    pixels: &mut [u8],
    sample: Sample,
    near: Sample,
    depth_m: f32,
    hits: &[Hit],
) {
    let top = first_row(sample.row);
    while state.has_hits() && hits[state.next_hit].depth_m <= depth_m {
        let hit = &hits[state.next_hit];
        let base = first_row(hit.base_row).max(top);
        if base < state.ybuf {
            fill_ground(pixels, base, state.ybuf, near, sample);
            state.set_ybuf(base);
        }
        state.set_ybuf(state.ybuf.min(draw_object(pixels, hit, state.ybuf)));
        state.next_hit += 1;
    }
    if top < state.ybuf {
        fill_ground(pixels, top, state.ybuf, near, sample);
        state.set_ybuf(top);
    }
    if state.ybuf <= 0 {
        state.next_hit = state.end_hit;
    }
    state.next_hit_m = if state.has_hits() { hits[state.next_hit].depth_m } else { f32::INFINITY };
}

/// Objects beyond the last ring, the haze out to the horizon, the sky.
fn finish_column(ground: &Ground<'_>, state: &mut ColumnState, last: Sample, hits: &[Hit], pixels: &mut [u8]) {
    draw_remaining_objects(state, hits, pixels);
    let horizon = first_row(ground.horizon_row);
    if horizon < state.ybuf && last.row.is_finite() {
        fill_ground(pixels, horizon, state.ybuf, last, last);
        state.set_ybuf(horizon);
    }
    let sky = state.ybuf.max(0) as usize;
    pixels[..sky].copy_from_slice(&ground.sky[..sky]);
}

/// The larger of two floats, `a` if `b` is NaN (one `maxss`, unlike `f32::max`).
pub(super) fn max(a: f32, b: f32) -> f32 {
    if b > a {
        b
    } else {
        a
    }
}

/// The smaller of two floats, `a` if `b` is NaN (one `minss`, unlike `f32::min`).
pub(super) fn min(a: f32, b: f32) -> f32 {
    if b < a {
        b
    } else {
        a
    }
}

/// 1.5·2²³: added to a float of magnitude below 2²², the sum's low mantissa
/// bits are that float rounded to the nearest integer.
const ROUNDER: f32 = 12_582_912.0;

/// First pixel row whose centre lies at or below a continuous row: ⌈row − ½⌉,
/// which is the nearest integer to row (ties either way), clamped to [−1, 2²⁰],
/// NaN to −1. Rounds by adding 1.5·2²³ (the integer lands in the low mantissa
/// bits): without SSE4.1, `f32::ceil` is a libm call and `as i32` saturates.
pub(super) fn first_row(row: f32) -> i32 {
    let r = min(max(-1.0, row), 1_048_576.0);
    (r + ROUNDER).to_bits() as i32 - ROUNDER.to_bits() as i32
}

/// Fills rows `from..to` of a column with ground: the straight line from the
/// `far` sample's shade at its row to the `near` sample's at its row, held at
/// the nearer one's below it (`near.row` may be infinite: no nearer sample).
/// Shades are within 0–255.
fn fill_ground(pixels: &mut [u8], from: i32, to: i32, near: Sample, far: Sample) {
    let (from, to) = (from.max(0) as usize, to.max(0) as usize);
    let span = near.row - far.row;
    let per_row = if span > 0.0 { (near.shade - far.shade) / span } else { 0.0 };
    let (lo, hi) = (far.shade.min(near.shade), far.shade.max(near.shade));
    let mut v = far.shade + per_row * (from as f32 + 0.5 - far.row);
    for px in pixels.get_mut(from..to).unwrap_or_default() {
        *px = gray(min(max(lo, v), hi));
        v += per_row;
    }
}

/// A shade within 0–255 as a gray level, rounded (in the low mantissa bits
/// of shade + 1.5·2²³: no saturating conversion).
fn gray(shade: f32) -> u8 {
    (shade + ROUNDER).to_bits() as u8
}

/// Draws an object from its top down to `ybuf`; returns its first row.
fn draw_object(pixels: &mut [u8], hit: &Hit, ybuf: i32) -> i32 {
    let top = first_row(hit.top_row).max(0);
    for i in top..ybuf {
        pixels[i as usize] = hit.shade_at(i as f32 + 0.5) as u8;
    }
    top
}

/// Writes a column-major image of `height` rows into the row-major `image`,
/// 8 × 8 blocks at a time (a byte transpose in u64 words), the rest by pixel.
pub(super) fn transpose(columns: &[u8], height: usize, image: &mut [u8]) {
    let width = columns.len() / height;
    let (full_w, full_h) = (width / 8 * 8, height / 8 * 8);
    for u in (0..full_w).step_by(8) {
        for r in (0..full_h).step_by(8) {
            // Word k holds rows r..r+8 of column u+k; after the transpose word j holds row r+j.
            let mut w = [0u64; 8];
            for (k, word) in w.iter_mut().enumerate() {
                let at = (u + k) * height + r;
                *word = u64::from_le_bytes(columns[at..at + 8].try_into().expect("8 bytes"));
            }
            transpose_8x8(&mut w);
            for (j, word) in w.iter().enumerate() {
                let at = (r + j) * width + u;
                image[at..at + 8].copy_from_slice(&word.to_le_bytes());
            }
        }
    }
    for r in 0..height {
        let full = if r < full_h { full_w } else { 0 };
        for u in full..width {
            image[r * width + u] = columns[u * height + r];
        }
    }
}

/// Transposes an 8 × 8 byte matrix held as 8 little-endian words (word = row,
/// byte c = column c): swap 4 × 4 blocks, then 2 × 2 blocks, then bytes.
fn transpose_8x8(w: &mut [u64; 8]) {
    const HALVES: u64 = 0x0000_0000_FFFF_FFFF;
    const PAIRS: u64 = 0x0000_FFFF_0000_FFFF;
    const BYTES: u64 = 0x00FF_00FF_00FF_00FF;
    for i in 0..4 {
        let t = ((w[i] >> 32) ^ w[i + 4]) & HALVES;
        w[i] ^= t << 32;
        w[i + 4] ^= t;
    }
    for i in [0, 1, 4, 5] {
        let t = ((w[i] >> 16) ^ w[i + 2]) & PAIRS;
        w[i] ^= t << 16;
        w[i + 2] ^= t;
    }
    for i in [0, 2, 4, 6] {
        let t = ((w[i] >> 8) ^ w[i + 1]) & BYTES;
        w[i] ^= t << 8;
        w[i + 1] ^= t;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transpose_matches_the_pixelwise_definition() {
        for (width, height) in [(256, 128), (13, 21), (8, 8), (16, 3)] {
            let columns: Vec<u8> = (0..width * height).map(|i| (i * 7 + i / 13) as u8).collect();
            let mut image = vec![0; width * height];
            transpose(&columns, height, &mut image);
            for r in 0..height {
                for u in 0..width {
                    assert_eq!(image[r * width + u], columns[u * height + r], "{width}×{height} at ({r}, {u})");
                }
            }
        }
    }

    #[test]
    fn first_row_is_the_first_pixel_centre_at_or_below() {
        for (row, expected) in
            [(0.0, 0), (0.49, 0), (0.51, 1), (3.2, 3), (3.9, 4), (-0.7, -1), (-5.0, -1), (1e9, 1 << 20)]
        {
            assert_eq!(first_row(row), expected, "row {row}");
        }
        assert_eq!(first_row(f32::NAN), -1);
    }

    #[test]
    fn ground_fill_interpolates_between_the_samples() {
        let mut pixels = [0u8; 10];
        fill_ground(&mut pixels, 2, 10, Sample { row: 8.0, shade: 200.0 }, Sample { row: 2.0, shade: 100.0 });
        assert_eq!(&pixels[..2], &[0, 0]);
        assert!(pixels[2..8].windows(2).all(|w| w[0] < w[1]), "{pixels:?}");
        assert!((i32::from(pixels[2]) - 108).abs() <= 1 && pixels[8] == 200 && pixels[9] == 200, "{pixels:?}");
    }
}
