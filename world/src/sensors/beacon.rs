//! Beacon receiver: range and bearing to the beacons the scout has
//! deployed at caches, within radio range (the paper's last 200 m).

use super::noise::{Noise, NoiseStream};
use super::wrap_angle;

/// Beacons farther than this are not heard.
pub const BEACON_RANGE_M: f64 = 200.0;

/// A deployed beacon, in the zone frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Beacon {
    /// The cache it marks.
    pub id: u8,
    pub x_m: f64,
    pub y_m: f64,
}

/// One beacon as the receiver measures it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeaconReading {
    pub id: u8,
    pub range_m: f64,
    /// Relative to the rover's heading, clockwise positive, in (−π, π].
    pub bearing_rad: f64,
}

/// Measurement noise of the receiver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeaconNoise {
    pub range_sigma_m: f64,
    /// Extra range noise, a fraction of the range.
    pub range_sigma_fraction: f64,
    pub bearing_sigma_rad: f64,
}

impl Default for BeaconNoise {
    /// 0.5 m + 1 % in range, 2° in bearing.
    fn default() -> Self {
        Self { range_sigma_m: 0.5, range_sigma_fraction: 0.01, bearing_sigma_rad: 2f64.to_radians() }
    }
}

#[derive(Clone, Debug)]
pub struct BeaconSensor {
    noise: Noise,
    spec: BeaconNoise,
}

impl BeaconSensor {
    pub fn new(mission_seed: u64, rover_index: u8, spec: BeaconNoise) -> Self {
        Self { noise: Noise::new(mission_seed, rover_index, NoiseStream::Beacon), spec }
    }

    /// Appends to `out` a reading of every beacon within [`BEACON_RANGE_M`] of
    /// a rover at (x, y) heading `heading_rad`, in the order of `beacons`.
    pub fn read(&mut self, x_m: f64, y_m: f64, heading_rad: f64, beacons: &[Beacon], out: &mut Vec<BeaconReading>) {
        for beacon in beacons {
            let (dx, dy) = (beacon.x_m - x_m, beacon.y_m - y_m);
            let range = dx.hypot(dy);
            if range > BEACON_RANGE_M {
                continue;
            }
            let range_sigma = self.spec.range_sigma_m + self.spec.range_sigma_fraction * range;
            let range_m = (range + self.noise.gaussian(range_sigma)).max(0.0);
            let bearing = dx.atan2(dy) - heading_rad + self.noise.gaussian(self.spec.bearing_sigma_rad);
            out.push(BeaconReading { id: beacon.id, range_m, bearing_rad: wrap_angle(bearing) });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BEACONS: [Beacon; 3] = [
        Beacon { id: 0, x_m: 150.0, y_m: 100.0 },
        Beacon { id: 1, x_m: 100.0, y_m: 400.0 },
        Beacon { id: 2, x_m: 50.0, y_m: 50.0 },
    ];

    #[test]
    fn only_beacons_in_range_are_heard() {
        let mut sensor = BeaconSensor::new(1, 0, BeaconNoise::default());
        let mut out = Vec::new();
        sensor.read(100.0, 100.0, 0.0, &BEACONS, &mut out);
        assert_eq!(out.iter().map(|r| r.id).collect::<Vec<_>>(), vec![0, 2]);
    }

    #[test]
    fn readings_are_seeded_and_unbiased() {
        let run = |seed| {
            let mut sensor = BeaconSensor::new(seed, 4, BeaconNoise::default());
            let mut out = Vec::new();
            for _ in 0..20_000 {
                // Rover heading east: the beacon 50 m east is dead ahead.
                sensor.read(100.0, 100.0, std::f64::consts::FRAC_PI_2, &BEACONS[..1], &mut out);
            }
            out
        };
        let a = run(8);
        assert_eq!(a, run(8));
        assert_ne!(a, run(9));
        let n = a.len() as f64;
        let range = a.iter().map(|r| r.range_m).sum::<f64>() / n;
        let bearing = a.iter().map(|r| r.bearing_rad).sum::<f64>() / n;
        assert!((range - 50.0).abs() < 0.02, "range {range}");
        assert!(bearing.abs() < 1e-3, "bearing {bearing}");
    }
}
