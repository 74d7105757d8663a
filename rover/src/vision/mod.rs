//! The wavelet level of the rover's visual brain: a 2-D discrete wavelet
//! transform of each image of the stereo pair, whose detail coefficients of
//! chosen levels become the vector the FSOFM ([`crate::fsofm`]) recalls.
//!
//! Wavelet: Haar, computed as one 2 × 2 block step per level. Why Haar and not
//! CDF 5/3 or 9/7: the map is matched against obstacles, i.e. edges, and the
//! Haar details are the sharpest edge detectors of the three (no smoothing
//! support beyond the 2 × 2 block); its step is four adds per block with no
//! boundary extension, so the transform of a 256 × 128 pair costs a small
//! fraction of reading the map's weights, which is the budget the perception
//! step is held to (`bismarc bench`: `perception_step_us` against
//! `memory_floor_us`). Lifting would give the same coefficients for Haar.
//!
//! Feature map: the vector holds |detail| (edges matter, not their sign, so
//! a rock left of a bright patch and right of a dark one look alike), scaled
//! to about 0–1. Per image and level, first the horizontal detail (rows
//! differ: horizontal edges such as a rock's top), then the vertical detail
//! (columns differ: a rock's flanks); left image first, finest level first.
//! Each band then goes through [`shrink_and_pool`]: a soft threshold of
//! [`SHRINK`] and a box mean over about 18 × 18 pixels of the image (radius 6
//! at level 1, 3 at level 2, 1 coarser) and a weight by image row ([`row_weight`]), so the vector says where in the view
//! the strong edges are rather than at which pixel.

mod haar;
mod pool;

pub use haar::haar_step;
pub use pool::shrink_and_pool;

/// Which wavelet levels feed the vector, and the image size they come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VisionConfig {
    /// Image width and height of one camera of the pair (pixels).
    pub width: usize,
    pub height: usize,
    /// The finest level that feeds the vector: 1 is the first (finest) DWT level.
    pub finest_level: usize,
    /// How many consecutive levels, from `finest_level` coarser, feed it.
    pub levels: usize,
}

impl Default for VisionConfig {
    /// The paper's vector: 256 × 128 images, the two finest levels, 40,960 values.
    fn default() -> Self {
        Self { width: 256, height: 128, finest_level: 1, levels: 2 }
    }
}

impl VisionConfig {
    /// The deepest level computed.
    pub fn deepest_level(&self) -> usize {
        self.finest_level + self.levels - 1
    }

    /// Whether the image halves evenly down to the deepest level and at least one level feeds the vector.
    pub fn is_valid(&self) -> bool {
        let d = self.deepest_level();
        self.finest_level >= 1
            && self.levels >= 1
            && d <= 12
            && self.width.is_multiple_of(1 << d)
            && self.height.is_multiple_of(1 << d)
            && self.width >= (1 << d)
            && self.height >= (1 << d)
    }

    /// Length of the vector: two images × two details × the coefficients of each level.
    pub fn vector_len(&self) -> usize {
        (self.finest_level..=self.deepest_level()).map(|l| 2 * 2 * (self.width >> l) * (self.height >> l)).sum()
    }
}

/// Scale of |detail| into the vector: a full-contrast edge (255 against 0) gives 255/2 → about 1.
const FEATURE_SCALE: f32 = 1.0 / 128.0;
/// Soft threshold on the scaled |detail|: about 6 gray levels of edge, below a rock's or a cache's.
pub const SHRINK: f32 = 0.05;

/// Box radius (coefficients) of the pooling at `level`: about 9 image pixels either side.
fn pool_radius(level: usize) -> usize {
    (12usize >> level).max(1)
}

/// The wavelet level with its preallocated buffers: `features` allocates nothing.
#[derive(Clone, Debug)]
pub struct Vision {
    config: VisionConfig,
    /// Approximation (LL) of the current level and the next, ping-ponged.
    approx: [Vec<f32>; 2],
    scratch: Vec<f32>,
    /// Per image row: the weight of its coefficients (see [`row_weight`]).
    row_weights: Vec<f32>,
}

/// Weight of the coefficients of image row `y` of an image `height` rows
/// high: the far field above the horizon band (the top 30 % of the pair's
/// view: distant ground, all texture, no obstacle within the look-ahead)
/// counts a quarter, ramping to full weight at 40 %, where the near ground
/// and the rocks standing on it begin.
pub fn row_weight(y: f32, height: f32) -> f32 {
    let t = (y / height - 0.3) / 0.1;
    0.25 + 0.75 * t.clamp(0.0, 1.0)
}

impl Vision {
    /// A wavelet level for `config`; an invalid config (see [`VisionConfig::is_valid`]) falls back to the default.
    pub fn new(config: &VisionConfig) -> Self {
        let config = if config.is_valid() { *config } else { VisionConfig::default() };
        let n = config.width * config.height;
        Self {
            config,
            approx: [vec![0.0; n], vec![0.0; n / 4]],
            scratch: vec![0.0; n / 4],
            row_weights: (0..config.height).map(|y| row_weight(y as f32 + 0.5, config.height as f32)).collect(),
        }
    }

    pub fn config(&self) -> &VisionConfig {
        &self.config
    }

    pub fn vector_len(&self) -> usize {
        self.config.vector_len()
    }

    /// The vector of a stereo pair (left then right image, 8-bit gray,
    /// row-major) into `out` (of [`Self::vector_len`] values). A pair of
    /// another size or a short `out` leaves `out` zeroed rather than panic in
    /// the rover's tick.
    pub fn features(&mut self, stereo: &[u8], width: usize, height: usize, out: &mut [f32]) {
        let (w, h) = (self.config.width, self.config.height);
        if width != w || height != h || stereo.len() < 2 * w * h || out.len() < self.vector_len() {
            out.fill(0.0);
            return;
        }
        let per_image = self.vector_len() / 2;
        for (image, out) in stereo.chunks_exact(w * h).take(2).zip(out.chunks_exact_mut(per_image)) {
            self.one_image(image, out);
        }
    }

    fn one_image(&mut self, image: &[u8], out: &mut [f32]) {
        let c = self.config;
        let [a, b] = &mut self.approx;
        for (dst, &p) in a.iter_mut().zip(image) {
            *dst = f32::from(p);
        }
        let (mut w, mut h) = (c.width, c.height);
        let mut at = 0;
        let (mut src, mut dst) = (a, b);
        for level in 1..=c.deepest_level() {
            let n = (w / 2) * (h / 2);
            let (hd, vd) = if level >= c.finest_level {
                let (hd, rest) = out[at..].split_at_mut(n);
                at += 2 * n;
                (Some(hd), Some(&mut rest[..n]))
            } else {
                (None, None)
            };
            let pooled = hd.is_some();
            haar_step(&src[..w * h], w, h, &mut dst[..n], hd, vd, FEATURE_SCALE);
            if pooled {
                let bands = &mut out[at - 2 * n..at];
                let (hd, vd) = bands.split_at_mut(n);
                shrink_and_pool(hd, w / 2, h / 2, pool_radius(level), SHRINK, &mut self.scratch);
                shrink_and_pool(vd, w / 2, h / 2, pool_radius(level), SHRINK, &mut self.scratch);
                let rows_per = 1 << level;
                for band in [hd, vd] {
                    for (y, row) in band.chunks_exact_mut(w / 2).enumerate() {
                        let weight = self.row_weights[y * rows_per + rows_per / 2];
                        for v in row {
                            *v *= weight;
                        }
                    }
                }
            }
            std::mem::swap(&mut src, &mut dst);
            w /= 2;
            h /= 2;
        }
    }
}

#[cfg(test)]
mod tests;
