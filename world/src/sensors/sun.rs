//! Sun sensor: the sun's bearing relative to the body, turned into a
//! heading estimate given the sun's azimuth (from the ephemeris). It only
//! works with the sun up, and its azimuth blurs as the sun nears the zenith.

use super::noise::{Noise, NoiseStream};
use super::wrap_angle;

/// Smallest cosine of the elevation the noise is scaled by (the sun at ~84°).
const MIN_COS_ELEVATION: f64 = 0.1;

#[derive(Clone, Debug)]
pub struct SunSensor {
    noise: Noise,
    sigma_rad: f64,
    min_elevation_rad: f64,
}

impl SunSensor {
    /// Default-grade sensor: 0.5° at low sun, blind below 3° of elevation.
    pub fn new(mission_seed: u64, rover_index: u8) -> Self {
        Self::with_noise(mission_seed, rover_index, 0.5f64.to_radians(), 3f64.to_radians())
    }

    pub fn with_noise(mission_seed: u64, rover_index: u8, sigma_rad: f64, min_elevation_rad: f64) -> Self {
        Self { noise: Noise::new(mission_seed, rover_index, NoiseStream::Sun), sigma_rad, min_elevation_rad }
    }

    /// Heading estimate (clockwise from north, in [0, 2π)) from the sun at
    /// `sun_azimuth_rad` (clockwise from north) and `sun_elevation_rad`, for a
    /// rover truly heading `heading_rad`; `None` while the sun is too low.
    pub fn read(&mut self, sun_azimuth_rad: f64, sun_elevation_rad: f64, heading_rad: f64) -> Option<f64> {
        if sun_elevation_rad < self.min_elevation_rad {
            return None;
        }
        let sigma = self.sigma_rad / sun_elevation_rad.cos().max(MIN_COS_ELEVATION);
        let seen_bearing = wrap_angle(sun_azimuth_rad - heading_rad) + self.noise.gaussian(sigma);
        Some((sun_azimuth_rad - seen_bearing).rem_euclid(std::f64::consts::TAU))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_reading_at_night() {
        let mut sun = SunSensor::new(1, 0);
        assert_eq!(sun.read(1.0, -0.2, 0.5), None);
        assert_eq!(sun.read(1.0, 0.01, 0.5), None);
    }

    #[test]
    fn heading_estimate_is_seeded_and_unbiased() {
        let estimates = |seed| -> Vec<f64> {
            let mut sun = SunSensor::new(seed, 3);
            (0..20_000).map(|_| sun.read(4.0, 0.5, 6.2).expect("sun up")).collect()
        };
        let a = estimates(2);
        assert_eq!(a, estimates(2));
        assert_ne!(a, estimates(3));
        let mean_error = a.iter().map(|h| wrap_angle(h - 6.2)).sum::<f64>() / a.len() as f64;
        assert!(mean_error.abs() < 2e-4, "mean error {mean_error}");
    }

    #[test]
    fn high_sun_blurs_the_heading() {
        let spread = |elevation: f64| {
            let mut sun = SunSensor::new(4, 0);
            let n = 5_000;
            ((0..n).map(|_| wrap_angle(sun.read(0.0, elevation, 1.0).expect("up") - 1.0).powi(2)).sum::<f64>()
                / f64::from(n))
            .sqrt()
        };
        assert!(spread(1.3) > 2.0 * spread(0.2));
    }
}
