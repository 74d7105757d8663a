//! The crude map handed to the rovers at landing (DESIGN §4): a 5 m grid of
//! 4-bit terrain labels, 0 = smooth and flat up to 15 = impassable, packed
//! two cells per byte for the radio.
//!
//! A cell's label grows with the slope of the plane fitted through its 6 × 6
//! ground heights at 1 m spacing, with the roughness left about that plane,
//! and with its rocky share; a cell any 1 m step of which is steeper than
//! `IMPASSABLE_SLOPE_DEG` is impassable.

use super::Terrain;

/// Side of a crude-map cell.
pub const CRUDE_CELL_M: f64 = 5.0;
/// The label of an impassable cell.
pub const IMPASSABLE: u8 = 15;
/// A 1 m step steeper than this makes a cell impassable.
pub const IMPASSABLE_SLOPE_DEG: f64 = 30.0;
/// Degrees of plane slope per label step.
const SLOPE_DEG_PER_LABEL: f64 = 2.5;
/// Metres of RMS residual roughness per label step.
const ROUGHNESS_M_PER_LABEL: f64 = 0.05;
/// Label steps a wholly rocky cell adds.
const ROCKY_LABELS: f64 = 3.0;
/// Samples per cell side (1 m apart, corners included).
const SAMPLES: usize = 6;

/// 4-bit terrain labels on a 5 m grid, row-major from the south-west corner.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CrudeMap {
    pub cols: usize,
    pub rows: usize,
    labels: Vec<u8>,
}

impl CrudeMap {
    /// Labels every cell of the terrain's zone.
    pub fn of(terrain: &Terrain) -> Self {
        let n = (terrain.size_m() / CRUDE_CELL_M).ceil() as usize;
        let mut labels = Vec::with_capacity(n * n);
        for j in 0..n {
            for i in 0..n {
                labels.push(label_cell(terrain, i as f64 * CRUDE_CELL_M, j as f64 * CRUDE_CELL_M));
            }
        }
        Self { cols: n, rows: n, labels }
    }

    /// A map from its labels (each masked to 4 bits); `labels.len()` must be `cols × rows`.
    pub fn from_labels(cols: usize, rows: usize, labels: Vec<u8>) -> Option<Self> {
        (labels.len() == cols * rows).then(|| Self {
            cols,
            rows,
            labels: labels.into_iter().map(|l| l & 0x0f).collect(),
        })
    }

    /// Label of the cell holding the point (outside the zone: the nearest edge cell).
    pub fn label(&self, x_m: f64, y_m: f64) -> u8 {
        let cell = |v: f64, n: usize| ((v / CRUDE_CELL_M).floor().max(0.0) as usize).min(n - 1);
        self.labels[cell(y_m, self.rows) * self.cols + cell(x_m, self.cols)]
    }

    /// All labels, row-major from the south-west corner.
    pub fn labels(&self) -> &[u8] {
        &self.labels
    }

    /// Two cells per byte, the even cell in the low nibble: ceil(cells / 2) bytes.
    pub fn encode(&self) -> Vec<u8> {
        self.labels.chunks(2).map(|pair| pair[0] | pair.get(1).map_or(0, |l| l << 4)).collect()
    }

    /// The inverse of [`encode`](Self::encode); None if the byte count does not fit.
    pub fn decode(cols: usize, rows: usize, bytes: &[u8]) -> Option<Self> {
        let cells = cols * rows;
        if bytes.len() != cells.div_ceil(2) {
            return None;
        }
        let labels = (0..cells).map(|c| (bytes[c / 2] >> (4 * (c % 2))) & 0x0f).collect();
        Some(Self { cols, rows, labels })
    }
}

/// The label of the cell whose south-west corner is (x0, y0).
fn label_cell(terrain: &Terrain, x0: f64, y0: f64) -> u8 {
    let step = CRUDE_CELL_M / (SAMPLES - 1) as f64;
    let mut h = [[0.0; SAMPLES]; SAMPLES];
    for (j, row) in h.iter_mut().enumerate() {
        for (i, v) in row.iter_mut().enumerate() {
            *v = terrain.ground_height_m(x0 + i as f64 * step, y0 + j as f64 * step);
        }
    }
    let mut steepest = 0.0f64;
    for j in 0..SAMPLES {
        for i in 0..SAMPLES {
            if i + 1 < SAMPLES {
                steepest = steepest.max((h[j][i + 1] - h[j][i]).abs());
            }
            if j + 1 < SAMPLES {
                steepest = steepest.max((h[j + 1][i] - h[j][i]).abs());
            }
        }
    }
    if (steepest / step).atan().to_degrees() > IMPASSABLE_SLOPE_DEG {
        return IMPASSABLE;
    }
    // Least-squares plane on the symmetric sample grid: the gradients separate.
    let mid = (SAMPLES - 1) as f64 / 2.0;
    let (mut sum, mut sx, mut sy, mut sxx) = (0.0, 0.0, 0.0, 0.0);
    for (j, row) in h.iter().enumerate() {
        for (i, &v) in row.iter().enumerate() {
            let (u, w) = (i as f64 - mid, j as f64 - mid);
            sum += v;
            sx += u * v;
            sy += w * v;
            sxx += u * u;
        }
    }
    let n = (SAMPLES * SAMPLES) as f64;
    let (mean, gx, gy) = (sum / n, sx / sxx / step, sy / sxx / step);
    let residual: f64 = h
        .iter()
        .enumerate()
        .flat_map(|(j, row)| row.iter().enumerate().map(move |(i, &v)| (i, j, v)))
        .map(|(i, j, v)| (v - mean - gx * (i as f64 - mid) * step - gy * (j as f64 - mid) * step).powi(2))
        .sum::<f64>()
        / n;
    let slope_deg = gx.hypot(gy).atan().to_degrees();
    let rocky = (0..SAMPLES * SAMPLES)
        .filter(|&k| terrain.rocky(x0 + (k % SAMPLES) as f64 * step, y0 + (k / SAMPLES) as f64 * step))
        .count() as f64
        / n;
    let score = slope_deg / SLOPE_DEG_PER_LABEL + residual.sqrt() / ROUGHNESS_M_PER_LABEL + rocky * ROCKY_LABELS;
    (score.round() as u8).min(IMPASSABLE - 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terrain_crude_map_packs_two_labels_per_byte() {
        let map = CrudeMap::from_labels(3, 1, vec![1, 15, 7]).unwrap();
        assert_eq!(map.encode(), vec![0xf1, 0x07]);
        assert_eq!(CrudeMap::decode(3, 1, &map.encode()), Some(map.clone()));
        assert_eq!(CrudeMap::decode(3, 2, &map.encode()), None);
        assert_eq!(map.label(12.0, 3.0), 7);
        assert_eq!(map.label(-1.0, 99.0), 1);
    }
}
