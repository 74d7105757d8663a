//! Impact craters: a population with cumulative size-frequency N(>D) ∝ D⁻²
//! (DESIGN §9), fresh simple bowls of depth ≈ 0.2·D with a raised rim and an
//! ejecta apron, looked up through a bucket index.

use rand::Rng;

use super::noise::{poisson, smoothstep, stream_rng, Stream};

/// A crater: centre, rim-to-rim diameter and rim-to-floor depth, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crater {
    pub x_m: f64,
    pub y_m: f64,
    pub diameter_m: f64,
    pub depth_m: f64,
}

/// Smallest crater of the generated population.
pub const MIN_CRATER_DIAMETER_M: f64 = 2.0;
/// Largest crater of the generated population.
pub const MAX_CRATER_DIAMETER_M: f64 = 100.0;
/// Depth-to-diameter ratio of a fresh simple crater.
pub const DEPTH_PER_DIAMETER: f64 = 0.2;
/// Rim height above the surroundings as a share of the depth (Pike: rim ≈ 0.04·D).
const RIM_PER_DEPTH: f64 = 0.2;
/// The ejecta apron fades out between these multiples of the radius.
const APRON_FADE: (f64, f64) = (2.0, 3.0);

/// Craters of the D⁻² population: `per_km2` craters of at least 2 m per km²
/// (a Pareto draw of exponent 2), those above `max_diameter_m` left out, at
/// uniform sites of the `size_m` square.
pub fn population(seed: u64, size_m: f64, per_km2: f64, max_diameter_m: f64) -> Vec<Crater> {
    let mut rng = stream_rng(seed, Stream::Craters, 0, 0);
    let n = poisson(&mut rng, per_km2 * size_m * size_m / 1e6);
    let mut craters = Vec::new();
    for _ in 0..n {
        let u: f64 = 1.0 - rng.gen::<f64>();
        let diameter_m = MIN_CRATER_DIAMETER_M / u.sqrt();
        let (x_m, y_m) = (rng.gen::<f64>() * size_m, rng.gen::<f64>() * size_m);
        let depth_m = DEPTH_PER_DIAMETER * diameter_m * rng.gen_range(0.9..1.1);
        if diameter_m <= max_diameter_m {
            craters.push(Crater { x_m, y_m, diameter_m, depth_m });
        }
    }
    craters
}

/// Craters of the given diameters at seeded sites, wholly inside the zone where they fit:
/// for each, the best of a few candidate sites, apart from the craters placed before
/// it and with the lowest `unevenness` (e.g. of the relief landforms under it).
pub fn large(seed: u64, size_m: f64, diameters_m: &[f64], unevenness: impl Fn(&Crater) -> f64) -> Vec<Crater> {
    const CANDIDATES: usize = 16;
    let mut rng = stream_rng(seed, Stream::LargeCraters, 0, 0);
    let mut placed: Vec<Crater> = Vec::new();
    for &diameter_m in diameters_m {
        let r = (diameter_m / 2.0).min(size_m / 2.0);
        let depth_m = DEPTH_PER_DIAMETER * diameter_m;
        let score = |c: &Crater| {
            let overlaps =
                placed.iter().any(|p| (p.x_m - c.x_m).hypot(p.y_m - c.y_m) < f64::midpoint(p.diameter_m, c.diameter_m));
            unevenness(c) + if overlaps { 1e9 } else { 0.0 }
        };
        let best = (0..CANDIDATES)
            .map(|_| {
                let mut at = || r + rng.gen::<f64>() * (size_m - 2.0 * r);
                Crater { x_m: at(), y_m: at(), diameter_m, depth_m }
            })
            .map(|c| (score(&c), c))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, c)| c);
        placed.extend(best);
    }
    placed
}

impl Crater {
    /// Radius beyond which the crater leaves the ground unchanged.
    pub fn reach_m(&self) -> f64 {
        APRON_FADE.1 * self.diameter_m / 2.0
    }

    /// Height the crater adds at distance `r_m` from its centre: a paraboloid
    /// bowl up to the rim, then a rim and apron falling off as (R/r)³.
    pub fn relief_m(&self, r_m: f64) -> f64 {
        let q = r_m / (self.diameter_m / 2.0);
        let rim = RIM_PER_DEPTH * self.depth_m;
        if q <= 1.0 {
            rim - self.depth_m * (1.0 - q * q)
        } else if q < APRON_FADE.1 {
            rim / (q * q * q) * (1.0 - smoothstep((q - APRON_FADE.0) / (APRON_FADE.1 - APRON_FADE.0)))
        } else {
            0.0
        }
    }
}

/// The craters of a zone with a bucket index of the ones reaching each bucket.
#[derive(Debug, Default)]
pub(crate) struct CraterField {
    craters: Vec<Crater>,
    bucket_m: f64,
    cols: usize,
    rows: usize,
    /// Bucket b's craters are `items[starts[b]..starts[b + 1]]`.
    starts: Vec<u32>,
    items: Vec<u32>,
}

impl CraterField {
    const BUCKET_M: f64 = 25.0;

    pub fn new(craters: Vec<Crater>, size_m: f64) -> Self {
        let bucket_m = Self::BUCKET_M;
        let n = ((size_m / bucket_m).ceil() as usize).max(1);
        let (cols, rows) = (n, n);
        let span = |c: &Crater| {
            let cell = |v: f64, n: usize| ((v / bucket_m).floor().max(0.0) as usize).min(n - 1);
            let r = c.reach_m();
            (cell(c.x_m - r, cols), cell(c.x_m + r, cols), cell(c.y_m - r, rows), cell(c.y_m + r, rows))
        };
        let mut counts = vec![0u32; cols * rows + 1];
        for c in &craters {
            let (i0, i1, j0, j1) = span(c);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    counts[j * cols + i + 1] += 1;
                }
            }
        }
        for b in 1..counts.len() {
            counts[b] += counts[b - 1];
        }
        let starts = counts;
        let mut fill = starts.clone();
        let mut items = vec![0u32; *starts.last().unwrap_or(&0) as usize];
        for (k, c) in craters.iter().enumerate() {
            let (i0, i1, j0, j1) = span(c);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let b = j * cols + i;
                    items[fill[b] as usize] = k as u32;
                    fill[b] += 1;
                }
            }
        }
        Self { craters, bucket_m, cols, rows, starts, items }
    }

    pub fn craters(&self) -> &[Crater] {
        &self.craters
    }

    /// Sum of the reliefs of the craters reaching the point.
    pub fn height_m(&self, x_m: f64, y_m: f64) -> f64 {
        if self.craters.is_empty() {
            return 0.0;
        }
        let cell = |v: f64, n: usize| ((v / self.bucket_m).floor().max(0.0) as usize).min(n - 1);
        let b = cell(y_m, self.rows) * self.cols + cell(x_m, self.cols);
        self.items[self.starts[b] as usize..self.starts[b + 1] as usize]
            .iter()
            .map(|&k| {
                let c = &self.craters[k as usize];
                c.relief_m((x_m - c.x_m).hypot(y_m - c.y_m))
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Least-squares slope of ln N(>D) against ln D at log-spaced D from `d0` to `d1`.
    fn cumulative_slope(craters: &[Crater], d0: f64, d1: f64) -> f64 {
        let points: Vec<(f64, f64)> = (0..=10)
            .map(|s| d0 * (d1 / d0).powf(f64::from(s) / 10.0))
            .map(|d| (d.ln(), (craters.iter().filter(|c| c.diameter_m >= d).count() as f64).ln()))
            .collect();
        let n = points.len() as f64;
        let mx = points.iter().map(|p| p.0).sum::<f64>() / n;
        let my = points.iter().map(|p| p.1).sum::<f64>() / n;
        let sxy: f64 = points.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
        let sxx: f64 = points.iter().map(|(x, _)| (x - mx).powi(2)).sum();
        sxy / sxx
    }

    #[test]
    fn terrain_crater_size_frequency_slope_is_minus_two() {
        // Acceptance 3. A 5 km zone at the default density holds ~5000 craters ≥ 2 m;
        // fitted over 2–30 m (≥ ~20 craters at the top) the slope's spread is ~0.05,
        // so the stated tolerance ±0.2 is about 4 standard deviations.
        let craters = population(1, 5000.0, 200.0, MAX_CRATER_DIAMETER_M);
        assert!(craters.len() > 4000, "{}", craters.len());
        let slope = cumulative_slope(&craters, 2.0, 30.0);
        eprintln!("crater cumulative size-frequency slope: {slope:.3} over {} craters", craters.len());
        assert!((slope + 2.0).abs() <= 0.2, "slope {slope}");
        // The same on the default 1 km zone's own craters, pooled over 10 zone seeds (~2000 craters).
        let pooled: Vec<Crater> = (1..=10).flat_map(|seed| population(seed, 1000.0, 200.0, 100.0)).collect();
        let slope = cumulative_slope(&pooled, 2.0, 20.0);
        assert!((slope + 2.0).abs() <= 0.2, "pooled slope {slope}");
    }

    #[test]
    fn terrain_craters_are_fresh_bowls_with_raised_rims() {
        let c = Crater { x_m: 0.0, y_m: 0.0, diameter_m: 10.0, depth_m: 2.0 };
        // Rim-to-floor depth is the configured depth; the rim stands above the plain.
        assert!((c.relief_m(5.0) - c.relief_m(0.0) - 2.0).abs() < 1e-12);
        assert!(c.relief_m(5.0) > 0.0 && c.relief_m(0.0) < 0.0);
        assert!(c.relief_m(9.0) > 0.0 && c.relief_m(15.0) == 0.0);
        for d in population(3, 1000.0, 200.0, 100.0) {
            assert!((2.0..=100.0).contains(&d.diameter_m));
            assert!((d.depth_m / d.diameter_m - 0.2).abs() <= 0.02 + 1e-12);
        }
    }

    #[test]
    fn terrain_crater_index_finds_every_crater() {
        let craters = population(5, 300.0, 2000.0, 100.0);
        let field = CraterField::new(craters.clone(), 300.0);
        for (x, y) in [(10.0, 10.0), (150.5, 77.25), (299.0, 3.0), (-4.0, 320.0)] {
            let brute: f64 = craters.iter().map(|c| c.relief_m((x - c.x_m).hypot(y - c.y_m))).sum();
            assert!((field.height_m(x, y) - brute).abs() < 1e-9);
        }
    }
}
