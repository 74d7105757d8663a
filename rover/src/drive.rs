//! Search geometry: distances to points and the scout's spiral of waypoints
//! through a hint circle. Motion itself is the FFH's ([`crate::brain`]).

use protocol::messages::Pose;
use protocol::wire::{CacheHint, CrudeBrief};

/// Distance from `pose` to a point.
pub fn distance(pose: Pose, x_m: f32, y_m: f32) -> f32 {
    (x_m - pose.x_m).hypot(y_m - pose.y_m)
}

/// The scout's search of a hint circle: an Archimedean spiral out from
/// (x, y), its turns `spacing` apart, to `radius`, with a waypoint every
/// `spacing` along it. The cache lies in the circle, uniformly, so the
/// route covers the disc and nothing past it (a square spiral's corners add
/// two fifths to the drive), nearest the centre first. A waypoint every
/// spacing keeps the rover on its sweep: a rock or rough ground that bends
/// it off heals at the next one, and a waypoint given up as stuck costs one
/// step of the spiral, not a leg cut short across the circle.
pub fn spiral(x_m: f32, y_m: f32, spacing: f32, radius: f32) -> Vec<(f32, f32)> {
    let mut points = vec![(x_m, y_m)];
    if !(spacing > 0.0 && radius.is_finite()) {
        return points;
    }
    // r = b θ: one turn outward per spacing.
    let b = spacing / std::f32::consts::TAU;
    // Half a turn out: the centre's own waypoint sees the first half spacing round.
    let mut theta = std::f32::consts::PI;
    loop {
        // One spacing of arc, ds = √(r² + b²) dθ, with r taken halfway along the step.
        let mut step = spacing / (b * theta).hypot(b);
        for _ in 0..3 {
            step = spacing / (b * (theta + 0.5 * step)).hypot(b);
        }
        theta += step;
        let r = b * theta;
        if r > radius {
            return points;
        }
        points.push((x_m + r * theta.sin(), y_m + r * theta.cos()));
    }
}

/// Distances at which the crude map is read ahead in each compass direction.
const ROUGH_LOOKAHEAD_M: [f32; 2] = [4.0, 8.0];

/// How rough the ground ahead is in each of the eight compass directions
/// (bin k at k × 45° clockwise from north): the share of the crude map's
/// cells read ahead that are labelled `rough_label` or more (0, ½ or 1).
/// The crude map is what every rover is handed at landing.
pub fn rough_ahead(crude: &CrudeBrief, pose: Pose, rough_label: u8) -> [f32; 8] {
    let mut out = [0.0; 8];
    let share = 1.0 / ROUGH_LOOKAHEAD_M.len() as f32;
    for (k, o) in out.iter_mut().enumerate() {
        let (sin, cos) = (k as f32 * std::f32::consts::FRAC_PI_4).sin_cos();
        for d in ROUGH_LOOKAHEAD_M {
            if crude.label(pose.x_m + d * sin, pose.y_m + d * cos) >= rough_label {
                *o += share;
            }
        }
    }
    out
}

/// Which open site to search next from `from`: the nearest, or with `away`
/// (where another searcher is), the one farthest from it. Ties: the lower index.
pub fn next_site(
    hints: &[CacheHint],
    open: impl Fn(usize) -> bool,
    from: (f32, f32),
    away: Option<(f32, f32)>,
) -> Option<usize> {
    let d = |h: &CacheHint, p: (f32, f32)| (h.x_m - p.0).hypot(h.y_m - p.1);
    let score = |h: &CacheHint| match away {
        Some(a) => -d(h, a),
        None => d(h, from),
    };
    let mut best: Option<(usize, f32)> = None;
    for (i, h) in hints.iter().enumerate().filter(|(i, _)| open(*i)) {
        let s = score(h);
        if best.is_none_or(|(_, b)| s < b) {
            best = Some((i, s));
        }
    }
    best.map(|(i, _)| i)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hint(x_m: f32, y_m: f32) -> CacheHint {
        CacheHint { cache: 0, x_m, y_m, radius_m: 200.0 }
    }

    #[test]
    fn the_nearest_open_site_or_the_one_farthest_from_the_other_searcher() {
        let hints = [hint(0.0, 100.0), hint(0.0, 10.0), hint(0.0, -50.0)];
        assert_eq!(next_site(&hints, |_| true, (0.0, 0.0), None), Some(1));
        assert_eq!(next_site(&hints, |i| i != 1, (0.0, 0.0), None), Some(2));
        assert_eq!(next_site(&hints, |_| true, (0.0, 0.0), Some((0.0, 90.0))), Some(2));
        assert_eq!(next_site(&hints, |_| false, (0.0, 0.0), None), None);
    }

    #[test]
    fn rough_ahead_reads_the_crude_map_in_each_direction() {
        // 4 × 4 cells of 5 m; the column x in 10..15 m is rough.
        let mut labels = vec![0u8; 8];
        for row in 0..4 {
            // Two labels a byte, low nibble first (see CrudeBrief::label).
            labels[row * 2 + 1] = 7;
        }
        let crude = CrudeBrief { cols: 4, rows: 4, cell_m: 5.0, labels };
        let pose = Pose { x_m: 7.5, y_m: 7.5, heading_rad: 0.0 };
        let r = rough_ahead(&crude, pose, 5);
        assert_eq!(r[2], 0.5, "east: 4 m is rough, 8 m is past it: {r:?}");
        assert_eq!(r[6], 0.0, "west is smooth: {r:?}");
    }

    #[test]
    fn the_spiral_starts_at_the_centre_and_covers_the_circle_only() {
        let (spacing, radius) = (16.0, 200.0);
        let s = spiral(10.0, 20.0, spacing, radius);
        assert_eq!(s[0], (10.0, 20.0));
        let far = s.iter().map(|&(x, y)| (x - 10.0).hypot(y - 20.0)).fold(0.0, f32::max);
        assert!((radius - spacing..=radius).contains(&far), "reaches {far}");
        // Consecutive waypoints at most one spacing apart.
        for w in s.windows(2) {
            assert!((w[1].0 - w[0].0).hypot(w[1].1 - w[0].1) <= spacing + 1e-3, "{w:?}");
        }
        // Every point of the circle is within the camera's reach (half a spacing, and a margin) of a waypoint.
        for k in 0..400 {
            let (a, r) = (k as f32 * 0.77, radius * ((k % 20) as f32 / 19.0).sqrt());
            let (cx, cy) = (10.0 + r * a.sin(), 20.0 + r * a.cos());
            let near = s.iter().map(|&(x, y)| (x - cx).hypot(y - cy)).fold(f32::INFINITY, f32::min);
            assert!(near <= spacing, "({cx}, {cy}) is {near} m from the route");
        }
        // About the disc's area over the spacing: no more ground driven than the sweep needs.
        let length: f32 = s.windows(2).map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1)).sum();
        let sweep = std::f32::consts::PI * radius * radius / spacing;
        assert!((0.9 * sweep..1.1 * sweep).contains(&length), "{length} for {sweep}");
    }
}
