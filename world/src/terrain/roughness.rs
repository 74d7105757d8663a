//! Roughness statistics of a height field: RMS slope at a baseline after
//! removing the zone-scale best-fit plane, and the Hurst exponent fitted to
//! the RMS height differences at 1, 10 and 100 m (DESIGN §9).
//!
//! RMS slope at baseline L = atan(sqrt(mean(((h(p + L·e) − h(p)) / L)²))),
//! over random points p and both axes e = x, y.

use rand::Rng;

/// The baselines the Pathfinder roughness is given at.
pub const BASELINES_M: [f64; 3] = [1.0, 10.0, 100.0];
/// RMS slope of the Pathfinder landing site at those baselines, degrees.
pub const PATHFINDER_RMS_SLOPE_DEG: [f64; 3] = [5.4, 2.5, 1.7];

/// Measured roughness of a terrain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Roughness {
    pub baselines_m: [f64; 3],
    /// RMS slope at each baseline, degrees (NaN where the zone is shorter than twice the baseline).
    pub rms_slope_deg: [f64; 3],
    /// Hurst exponent H of a least-squares fit RMS height difference ∝ L^H over the measured baselines.
    pub hurst: f64,
}

/// A height field as a function of (x, y), metres.
pub(crate) type Field<'a> = &'a dyn Fn(f64, f64) -> f64;

/// Horizontal gradient of a best-fit plane, m/m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Plane {
    pub gx: f64,
    pub gy: f64,
}

/// Least-squares plane through `n × n` regularly spaced samples of the square `[0, extent]²`.
pub(crate) fn fit_plane(field: Field, extent_m: f64) -> Plane {
    const N: usize = 64;
    let at = |i: usize| (i as f64 + 0.5) / N as f64 * extent_m;
    let mid = extent_m / 2.0;
    let (mut sx, mut sy, mut sxx) = (0.0, 0.0, 0.0);
    for j in 0..N {
        for i in 0..N {
            let h = field(at(i), at(j));
            sx += (at(i) - mid) * h;
            sy += (at(j) - mid) * h;
        }
        sxx += (at(j) - mid).powi(2) * N as f64;
    }
    Plane { gx: sx / sxx, gy: sy / sxx }
}

/// Start points of height differences at one baseline: the first half along x, the rest along y.
pub(crate) struct Pairs {
    pub baseline_m: f64,
    pub starts: Vec<[f64; 2]>,
}

impl Pairs {
    /// `per_axis` random pairs along each axis, both ends inside `[0, extent]²`.
    pub fn random(extent_m: f64, baseline_m: f64, per_axis: usize, rng: &mut impl Rng) -> Self {
        let span = (extent_m - baseline_m).max(0.0);
        let mut starts = Vec::with_capacity(2 * per_axis);
        for _ in 0..per_axis {
            starts.push([rng.gen::<f64>() * span, rng.gen::<f64>() * extent_m]);
        }
        for _ in 0..per_axis {
            starts.push([rng.gen::<f64>() * extent_m, rng.gen::<f64>() * span]);
        }
        Self { baseline_m, starts }
    }

    /// Height differences at the pairs, metres, after removing `plane`.
    pub fn differences(&self, field: Field, plane: Plane) -> Vec<f64> {
        let l = self.baseline_m;
        let half = self.starts.len() / 2;
        self.starts
            .iter()
            .enumerate()
            .map(|(n, &[x, y])| {
                if n < half {
                    field(x + l, y) - field(x, y) - plane.gx * l
                } else {
                    field(x, y + l) - field(x, y) - plane.gy * l
                }
            })
            .collect()
    }

    /// Mean squared height difference, m², after removing `plane`.
    pub fn mean_square_difference(&self, field: Field, plane: Plane) -> f64 {
        self.differences(field, plane).iter().map(|d| d * d).sum::<f64>() / self.starts.len().max(1) as f64
    }
}

/// RMS slope in degrees from a mean squared height difference at baseline `l`.
pub(crate) fn slope_deg(mean_square_m2: f64, l: f64) -> f64 {
    (mean_square_m2.sqrt() / l).atan().to_degrees()
}

/// Mean squared height difference at baseline `l` of an RMS slope in degrees.
pub(crate) fn mean_square_of_slope(slope_deg: f64, l: f64) -> f64 {
    (l * slope_deg.to_radians().tan()).powi(2)
}

/// Slope of the least-squares line through (ln L, ln RMS height difference), ignoring NaNs.
pub fn fit_hurst(baselines_m: &[f64], rms_height_m: &[f64]) -> f64 {
    let points: Vec<(f64, f64)> = baselines_m
        .iter()
        .zip(rms_height_m)
        .filter(|(_, h)| h.is_finite() && **h > 0.0)
        .map(|(l, h)| (l.ln(), h.ln()))
        .collect();
    if points.len() < 2 {
        return f64::NAN;
    }
    let n = points.len() as f64;
    let (mx, my) = (points.iter().map(|p| p.0).sum::<f64>() / n, points.iter().map(|p| p.1).sum::<f64>() / n);
    let sxy: f64 = points.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = points.iter().map(|(x, _)| (x - mx).powi(2)).sum();
    sxy / sxx
}

/// Roughness of `field` over `[0, extent]²`, from `per_axis` random pairs per axis and baseline.
pub(crate) fn measure(field: Field, extent_m: f64, per_axis: usize, rng: &mut impl Rng) -> Roughness {
    let plane = fit_plane(field, extent_m);
    let mut rms_slope_deg = [f64::NAN; 3];
    let mut rms_height_m = [f64::NAN; 3];
    for (b, &l) in BASELINES_M.iter().enumerate() {
        if l <= extent_m / 2.0 {
            let msd = Pairs::random(extent_m, l, per_axis, rng).mean_square_difference(field, plane);
            rms_slope_deg[b] = slope_deg(msd, l);
            rms_height_m[b] = msd.sqrt();
        }
    }
    Roughness { baselines_m: BASELINES_M, rms_slope_deg, hurst: fit_hurst(&BASELINES_M, &rms_height_m) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::noise::{stream_rng, Stream};

    #[test]
    fn terrain_plane_is_removed_from_the_slopes() {
        // A pure plane has zero roughness once its best fit is removed (exact up to rounding).
        let field = |x: f64, y: f64| 0.05 * x - 0.02 * y + 3.0;
        let plane = fit_plane(&field, 200.0);
        assert!((plane.gx - 0.05).abs() < 1e-12 && (plane.gy + 0.02).abs() < 1e-12, "{plane:?}");
        let r = measure(&field, 200.0, 100, &mut stream_rng(1, Stream::Sampling, 0, 0));
        assert!(r.rms_slope_deg[..2].iter().all(|s| s.abs() < 1e-9), "{r:?}");
        assert!(r.rms_slope_deg[2].abs() < 1e-9, "{r:?}");
    }

    #[test]
    fn terrain_hurst_fit_recovers_a_power_law() {
        let h: Vec<f64> = BASELINES_M.iter().map(|l| 0.1 * l.powf(0.6)).collect();
        assert!((fit_hurst(&BASELINES_M, &h) - 0.6).abs() < 1e-12);
        assert!(fit_hurst(&BASELINES_M, &[1.0, f64::NAN, f64::NAN]).is_nan());
    }

    #[test]
    fn terrain_slope_conversions_invert() {
        let msd = mean_square_of_slope(5.4, 1.0);
        assert!((slope_deg(msd, 1.0) - 5.4).abs() < 1e-12);
    }
}
