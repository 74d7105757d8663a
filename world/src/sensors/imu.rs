//! Inertial sensors: a 3-axis accelerometer and a yaw-rate gyro.
//!
//! Body frame: x forward, y left, z up. Attitude from the terrain: pitch
//! positive nose-up, roll positive right side down. Yaw rate is clockwise
//! positive, like headings.

use super::noise::{Noise, NoiseStream};

/// Surface gravity of Mars, m/s².
pub const MARS_GRAVITY_MPS2: f64 = 3.71;

/// The body's true motion at this tick, from the physics.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct BodyMotion {
    /// Forward speed along the body x axis.
    pub speed_mps: f64,
    /// Clockwise positive.
    pub yaw_rate_radps: f64,
    /// Nose-up positive.
    pub pitch_rad: f64,
    /// Right side down positive.
    pub roll_rad: f64,
}

/// Noise of the inertial sensors, per reading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuNoise {
    pub accel_sigma_mps2: f64,
    pub gyro_sigma_radps: f64,
    /// Spread of the gyro's constant bias, drawn once per rover.
    pub gyro_bias_sigma_radps: f64,
}

impl Default for ImuNoise {
    /// A MEMS-grade unit: 0.02 m/s² and 0.003 rad/s white noise, bias ~20°/h.
    fn default() -> Self {
        Self { accel_sigma_mps2: 0.02, gyro_sigma_radps: 0.003, gyro_bias_sigma_radps: 1e-4 }
    }
}

/// Specific force (what an accelerometer at rest on a slope feels: the
/// ground's push against gravity) plus the motion's acceleration, body frame.
pub fn specific_force_mps2(motion: &BodyMotion, forward_accel_mps2: f64) -> [f64; 3] {
    let g = MARS_GRAVITY_MPS2;
    let (sin_p, cos_p) = motion.pitch_rad.sin_cos();
    let (sin_r, cos_r) = motion.roll_rad.sin_cos();
    // Turning clockwise pulls toward the right: −y.
    let centripetal = -motion.speed_mps * motion.yaw_rate_radps;
    [forward_accel_mps2 + g * sin_p, centripetal + g * sin_r * cos_p, g * cos_r * cos_p]
}

/// 3-axis accelerometer.
#[derive(Clone, Debug)]
pub struct Accelerometer {
    noise: Noise,
    sigma_mps2: f64,
    last_speed_mps: Option<f64>,
}

impl Accelerometer {
    pub fn new(mission_seed: u64, rover_index: u8, sigma_mps2: f64) -> Self {
        Self {
            noise: Noise::new(mission_seed, rover_index, NoiseStream::Accelerometer),
            sigma_mps2,
            last_speed_mps: None,
        }
    }

    /// Reading after `dt_s` seconds of motion (forward acceleration from the change of speed), m/s².
    pub fn step(&mut self, dt_s: f64, motion: &BodyMotion) -> [f64; 3] {
        let accel = match self.last_speed_mps {
            Some(v) if dt_s > 0.0 => (motion.speed_mps - v) / dt_s,
            _ => 0.0,
        };
        self.last_speed_mps = Some(motion.speed_mps);
        specific_force_mps2(motion, accel).map(|a| a + self.noise.gaussian(self.sigma_mps2))
    }
}

/// Yaw-rate gyro with white noise and a constant per-rover bias.
#[derive(Clone, Debug)]
pub struct Gyro {
    noise: Noise,
    sigma_radps: f64,
    bias_radps: f64,
}

impl Gyro {
    pub fn new(mission_seed: u64, rover_index: u8, sigma_radps: f64, bias_sigma_radps: f64) -> Self {
        let mut noise = Noise::new(mission_seed, rover_index, NoiseStream::Gyro);
        let bias_radps = noise.gaussian(bias_sigma_radps);
        Self { noise, sigma_radps, bias_radps }
    }

    pub fn bias_radps(&self) -> f64 {
        self.bias_radps
    }

    /// Measured yaw rate, clockwise positive.
    pub fn read(&mut self, yaw_rate_radps: f64) -> f64 {
        yaw_rate_radps + self.bias_radps + self.noise.gaussian(self.sigma_radps)
    }
}

/// One inertial reading.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ImuReading {
    /// Body frame x forward, y left, z up.
    pub accel_mps2: [f64; 3],
    /// Clockwise positive.
    pub yaw_rate_radps: f64,
}

/// Accelerometer and gyro of one rover, stepped together.
#[derive(Clone, Debug)]
pub struct Imu {
    pub accelerometer: Accelerometer,
    pub gyro: Gyro,
}

impl Imu {
    pub fn new(mission_seed: u64, rover_index: u8, noise: ImuNoise) -> Self {
        Self {
            accelerometer: Accelerometer::new(mission_seed, rover_index, noise.accel_sigma_mps2),
            gyro: Gyro::new(mission_seed, rover_index, noise.gyro_sigma_radps, noise.gyro_bias_sigma_radps),
        }
    }

    pub fn step(&mut self, dt_s: f64, motion: &BodyMotion) -> ImuReading {
        ImuReading {
            accel_mps2: self.accelerometer.step(dt_s, motion),
            yaw_rate_radps: self.gyro.read(motion.yaw_rate_radps),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn at_rest_on_level_ground_the_accelerometer_feels_mars_gravity_up() {
        let f = specific_force_mps2(&BodyMotion::default(), 0.0);
        assert_eq!(f, [0.0, 0.0, MARS_GRAVITY_MPS2]);
    }

    #[test]
    fn tilt_turns_gravity_into_the_body_axes() {
        let nose_up = specific_force_mps2(&BodyMotion { pitch_rad: 0.3, ..BodyMotion::default() }, 0.0);
        assert!((nose_up[0] - MARS_GRAVITY_MPS2 * 0.3f64.sin()).abs() < 1e-12);
        let right_down = specific_force_mps2(&BodyMotion { roll_rad: 0.2, ..BodyMotion::default() }, 0.0);
        assert!(right_down[1] > 0.0 && right_down[0] == 0.0);
        let tilted = specific_force_mps2(&BodyMotion { pitch_rad: 0.3, roll_rad: -0.4, ..BodyMotion::default() }, 0.0);
        let norm = tilted.iter().map(|a| a * a).sum::<f64>().sqrt();
        assert!((norm - MARS_GRAVITY_MPS2).abs() < 1e-12);
    }

    #[test]
    fn accelerometer_sees_speeding_up_and_turning_and_is_unbiased() {
        let n = 20_000;
        let mean = |acc: &mut Accelerometer, motion: &dyn Fn(u32) -> BodyMotion| {
            let mut sum = [0.0; 3];
            for i in 0..=n {
                let r = acc.step(0.1, &motion(i));
                if i > 0 {
                    sum.iter_mut().zip(r).for_each(|(s, r)| *s += r);
                }
            }
            sum.map(|s| s / f64::from(n))
        };
        // Speeding up at 0.1 m/s².
        let mut acc = Accelerometer::new(3, 1, 0.02);
        let ramp = mean(&mut acc, &|i| BodyMotion { speed_mps: 0.01 * f64::from(i), ..BodyMotion::default() });
        assert!((ramp[0] - 0.1).abs() < 1e-3 && ramp[1].abs() < 1e-3, "{ramp:?}");
        assert!((ramp[2] - MARS_GRAVITY_MPS2).abs() < 1e-3, "{ramp:?}");
        // Turning right at 0.5 rad/s at 0.3 m/s pulls 0.15 m/s² to the right.
        let turn = mean(&mut acc, &|_| BodyMotion { speed_mps: 0.3, yaw_rate_radps: 0.5, ..BodyMotion::default() });
        assert!(turn[0].abs() < 1e-3 && (turn[1] + 0.15).abs() < 1e-3, "{turn:?}");
    }

    #[test]
    fn gyro_is_seeded_and_off_by_its_bias_only() {
        let read = |seed| {
            let mut g = Gyro::new(seed, 2, 0.003, 1e-4);
            ((0..50_000).map(|_| g.read(0.2)).sum::<f64>() / 50_000.0, g.bias_radps())
        };
        let (mean, bias) = read(11);
        assert_eq!(read(11), (mean, bias));
        assert_ne!(read(12).1, bias);
        assert!(bias != 0.0 && bias.abs() < 6e-4);
        assert!((mean - 0.2 - bias).abs() < 1e-4, "mean {mean} bias {bias}");
    }
}
