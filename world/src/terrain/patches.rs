//! Rocky-terrain patches: a seeded, irregular set of blobs covering a chosen
//! fraction of the zone, stored as one bit per grid cell. Rovers slip 5 %
//! and crawl at 2 cm/s there, and the rocks are denser.

use super::noise::{bspline_grid, stream_rng, Stream};

/// Noise octaves whose sum is thresholded: (lattice spacing m, amplitude).
const OCTAVES: [(f64, f64); 3] = [(60.0, 1.0), (24.0, 0.5), (8.0, 0.25)];

/// One bit per square cell of `cell_m`, row-major from the south-west corner.
#[derive(Clone, Debug)]
pub(crate) struct RockyMap {
    n: usize,
    cell_m: f64,
    bits: Vec<u64>,
}

impl RockyMap {
    /// Patches covering `fraction` of the `size_m` square, in cells of `cell_m`.
    pub fn generate(seed: u64, size_m: f64, cell_m: f64, fraction: f64) -> Self {
        let n = ((size_m / cell_m).ceil() as usize).max(1);
        let mut bits = vec![0u64; (n * n).div_ceil(64)];
        if fraction > 0.0 {
            let (mut sum, mut octave, mut scratch) = (vec![0.0f32; n * n], Vec::new(), Vec::new());
            for (k, &(spacing, amplitude)) in OCTAVES.iter().enumerate() {
                let mut rng = stream_rng(seed, Stream::RockyPatches, k as i64, 0);
                bspline_grid(&mut rng, (n, n), cell_m, spacing, &mut octave, &mut scratch);
                for (s, o) in sum.iter_mut().zip(&octave) {
                    *s += amplitude as f32 * o;
                }
            }
            let mut sorted = sum.clone();
            let rank = (((1.0 - fraction) * (n * n) as f64) as usize).min(n * n - 1);
            let threshold = *sorted.select_nth_unstable_by(rank, f32::total_cmp).1;
            for (i, &s) in sum.iter().enumerate() {
                if s > threshold {
                    bits[i / 64] |= 1 << (i % 64);
                }
            }
        }
        Self { n, cell_m, bits }
    }

    fn cell(&self, v: f64) -> usize {
        ((v / self.cell_m).floor().max(0.0) as usize).min(self.n - 1)
    }

    fn bit(&self, i: usize, j: usize) -> bool {
        let k = j * self.n + i;
        self.bits[k / 64] & (1 << (k % 64)) != 0
    }

    /// Whether the point lies on a rocky patch (outside the zone: the nearest edge cell).
    pub fn rocky(&self, x_m: f64, y_m: f64) -> bool {
        self.bit(self.cell(x_m), self.cell(y_m))
    }

    /// Rocky cells and all cells overlapping the box `[x0, x1] × [y0, y1]`.
    pub fn count_in(&self, [x0, y0, x1, y1]: [f64; 4]) -> (usize, usize) {
        let (mut rocky, mut all) = (0, 0);
        for j in self.cell(y0)..=self.cell(y1) {
            for i in self.cell(x0)..=self.cell(x1) {
                rocky += usize::from(self.bit(i, j));
                all += 1;
            }
        }
        (rocky, all)
    }

    /// Share of the zone's cells that are rocky.
    #[cfg(test)]
    pub fn fraction(&self) -> f64 {
        let ones: u32 = self.bits.iter().map(|w| w.count_ones()).sum();
        f64::from(ones) / (self.n * self.n) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terrain_rocky_patches_cover_the_configured_fraction_in_blobs() {
        let map = RockyMap::generate(1, 500.0, 1.0, 0.15);
        assert!((map.fraction() - 0.15).abs() < 0.001, "{}", map.fraction());
        // Patches are blobs, not speckle: a rocky cell's east neighbour is mostly rocky too.
        let (mut rocky, mut both) = (0, 0);
        for j in 0..500 {
            for i in 0..499 {
                if map.bit(i, j) {
                    rocky += 1;
                    both += usize::from(map.bit(i + 1, j));
                }
            }
        }
        assert!(both as f64 > 0.9 * rocky as f64, "{both} / {rocky}");
        assert_eq!(RockyMap::generate(1, 500.0, 1.0, 0.0).fraction(), 0.0);
        assert_eq!(map.count_in([0.0, 0.0, 0.5, 0.5]).1, 1);
    }
}
