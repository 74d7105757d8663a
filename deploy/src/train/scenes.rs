//! Training pairs: stereo images rendered by the world's cameras at poses
//! chosen so the six visual classes come out about equally often, each
//! labelled by the ground truth (the terrain's rocks, the caches placed).
//!
//! The labelling rule, in the rover's frame at the pose (bearing b to the
//! right of the heading, distance d from the pair's centre):
//! - an *obstacle* is a rock that looms: seen from the cameras' mount height
//!   c, it rises at least [`LOOM_DEG`] from its base to its top at its near
//!   edge n = d − r, i.e. atan(c/n) − atan((c − height)/n) ≥ 15°. The paper
//!   turns "only when its field of view has the vector of wavelet
//!   coefficients that indicate looming of an obstacle large enough to need
//!   avoidance behavior" (§4). A rule on height and distance apart (taller
//!   than the 200 mm clearance within 2.5 m) asks the images for what their
//!   pixels cannot tell from 0.3 m up: a 0.1 m rock at 1 m and a 0.25 m rock
//!   at 2 m are the same few rows. Under it no classifier we tried recalled
//!   more than 0.65 of fresh pairs, linear ones on raw pixels and 3,000
//!   training pairs included; the map reached 0.40;
//! - its footprint covers the bearings b ± asin(r/d); the view is split into
//!   the left field (−55°..−15°), the centre (−15°..15°) and the right field
//!   (15°..55°), and an obstacle blocks each part its bearings overlap;
//! - *goal*: a cache within the 10 m visual-guidance range and within ±55°
//!   that shows in the pair: drawing it changes at least 12 pixels of one
//!   image. A cache the rocks hide is not in view; the pair is labelled as
//!   if it were not there. The goal wins over obstacles: it is what the
//!   rover steers by. The paper's Fig. 6, a cache partly hidden by rocks on
//!   the right, gave "turn left" 0.49 and "goal" 0.39, so the two are close
//!   there;
//! - otherwise *total occlusion* when both fields are blocked; *left-field
//!   occluded* when the left field is blocked (centre or not) and the right
//!   is free, *right-field occluded* likewise; *centered* when only the
//!   centre is blocked, both sides passable (so: pick either direction);
//!   *clear* when nothing is blocked.
//!
//! *Centered* is rare under this rule (1 or 2 pairs in 500): a dome that
//! looms 30° from the mast is too wide to stay within the centre's 30°.
//!
//! Training and held-out pairs are both drawn from poses whose label is the
//! same with the looming angle halved or doubled (see `unambiguous`).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rover::fsofm::Action;
use world::sensors::{ObjectKind, SceneObject};
use world::terrain::{Rock, Terrain};
use world::view::Cameras;

/// How far a rock must rise in the view, base to top, to be an obstacle.
pub const LOOM_DEG: f64 = 15.0;
/// A pose is kept when its label is the same with [`LOOM_DEG`] divided and multiplied by this.
const LOOM_MARGIN: f64 = 2.0;
/// Where rocks are looked up: no rock farther loom that much from the mast (a 2 m boulder at 12 m: 9°).
const LOOM_REACH_M: f64 = 12.0;
/// Reach of visual guidance to a cache.
pub const GOAL_RANGE_M: f64 = 10.0;
/// How far a training scene's cache is placed: its last metres, where the
/// 0.3 m cache is 4–15 pixels wide (at 10 m it is 2).
const GOAL_PLACED_M: (f64, f64) = (1.2, 4.2);
/// How far ahead of the rover the recipes put the near edge of their rock, at most.
const RECIPE_AHEAD_M: f64 = 2.5;
/// Draws of a recipe's pose before the truth is taken as it comes.
const DRAWS: usize = 400;
/// Pixels of one image a cache must cover to be in view: a 3 × 4 patch (whole, a cache at 4 m covers about 80).
const CACHE_SEEN_PX: usize = 12;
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

impl Shot {
    fn without_caches(&self) -> Shot {
        Shot { caches: Vec::new(), ..*self }
    }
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
    /// class comes up, up to [`DRAWS`] times; with 80 the held-out set had 26 clear pairs), labelled by the truth.
    pub fn pair(&mut self, i: usize, rng: &mut ChaCha8Rng) -> Pair {
        // Draw again (cheap: no rendering, but for a goal's visibility) until the truth agrees with the
        // recipe, a bounded number of times.
        let want = Action::ALL[i % 6];
        let mut shot = self.shot(want, rng);
        for _ in 0..DRAWS {
            if self.unambiguous(&shot) == Some(want) && (want != Action::Goal || self.draw(&shot)) {
                break;
            }
            shot = self.shot(want, rng);
        }
        self.render(&shot)
    }

    fn render(&mut self, shot: &Shot) -> Pair {
        // A cache the rocks hide entirely leaves the picture as it would be without it: labelled without it.
        let label = if self.draw(shot) { self.label(shot) } else { self.label(&shot.without_caches()) };
        Pair { label, stereo: self.cameras.stereo_image.clone() }
    }

    /// Draws the shot's pair, and says whether a cache of it shows there: at least
    /// [`CACHE_SEEN_PX`] pixels of either image change when the caches are drawn
    /// (so a shot with caches is drawn twice, without them first).
    fn draw(&mut self, shot: &Shot) -> bool {
        self.cameras.render(&self.terrain, shot.x, shot.y, shot.heading, &[], false);
        if shot.caches.is_empty() {
            return false;
        }
        let bare = self.cameras.stereo_image.clone();
        self.cameras.render(&self.terrain, shot.x, shot.y, shot.heading, &shot.caches, false);
        let half = bare.len() / 2;
        let changed = |r: std::ops::Range<usize>| {
            bare[r.clone()].iter().zip(&self.cameras.stereo_image[r]).filter(|(a, b)| a.abs_diff(**b) > 4).count()
        };
        changed(0..half).max(changed(half..bare.len())) >= CACHE_SEEN_PX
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
                let d = between(rng, r + 0.5, r + RECIPE_AHEAD_M - 0.2);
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
                let d = between(rng, d_min, (d_min + 1.0).max(r + RECIPE_AHEAD_M - 0.1).max(d_min + 0.01));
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
                let (near, far) = GOAL_PLACED_M;
                let dist = near + (far - near) * rng.gen::<f64>().powf(1.5);
                let (s, c) = (heading + between(rng, deg(-40.0), deg(40.0))).sin_cos();
                (x, y, vec![cache(x + dist * s, y + dist * c)])
            }
        };
        Shot { x, y, heading, caches }
    }

    /// The class of a shot when the rule gives it whatever the looming angle
    /// (half to twice [`LOOM_DEG`]): poses far from the rule's boundaries,
    /// where a rock that just looms looks like one that just does not.
    /// Training on them teaches the classes, not the boundary noise.
    fn unambiguous(&mut self, shot: &Shot) -> Option<Action> {
        let loom = LOOM_DEG.to_radians();
        let strict = self.label_with(shot, loom / LOOM_MARGIN);
        (strict == self.label_with(shot, loom * LOOM_MARGIN)).then_some(strict)
    }

    /// The class the truth gives a shot (the rule at the top of this file).
    fn label(&mut self, shot: &Shot) -> Action {
        self.label_with(shot, LOOM_DEG.to_radians())
    }

    fn label_with(&mut self, shot: &Shot, loom_rad: f64) -> Action {
        let (sin, cos) = shot.heading.sin_cos();
        let to_view = |px: f64, py: f64| {
            let (dx, dy) = (px - shot.x, py - shot.y);
            (dx * sin + dy * cos, dx * cos - dy * sin)
        };
        let cache_in_view = shot.caches.iter().any(|c| {
            let (depth, lateral) = to_view(c.x_m, c.y_m);
            depth > 0.0 && depth.hypot(lateral) <= GOAL_RANGE_M && lateral.atan2(depth).abs() <= FIELD_DEG.to_radians()
        });
        if cache_in_view {
            return Action::Goal;
        }
        let reach = LOOM_REACH_M;
        self.near.clear();
        self.terrain.rocks_in(shot.x - reach, shot.y - reach, shot.x + reach, shot.y + reach, &mut self.near);
        let mast = self.cameras.stereo_model.mount_height_m;
        let (mut left, mut centre, mut right) = (false, false, false);
        let (c, f) = (CENTRE_DEG.to_radians(), FIELD_DEG.to_radians());
        for rock in &self.near {
            let (depth, lateral) = to_view(rock.x_m, rock.y_m);
            let (d, r) = (depth.hypot(lateral), rock.diameter_m / 2.0);
            // Rise in the view at the near edge (a rock the rover stands in looms whatever its height).
            let near = (d - r).max(0.05);
            let rise = (mast / near).atan() - ((mast - rock.height_m) / near).atan();
            if rise < loom_rad || depth + r <= 0.0 {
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rover::model::Model;
    use rover::vision::Vision;

    fn paper_scenes() -> Scenes {
        let (config, _) = crate::fleet_config::load_file(None).expect("the built-in config");
        Scenes::new(Terrain::new(&config.terrain).expect("the paper's terrain"), &config.rover)
    }

    /// A scene like the paper's Fig. 6, drawn afresh (no training or
    /// held-out pose): a rock looming in the right field, a cache a metre or
    /// two behind its left edge, so partly hidden by it.
    fn fig6_shot(scenes: &Scenes, rng: &mut ChaCha8Rng) -> Shot {
        let rock = scenes.big_rocks[rng.gen_range(0..scenes.big_rocks.len())];
        let r = rock.diameter_m / 2.0;
        let heading = between(rng, 0.0, std::f64::consts::TAU);
        let d = r + between(rng, 0.5, 1.0);
        let b = between(rng, 25f64.to_radians(), 40f64.to_radians());
        let (s, c) = (heading + b).sin_cos();
        let (x, y) = (rock.x_m - d * s, rock.y_m - d * c);
        // Behind the rock, on the ray past its left edge.
        let edge = b - (r / d).asin() + 2f64.to_radians();
        let behind = d + between(rng, 1.0, 2.0);
        let (s, c) = (heading + edge).sin_cos();
        Shot { x, y, heading, caches: vec![cache(x + behind * s, y + behind * c)] }
    }

    /// The paper's Fig. 6: a pair not in the training set, "a cache container
    /// that is partially hidden by rocks on the right-hand side", ranked
    /// turn left (0.49) then goal (0.39).
    #[test]
    fn a_cache_partly_hidden_by_rocks_on_the_right_calls_for_a_left_turn_and_the_goal() {
        let mut scenes = paper_scenes();
        let model = Model::embedded_default();
        let mut vision = Vision::new(&model.vision);
        let mut v = vec![0f32; vision.vector_len()];
        let (w, h) = scenes.image_size();
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let (mut seen, mut top_two) = (0, 0);
        while seen < 40 {
            let shot = fig6_shot(&scenes, &mut rng);
            // The scene without its cache is a left turn (with it, the rule says goal).
            let without = shot.without_caches();
            if scenes.label(&without) != Action::TurnLeft || scenes.label(&shot) != Action::Goal {
                continue;
            }
            seen += 1;
            vision.features(&scenes.render(&shot).stereo, w, h, &mut v);
            let u = model.map.recall(&v);
            let mut order: Vec<usize> = (0..6).collect();
            order.sort_by(|&a, &b| u[b].total_cmp(&u[a]));
            let mut two = [order[0], order[1]];
            two.sort_unstable();
            if two == [Action::TurnLeft.index(), Action::Goal.index()] {
                top_two += 1;
            }
        }
        // The committed model: 19 of 40 (`rover/models/default.bsom`, seed 1).
        // The paper shows one such pair; a share is what a fresh draw can promise.
        assert!(top_two >= 15, "{top_two} of 40 Fig. 6 scenes with turn left and goal the two largest memberships");
    }
}
