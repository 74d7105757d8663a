//! A rover's body in the world: pose, motion, what it carries, its fate.
//!
//! PLACEHOLDER: replaced by "World: a Mars terrain and sensors faithful to the
//! literature" (unicycle on the heightfield, slip, falls). Until then a rover
//! moves as a unicycle on flat ground at the speed it asks for, capped.

use protocol::event::DeathCause;
use protocol::wire::DriveCommand;

/// Largest turn rate a rover can do, rad/s.
const MAX_TURN_RATE_RADPS: f64 = 0.6;
/// Simulated seconds between two points of the recorded path.
const PATH_SAMPLE_TICKS: u64 = 50;

#[derive(Debug, Clone)]
pub struct Body {
    pub x_m: f64,
    pub y_m: f64,
    /// Clockwise from north.
    pub heading_rad: f64,
    pub speed_mps: f64,
    pub carrying: Option<u8>,
    pub death: Option<(u64, DeathCause)>,
    pub distance_m: f64,
    /// Sampled positions, for map.png and the report.
    pub path: Vec<(f32, f32)>,
}

impl Body {
    pub fn new(x_m: f64, y_m: f64, heading_rad: f64) -> Self {
        Self {
            x_m,
            y_m,
            heading_rad,
            speed_mps: 0.0,
            carrying: None,
            death: None,
            distance_m: 0.0,
            path: vec![(x_m as f32, y_m as f32)],
        }
    }

    pub fn alive(&self) -> bool {
        self.death.is_none()
    }

    /// Moves for one tick of `dt_s` seconds, kept inside the zone.
    pub fn drive(&mut self, tick: u64, drive: DriveCommand, top_speed_mps: f64, dt_s: f64, size_m: f64) {
        if !self.alive() {
            self.speed_mps = 0.0;
            return;
        }
        let speed = f64::from(drive.speed_mps).clamp(-top_speed_mps, top_speed_mps);
        let turn = f64::from(drive.turn_rate_radps).clamp(-MAX_TURN_RATE_RADPS, MAX_TURN_RATE_RADPS);
        self.heading_rad = (self.heading_rad + turn * dt_s).rem_euclid(std::f64::consts::TAU);
        let (sin, cos) = self.heading_rad.sin_cos();
        let nx = (self.x_m + speed * dt_s * sin).clamp(0.0, size_m);
        let ny = (self.y_m + speed * dt_s * cos).clamp(0.0, size_m);
        self.distance_m += (nx - self.x_m).hypot(ny - self.y_m);
        self.x_m = nx;
        self.y_m = ny;
        self.speed_mps = speed;
        if tick.is_multiple_of(PATH_SAMPLE_TICKS) && speed != 0.0 {
            self.path.push((nx as f32, ny as f32));
        }
    }

    pub fn distance_to(&self, x_m: f64, y_m: f64) -> f64 {
        (self.x_m - x_m).hypot(self.y_m - y_m)
    }

    /// Bearing to a point relative to the heading, clockwise positive, in (−π, π].
    pub fn bearing_to(&self, x_m: f64, y_m: f64) -> f64 {
        let absolute = (x_m - self.x_m).atan2(y_m - self.y_m);
        let mut rel = absolute - self.heading_rad;
        while rel > std::f64::consts::PI {
            rel -= std::f64::consts::TAU;
        }
        while rel <= -std::f64::consts::PI {
            rel += std::f64::consts::TAU;
        }
        rel
    }
}
