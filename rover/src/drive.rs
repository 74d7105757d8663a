//! Going to a point: the one motor skill the placeholder controller has.
//!
//! PLACEHOLDER: replaced by "Rover brain: the paper's three levels" (the FFH
//! picks motion from vision and behaviours).

use protocol::messages::Pose;
use protocol::wire::DriveCommand;

/// Turn rate per radian of bearing error.
const TURN_GAIN: f32 = 1.2;
const MAX_TURN_RADPS: f32 = 0.5;
/// The paper's speed while turning.
const TURN_SPEED_MPS: f32 = 0.03;

/// Distance from `pose` to a point.
pub fn distance(pose: Pose, x_m: f32, y_m: f32) -> f32 {
    (x_m - pose.x_m).hypot(y_m - pose.y_m)
}

/// Steers toward (x, y): turn in place-ish when far off heading, else drive.
pub fn toward(pose: Pose, x_m: f32, y_m: f32, top_speed_mps: f32) -> DriveCommand {
    let d = distance(pose, x_m, y_m);
    let absolute = (x_m - pose.x_m).atan2(y_m - pose.y_m);
    let mut err = absolute - pose.heading_rad;
    while err > std::f32::consts::PI {
        err -= std::f32::consts::TAU;
    }
    while err < -std::f32::consts::PI {
        err += std::f32::consts::TAU;
    }
    let turn = (err * TURN_GAIN).clamp(-MAX_TURN_RADPS, MAX_TURN_RADPS);
    let speed = if err.abs() > 0.4 { TURN_SPEED_MPS } else { top_speed_mps.min(d.max(0.02)) };
    DriveCommand { speed_mps: speed, turn_rate_radps: turn }
}

/// A square spiral of waypoints around (x, y), legs growing by `spacing`,
/// out to `radius`: how the placeholder scout searches a hint circle.
pub fn spiral(x_m: f32, y_m: f32, spacing: f32, radius: f32) -> Vec<(f32, f32)> {
    let mut points = vec![(x_m, y_m)];
    let (mut px, mut py) = (x_m, y_m);
    let dirs = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)];
    let mut leg = spacing;
    let mut k = 0;
    while leg <= 2.0 * radius + spacing {
        for _ in 0..2 {
            let (dx, dy) = dirs[k % 4];
            px += dx * leg;
            py += dy * leg;
            points.push((px, py));
            k += 1;
        }
        leg += spacing;
    }
    points
}
