//! Wheel odometry: the pose a rover would dead-reckon from its wheels alone.
//!
//! On slippery ground the wheels turn more than the body moves: with a slip
//! fraction s the wheels roll d / (1 − s) for a body displacement d (and turn
//! likewise), and the odometry integrates what the wheels did, plus encoder
//! noise that grows like a random walk with the distance rolled. Its error
//! therefore grows with slip and with distance, never shrinks.

use super::noise::{Noise, NoiseStream};

/// Largest slip fraction the odometry accepts (a body stuck in sand).
const MAX_SLIP: f64 = 0.95;

/// A pose in the zone frame: x east, y north, heading clockwise from north.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct PlanarPose {
    pub x_m: f64,
    pub y_m: f64,
    pub heading_rad: f64,
}

/// Encoder noise, as random walks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OdometryNoise {
    /// Distance error after 1 m of wheel travel, m (grows with √distance).
    pub distance_sigma_m_per_sqrt_m: f64,
    /// Heading error after 1 m of wheel travel, rad.
    pub heading_sigma_rad_per_sqrt_m: f64,
    /// Heading error after 1 rad of wheel turn, rad.
    pub turn_sigma_rad_per_sqrt_rad: f64,
}

impl Default for OdometryNoise {
    fn default() -> Self {
        Self {
            distance_sigma_m_per_sqrt_m: 0.005,
            heading_sigma_rad_per_sqrt_m: 0.002,
            turn_sigma_rad_per_sqrt_rad: 0.01,
        }
    }
}

/// Dead reckoning from the wheels.
#[derive(Clone, Debug)]
pub struct WheelOdometry {
    estimate: PlanarPose,
    noise: Noise,
    spec: OdometryNoise,
    wheel_distance_m: f64,
}

impl WheelOdometry {
    /// Starts from a known pose (the landing pose).
    pub fn new(mission_seed: u64, rover_index: u8, start: PlanarPose, spec: OdometryNoise) -> Self {
        Self {
            estimate: start,
            noise: Noise::new(mission_seed, rover_index, NoiseStream::Odometry),
            spec,
            wheel_distance_m: 0.0,
        }
    }

    /// The body really moved `body_distance_m` forward (negative backward)
    /// and turned `body_turn_rad` clockwise this tick, on ground where the
    /// wheels slip by `slip` (0 none, 0.05 the body covers 5 % less than the wheels).
    pub fn step(&mut self, body_distance_m: f64, body_turn_rad: f64, slip: f64) -> PlanarPose {
        let roll = 1.0 / (1.0 - slip.clamp(0.0, MAX_SLIP));
        let wheel_m = body_distance_m * roll;
        let wheel_turn = body_turn_rad * roll;
        let s = &self.spec;
        let distance = wheel_m + self.noise.gaussian(s.distance_sigma_m_per_sqrt_m * wheel_m.abs().sqrt());
        let heading_sigma = (s.heading_sigma_rad_per_sqrt_m.powi(2) * wheel_m.abs()
            + s.turn_sigma_rad_per_sqrt_rad.powi(2) * wheel_turn.abs())
        .sqrt();
        let turn = wheel_turn + self.noise.gaussian(heading_sigma);
        // Midpoint rule: move along the heading halfway through the turn.
        let mid = self.estimate.heading_rad + 0.5 * turn;
        let (sin, cos) = mid.sin_cos();
        self.estimate.x_m += distance * sin;
        self.estimate.y_m += distance * cos;
        self.estimate.heading_rad = (self.estimate.heading_rad + turn).rem_euclid(std::f64::consts::TAU);
        self.wheel_distance_m += wheel_m.abs();
        self.estimate
    }

    pub fn estimate(&self) -> PlanarPose {
        self.estimate
    }

    /// Total distance the wheels have rolled, m.
    pub fn wheel_distance_m(&self) -> f64 {
        self.wheel_distance_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Drives 100 m north in 1 cm ticks; returns how far north of the truth the estimate ends.
    fn overshoot(seed: u64, slip: f64, spec: OdometryNoise) -> f64 {
        let mut odo = WheelOdometry::new(seed, 0, PlanarPose::default(), spec);
        for _ in 0..10_000 {
            odo.step(0.01, 0.0, slip);
        }
        odo.estimate().y_m - 100.0
    }

    #[test]
    fn odometry_is_seeded() {
        let spec = OdometryNoise::default();
        assert_eq!(overshoot(5, 0.05, spec), overshoot(5, 0.05, spec));
        assert_ne!(overshoot(5, 0.05, spec), overshoot(6, 0.05, spec));
    }

    #[test]
    fn odometry_drift_grows_with_slip() {
        let mut last = f64::NEG_INFINITY;
        for slip in [0.0, 0.05, 0.2, 0.5] {
            let expected = 100.0 * slip / (1.0 - slip);
            let drift = overshoot(9, slip, OdometryNoise::default());
            assert!((drift - expected).abs() < 0.3, "slip {slip}: drift {drift}, expected {expected}");
            assert!(drift > last);
            last = drift;
        }
    }

    #[test]
    fn without_slip_the_distance_noise_averages_out() {
        let spec = OdometryNoise { heading_sigma_rad_per_sqrt_m: 0.0, ..OdometryNoise::default() };
        let runs = 200;
        let mean = (0..runs).map(|seed| overshoot(seed, 0.0, spec)).sum::<f64>() / runs as f64;
        // One run's sigma is 0.005 · √100 = 0.05 m; the mean of 200 is within 0.011 m at 3 sigma.
        assert!(mean.abs() < 0.011, "mean overshoot {mean}");
    }

    #[test]
    fn a_turn_on_the_spot_overturns_by_the_slip() {
        let mut odo = WheelOdometry::new(1, 0, PlanarPose::default(), OdometryNoise::default());
        for _ in 0..100 {
            odo.step(0.0, 0.01, 0.1);
        }
        let expected = 1.0 / 0.9;
        assert!((odo.estimate().heading_rad - expected).abs() < 0.05, "{:?}", odo.estimate());
        assert_eq!((odo.estimate().x_m, odo.estimate().y_m), (0.0, 0.0));
    }
}
