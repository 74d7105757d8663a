//! The front-to-back march of one camera's columns over the ground cache,
//! ring by ring, with a y-buffer per column, objects drawn at their entry
//! depth, haze down to the horizon and sky above.
//!
//! The image is drawn row-major, as it is delivered, and the ground of a
//! ring is drawn a block of [`BLOCK`] neighbouring columns at a time, row by
//! row over the rows the block's columns fill: each row of a block is a few
//! vector operations (shade, clamp, mask, store) with no branch per column.
//! Why: per column the work of a ring is one to a few pixels, and a
//! column-at-a-time march spent its time in the per-column control flow, not
//! in the pixels. Neighbouring columns see neighbouring ground, so a block's
//! columns fill nearly the same rows and the masked rows cost little. The
//! columns an object enters at a ring go the scalar way, column by column.

use super::shapes::Hit;

/// Columns drawn together: four SSE vectors of floats.
const BLOCK: usize = 16;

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

/// The march state of one camera's columns, as arrays (one entry per
/// column), and this ring's and the previous ring's ground sample per column.
/// Rows from `ybuf[u]` down are drawn in column u (a whole number, ≥ 0, as a
/// float so the block loops compare it with rows in the same lanes); its
/// objects are `hits[next_hit[u]..end_hit[u]]`, nearest first.
#[derive(Debug, Default)]
pub(super) struct Columns {
    ybuf: Vec<f32>,
    next_hit_m: Vec<f32>,
    next_hit: Vec<usize>,
    end_hit: Vec<usize>,
    /// The nearest `next_hit_m` of all columns: rings before it draw ground only.
    next_object_m: f32,
    rows: Vec<f32>,
    shades: Vec<f32>,
    previous_rows: Vec<f32>,
    previous_shades: Vec<f32>,
    ramp: Ramp,
}

impl Columns {
    pub(super) fn new(width: usize) -> Self {
        Self {
            ybuf: vec![0.0; width],
            next_hit_m: vec![f32::INFINITY; width],
            next_hit: vec![0; width],
            end_hit: vec![0; width],
            next_object_m: f32::INFINITY,
            rows: vec![0.0; width],
            shades: vec![0.0; width],
            previous_rows: vec![0.0; width],
            previous_shades: vec![0.0; width],
            ramp: Ramp::new(width),
        }
    }

    /// Starts a frame of `height` rows; `hit_ends[u]` is where column u's hits end (they start at the previous end).
    pub(super) fn reset(&mut self, height: usize, hits: &[Hit], hit_ends: &[usize]) {
        self.previous_rows.fill(f32::INFINITY);
        self.previous_shades.fill(0.0);
        self.ybuf.fill(height as f32);
        let mut start = 0;
        for (u, &end) in hit_ends.iter().enumerate().take(self.ybuf.len()) {
            self.next_hit[u] = start;
            self.end_hit[u] = end;
            self.next_hit_m[u] = if start < end { hits[start].depth_m } else { f32::INFINITY };
            start = end;
        }
        self.next_object_m = min_by_lanes(&self.next_hit_m);
    }

    /// Each column's first drawn row (rows above it are still open).
    pub(super) fn ybufs(&self) -> impl Iterator<Item = i32> + Clone + '_ {
        self.ybuf.iter().map(|&y| y as i32)
    }

    /// After [`Self::reset`]: starts column u with rows from `ybufs[u]` down drawn already, and the
    /// previous ring's samples at `rows`, `shades` (the march then goes on from a later ring).
    pub(super) fn resume(&mut self, ybufs: impl Iterator<Item = i32>, rows: &[f32], shades: &[f32]) {
        for (y, ybuf) in self.ybuf.iter_mut().zip(ybufs) {
            *y = ybuf.max(0) as f32;
        }
        let width = self.ybuf.len();
        self.previous_rows.copy_from_slice(&rows[..width]);
        self.previous_shades.copy_from_slice(&shades[..width]);
    }

    /// Draws column u's objects entered before `depth_m` and the ground up to this ring's `sample`.
    fn advance_with_objects(&mut self, u: usize, image: &mut Image<'_>, sample: Sample, depth_m: f32, hits: &[Hit]) {
        let near = Sample { row: self.previous_rows[u], shade: self.previous_shades[u] };
        let top = first_row(sample.row);
        let mut ybuf = self.ybuf[u] as i32;
        let mut next = self.next_hit[u];
        while next < self.end_hit[u] && hits[next].depth_m <= depth_m {
            let hit = &hits[next];
            let base = first_row(hit.base_row).max(top);
            if base < ybuf {
                image.fill_ground(u, base, ybuf, near, sample);
                ybuf = base;
            }
            ybuf = ybuf.min(image.draw_object(u, hit, ybuf));
            next += 1;
        }
        if top < ybuf {
            image.fill_ground(u, top, ybuf, near, sample);
            ybuf = top;
        }
        let ybuf = ybuf.max(0);
        if ybuf == 0 {
            next = self.end_hit[u];
        }
        self.ybuf[u] = ybuf as f32;
        self.next_hit[u] = next;
        self.next_hit_m[u] = if next < self.end_hit[u] { hits[next].depth_m } else { f32::INFINITY };
    }

    /// Draws the ground this ring (`rows`, `shades`) adds to every column: first each column's
    /// first row and shade line, in one pass over all columns, then the rows [`BLOCK`] columns at
    /// a time (the last few, if the width is not a multiple, one by one).
    fn ground(&mut self, image: &mut Image<'_>) {
        let n = self.ybuf.len();
        let ramp = &mut self.ramp;
        let (rows, shades) = (&self.rows[..n], &self.shades[..n]);
        let (near_rows, near_shades) = (&self.previous_rows[..n], &self.previous_shades[..n]);
        let (top, first, per_row) = (&mut ramp.top[..n], &mut ramp.first[..n], &mut ramp.per_row[..n]);
        let (lo, hi) = (&mut ramp.lo[..n], &mut ramp.hi[..n]);
        for u in 0..n {
            let (row, shade, near_row, near_shade) = (rows[u], shades[u], near_rows[u], near_shades[u]);
            let span = near_row - row;
            let per = if span > 0.0 { (near_shade - shade) / span } else { 0.0 };
            top[u] = first_row_f(row);
            per_row[u] = per;
            // Shade at row r (its centre r + ½) is first + per·r.
            first[u] = shade + per * (0.5 - row);
            lo[u] = min(shade, near_shade);
            hi[u] = max(shade, near_shade);
        }
        let ramp = &self.ramp;
        let full = n / BLOCK * BLOCK;
        for u0 in (0..full).step_by(BLOCK) {
            let ybuf: &[f32; BLOCK] = self.ybuf[u0..u0 + BLOCK].try_into().expect("a block");
            ground_rows(&ramp.block(u0), ybuf, image, u0);
        }
        for u in full..n {
            ground_rows::<1>(&ramp.block(u), &[self.ybuf[u]], image, u);
        }
        for (y, &t) in self.ybuf.iter_mut().zip(&ramp.top) {
            *y = max(0.0, min(*y, t));
        }
    }

    /// Draws column u's objects not reached by the march (those beyond its last ring).
    fn draw_remaining_objects(&mut self, u: usize, image: &mut Image<'_>, hits: &[Hit]) {
        let mut ybuf = self.ybuf[u] as i32;
        for hit in &hits[self.next_hit[u]..self.end_hit[u]] {
            ybuf = ybuf.min(image.draw_object(u, hit, ybuf));
        }
        self.ybuf[u] = ybuf.max(0) as f32;
        self.next_hit[u] = self.end_hit[u];
        self.next_hit_m[u] = f32::INFINITY;
    }
}

/// A row-major image being drawn.
pub(super) struct Image<'a> {
    pub pixels: &'a mut [u8],
    pub width: usize,
}

impl Image<'_> {
    /// Fills rows `from..to` of column u with ground: the straight line from the `far` sample's
    /// shade at its row to the `near` sample's at its row, held at the nearer one's below it
    /// (`near.row` may be infinite: no nearer sample). Shades are within 0–255.
    fn fill_ground(&mut self, u: usize, from: i32, to: i32, near: Sample, far: Sample) {
        let (from, to) = (from.max(0) as usize, to.max(0) as usize);
        let span = near.row - far.row;
        let per_row = if span > 0.0 { (near.shade - far.shade) / span } else { 0.0 };
        let (lo, hi) = (min(far.shade, near.shade), max(far.shade, near.shade));
        let mut v = far.shade + per_row * (from as f32 + 0.5 - far.row);
        for r in from..to {
            self.pixels[r * self.width + u] = gray(min(max(lo, v), hi));
            v += per_row;
        }
    }

    /// Draws an object in column u from its top down to `ybuf`; returns its first row.
    fn draw_object(&mut self, u: usize, hit: &Hit, ybuf: i32) -> i32 {
        let top = first_row(hit.top_row).max(0);
        let bottom = ybuf.max(top);
        // Three runs of rows: the top face's shade down to the face row, the side's straight line
        // from its face row to its base row, and the base shade held below it. Each run is a
        // strided store with at most one add a pixel: no branch, division or clamp per pixel.
        let face = first_row(hit.face_row).clamp(top, bottom);
        let span = hit.base_row - hit.face_row;
        let base = if span > 0.0 { first_row(hit.base_row).clamp(face, bottom) } else { face };
        let width = self.width;
        let mut at = top as usize * width + u;
        for _ in top..face {
            self.pixels[at] = hit.top_shade as u8;
            at += width;
        }
        if base > face {
            let per_row = (hit.base_shade - hit.side_shade) / span;
            let mut shade = hit.side_shade + per_row * (face as f32 + 0.5 - hit.face_row);
            for _ in face..base {
                self.pixels[at] = shade as u8;
                shade += per_row;
                at += width;
            }
        }
        for _ in base..bottom {
            self.pixels[at] = hit.base_shade as u8;
            at += width;
        }
        top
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

/// Draws every column into the row-major `image`.
pub(super) fn march(ground: &Ground<'_>, columns: &mut Columns, hits: &[Hit], image: &mut Image<'_>) {
    march_rings(ground, columns, hits, image);
    finish(ground, columns, hits, image);
}

/// Draws the rings `ground.steps` (and the objects entered on the way), stopping early once no
/// later ring can fill anything; the columns are left open for more (`finish`, `finish_objects`).
pub(super) fn march_rings(ground: &Ground<'_>, columns: &mut Columns, hits: &[Hit], image: &mut Image<'_>) {
    let width = columns.ybuf.len();
    for step in ground.steps {
        // This ring's samples for all columns at once (loops the compiler vectorizes).
        let r = &ground.rows[step.index..=step.index + width];
        let s = &ground.shades[step.index..=step.index + width];
        for (u, (row, shade)) in columns.rows.iter_mut().zip(columns.shades.iter_mut()).enumerate() {
            *row = r[u] + (r[u + 1] - r[u]) * step.blend;
            *shade = s[u] + (s[u + 1] - s[u]) * step.blend;
        }
        if step.depth_m >= columns.next_object_m {
            for u0 in (0..width).step_by(BLOCK) {
                let u1 = (u0 + BLOCK).min(width);
                // Most blocks enter no object at a ring: their nearest next object tells.
                let nearest = match columns.next_hit_m[u0..u1].try_into() {
                    Ok(block) => halving::<BLOCK>(block, min),
                    Err(_) => min_by_lanes(&columns.next_hit_m[u0..u1]),
                };
                if step.depth_m < nearest {
                    continue;
                }
                for u in u0..u1 {
                    if step.depth_m >= columns.next_hit_m[u] {
                        let sample = Sample { row: columns.rows[u], shade: columns.shades[u] };
                        columns.advance_with_objects(u, image, sample, step.depth_m, hits);
                    }
                }
            }
            columns.next_object_m = min_by_lanes(&columns.next_hit_m);
        }
        columns.ground(image);
        std::mem::swap(&mut columns.rows, &mut columns.previous_rows);
        std::mem::swap(&mut columns.shades, &mut columns.previous_shades);
        // Done when no later ring can fill any column: objects still ahead
        // cannot be covered by ground any more, and `finish` draws them.
        if max_by_lanes(&columns.ybuf) <= step.reach_after.max(0) as f32 {
            break;
        }
    }
}

/// Per column, for the ring being drawn: its first row, and its shade line (shade at row r is
/// `first + per_row·r`, held within `lo..hi`).
#[derive(Debug, Default)]
struct Ramp {
    top: Vec<f32>,
    first: Vec<f32>,
    per_row: Vec<f32>,
    lo: Vec<f32>,
    hi: Vec<f32>,
}

/// A [`Ramp`]'s values for `N` neighbouring columns.
struct RampBlock<'a, const N: usize> {
    top: &'a [f32; N],
    first: &'a [f32; N],
    per_row: &'a [f32; N],
    lo: &'a [f32; N],
    hi: &'a [f32; N],
}

impl Ramp {
    fn new(width: usize) -> Self {
        let v = || vec![0.0; width];
        Self { top: v(), first: v(), per_row: v(), lo: v(), hi: v() }
    }

    fn block<const N: usize>(&self, u0: usize) -> RampBlock<'_, N> {
        fn at<const N: usize>(v: &[f32], u0: usize) -> &[f32; N] {
            v[u0..u0 + N].try_into().expect("a block")
        }
        RampBlock {
            top: at(&self.top, u0),
            first: at(&self.first, u0),
            per_row: at(&self.per_row, u0),
            lo: at(&self.lo, u0),
            hi: at(&self.hi, u0),
        }
    }
}

/// Draws the ground a ring adds to the columns `u0..u0 + N` (`N` a constant, so every loop is
/// straight vector code): in each column the rows from the ring's first row to the y-buffer,
/// each row of the block a few masked vector operations.
#[allow(clippy::needless_bitwise_bool, reason = "the row mask is a vector and, not a branch per column")]
fn ground_rows<const N: usize>(ramp: &RampBlock<'_, N>, ybuf: &[f32; N], image: &mut Image<'_>, u0: usize) {
    let (mut from, mut to) = ([0f32; N], [0f32; N]);
    for i in 0..N {
        let fills = ramp.top[i] < ybuf[i];
        from[i] = if fills { ramp.top[i] } else { f32::INFINITY };
        to[i] = if fills { ybuf[i] } else { f32::NEG_INFINITY };
    }
    let (r0, r1) = (max(0.0, halving(from, min)), halving(to, max));
    if r1 <= r0 {
        return;
    }
    for r in r0 as usize..r1 as usize {
        let rf = r as f32;
        let dst: &mut [u8; N] = (&mut image.pixels[r * image.width + u0..][..N]).try_into().expect("a block");
        let mut out = *dst;
        for i in 0..N {
            let v = gray(min(max(ramp.lo[i], ramp.first[i] + ramp.per_row[i] * rf), ramp.hi[i]));
            out[i] = if (rf >= ramp.top[i]) & (rf < ybuf[i]) { v } else { out[i] };
        }
        *dst = out;
    }
}

/// `op` (min or max) over `N` values (a power of two) by halving: each step is one vector
/// operation on two halves, where a running fold would be `N` dependent scalar ones.
fn halving<const N: usize>(mut values: [f32; N], op: fn(f32, f32) -> f32) -> f32 {
    let mut n = N;
    while n > 1 {
        n /= 2;
        for i in 0..n {
            values[i] = op(values[i], values[i + n]);
        }
    }
    values[0]
}

/// Ends every column: the objects beyond the last ring marched, the haze down to the horizon, the sky.
pub(super) fn finish(ground: &Ground<'_>, columns: &mut Columns, hits: &[Hit], image: &mut Image<'_>) {
    finish_objects(columns, hits, image);
    let horizon = max(0.0, first_row_f(ground.horizon_row));
    let width = columns.ybuf.len();
    // The haze is the last ring's shade held down to the horizon (none where no ring was marched).
    let mut haze_until = [0f32; BLOCK];
    let mut haze = [0u8; BLOCK];
    for (k, ybuf) in columns.ybuf.chunks_mut(BLOCK).enumerate() {
        let u0 = k * BLOCK;
        let n = ybuf.len();
        for i in 0..n {
            let (row, shade) = (columns.previous_rows[u0 + i], columns.previous_shades[u0 + i]);
            haze[i] = gray(min(max(0.0, shade), 255.0));
            haze_until[i] = if row.is_finite() { horizon } else { f32::INFINITY };
        }
        let rows = max_by_lanes(ybuf) as usize;
        for r in 0..rows.min(ground.sky.len()) {
            let (rf, sky) = (r as f32, ground.sky[r]);
            let dst = &mut image.pixels[r * width + u0..][..n];
            for i in 0..n {
                let v = if rf >= haze_until[i] { haze[i] } else { sky };
                dst[i] = if rf < ybuf[i] { v } else { dst[i] };
            }
        }
        ybuf.fill(0.0);
    }
}

/// Draws every column's objects not reached by the march (those beyond its last ring), nothing else.
pub(super) fn finish_objects(columns: &mut Columns, hits: &[Hit], image: &mut Image<'_>) {
    for u in 0..columns.ybuf.len() {
        if columns.next_hit[u] < columns.end_hit[u] {
            columns.draw_remaining_objects(u, image, hits);
        }
    }
    columns.next_object_m = f32::INFINITY;
}

/// Copies into `image` the pixels of `source` (the same size) that lie above each column's
/// y-buffer in `columns` (its still-open rows).
pub(super) fn copy_open(columns: &Columns, source: &[u8], image: &mut Image<'_>) {
    let width = image.width;
    // Rows open in every column (the sky, most of the far field) are one contiguous copy.
    let all_open = min_by_lanes(&columns.ybuf).max(0.0) as usize * width;
    image.pixels[..all_open].copy_from_slice(&source[..all_open]);
    let first = all_open / width.max(1);
    let full = width / BLOCK * BLOCK;
    for u0 in (0..full).step_by(BLOCK) {
        let ybuf: &[f32; BLOCK] = columns.ybuf[u0..u0 + BLOCK].try_into().expect("a block");
        for r in first..halving(*ybuf, max) as usize {
            let (rf, at) = (r as f32, r * width + u0);
            let src: &[u8; BLOCK] = source[at..at + BLOCK].try_into().expect("a block");
            let dst: &mut [u8; BLOCK] = (&mut image.pixels[at..at + BLOCK]).try_into().expect("a block");
            let mut out = *dst;
            for i in 0..BLOCK {
                out[i] = if rf < ybuf[i] { src[i] } else { out[i] };
            }
            *dst = out;
        }
    }
    for u in full..width {
        for r in first..columns.ybuf[u] as usize {
            image.pixels[r * width + u] = source[r * width + u];
        }
    }
}

/// The largest of some floats, ignoring NaN (−∞ for none).
pub(super) fn max_by_lanes(values: &[f32]) -> f32 {
    fold_by_lanes(values, f32::NEG_INFINITY, max)
}

/// The smallest of some floats, ignoring NaN (+∞ for none).
fn min_by_lanes(values: &[f32]) -> f32 {
    fold_by_lanes(values, f32::INFINITY, min)
}

/// `op` (min or max) over some floats in eight independent running results over eight-value
/// chunks (two vector operations a chunk): one long chain of dependent scalar ones would stall
/// on its latency.
fn fold_by_lanes(values: &[f32], init: f32, op: fn(f32, f32) -> f32) -> f32 {
    let mut lanes = [init; 8];
    let chunks = values.chunks_exact(8);
    let rest = chunks.remainder();
    for chunk in chunks {
        for (lane, &v) in lanes.iter_mut().zip(chunk) {
            *lane = op(*lane, v);
        }
    }
    rest.iter().chain(&lanes).fold(init, |a, &b| op(a, b))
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

/// [`first_row`] as a float (the same whole number), for the block loops.
fn first_row_f(row: f32) -> f32 {
    let r = min(max(-1.0, row), 1_048_576.0);
    (r + ROUNDER) - ROUNDER
}

/// A shade within 0–255 as a gray level, rounded (in the low mantissa bits
/// of shade + 1.5·2²³: no saturating conversion).
fn gray(shade: f32) -> u8 {
    (shade + ROUNDER).to_bits() as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_row_is_the_first_pixel_centre_at_or_below() {
        for (row, expected) in
            [(0.0, 0), (0.49, 0), (0.51, 1), (3.2, 3), (3.9, 4), (-0.7, -1), (-5.0, -1), (1e9, 1 << 20)]
        {
            assert_eq!(first_row(row), expected, "row {row}");
            assert_eq!(first_row_f(row), expected as f32, "row {row}");
        }
        assert_eq!(first_row(f32::NAN), -1);
    }

    #[test]
    fn ground_fill_interpolates_between_the_samples() {
        let mut pixels = [0u8; 10];
        let mut image = Image { pixels: &mut pixels, width: 1 };
        image.fill_ground(0, 2, 10, Sample { row: 8.0, shade: 200.0 }, Sample { row: 2.0, shade: 100.0 });
        assert_eq!(&pixels[..2], &[0, 0]);
        assert!(pixels[2..8].windows(2).all(|w| w[0] < w[1]), "{pixels:?}");
        assert!((i32::from(pixels[2]) - 108).abs() <= 1 && pixels[8] == 200 && pixels[9] == 200, "{pixels:?}");
    }

    #[test]
    fn a_ring_fills_each_column_from_its_row_to_its_y_buffer_and_nothing_else() {
        // Three columns of a 10-row image: the ring at rows 4.2, 6.0 and 9.7 over y-buffers 8, 10, 3.
        let (width, height) = (3, 10);
        let mut pixels = vec![7u8; width * height];
        let mut columns = Columns::new(width);
        columns.ybuf.copy_from_slice(&[8.0, 10.0, 3.0]);
        columns.rows.copy_from_slice(&[4.2, 6.0, 9.7]);
        columns.shades.fill(100.0);
        columns.previous_rows.fill(f32::INFINITY);
        columns.ground(&mut Image { pixels: &mut pixels, width });
        let column = |u: usize| (0..height).map(|r| pixels[r * width + u]).collect::<Vec<_>>();
        assert_eq!(column(0), [7, 7, 7, 7, 100, 100, 100, 100, 7, 7]);
        assert_eq!(column(1), [7, 7, 7, 7, 7, 7, 100, 100, 100, 100]);
        assert_eq!(column(2), [7; 10], "a ring below the y-buffer fills nothing");
        assert_eq!(columns.ybuf, [4.0, 6.0, 3.0]);
    }

    #[test]
    fn open_rows_are_copied_and_drawn_ones_kept() {
        let (width, height) = (2, 4);
        let mut columns = Columns::new(width);
        columns.ybuf.copy_from_slice(&[1.0, 3.0]);
        let source = vec![9u8; width * height];
        let mut pixels = vec![0u8; width * height];
        copy_open(&columns, &source, &mut Image { pixels: &mut pixels, width });
        assert_eq!(pixels, [9, 9, 0, 9, 0, 9, 0, 0]);
    }
}
