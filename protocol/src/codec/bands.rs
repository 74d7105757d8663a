//! The subbands of a Mallat-layout wavelet image: where each lies, what it
//! is oriented along, and which coarser band holds its parents.

use super::dwt::level_size;

/// Which way a band's detail runs; it decides which neighbours predict significance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Orientation {
    /// The coarsest low-pass band.
    Low,
    /// Low-pass across, high-pass down: horizontal edges, neighbours to the left and right agree.
    Horizontal,
    /// High-pass across, low-pass down: vertical edges, neighbours above and below agree.
    Vertical,
    /// High-pass both ways.
    Diagonal,
}

#[derive(Debug, Clone, Copy)]
pub struct Band {
    pub x0: usize,
    pub y0: usize,
    pub width: usize,
    pub height: usize,
    pub orientation: Orientation,
    /// The band one level coarser with the same orientation (the low band for the coarsest details).
    pub parent: Option<usize>,
}

impl Band {
    pub fn contains(&self, x: isize, y: isize) -> bool {
        x >= self.x0 as isize
            && y >= self.y0 as isize
            && x < (self.x0 + self.width) as isize
            && y < (self.y0 + self.height) as isize
    }
}

/// The bands in coding order: low band, then coarse to fine, each level's
/// vertical, horizontal and diagonal band. Empty bands (an image one pixel
/// wide) are left out.
pub fn bands(width: usize, height: usize, levels: usize) -> Vec<Band> {
    let (lw, lh) = level_size(width, height, levels);
    let mut out = vec![Band { x0: 0, y0: 0, width: lw, height: lh, orientation: Orientation::Low, parent: None }];
    let mut previous: [Option<usize>; 3] = [Some(0); 3];
    for level in (0..levels).rev() {
        let (w, h) = level_size(width, height, level);
        let (lw, lh) = (w.div_ceil(2), h.div_ceil(2));
        let candidates = [
            (lw, 0, w - lw, lh, Orientation::Vertical),
            (0, lh, lw, h - lh, Orientation::Horizontal),
            (lw, lh, w - lw, h - lh, Orientation::Diagonal),
        ];
        for (k, (x0, y0, bw, bh, orientation)) in candidates.into_iter().enumerate() {
            if bw == 0 || bh == 0 {
                continue;
            }
            out.push(Band { x0, y0, width: bw, height: bh, orientation, parent: previous[k] });
            previous[k] = Some(out.len() - 1);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_tile_the_image_exactly_once() {
        for (w, h, levels) in [(256, 128, 5), (37, 21, 3), (1, 9, 2), (5, 5, 0)] {
            let mut hits = vec![0u8; w * h];
            for b in bands(w, h, levels) {
                for y in b.y0..b.y0 + b.height {
                    for x in b.x0..b.x0 + b.width {
                        hits[y * w + x] += 1;
                    }
                }
            }
            assert!(hits.iter().all(|&n| n == 1), "{w}x{h} at {levels} levels");
        }
    }

    #[test]
    fn a_parent_is_coarser_and_alike() {
        let all = bands(256, 128, 5);
        assert_eq!(all.len(), 16);
        for b in &all[1..] {
            let p = all[b.parent.expect("every detail band has a parent")];
            assert!(p.orientation == b.orientation || p.orientation == Orientation::Low);
            assert!(p.width <= b.width && p.height <= b.height);
        }
    }
}
