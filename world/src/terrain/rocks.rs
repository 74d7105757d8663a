//! Rocks from the Golombek–Rapp rock-abundance model (DESIGN §9): cumulative
//! area fraction F(D) = k·exp(−q·D), q = 1.79 + 0.152/k, number density
//! n(D) = 4kq·e^(−qD)/(πD²) per m² per m of diameter, rock height ≈ 0.5·D.
//!
//! Rocks are drawn per generation cell of 2.5 m from a stream seeded by
//! (zone seed, cell), so any part of the zone can be regenerated alone.
//! Rocky patches carry three times the abundance of the smooth ground
//! around them, the two chosen so that the zone-wide abundance is `k`.

use rand::Rng;

use super::noise::{poisson, stream_rng, Stream};
use super::patches::RockyMap;

/// A rock: centre, diameter and height above the ground, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rock {
    pub x_m: f64,
    pub y_m: f64,
    pub diameter_m: f64,
    pub height_m: f64,
}

/// Smallest rock: the 5 cm local detail.
pub const MIN_ROCK_DIAMETER_M: f64 = 0.05;
/// Largest rock.
pub const MAX_ROCK_DIAMETER_M: f64 = 3.0;
/// Rock abundance of rocky patches over that of the smooth ground.
pub const ROCKY_ABUNDANCE_RATIO: f64 = 3.0;
/// Highest abundance given to rocky patches.
const MAX_ROCKY_K: f64 = 0.6;
/// Side of a generation cell; more than the largest rock's radius, so a rock
/// only reaches into the cells next to its own.
pub(crate) const CELL_M: f64 = 2.5;

/// Golombek–Rapp q(k), per metre.
pub fn golombek_rapp_q(k: f64) -> f64 {
    1.79 + 0.152 / k
}

/// Cumulative area fraction covered by rocks of diameter at least `d_m`.
pub fn cumulative_area_fraction(k: f64, d_m: f64) -> f64 {
    k * (-golombek_rapp_q(k) * d_m).exp()
}

/// Rocks of diameter `d_m` per m² per m of diameter.
pub fn number_density(k: f64, d_m: f64) -> f64 {
    let q = golombek_rapp_q(k);
    4.0 * k * q * (-q * d_m).exp() / (std::f64::consts::PI * d_m * d_m)
}

/// The rocks of one abundance k between the smallest and largest diameters.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Population {
    q: f64,
    per_m2: f64,
}

impl Population {
    fn new(k: f64) -> Self {
        // ∫ n(D) dD by Simpson's rule in ln D, where the integrand is smooth.
        const STEPS: usize = 2000;
        if k <= 0.0 {
            return Self { q: 0.0, per_m2: 0.0 };
        }
        let (a, b) = (MIN_ROCK_DIAMETER_M.ln(), MAX_ROCK_DIAMETER_M.ln());
        let h = (b - a) / STEPS as f64;
        let f = |t: f64| number_density(k, t.exp()) * t.exp();
        let inner: f64 = (1..STEPS).map(|i| f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 }).sum();
        Self { q: golombek_rapp_q(k), per_m2: (f(a) + f(b) + inner) * h / 3.0 }
    }

    /// A diameter drawn from n(D): a D⁻² proposal accepted with probability e^(−q(D − Dmin)).
    fn sample_diameter(&self, rng: &mut impl Rng) -> f64 {
        let (lo, hi) = (1.0 / MIN_ROCK_DIAMETER_M, 1.0 / MAX_ROCK_DIAMETER_M);
        loop {
            let d = 1.0 / (lo - rng.gen::<f64>() * (lo - hi));
            if rng.gen::<f64>() < (-self.q * (d - MIN_ROCK_DIAMETER_M)).exp() {
                return d;
            }
        }
    }
}

/// How rocks are drawn in one zone.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RockModel {
    seed: u64,
    size_m: f64,
    smooth: Population,
    rocky: Population,
    /// Abundances of the smooth ground and of the rocky patches.
    pub k: (f64, f64),
}

impl RockModel {
    /// Zone-wide abundance `k` with a `rocky_fraction` of the zone in rocky patches.
    pub fn new(seed: u64, size_m: f64, k: f64, rocky_fraction: f64) -> Self {
        let f = rocky_fraction;
        let mut smooth = k / (1.0 + (ROCKY_ABUNDANCE_RATIO - 1.0) * f);
        let mut rocky = ROCKY_ABUNDANCE_RATIO * smooth;
        if rocky > MAX_ROCKY_K && k <= MAX_ROCKY_K {
            rocky = MAX_ROCKY_K;
            smooth = (k - f * rocky) / (1.0 - f);
        }
        Self { seed, size_m, smooth: Population::new(smooth), rocky: Population::new(rocky), k: (smooth, rocky) }
    }

    /// Appends the rocks centred in generation cell (i, j) to `out`.
    pub fn cell_rocks(&self, (i, j): (i64, i64), patches: &RockyMap, out: &mut Vec<Rock>) {
        let (x0, y0) = (i as f64 * CELL_M, j as f64 * CELL_M);
        let (rocky_cells, all_cells) = patches.count_in([x0, y0, x0 + CELL_M, y0 + CELL_M]);
        for (population, stream, on_rocky) in
            [(&self.smooth, Stream::SmoothRocks, false), (&self.rocky, Stream::RockyRocks, true)]
        {
            let present = if on_rocky { rocky_cells > 0 } else { rocky_cells < all_cells };
            if !present || population.per_m2 == 0.0 {
                continue;
            }
            let mut rng = stream_rng(self.seed, stream, i, j);
            for _ in 0..poisson(&mut rng, population.per_m2 * CELL_M * CELL_M) {
                let x_m = x0 + rng.gen::<f64>() * CELL_M;
                let y_m = y0 + rng.gen::<f64>() * CELL_M;
                let diameter_m = population.sample_diameter(&mut rng);
                let height_m = 0.5 * diameter_m * rng.gen_range(0.8..1.2);
                let inside = x_m < self.size_m && y_m < self.size_m;
                if inside && patches.rocky(x_m, y_m) == on_rocky {
                    out.push(Rock { x_m, y_m, diameter_m, height_m });
                }
            }
        }
    }

    /// Generation cells along one axis of the zone.
    pub fn cells_per_side(&self) -> i64 {
        (self.size_m / CELL_M).ceil() as i64
    }
}

impl Rock {
    /// Height of the rock's dome above the ground at `(x, y)`, or 0 off it: a half-ellipsoid.
    pub fn dome_m(&self, x_m: f64, y_m: f64) -> f64 {
        let r = self.diameter_m / 2.0;
        let q = ((x_m - self.x_m).powi(2) + (y_m - self.y_m).powi(2)) / (r * r);
        if q < 1.0 {
            self.height_m * (1.0 - q).sqrt()
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terrain_golombek_rapp_density_integrates_to_the_area_fraction() {
        // −dF/dD = (π D²/4)·n(D): check by a finite difference at a few diameters (1e-6 relative).
        for k in [0.07, 0.19] {
            for d in [0.1, 0.5, 1.5] {
                let h = 1e-5;
                let dfdd = (cumulative_area_fraction(k, d + h) - cumulative_area_fraction(k, d - h)) / (2.0 * h);
                let area = std::f64::consts::PI * d * d / 4.0 * number_density(k, d);
                assert!((area + dfdd).abs() < 1e-6 * area, "{k} {d}");
            }
        }
    }

    #[test]
    fn terrain_rocky_and_smooth_abundances_average_to_k() {
        for (k, f) in [(0.19, 0.15), (0.07, 0.3), (0.4, 0.5)] {
            let m = RockModel::new(1, 100.0, k, f);
            assert!((f * m.k.1 + (1.0 - f) * m.k.0 - k).abs() < 1e-12, "{k} {f} {:?}", m.k);
            assert!(m.k.1 > m.k.0 && m.k.0 > 0.0);
        }
    }

    #[test]
    fn terrain_rock_diameters_stay_in_range_and_domes_are_half_ellipsoids() {
        let p = Population::new(0.19);
        let mut rng = stream_rng(1, Stream::Sampling, 0, 0);
        assert!((0..1000).map(|_| p.sample_diameter(&mut rng)).all(|d| (0.05..=3.0).contains(&d)));
        let rock = Rock { x_m: 1.0, y_m: 1.0, diameter_m: 0.4, height_m: 0.2 };
        assert_eq!(rock.dome_m(1.0, 1.0), 0.2);
        assert_eq!(rock.dome_m(1.3, 1.0), 0.0);
        assert!((rock.dome_m(1.1, 1.0) - 0.2 * 0.75f64.sqrt()).abs() < 1e-12);
    }
}
