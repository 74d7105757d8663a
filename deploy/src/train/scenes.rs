//! Training pairs: stereo images rendered by the world's cameras at poses
//! chosen so the six visual classes come out about equally often, each
//! labelled by the ground truth (the terrain's rocks, the caches placed).
//!
//! The labelling rule, in the rover's frame at the pose (bearing b to the
//! right of the heading, distance from the pair's centre):
//! - an *obstacle* is a rock taller than the 200 mm clearance whose near edge
//!   lies within the 2.5 m look-ahead, ahead of the rover;
//! - its footprint covers the bearings b ± asin(r/d); the view is split into
//!   the left field (−55°..−15°), the centre (−15°..15°) and the right field
//!   (15°..55°), and an obstacle blocks each part its bearings overlap;
//! - *goal*: a cache within the 10 m visual-guidance range and within ±55°
//!   (it wins over obstacles: the goal is what the rover steers by);
//! - otherwise *total occlusion* when both fields are blocked; *left-field
//!   occluded* when the left field is blocked (centre or not) and the right
//!   is free, *right-field occluded* likewise; *centered* when only the
//!   centre is blocked, both sides passable (so: pick either direction);
//!   *clear* when nothing is blocked.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rover::fsofm::Action;
use world::sensors::{ObjectKind, SceneObject};
use world::terrain::{Rock, Terrain};
use world::view::Cameras;

/// Ground clearance: taller rocks are obstacles.
pub const CLEARANCE_M: f64 = 0.2;
/// How far ahead an obstacle's near edge must be to count.
pub const LOOK_AHEAD_M: f64 = 2.5;
/// Reach of visual guidance to a cache.
pub const GOAL_RANGE_M: f64 = 10.0;
/// Half-width of the centre of the view.
const CENTRE_DEG: f64 = 15.0;
/// Outer edge of the left and right fields.
const FIELD_DEG: f64 = 55.0;

/// Where the poses are drawn: a square of the zone around its centre.
const REGION_HALF_M: f64 = 60.0;

/// A labelled stereo pair.
pub struct Pair {
    pub label: Action,
    pub stereo: Vec<u8>,
}

/// The pose of one picture and the caches placed for it.
struct Shot {
    x: f64,
    y: f64,
    heading: f64,
    caches: Vec<SceneObject>,
}

/// The terrain, its big rocks, and the cameras that render it.
pub struct Scenes {
    terrain: Terrain,
    big_rocks: Vec<Rock>,
    cameras: Cameras,
    near: Vec<Rock>,
    centre: (f64, f64),
}

impl Scenes {
    pub fn new(terrain: Terrain, rover: &protocol::config::RoverSection) -> Self {
        let c = terrain.size_m() / 2.0;
        let mut rocks = Vec::new();
        terrain.rocks_in(c - REGION_HALF_M, c - REGION_HALF_M, c + REGION_HALF_M, c + REGION_HALF_M, &mut rocks);
        rocks.retain(|r| r.diameter_m > 0.6 && r.height_m > 0.3);
        Self { terrain, big_rocks: rocks, cameras: Cameras::new(rover), near: Vec::new(), centre: (c, c) }
    }

    pub fn image_size(&self) -> (usize, usize) {
        (self.cameras.stereo_model.width, self.cameras.stereo_model.height)
    }

    /// The `i`-th pair of a stream: the recipe of class `i mod 6` (redrawn until an unambiguous pose of that
    /// class comes up, up to 80 times), labelled by the truth.
    pub fn pair(&mut self, i: usize, rng: &mut ChaCha8Rng) -> Pair {
        // Draw again (cheap: no rendering) until the truth agrees with the recipe, a bounded number of times.
        let want = Action::ALL[i % 6];
        let mut shot = self.shot(want, rng);
        for _ in 0..80 {
            if self.unambiguous(&shot) == Some(want) {
                break;
            }
            shot = self.shot(want, rng);
        }
        self.render(&shot)
    }

    fn render(&mut self, shot: &Shot) -> Pair {
        self.cameras.render(&self.terrain, shot.x, shot.y, shot.heading, &shot.caches, false);
        let label = self.label(shot);
        Pair { label, stereo: self.cameras.stereo_image.clone() }
    }

    fn shot(&self, want: Action, rng: &mut ChaCha8Rng) -> Shot {
        let heading = between(rng, 0.0, std::f64::consts::TAU);
        let (cx, cy) = self.centre;
        let random = |rng: &mut ChaCha8Rng| {
            (cx + between(rng, -REGION_HALF_M, REGION_HALF_M), cy + rng.gen_range(-REGION_HALF_M..REGION_HALF_M))
        };
        // The rover placed so that `rock` lies `d` away at bearing `b`.
        let facing = |rock: &Rock, d: f64, b: f64| {
            let (s, c) = (heading + b).sin_cos();
            (rock.x_m - d * s, rock.y_m - d * c)
        };
        // A zone without big rocks gets a stand-in one (its label then follows the truth: clear).
        let rock = if self.big_rocks.is_empty() {
            Rock { x_m: cx, y_m: cy, diameter_m: 0.5, height_m: 0.25 }
        } else {
            self.big_rocks[rng.gen_range(0..self.big_rocks.len())]
        };
        let r = rock.diameter_m / 2.0;
        let deg = f64::to_radians;
        let (x, y, caches) = match want {
            Action::Forward => {
                let (x, y) = random(rng);
                (x, y, Vec::new())
            }
            Action::TurnRight | Action::TurnLeft => {
                let d = between(rng, r + 0.5, r + LOOK_AHEAD_M - 0.2);
                let half = (r / d).asin();
                let b = between(rng, deg(CENTRE_DEG + 3.0) + half, deg(FIELD_DEG - 5.0)).max(deg(CENTRE_DEG) + half);
                let b = if want == Action::TurnRight { -b } else { b };
                let (x, y) = facing(&rock, d, b);
                (x, y, Vec::new())
            }
            Action::BackUp => {
                let d = (r / between(rng, deg(22.0), deg(45.0)).sin()).max(r + 0.35);
                let (x, y) = facing(&rock, d, between(rng, deg(-4.0), deg(4.0)));
                (x, y, Vec::new())
            }
            Action::EitherDirection => {
                let b = between(rng, deg(-4.0), deg(4.0));
                let room = deg(CENTRE_DEG - 2.0) - b.abs();
                let d_min = (r / room.sin()).max(r + 0.5);
                let d = between(rng, d_min, (d_min + 1.0).max(r + LOOK_AHEAD_M - 0.1).max(d_min + 0.01));
                let (x, y) = facing(&rock, d, b);
                (x, y, Vec::new())
            }
            Action::Goal => {
                // Half the caches are seen past a rock to one side, as in the paper's Fig. 6.
                let (x, y) = if rng.gen_bool(0.5) {
                    let d = between(rng, r + 0.6, r + 2.0);
                    let side = if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
                    facing(&rock, d, side * between(rng, deg(20.0), deg(45.0)))
                } else {
                    random(rng)
                };
                let dist = 1.2 + 8.6 * rng.gen::<f64>().powf(1.5);
                let (s, c) = (heading + between(rng, deg(-40.0), deg(40.0))).sin_cos();
                (x, y, vec![cache(x + dist * s, y + dist * c)])
            }
        };
        Shot { x, y, heading, caches }
    }

    /// The class of a shot when the rule gives it whatever the clearance
    /// (0.12–0.3 m) and the look-ahead (2–3 m): poses far from the rule's
    /// boundaries, where a rock just under the clearance looks like one just
    /// over it. Training on them teaches the classes, not the boundary noise.
    fn unambiguous(&mut self, shot: &Shot) -> Option<Action> {
        let strict = self.label_with(shot, 0.12, LOOK_AHEAD_M + 0.5);
        (strict == self.label_with(shot, 0.3, LOOK_AHEAD_M - 0.5)).then_some(strict)
    }

    /// The class the truth gives a shot (the rule at the top of this file).
    fn label(&mut self, shot: &Shot) -> Action {
        self.label_with(shot, CLEARANCE_M, LOOK_AHEAD_M)
    }

    fn label_with(&mut self, shot: &Shot, clearance_m: f64, look_ahead_m: f64) -> Action {
        let (sin, cos) = shot.heading.sin_cos();
        let to_view = |px: f64, py: f64| {
            let (dx, dy) = (px - shot.x, py - shot.y);
            (dx * sin + dy * cos, dx * cos - dy * sin)
        };
        for c in &shot.caches {
            let (depth, lateral) = to_view(c.x_m, c.y_m);
            if depth > 0.0
                && depth.hypot(lateral) <= GOAL_RANGE_M
                && lateral.atan2(depth).abs() <= FIELD_DEG.to_radians()
            {
                return Action::Goal;
            }
        }
        let reach = look_ahead_m + 1.6;
        self.near.clear();
        self.terrain.rocks_in(shot.x - reach, shot.y - reach, shot.x + reach, shot.y + reach, &mut self.near);
        let (mut left, mut centre, mut right) = (false, false, false);
        let (c, f) = (CENTRE_DEG.to_radians(), FIELD_DEG.to_radians());
        for rock in self.near.iter().filter(|r| r.height_m > clearance_m) {
            let (depth, lateral) = to_view(rock.x_m, rock.y_m);
            let (d, r) = (depth.hypot(lateral), rock.diameter_m / 2.0);
            if d - r > look_ahead_m || depth + r <= 0.0 {
                continue;
            }
            let (lo, hi) = if d <= r {
                (-f, f)
            } else {
                let (b, half) = (lateral.atan2(depth), (r / d).asin());
                (b - half, b + half)
            };
            left |= lo < -c && hi > -f;
            centre |= lo <= c && hi >= -c;
            right |= hi > c && lo < f;
        }
        match (left, centre, right) {
            (true, _, true) => Action::BackUp,
            (true, _, false) => Action::TurnRight,
            (false, _, true) => Action::TurnLeft,
            (false, true, false) => Action::EitherDirection,
            (false, false, false) => Action::Forward,
        }
    }
}

fn cache(x_m: f64, y_m: f64) -> SceneObject {
    SceneObject { x_m, y_m, radius_m: 0.15, height_m: 0.3, shade: 235, kind: ObjectKind::Cache }
}

/// A uniform draw from [lo, hi), or `lo` when the range is empty.
fn between(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    if hi > lo {
        rng.gen_range(lo..hi)
    } else {
        lo
    }
}
