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
/// at least `w·h` values. Running sums along rows, then along columns: four
/// adds per value whatever `r`.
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
    // Columns: scratch → band, a running sum of whole rows (contiguous,
    // vectorises): row y is row y − 1 plus scratch row y + r, less scratch
    // row y − r − 1, so the cost is two adds per value whatever `r`.
    band.fill(0.0);
    for yy in 0..=r.min(h - 1) {
        for (o, &v) in band[..w].iter_mut().zip(&scratch[yy * w..(yy + 1) * w]) {
            *o += v;
        }
    }
    for y in 1..h {
        let (done, rest) = band.split_at_mut(y * w);
        let (prev, out) = (&done[(y - 1) * w..], &mut rest[..w]);
        out.copy_from_slice(prev);
        if y + r < h {
            for (o, &v) in out.iter_mut().zip(&scratch[(y + r) * w..(y + r + 1) * w]) {
                *o += v;
            }
        }
        if y > r {
            for (o, &v) in out.iter_mut().zip(&scratch[(y - r - 1) * w..(y - r) * w]) {
                // Never below 0 by rounding: the sum is of values ≥ 0.
                *o = (*o - v).max(0.0);
            }
        }
    }
    for o in band.iter_mut() {
        *o *= norm;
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

    #[test]
    fn the_running_sums_give_the_box_mean_of_a_direct_sum() {
        for (w, h, r) in [(16, 8, 2), (13, 5, 6), (64, 32, 3), (4, 3, 0)] {
            let raw: Vec<f32> = (0..w * h).map(|i| ((i * 37 % 101) as f32 / 50.0).powi(2)).collect();
            let mut band = raw.clone();
            let mut scratch = vec![0.0; w * h];
            shrink_and_pool(&mut band, w, h, r, 0.3, &mut scratch);
            let shrunk: Vec<f32> = raw.iter().map(|v| (v - 0.3).max(0.0)).collect();
            let n = ((2 * r + 1) * (2 * r + 1)) as f32;
            for y in 0..h {
                for x in 0..w {
                    let mut sum = 0.0;
                    for yy in y.saturating_sub(r)..=(y + r).min(h - 1) {
                        for xx in x.saturating_sub(r)..=(x + r).min(w - 1) {
                            sum += shrunk[yy * w + xx];
                        }
                    }
                    let want = if r == 0 { shrunk[y * w + x] } else { sum / n };
                    let got = band[y * w + x];
                    assert!((got - want).abs() <= 1e-5 * (1.0 + want), "{w}×{h} r {r} at {x},{y}: {got} vs {want}");
                }
            }
        }
    }
}
