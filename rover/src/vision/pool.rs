//! The fixed feature map applied to each detail band: a soft threshold, then
//! a box mean over a square of the band.
//!
//! Why: the ground's own texture gives small details everywhere; the soft
//! threshold (wavelet shrinkage) removes most of it and keeps the strong
//! edges of rocks and caches. The box mean then turns "an edge at exactly
//! this pixel" into "edge energy in this part of the view", which is what
//! the six classes are about (which field, how near), so a prototype
//! matches a rock a few pixels off where the training rock was.

/// Shrinks every value by `threshold` (to ≥ 0), then replaces it by the mean
/// of the (2r+1)² square around it (zero outside the band); `scratch` holds
/// at least `w·h` values. Running sums: four adds per value whatever `r`.
pub fn shrink_and_pool(band: &mut [f32], w: usize, h: usize, r: usize, threshold: f32, scratch: &mut [f32]) {
    let n = w * h;
    let (band, scratch) = (&mut band[..n], &mut scratch[..n]);
    for v in band.iter_mut() {
        *v = (*v - threshold).max(0.0);
    }
    if r == 0 {
        return;
    }
    let norm = 1.0 / ((2 * r + 1) * (2 * r + 1)) as f32;
    // Rows: band → scratch.
    for (src, dst) in band.chunks_exact(w).zip(scratch.chunks_exact_mut(w)) {
        let mut sum: f32 = src[..r.min(w)].iter().sum();
        for x in 0..w {
            if x + r < w {
                sum += src[x + r];
            }
            dst[x] = sum;
            if x >= r {
                sum -= src[x - r];
            }
        }
    }
    // Columns: scratch → band, a row of sums at a time (contiguous, vectorises).
    band.fill(0.0);
    for y in 0..h {
        let lo = y.saturating_sub(r);
        let hi = (y + r).min(h - 1);
        let out = &mut band[y * w..(y + 1) * w];
        for yy in lo..=hi {
            for (o, &s) in out.iter_mut().zip(&scratch[yy * w..(yy + 1) * w]) {
                *o += s;
            }
        }
        for o in out.iter_mut() {
            *o *= norm;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_single_strong_value_spreads_over_its_square_and_weak_ones_vanish() {
        let (w, h) = (9, 7);
        let mut band = vec![0.01f32; w * h];
        band[3 * w + 4] = 1.0;
        let mut scratch = vec![0.0; w * h];
        shrink_and_pool(&mut band, w, h, 1, 0.1, &mut scratch);
        let each = 0.9 / 9.0;
        for y in 0..h {
            for x in 0..w {
                let inside = (2..=4).contains(&y) && (3..=5).contains(&x);
                let want = if inside { each } else { 0.0 };
                assert!((band[y * w + x] - want).abs() < 1e-6, "{x},{y}: {}", band[y * w + x]);
            }
        }
    }
}
