//! What a rover senses, computed by the world from the truth: the stereo
//! pair and the goal camera rendered from the terrain, inertial sensors,
//! wheel odometry, the sun sensor and the beacon receiver. Pure and
//! deterministic: noise comes from per-rover seeded streams ([`noise`]), and
//! nothing here does I/O or allocates per tick once warmed up.
//!
//! - [`scene`]: the [`Scene`] trait the cameras look at (terrain + objects).
//! - [`camera`]: the optics ([`CameraModel`]: stereo pair, goal camera).
//! - [`Renderer`]: the heightfield column renderer (`render` samples the
//!   ground, `march` draws the rings a block of columns at a time, `objects`
//!   and `shapes` the objects).
//! - [`imu`], [`odometry`], [`sun`], [`beacon`]: the other sensors.

pub mod beacon;
pub mod camera;
pub mod imu;
mod march;
pub mod noise;
mod objects;
pub mod odometry;
mod render;
pub mod scene;
mod shapes;
pub mod sun;

pub use beacon::{Beacon, BeaconNoise, BeaconReading, BeaconSensor, BEACON_RANGE_M};
pub use camera::{CameraModel, ViewPose};
pub use imu::{Accelerometer, BodyMotion, Gyro, Imu, ImuNoise, ImuReading, MARS_GRAVITY_MPS2};
pub use noise::{Noise, NoiseStream};
pub use odometry::{OdometryNoise, PlanarPose, WheelOdometry};
pub use render::Renderer;
pub use scene::{FlatScene, ObjectKind, Scene, SceneObject};
pub use sun::SunSensor;

/// An angle brought into (−π, π].
pub fn wrap_angle(angle_rad: f64) -> f64 {
    let wrapped = angle_rad.rem_euclid(std::f64::consts::TAU);
    if wrapped > std::f64::consts::PI {
        wrapped - std::f64::consts::TAU
    } else {
        wrapped
    }
}
