//! The base heightfield: heights at the nodes of a regular grid over the
//! zone, bilinear in between. Node (i, j) stands at x = i·cell, y = j·cell;
//! rows run south to north.

/// Heights at grid nodes, metres, row-major from the south-west corner.
#[derive(Clone, Debug)]
pub(crate) struct Grid {
    pub cols: usize,
    pub rows: usize,
    pub cell_m: f64,
    pub data: Vec<f32>,
}

impl Grid {
    /// A flat grid of `cols × rows` nodes (at least 2 × 2).
    pub fn flat(cols: usize, rows: usize, cell_m: f64) -> Self {
        debug_assert!(cols >= 2 && rows >= 2);
        Self { cols, rows, cell_m, data: vec![0.0; cols * rows] }
    }

    /// Side of the square area the grid covers (its smaller extent).
    pub fn extent_m(&self) -> f64 {
        (self.cols.min(self.rows) - 1) as f64 * self.cell_m
    }

    /// Bilinear height at a point; outside the grid, the nearest edge's.
    pub fn sample(&self, x_m: f64, y_m: f64) -> f64 {
        bilinear(&self.data, (self.cols, self.rows), self.cell_m, x_m, y_m)
    }

    /// The grid at half the resolution (each node the mean of up to 2 × 2 nodes).
    pub fn halved(&self) -> Self {
        let (cols, rows) = (self.cols.div_ceil(2).max(2), self.rows.div_ceil(2).max(2));
        let mut data = Vec::with_capacity(cols * rows);
        for j in 0..rows {
            for i in 0..cols {
                let (mut sum, mut n) = (0.0f32, 0.0f32);
                for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let (a, b) = (2 * i + di, 2 * j + dj);
                    if a < self.cols && b < self.rows {
                        sum += self.data[b * self.cols + a];
                        n += 1.0;
                    }
                }
                data.push(sum / n.max(1.0));
            }
        }
        Self { cols, rows, cell_m: self.cell_m * 2.0, data }
    }

    /// Adds `f(x, y)` to every node.
    pub fn add(&mut self, f: impl Fn(f64, f64) -> f64) {
        for (j, row) in self.data.chunks_exact_mut(self.cols).enumerate() {
            let y = j as f64 * self.cell_m;
            for (i, h) in row.iter_mut().enumerate() {
                *h += f(i as f64 * self.cell_m, y) as f32;
            }
        }
    }

    /// Adds `f(x, y)` to the nodes inside the box `[x0, x1] × [y0, y1]`.
    pub fn add_in(&mut self, [x0, y0, x1, y1]: [f64; 4], f: impl Fn(f64, f64) -> f64) {
        let index = |v: f64, n: usize| (v / self.cell_m).clamp(0.0, (n - 1) as f64);
        let (i0, i1) = (index(x0, self.cols).floor() as usize, index(x1, self.cols).ceil() as usize);
        let (j0, j1) = (index(y0, self.rows).floor() as usize, index(y1, self.rows).ceil() as usize);
        for j in j0..=j1 {
            let y = j as f64 * self.cell_m;
            for i in i0..=i1 {
                self.data[j * self.cols + i] += f(i as f64 * self.cell_m, y) as f32;
            }
        }
    }

    /// Lowest and highest node.
    pub fn range_m(&self) -> (f64, f64) {
        let lo = self.data.iter().copied().fold(f32::INFINITY, f32::min);
        let hi = self.data.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        (f64::from(lo), f64::from(hi))
    }
}

/// Bilinear interpolation in a row-major node array of `cols × rows` spaced
/// `cell_m`, clamped to its edges.
pub(crate) fn bilinear(data: &[f32], (cols, rows): (usize, usize), cell_m: f64, x_m: f64, y_m: f64) -> f64 {
    let fx = (x_m / cell_m).clamp(0.0, (cols - 1) as f64);
    let fy = (y_m / cell_m).clamp(0.0, (rows - 1) as f64);
    let i = (fx as usize).min(cols - 2);
    let j = (fy as usize).min(rows - 2);
    let (tx, ty) = (fx - i as f64, fy - j as f64);
    let at = |i: usize, j: usize| f64::from(data[j * cols + i]);
    let south = at(i, j) + (at(i + 1, j) - at(i, j)) * tx;
    let north = at(i, j + 1) + (at(i + 1, j + 1) - at(i, j + 1)) * tx;
    south + (north - south) * ty
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terrain_grid_is_bilinear_between_nodes_and_clamped_outside() {
        let mut g = Grid::flat(3, 3, 2.0);
        g.add(|x, y| x + 10.0 * y);
        assert!((g.sample(1.0, 1.0) - 11.0).abs() < 1e-9);
        assert!((g.sample(3.0, 4.0) - 43.0).abs() < 1e-9);
        assert!((g.sample(-5.0, 100.0) - 40.0).abs() < 1e-9);
        assert_eq!(g.extent_m(), 4.0);
        assert_eq!(g.range_m(), (0.0, 44.0));
    }

    #[test]
    fn terrain_grid_adds_only_inside_a_box() {
        let mut g = Grid::flat(5, 5, 1.0);
        g.add_in([1.0, 1.0, 2.0, 2.0], |_, _| 1.0);
        let touched = g.data.iter().filter(|&&h| h == 1.0).count();
        assert_eq!(touched, 4);
    }
}
