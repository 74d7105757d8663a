//! One rover's instruments, stepped with its body every tick: IMU, wheel
//! odometry (with the slip error the physics made), sun sensor and beacon
//! receiver, all seeded from (mission seed, lockstep index).

use protocol::messages::Pose;
use protocol::wire::BeaconFix;

use crate::sensors::{
    Beacon, BeaconNoise, BeaconReading, BeaconSensor, BodyMotion, Imu, ImuNoise, ImuReading, OdometryNoise, PlanarPose,
    SunSensor, WheelOdometry,
};
use crate::sol::SunState;
use crate::terrain::Terrain;

/// Beacons a tick reports, nearest first.
pub const MAX_BEACON_FIXES: usize = 4;

pub struct Instruments {
    imu: Imu,
    odometry: WheelOdometry,
    sun: SunSensor,
    beacons: BeaconSensor,
    readings: Vec<BeaconReading>,
    pub imu_now: ImuReading,
    pub sun_heading_rad: Option<f64>,
}

/// What the body did this tick.
pub struct Motion {
    pub x_m: f64,
    pub y_m: f64,
    pub heading_rad: f64,
    pub moved_m: f64,
    pub turned_rad: f64,
    pub slip: f64,
    pub speed_mps: f64,
}

impl Instruments {
    pub fn new(mission_seed: u64, index: u8, start: PlanarPose) -> Self {
        Self {
            imu: Imu::new(mission_seed, index, ImuNoise::default()),
            odometry: WheelOdometry::new(mission_seed, index, start, OdometryNoise::default()),
            sun: SunSensor::new(mission_seed, index),
            beacons: BeaconSensor::new(mission_seed, index, BeaconNoise::default()),
            readings: Vec::with_capacity(16),
            imu_now: ImuReading::default(),
            sun_heading_rad: None,
        }
    }

    pub fn step(&mut self, dt_s: f64, m: &Motion, terrain: &Terrain, sun: &SunState, beacons: &[Beacon]) {
        let [gx, gy] = terrain.gradient(m.x_m, m.y_m);
        let (sin, cos) = m.heading_rad.sin_cos();
        // Uphill ahead is nose up; ground falling away to the right is right side down.
        let pitch_rad = (gx * sin + gy * cos).atan();
        let roll_rad = (-(gx * cos - gy * sin)).atan();
        let motion = BodyMotion { speed_mps: m.speed_mps, yaw_rate_radps: m.turned_rad / dt_s, pitch_rad, roll_rad };
        self.imu_now = self.imu.step(dt_s, &motion);
        self.odometry.step(m.moved_m, m.turned_rad, m.slip);
        self.sun_heading_rad = self.sun.read(sun.azimuth_rad, sun.elevation_rad, m.heading_rad);
        self.readings.clear();
        self.beacons.read(m.x_m, m.y_m, m.heading_rad, beacons, &mut self.readings);
        self.readings.sort_by(|a, b| a.range_m.total_cmp(&b.range_m));
    }

    /// The pose the wheels believe in.
    pub fn odometry_pose(&self) -> Pose {
        let p = self.odometry.estimate();
        Pose { x_m: p.x_m as f32, y_m: p.y_m as f32, heading_rad: p.heading_rad as f32 }
    }

    pub fn beacon_fixes(&self) -> [Option<BeaconFix>; MAX_BEACON_FIXES] {
        let mut out = [None; MAX_BEACON_FIXES];
        for (slot, r) in out.iter_mut().zip(&self.readings) {
            *slot = Some(BeaconFix { beacon: r.id, range_m: r.range_m as f32, bearing_rad: r.bearing_rad as f32 });
        }
        out
    }
}
