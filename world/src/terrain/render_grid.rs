//! What the cameras see of the ground: the base grid with the craters baked
//! into its nodes, coarser mip levels of it, and the rocky patches at their
//! own cell size, read along the lines of points the renderer samples (one
//! line per depth ring, a few hundred points each). A line is walked in grid
//! coordinates: no division, no libm call, one bilinear lookup a point.

use super::heightfield::Grid;

/// Levels of the grid: 1, 2, 4, 8 and 16 m cells on the default zone.
const LEVELS: usize = 5;

/// The render grid; built once with the terrain.
#[derive(Clone, Debug)]
pub(crate) struct RenderGrid {
    levels: Vec<Grid>,
    rocky: CellBits,
}

/// One bit per square cell of `cell_m`, `n × n` cells from the south-west
/// corner; points outside read the nearest edge cell.
#[derive(Clone, Debug)]
struct CellBits {
    n: usize,
    cell_m: f64,
    bits: Vec<u64>,
}

impl RenderGrid {
    /// The levels of `fine`, and a copy of `rocky` at its cells (`rocky_cell_m`, over the `size_m` square).
    pub fn new(fine: Grid, size_m: f64, rocky_cell_m: f64, rocky: impl Fn(f64, f64) -> bool) -> Self {
        let mut levels = vec![fine];
        while levels.len() < LEVELS {
            let coarser = levels[levels.len() - 1].halved();
            levels.push(coarser);
        }
        let n = ((size_m / rocky_cell_m).ceil() as usize).max(1);
        let mut bits = vec![0u64; (n * n).div_ceil(64)];
        for j in 0..n {
            for i in 0..n {
                if rocky((i as f64 + 0.5) * rocky_cell_m, (j as f64 + 0.5) * rocky_cell_m) {
                    let k = j * n + i;
                    bits[k / 64] |= 1 << (k % 64);
                }
            }
        }
        Self { levels, rocky: CellBits { n, cell_m: rocky_cell_m, bits } }
    }

    /// Heights and rocky flags (1 on a rocky patch, else 0) at the points
    /// (x + i·step_x, y + i·step_y), i = 0..heights_m.len(), from the level
    /// whose cells match the spacing of the points.
    pub fn line(&self, x_m: f64, y_m: f64, step_x_m: f64, step_y_m: f64, heights_m: &mut [f64], rocky: &mut [u8]) {
        let step = step_x_m.hypot(step_y_m);
        let level = self.levels.iter().rposition(|g| g.cell_m <= step.max(1e-9)).unwrap_or(0);
        let grid = &self.levels[level];
        let (cols, rows) = (grid.cols, grid.rows);
        let per_m = 1.0 / grid.cell_m;
        let data = &grid.data[..cols * rows];
        // Just inside the last cell, so that the cell's index is at most cols − 2.
        let (x_max, y_max) = ((cols - 1) as f64 - 1e-6, (rows - 1) as f64 - 1e-6);
        let (gx, gy, dx, dy) = (x_m * per_m, y_m * per_m, step_x_m * per_m, step_y_m * per_m);
        let end = heights_m.len().saturating_sub(1) as f64;
        let inside = |g: f64, d: f64, hi: f64| g >= 0.0 && g <= hi && g + end * d >= 0.0 && g + end * d <= hi;
        // Points closer than half a cell: cell by cell (the rocky cells are the grid's on the finest level).
        if level == 0 && step < 0.5 * grid.cell_m && inside(gx, dx, x_max) && inside(gy, dy, y_max) {
            let same_cells = self.rocky.cell_m == grid.cell_m && self.rocky.n == cols - 1;
            let mut k = 0;
            while k < heights_m.len() {
                let run = bilinear_run(data, cols, gx + k as f64 * dx, gy + k as f64 * dy, dx, dy, &mut heights_m[k..]);
                if same_cells {
                    let ((i, _), (j, _)) = (cell_of(gx + k as f64 * dx), cell_of(gy + k as f64 * dy));
                    rocky[k..k + run].fill(self.rocky.get(i, j));
                }
                k += run;
            }
            if same_cells {
                return;
            }
        } else {
            // The point's grid coordinates, advanced a step at a time.
            let (mut fx, mut fy) = (gx, gy);
            for h in heights_m.iter_mut() {
                let (cx, cy) = (clamp(fx, x_max), clamp(fy, y_max));
                let ((i, x0), (j, y0)) = (cell_of(cx), cell_of(cy));
                let (tx, ty) = ((cx - x0) as f32, (cy - y0) as f32);
                let at = j * cols + i;
                let (south, north) = (&data[at..at + 2], &data[at + cols..at + cols + 2]);
                let s = south[0] + (south[1] - south[0]) * tx;
                let n = north[0] + (north[1] - north[0]) * tx;
                *h = f64::from(s + (n - s) * ty);
                (fx, fy) = (fx + dx, fy + dy);
            }
        }
        let bits = &self.rocky;
        let per_m = 1.0 / bits.cell_m;
        let (mut fx, mut fy) = (x_m * per_m, y_m * per_m);
        let (dx, dy) = (step_x_m * per_m, step_y_m * per_m);
        let last = bits.n as f64 - 1e-6;
        for r in rocky.iter_mut() {
            let ((i, _), (j, _)) = (cell_of(clamp(fx, last)), cell_of(clamp(fy, last)));
            *r = bits.get(i, j);
            (fx, fy) = (fx + dx, fy + dy);
        }
    }
}

impl CellBits {
    fn get(&self, i: usize, j: usize) -> u8 {
        let at = j * self.n + i;
        ((self.bits[at / 64] >> (at % 64)) & 1) as u8
    }
}

/// Heights at the points (gx + m·dx, gy + m·dy) in grid coordinates (inside
/// the grid) that lie in the first point's cell, into the start of `out`;
/// returns how many (at least one). Along a line the bilinear patch is a
/// quadratic in m, evaluated by forward differences: two additions a point.
fn bilinear_run(data: &[f32], cols: usize, gx: f64, gy: f64, dx: f64, dy: f64, out: &mut [f64]) -> usize {
    let ((i, x0), (j, y0)) = (cell_of(gx), cell_of(gy));
    let (tx, ty) = (gx - x0, gy - y0);
    // Points before the line leaves the cell along one axis (t + m·d within [0, 1]).
    let within = |t: f64, d: f64| {
        if d > 0.0 {
            ((1.0 - t) / d) as usize + 1
        } else if d < 0.0 {
            (t / -d) as usize + 1
        } else {
            usize::MAX
        }
    };
    let run = within(tx, dx).min(within(ty, dy)).min(out.len()).max(1);
    let at = j * cols + i;
    let (south, north) = (&data[at..at + 2], &data[at + cols..at + cols + 2]);
    let (sw, se, nw, ne) = (f64::from(south[0]), f64::from(south[1]), f64::from(north[0]), f64::from(north[1]));
    let twist = sw - se - nw + ne;
    let mut h = sw + (se - sw) * tx + (nw - sw) * ty + twist * tx * ty;
    let curve = twist * dx * dy;
    let mut slope = (se - sw) * dx + (nw - sw) * dy + twist * (tx * dy + ty * dx) + curve;
    for out in &mut out[..run] {
        *out = h;
        h += slope;
        slope += 2.0 * curve;
    }
    run
}

/// 1.5·2⁵²: added to a float of magnitude below 2⁵¹, the sum's low mantissa
/// bits are that float rounded to the nearest integer.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

/// The cell a non-negative grid coordinate lies in, as an index and as a
/// float: ⌊v⌋, or v − 1 at an integer v (its corner is then the far one, the
/// same bilinear value). Rounds by adding 1.5·2⁵², without `floor` (a libm
/// call without SSE4.1) or an integer-to-float conversion.
fn cell_of(v: f64) -> (usize, f64) {
    let rounded = (v - 0.5) + ROUNDER;
    ((rounded.to_bits() - ROUNDER.to_bits()) as usize, rounded - ROUNDER)
}

/// `v` within [0, hi] (0 for NaN), in two instructions.
fn clamp(v: f64, hi: f64) -> f64 {
    let v = if v > 0.0 { v } else { 0.0 };
    if v < hi {
        v
    } else {
        hi
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terrain_render_line_is_bilinear_and_reads_the_rocky_cells() {
        let mut fine = Grid::flat(5, 5, 1.0);
        fine.add(|x, y| x + 10.0 * y);
        let grid = RenderGrid::new(fine, 4.0, 1.0, |x, _| x > 2.0);
        let (mut heights, mut rocky) = ([0.0; 4], [9; 4]);
        grid.line(0.5, 0.25, 1.0, 0.5, &mut heights, &mut rocky);
        for (k, h) in heights.iter().enumerate() {
            let (x, y) = (0.5 + k as f64, 0.25 + 0.5 * k as f64);
            assert!((h - (x + 10.0 * y)).abs() < 1e-5, "{k}: {h}");
        }
        assert_eq!(rocky, [0, 0, 1, 1]);
        grid.line(-3.0, 9.0, 0.0, 0.0, &mut heights[..1], &mut rocky[..1]);
        assert!((heights[0] - 40.0).abs() < 1e-4 && rocky[0] == 0);
    }

    #[test]
    fn terrain_render_line_walks_close_points_cell_by_cell() {
        let mut fine = Grid::flat(6, 6, 1.0);
        fine.add(|x, y| (x * 1.7).sin() + x * y * 0.3 + (y * 0.9).cos());
        let grid = RenderGrid::new(fine.clone(), 5.0, 1.0, |x, y| x + y > 4.0);
        let (mut heights, mut rocky) = ([0.0; 40], [9; 40]);
        // Points 0.1 m apart, some 10 to a cell, crossing cells on both axes.
        grid.line(0.13, 4.6, 0.11, -0.1, &mut heights, &mut rocky);
        for (k, (&h, &r)) in heights.iter().zip(&rocky).enumerate() {
            let (x, y) = (0.13 + 0.11 * k as f64, 4.6 - 0.1 * k as f64);
            assert!((h - fine.sample(x, y)).abs() < 1e-5, "{k}: {h} vs {}", fine.sample(x, y));
            assert_eq!(r, u8::from(x.floor() + y.floor() + 1.0 > 4.0), "{k}");
        }
    }
}
