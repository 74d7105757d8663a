//! Seeded sensor noise. Every sensor of every rover draws from its own
//! ChaCha8 stream, keyed by (mission seed, rover index, sensor), so a run is
//! reproducible and one sensor reading more or less never shifts another's.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Which sensor a noise stream belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoiseStream {
    Accelerometer = 1,
    Gyro = 2,
    Odometry = 3,
    Sun = 4,
    Beacon = 5,
}

/// Tag mixed into the seed so these streams never coincide with the world's other seeded draws.
const DOMAIN: &[u8; 8] = b"sensors1";

/// A source of seeded, zero-mean noise.
#[derive(Clone, Debug)]
pub struct Noise {
    rng: ChaCha8Rng,
    /// The second value of the last Box–Muller pair.
    spare: Option<f64>,
}

impl Noise {
    pub fn new(mission_seed: u64, rover_index: u8, stream: NoiseStream) -> Self {
        let mut seed = [0u8; 32];
        seed[..8].copy_from_slice(&mission_seed.to_le_bytes());
        seed[8] = rover_index;
        seed[16..24].copy_from_slice(DOMAIN);
        let mut rng = ChaCha8Rng::from_seed(seed);
        rng.set_stream(stream as u64);
        Self { rng, spare: None }
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.rng.gen::<f64>()
    }

    /// Standard normal (Box–Muller).
    pub fn standard_normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        let r = (-2.0 * u1.ln()).sqrt();
        let (sin, cos) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(r * sin);
        r * cos
    }

    /// Normal with mean 0 and standard deviation `sigma`.
    pub fn gaussian(&mut self, sigma: f64) -> f64 {
        sigma * self.standard_normal()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn draws(noise: &mut Noise, n: usize) -> Vec<f64> {
        (0..n).map(|_| noise.standard_normal()).collect()
    }

    #[test]
    fn same_key_same_noise_other_key_other_noise() {
        let a = draws(&mut Noise::new(7, 1, NoiseStream::Gyro), 16);
        assert_eq!(a, draws(&mut Noise::new(7, 1, NoiseStream::Gyro), 16));
        assert_ne!(a, draws(&mut Noise::new(8, 1, NoiseStream::Gyro), 16));
        assert_ne!(a, draws(&mut Noise::new(7, 2, NoiseStream::Gyro), 16));
        assert_ne!(a, draws(&mut Noise::new(7, 1, NoiseStream::Sun), 16));
    }

    #[test]
    fn gaussian_has_zero_mean_and_the_asked_spread() {
        let mut noise = Noise::new(42, 0, NoiseStream::Beacon);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| noise.gaussian(2.0)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.02, "mean {mean}");
        assert!((var.sqrt() - 2.0).abs() < 0.02, "sigma {}", var.sqrt());
    }
}
