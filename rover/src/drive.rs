//! Search geometry: distances to points and the scout's spiral of waypoints
//! through a hint circle. Motion itself is the FFH's ([`crate::brain`]).

use protocol::messages::Pose;

/// Distance from `pose` to a point.
pub fn distance(pose: Pose, x_m: f32, y_m: f32) -> f32 {
    (x_m - pose.x_m).hypot(y_m - pose.y_m)
}

/// A square spiral of waypoints around (x, y), legs growing by `spacing`,
/// out to `radius`: how the scout searches a hint circle.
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
