//! The CDF 9/7 wavelet (the irreversible transform of JPEG 2000 and CCSDS
//! 122) by lifting, in f32, over any width and height, several levels in the
//! Mallat layout: after each level the low-pass quarter sits top-left and the
//! three detail bands beside and below it.
//!
//! The bands are scaled so the transform is close to orthonormal; then one
//! unit of coefficient error costs about one unit of pixel error in every band,
//! which is what lets the bit-plane coder treat all bands alike (a plane of a
//! coarse band is worth as much as the same plane of a fine one).
//!
//! Edges use whole-sample symmetric extension, so a length need not be even
//! or a power of two: an odd length gives one more low than high sample.

const ALPHA: f32 = -1.586_134_3;
const BETA: f32 = -0.052_980_118;
const GAMMA: f32 = 0.882_911_1;
const DELTA: f32 = 0.443_506_85;
/// After the four lifting steps the low band has a DC gain of √2 / K; this
/// brings it to √2 (and the high band to unit gain), near-orthonormal.
const K: f32 = 1.149_604_4;

/// The width and height of the region a level `level` (0 = the full image)
/// transforms: each level halves, rounding up.
pub fn level_size(width: usize, height: usize, level: usize) -> (usize, usize) {
    let mut size = (width, height);
    for _ in 0..level {
        size = (size.0.div_ceil(2), size.1.div_ceil(2));
    }
    size
}

/// Reflects an index into `0..n` (whole-sample symmetric: -1 → 1, n → n - 2).
fn mirror(i: isize, n: usize) -> usize {
    let n = n as isize;
    let j = if i < 0 {
        -i
    } else if i >= n {
        2 * (n - 1) - i
    } else {
        i
    };
    j.clamp(0, n - 1) as usize
}

/// Adds `coef` × (left + right neighbour) to every sample of one parity.
fn lift(x: &mut [f32], parity: usize, coef: f32) {
    let n = x.len();
    for i in (parity..n).step_by(2) {
        let left = x[mirror(i as isize - 1, n)];
        let right = x[mirror(i as isize + 1, n)];
        x[i] += coef * (left + right);
    }
}

/// One level along one line: `line` in, lows then highs out (via `tmp`).
fn forward_line(line: &mut [f32], tmp: &mut [f32]) {
    let n = line.len();
    if n < 2 {
        return;
    }
    lift(line, 1, ALPHA);
    lift(line, 0, BETA);
    lift(line, 1, GAMMA);
    lift(line, 0, DELTA);
    let lows = n.div_ceil(2);
    for (i, v) in line.iter().enumerate() {
        if i % 2 == 0 {
            tmp[i / 2] = v * K;
        } else {
            tmp[lows + i / 2] = v / K;
        }
    }
    line.copy_from_slice(&tmp[..n]);
}

/// The exact inverse of [`forward_line`].
fn inverse_line(line: &mut [f32], tmp: &mut [f32]) {
    let n = line.len();
    if n < 2 {
        return;
    }
    let lows = n.div_ceil(2);
    for (i, t) in tmp[..n].iter_mut().enumerate() {
        *t = if i % 2 == 0 { line[i / 2] / K } else { line[lows + i / 2] * K };
    }
    line.copy_from_slice(&tmp[..n]);
    lift(line, 0, -DELTA);
    lift(line, 1, -GAMMA);
    lift(line, 0, -BETA);
    lift(line, 1, -ALPHA);
}

type LineFn = fn(&mut [f32], &mut [f32]);

fn rows(data: &mut [f32], stride: usize, (w, h): (usize, usize), f: LineFn, tmp: &mut [f32]) {
    for y in 0..h {
        f(&mut data[y * stride..y * stride + w], tmp);
    }
}

fn cols(data: &mut [f32], stride: usize, (w, h): (usize, usize), f: LineFn, line: &mut [f32], tmp: &mut [f32]) {
    for x in 0..w {
        for y in 0..h {
            line[y] = data[y * stride + x];
        }
        f(&mut line[..h], tmp);
        for y in 0..h {
            data[y * stride + x] = line[y];
        }
    }
}

/// `levels` levels of the 2-D transform, in place, `data` row-major `width × height`.
pub fn forward(data: &mut [f32], width: usize, height: usize, levels: usize) {
    let (mut line, mut tmp) = (vec![0.0; width.max(height)], vec![0.0; width.max(height)]);
    for level in 0..levels {
        let size = level_size(width, height, level);
        rows(data, width, size, forward_line, &mut tmp);
        cols(data, width, size, forward_line, &mut line, &mut tmp);
    }
}

/// Undoes [`forward`].
pub fn inverse(data: &mut [f32], width: usize, height: usize, levels: usize) {
    let (mut line, mut tmp) = (vec![0.0; width.max(height)], vec![0.0; width.max(height)]);
    for level in (0..levels).rev() {
        let size = level_size(width, height, level);
        cols(data, width, size, inverse_line, &mut line, &mut tmp);
        rows(data, width, size, inverse_line, &mut tmp);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noise(n: usize, seed: u64) -> Vec<f32> {
        let mut s = seed | 1;
        (0..n)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                (s % 256) as f32 - 128.0
            })
            .collect()
    }

    #[test]
    fn inverse_undoes_forward_on_odd_and_even_sizes() {
        for (w, h, levels) in [(256, 128, 5), (37, 21, 3), (2, 2, 1), (1, 9, 2), (64, 64, 6)] {
            let original = noise(w * h, (w * 31 + h) as u64);
            let mut data = original.clone();
            forward(&mut data, w, h, levels);
            assert_ne!(data, original);
            inverse(&mut data, w, h, levels);
            let worst = data.iter().zip(&original).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
            assert!(worst < 1e-3, "{w}x{h}: worst error {worst}");
        }
    }

    #[test]
    fn transform_nearly_keeps_energy() {
        // Near-orthonormal: the energy of white noise changes by a few percent at most.
        let (w, h) = (128, 64);
        let original = noise(w * h, 7);
        let mut data = original.clone();
        forward(&mut data, w, h, 4);
        let e0: f32 = original.iter().map(|v| v * v).sum();
        let e1: f32 = data.iter().map(|v| v * v).sum();
        assert!((e1 / e0 - 1.0).abs() < 0.1, "energy ratio {}", e1 / e0);
        // A unit impulse in any band, away from the edges, comes back with about unit energy.
        for (x, y) in [(4, 2), (100, 10), (10, 40), (70, 40), (20, 5)] {
            let mut d = vec![0.0; w * h];
            d[y * w + x] = 1.0;
            inverse(&mut d, w, h, 4);
            let e: f32 = d.iter().map(|v| v * v).sum();
            assert!((0.8..1.25).contains(&e), "impulse at {x},{y}: energy {e}");
        }
    }

    #[test]
    fn a_flat_image_leaves_only_the_low_band() {
        let (w, h) = (32, 16);
        let mut data = vec![10.0; w * h];
        forward(&mut data, w, h, 2);
        let (lw, lh) = level_size(w, h, 2);
        for y in 0..h {
            for x in 0..w {
                if x >= lw || y >= lh {
                    assert!(data[y * w + x].abs() < 1e-3, "detail at {x},{y} = {}", data[y * w + x]);
                }
            }
        }
        assert!((data[0] - 40.0).abs() < 1e-2, "DC gain 2 per level: {}", data[0]);
    }
}
