//! Seeded, order-free randomness for the terrain: independent random streams
//! derived from (seed, purpose, indices), a Poisson sampler, and cubic
//! B-spline lattice noise evaluated on a grid.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// What a random stream is for, so that every stream of the terrain is
/// independent of the others and of the order in which they are drawn.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Stream {
    Octave = 1,
    Craters,
    LargeCraters,
    Features,
    RockyPatches,
    SmoothRocks,
    RockyRocks,
    Sampling,
}

/// SplitMix64's finaliser: a bijective 64-bit mixer.
pub(crate) fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The random stream for `purpose` at indices (a, b) of the zone with this seed.
pub(crate) fn stream_rng(seed: u64, purpose: Stream, a: i64, b: i64) -> ChaCha8Rng {
    let h = mix(mix(mix(mix(seed) ^ purpose as u64) ^ a as u64) ^ b as u64);
    ChaCha8Rng::seed_from_u64(h)
}

/// A Poisson draw of mean `lambda`: Knuth's product method over chunks of
/// mean at most 16, so it is exact and costs O(λ) uniforms.
pub(crate) fn poisson(rng: &mut impl Rng, lambda: f64) -> u64 {
    let mut left = lambda.max(0.0);
    let mut n = 0;
    while left > 0.0 {
        let chunk = left.min(16.0);
        left -= chunk;
        let limit = (-chunk).exp();
        let mut p = 1.0;
        loop {
            p *= rng.gen::<f64>();
            if p <= limit {
                break;
            }
            n += 1;
        }
    }
    n
}

/// Hermite smoothstep of `t` clamped to [0, 1].
pub(crate) fn smoothstep(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Cubic B-spline weights of the four lattice nodes around fraction `t`.
fn bspline_weights(t: f64) -> [f32; 4] {
    let t2 = t * t;
    let t3 = t2 * t;
    let s = 1.0 - t;
    [
        (s * s * s / 6.0) as f32,
        ((3.0 * t3 - 6.0 * t2 + 4.0) / 6.0) as f32,
        ((-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) / 6.0) as f32,
        (t3 / 6.0) as f32,
    ]
}

/// For each of `n` grid nodes spaced `cell_m`, the first of its four lattice
/// nodes and their weights, for a lattice of `spacing_m` shifted by `offset_m`.
fn taps(n: usize, cell_m: f64, spacing_m: f64, offset_m: f64) -> Vec<(usize, [f32; 4])> {
    (0..n)
        .map(|i| {
            let u = (i as f64 * cell_m + offset_m) / spacing_m;
            let k = u.floor();
            (k as usize, bspline_weights(u - k))
        })
        .collect()
}

/// Cubic B-spline lattice noise of lattice spacing `spacing_m` (node values
/// uniform with unit variance, origin shifted by a random fraction of a
/// spacing) sampled at the nodes of a `cols × rows` grid of `cell_m`, node
/// (i, j) at x = i·cell, y = j·cell, into `out` (row-major, row 0 south).
/// Separable: one pass along x per lattice row into `scratch`, one along y.
pub(crate) fn bspline_grid(
    rng: &mut ChaCha8Rng,
    (cols, rows): (usize, usize),
    cell_m: f64,
    spacing_m: f64,
    out: &mut Vec<f32>,
    scratch: &mut Vec<f32>,
) {
    let offset_x = rng.gen::<f64>() * spacing_m;
    let offset_y = rng.gen::<f64>() * spacing_m;
    let tx = taps(cols, cell_m, spacing_m, offset_x);
    let ty = taps(rows, cell_m, spacing_m, offset_y);
    let lattice_cols = tx.last().map_or(0, |t| t.0) + 4;
    let lattice_rows = ty.last().map_or(0, |t| t.0) + 4;
    let amplitude = 3.0f32.sqrt();
    let lattice: Vec<f32> = (0..lattice_cols * lattice_rows).map(|_| rng.gen_range(-amplitude..amplitude)).collect();

    scratch.clear();
    scratch.resize(lattice_rows * cols, 0.0);
    for (r, lattice_row) in lattice.chunks_exact(lattice_cols).enumerate() {
        let row = &mut scratch[r * cols..(r + 1) * cols];
        for (value, (k, w)) in row.iter_mut().zip(&tx) {
            let l = &lattice_row[*k..*k + 4];
            *value = w[0] * l[0] + w[1] * l[1] + w[2] * l[2] + w[3] * l[3];
        }
    }
    out.clear();
    out.resize(rows * cols, 0.0);
    for (j, (k, w)) in ty.iter().enumerate() {
        let row = &mut out[j * cols..(j + 1) * cols];
        let s = |b: usize| &scratch[(k + b) * cols..(k + b + 1) * cols];
        let (s0, s1, s2, s3) = (s(0), s(1), s(2), s(3));
        for i in 0..cols {
            row[i] = w[0] * s0[i] + w[1] * s1[i] + w[2] * s2[i] + w[3] * s3[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terrain_streams_are_reproducible_and_distinct() {
        let a: u64 = stream_rng(7, Stream::Craters, 1, 2).gen();
        let b: u64 = stream_rng(7, Stream::Craters, 1, 2).gen();
        let c: u64 = stream_rng(7, Stream::Craters, 2, 1).gen();
        let d: u64 = stream_rng(8, Stream::Craters, 1, 2).gen();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
    }

    #[test]
    fn terrain_poisson_has_the_right_mean() {
        // Mean of 2000 draws of mean 50: standard error 0.16, tolerance 1.
        let mut rng = stream_rng(1, Stream::Sampling, 0, 0);
        let total: u64 = (0..2000).map(|_| poisson(&mut rng, 50.0)).sum();
        let mean = total as f64 / 2000.0;
        assert!((mean - 50.0).abs() < 1.0, "{mean}");
    }

    #[test]
    fn terrain_bspline_weights_sum_to_one_and_noise_is_smooth() {
        for t in [0.0, 0.3, 0.99] {
            let s: f32 = bspline_weights(t).iter().sum();
            assert!((s - 1.0).abs() < 1e-6);
        }
        let (mut out, mut scratch) = (Vec::new(), Vec::new());
        let mut rng = stream_rng(1, Stream::Octave, 0, 0);
        bspline_grid(&mut rng, (64, 48), 1.0, 8.0, &mut out, &mut scratch);
        assert_eq!(out.len(), 64 * 48);
        // Neighbouring nodes an eighth of a spacing apart differ far less than the field varies.
        let step = out.chunks(64).flat_map(|row| row.windows(2).map(|w| (w[1] - w[0]).abs())).fold(0.0f32, f32::max);
        let range = out.iter().fold(f32::MIN, |a, &b| a.max(b)) - out.iter().fold(f32::MAX, |a, &b| a.min(b));
        assert!(step < range / 3.0, "step {step} range {range}");
    }
}
