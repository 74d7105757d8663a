//! The paper's three levels wired together for one rover: the stereo pair
//! goes through the wavelet level into the FSOFM (level 1–2, at the
//! perception rate), and the free-flow hierarchy (level 3) turns those
//! memberships, the goal and the rover's health into a motion every tick.
//!
//! Perception is the expensive part (a render in the world, a wavelet
//! transform and one FSOFM recall here), so the rover looks every
//! `brain.perception_period_s` while driving (5 s: one look per 1.5 m at top
//! speed) and every tick inside `brain.close_range_m` of a goal, and reuses
//! its last memberships in between; the FFH still steps every tick.

use protocol::clock::{tick_to_seconds, TICK_SECONDS};
use protocol::config::BrainSection;
use protocol::wire::{DriveCommand, Images, SensorFrame};

use crate::behaviors::{
    good_health, DaylightClock, Decision, Escape, EscapeInputs, FindCache, FindCacheInputs, Follow, FollowInputs,
    Ground,
};
use crate::fsofm::Fsofm;
use crate::model::Model;
use crate::vision::Vision;

/// What the FFH is told when the FSOFM is not steering: the view is clear.
const CLEAR_VIEW: [f32; 6] = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];

/// Turn rate per radian of heading error, and its limit.
const TURN_GAIN: f32 = 1.2;
const MAX_TURN_RADPS: f32 = 0.5;

/// Where the current task wants the rover to go.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// A place to pass through (a search waypoint, the lander): no crawl near it.
    Waypoint { x_m: f32, y_m: f32 },
    /// Cache `cache`: beacon guidance, then visual guidance and a 1 cm/s
    /// approach. The goal camera guides only when it sees this cache: a
    /// rover sent for one cache that steered to whichever lay nearest picked
    /// up another rover's cache and then waited at its own for ever.
    Cache { cache: u8, x_m: f32, y_m: f32 },
    /// Another rover to follow (Mataric's follow), from its last beacon.
    Leader { x_m: f32, y_m: f32 },
    /// Stand still.
    Stay,
}

/// One rover's brain: perception state and the behaviours.
pub struct Brain {
    vision: Vision,
    map: Fsofm,
    features: Vec<f32>,
    /// The FSOFM's answer to `last_pair` (Forward, TurnRight, TurnLeft,
    /// BackUp, EitherDirection, Goal), once `pending` is false.
    memberships: [f32; 6],
    /// Levels 1–2 of `last_pair` not run yet: they run when something reads
    /// the memberships (see [`Brain::memberships`]).
    pending: bool,
    /// The winning action at the controller's last [`Brain::note`], and the
    /// pair it was read from when that pair is no longer the last one.
    noted: Noted,
    noted_pair: Vec<u8>,
    find_cache: FindCache,
    follow: Follow,
    /// The bumper's escape legs, shared by both behaviours.
    escape: Escape,
    /// Speed of the last tick, to take the drive's own acceleration out of the tilt.
    last_speed_mps: f32,
    daylight: DaylightClock,
    period_ticks: u64,
    close_range_m: f32,
    /// PLACEHOLDER switch (`brain.vision_steering`, default off): until the
    /// FSOFM's held-out recall reaches the 90 % goal its memberships are not
    /// trusted to steer, and the FFH sees a clear view plus the bumper.
    vision_steering: bool,
    last_look: Option<u64>,
    best_goal_m: f32,
    last_target: Option<Target>,
    /// The stereo pair of the last look: its left image is the site view the
    /// scout sends, and a look at the same pair again (a rover held by a
    /// rock, turning on the spot) reuses the memberships it gave.
    last_pair: Vec<u8>,
    last_view_size: (u16, u16),
    /// Figures for the log: looks taken, and those that saw the last pair again.
    pub looks: u64,
    pub repeated_looks: u64,
}

impl Brain {
    pub fn new(model: Model, seed: u64, config: &BrainSection) -> Self {
        let vision = Vision::new(&model.vision);
        let features = vec![0.0; vision.vector_len()];
        Self {
            vision,
            map: model.map,
            features,
            memberships: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            pending: false,
            noted: Noted::Winner(0),
            noted_pair: Vec::new(),
            find_cache: FindCache::new(seed),
            follow: Follow::new(),
            escape: Escape::new(seed),
            last_speed_mps: 0.0,
            daylight: DaylightClock::default(),
            period_ticks: (config.perception_period_s / TICK_SECONDS).round().max(1.0) as u64,
            close_range_m: config.close_range_m as f32,
            vision_steering: config.vision_steering,
            last_look: None,
            best_goal_m: f32::INFINITY,
            last_target: None,
            last_pair: Vec::new(),
            last_view_size: (0, 0),
            looks: 0,
            repeated_looks: 0,
        }
    }

    /// The memberships of the last look, indexed like [`crate::fsofm::Action::ALL`].
    ///
    /// Levels 1–2 run here, on the first read after a look, not when the
    /// pair arrives. Why: they are a pure function of the pair, and while the
    /// FSOFM does not steer (`vision_steering` off) only a scout's landmarks
    /// read them; a retrieval rover that follows or fetches would spend
    /// two-thirds of a mission's perception on answers nobody reads. What is
    /// read is what an eager look would have given, bit for bit.
    pub fn memberships(&mut self) -> [f32; 6] {
        if self.pending {
            self.memberships = self.levels_one_and_two(false);
            self.pending = false;
        }
        self.memberships
    }

    /// The controller's obstacle landmarks (paper §3: an action change is a
    /// landmark): for a scout, the winning action now and at the last call,
    /// `(before, now)`; `None`, reading nothing, for a rover that does not scout.
    pub fn note(&mut self, scouting: bool) -> Option<(usize, usize)> {
        if !scouting {
            self.noted = Noted::Last;
            return None;
        }
        let now = winner(&self.memberships());
        let before = self.noted_winner();
        self.noted = Noted::Winner(now);
        Some((before, now))
    }

    /// The winning action at the last [`Self::note`] (for checkpoints).
    pub fn noted_winner(&mut self) -> usize {
        match self.noted {
            Noted::Winner(a) => a,
            Noted::Last => winner(&self.memberships()),
            // Only the features buffer is shared: the memberships held stay the last pair's.
            Noted::Kept => winner(&self.levels_one_and_two(true)),
        }
    }

    /// Wavelet and FSOFM recall of the last pair, or of the kept one.
    fn levels_one_and_two(&mut self, kept: bool) -> [f32; 6] {
        let (w, h) = (usize::from(self.last_view_size.0), usize::from(self.last_view_size.1));
        let pair = if kept { &self.noted_pair } else { &self.last_pair };
        self.vision.features(pair, w, h, &mut self.features);
        self.map.recall(&self.features)
    }

    /// A restored controller's last winning action.
    pub fn restore_noted(&mut self, action: usize) {
        self.noted = Noted::Winner(action);
    }

    /// Keeps the day's clock (also while asleep, so *Night* is right at dawn).
    pub fn observe_daylight(&mut self, tick: u64, daylight: bool) -> f32 {
        self.daylight.observe(tick_to_seconds(tick), daylight)
    }

    /// Level 1–2: the stereo pair that arrived this tick, if any.
    pub fn perceive(&mut self, images: Option<&Images<'_>>) {
        let Some(images) = images else { return };
        let (w, h) = (usize::from(images.width), usize::from(images.height));
        if images.stereo.len() != 2 * w * h || self.features.is_empty() {
            return;
        }
        self.looks += 1;
        // Levels 1–2 are pure functions of the pair: the same pair, the same memberships.
        if self.last_pair == images.stereo {
            self.repeated_looks += 1;
            return;
        }
        // The last note read the pair this one replaces: keep what it needs.
        if self.noted == Noted::Last {
            if self.pending {
                std::mem::swap(&mut self.last_pair, &mut self.noted_pair);
                self.noted = Noted::Kept;
            } else {
                self.noted = Noted::Winner(winner(&self.memberships));
            }
        }
        // Sized once, on the first look (twice with a kept pair); a copy of 64 KB per look.
        self.last_pair.resize(2 * w * h, 0);
        self.last_pair.copy_from_slice(images.stereo);
        self.last_view_size = (images.width, images.height);
        self.pending = true;
    }

    /// Whether to ask the world for a stereo pair this tick (it arrives next tick).
    ///
    /// `scouting`: the landmarks and the site views read what the rover sees.
    /// A rover that only follows or fetches looks only when its memberships
    /// steer (`vision_steering`): a pair nobody reads is a render the world
    /// would pay for nothing (rendering is the world's largest cost).
    pub fn wants_look(&mut self, tick: u64, moving: bool, scouting: bool, goal_m: Option<f32>) -> bool {
        if !moving || !(scouting || self.vision_steering) {
            return false;
        }
        let close = goal_m.is_some_and(|d| d <= self.close_range_m);
        let due = self.last_look.is_none_or(|t| tick >= t + self.period_ticks);
        if close || due {
            self.last_look = Some(tick);
            return true;
        }
        false
    }

    /// Level 3: one tick of motion toward `target`.
    /// `rocky`: the crude map rates the ground here rough (2 cm/s);
    /// `rough_ahead`: how rough it rates the ground ahead per compass bin.
    pub fn steer(
        &mut self,
        s: &SensorFrame,
        target: Target,
        night: f32,
        rocky: bool,
        rough_ahead: [f32; 8],
    ) -> (DriveCommand, Decision) {
        let pose = s.pose;
        if self.last_target.is_none_or(|t| !same_goal(t, target)) {
            self.find_cache.new_goal();
            self.best_goal_m = f32::INFINITY;
            self.last_target = Some(target);
        }
        let health = good_health(s.battery, s.internal_temp_c);
        let memberships = if self.vision_steering { self.memberships() } else { CLEAR_VIEW };
        let dt_s = TICK_SECONDS as f32;
        let tilt_rad = tilt_from_level(s.accel_mps2, (s.speed_mps - self.last_speed_mps) / dt_s);
        self.last_speed_mps = s.speed_mps;
        let escape_rad = match target_point(target) {
            Some((x_m, y_m)) => self.escape.step(&EscapeInputs {
                heading_rad: pose.heading_rad,
                goal_bearing_rad: Some(bearing_to(pose, x_m, y_m)),
                blocked: s.blocked,
                speed_mps: s.speed_mps,
                tilt_rad,
                dt_s,
            }),
            None => None,
        };
        self.escape.idle(dt_s);
        let ground = Ground { escape_rad, rough_ahead };
        let (bearing, distance, visual) = match target {
            Target::Stay => (None, None, false),
            Target::Waypoint { x_m, y_m } => (Some(bearing_to(pose, x_m, y_m)), None, false),
            Target::Cache { cache, x_m, y_m } => match s.goal.filter(|g| g.cache == cache) {
                Some(g) => (Some(pose.heading_rad + g.bearing_rad), Some(g.range_m), true),
                None => {
                    let d = (x_m - pose.x_m).hypot(y_m - pose.y_m);
                    (Some(bearing_to(pose, x_m, y_m)), Some(d), false)
                }
            },
            Target::Leader { x_m, y_m } => {
                let d = (x_m - pose.x_m).hypot(y_m - pose.y_m);
                let f = self.follow.step(&FollowInputs {
                    memberships,
                    heading_rad: pose.heading_rad,
                    leader_bearing_rad: Some(bearing_to(pose, x_m, y_m)),
                    leader_distance_m: Some(d),
                    rocky,
                    blocked: s.blocked,
                    ground,
                });
                let decision = Decision {
                    direction_rad: f.direction_rad,
                    speed_mps: f.speed_mps,
                    stop_at_goal: false,
                    action: crate::behaviors::FindCacheAction::Explore,
                    activation: 0.0,
                };
                return (motion(pose.heading_rad, decision.direction_rad, decision.speed_mps), decision);
            }
        };
        let progress = match distance.or_else(|| self.last_target.and_then(|t| target_distance(t, pose))) {
            Some(d) if d < self.best_goal_m - 0.05 => {
                self.best_goal_m = d;
                true
            }
            _ => false,
        };
        let decision = self.find_cache.step(&FindCacheInputs {
            memberships,
            heading_rad: pose.heading_rad,
            goal_bearing_rad: bearing,
            goal_distance_m: distance,
            visual_goal: visual,
            rocky,
            blocked: s.blocked,
            ground,
            night,
            good_health: health,
            dt_s,
            progress,
        });
        let speed = if target == Target::Stay { 0.0 } else { decision.speed_mps };
        (motion(pose.heading_rad, decision.direction_rad, speed), decision)
    }

    /// The last view, wavelet-compressed to `budget_bytes` (paper §5: the
    /// scout's views of a cache site), if the rover has looked at all.
    pub fn compressed_view(&self, budget_bytes: usize) -> Option<Vec<u8>> {
        let (w, h) = self.last_view_size;
        if self.last_pair.is_empty() {
            return None;
        }
        let left = &self.last_pair[..usize::from(w) * usize::from(h)];
        match protocol::codec::encode(left, w, h, budget_bytes) {
            Ok(bytes) => Some(bytes),
            Err(e) => {
                tracing::warn!(error = %e, "cannot compress the site view");
                None
            }
        }
    }

    /// Escape legs started since launch (for logs).
    pub fn escape_legs(&self) -> u64 {
        self.escape.legs
    }

    /// Seconds the approach has been stuck (the temporal penalty's count).
    pub fn stuck_s(&self) -> f32 {
        self.find_cache.approach_stuck_s()
    }
}

/// What [`Brain::note`] compares with: a winner already read, or the winner
/// of the last pair (`Last`) or of the kept one (`Kept`), read when needed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Noted {
    Winner(usize),
    Last,
    Kept,
}

/// The action of highest membership (ties: the last), as landmarks count it.
pub fn winner(m: &[f32; 6]) -> usize {
    (0..6).max_by(|&a, &b| m[a].total_cmp(&m[b])).unwrap_or(0)
}

fn same_goal(a: Target, b: Target) -> bool {
    match (a, b) {
        (Target::Leader { .. }, Target::Leader { .. }) => true,
        _ => a == b,
    }
}

fn target_point(t: Target) -> Option<(f32, f32)> {
    match t {
        Target::Waypoint { x_m, y_m } | Target::Cache { x_m, y_m, .. } | Target::Leader { x_m, y_m } => {
            Some((x_m, y_m))
        }
        Target::Stay => None,
    }
}

fn target_distance(t: Target, pose: protocol::messages::Pose) -> Option<f32> {
    target_point(t).map(|(x_m, y_m)| (x_m - pose.x_m).hypot(y_m - pose.y_m))
}

/// The body's tilt from level, radians, from the accelerometer's specific
/// force (forward, lateral, up) less the drive's own forward acceleration.
fn tilt_from_level(accel_mps2: [f32; 3], forward_accel_mps2: f32) -> f32 {
    let forward = accel_mps2[0] - if forward_accel_mps2.is_finite() { forward_accel_mps2 } else { 0.0 };
    let t = forward.hypot(accel_mps2[1]).atan2(accel_mps2[2]);
    if t.is_finite() {
        t
    } else {
        0.0
    }
}

/// World bearing from `pose` to a point, clockwise from north.
pub fn bearing_to(pose: protocol::messages::Pose, x_m: f32, y_m: f32) -> f32 {
    (x_m - pose.x_m).atan2(y_m - pose.y_m)
}

/// Wheels: turn toward `direction`, at `speed` (the FFH chose both).
fn motion(heading_rad: f32, direction_rad: f32, speed_mps: f32) -> DriveCommand {
    let mut err = direction_rad - heading_rad;
    err = (err + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI;
    DriveCommand { speed_mps, turn_rate_radps: (err * TURN_GAIN).clamp(-MAX_TURN_RADPS, MAX_TURN_RADPS) }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(seed: u32) -> Vec<u8> {
        // A ground gradient with a dark block (a "rock") whose place and size depend on `seed`.
        let (w, h) = (256usize, 128usize);
        let (cx, half, top) = (20 + 53 * (seed % 5), 10 + 18 * (seed % 3), 40 + 13 * (seed % 4));
        let mut px = vec![0u8; 2 * w * h];
        for (i, p) in px.iter_mut().enumerate() {
            let (x, y) = ((i % (w * h)) % w, (i % (w * h)) / w);
            let rock = (x as u32).abs_diff(cx) < half && y as u32 > top;
            let texture = ((x * 7 + y * 13) % 17) as u8;
            *p = if rock { 60 + texture } else { (170 + y / 3) as u8 + texture };
        }
        px
    }

    #[test]
    #[ignore = "prints the winners of the test pairs"]
    fn winners_of_the_test_pairs() {
        let mut b = Brain::new(Model::embedded_default(), 1, &BrainSection::default());
        for k in 0..30 {
            let p = pair(k);
            b.perceive(Some(&images(&p)));
            eprintln!("{k}: {}", winner(&b.memberships()));
        }
    }

    fn images(px: &[u8]) -> Images<'_> {
        Images { width: 256, height: 128, stereo: px, goal_width: 0, goal_height: 0, goal: &[] }
    }

    #[test]
    fn a_rover_sent_for_one_cache_does_not_stop_at_another_in_sight() {
        use protocol::wire::{GoalSighting, SensorFrame};
        let frame = |cache| SensorFrame {
            battery: 1.0,
            internal_temp_c: 20.0,
            daylight: true,
            // A cache 0.2 m dead ahead, close enough to pick up.
            goal: Some(GoalSighting { cache, range_m: 0.2, bearing_rad: 0.0 }),
            ..SensorFrame::default()
        };
        // Sent for cache 2, 40 m to the east (the rover faces north).
        let target = Target::Cache { cache: 2, x_m: 40.0, y_m: 0.0 };
        let mut brain = Brain::new(Model::embedded_default(), 1, &BrainSection::default());
        let (_, d) = brain.steer(&frame(2), target, 1.0, false, [0.0; 8]);
        assert!(d.stop_at_goal, "its own cache within reach: stop and pick it up");
        let mut brain = Brain::new(Model::embedded_default(), 1, &BrainSection::default());
        let (_, d) = brain.steer(&frame(0), target, 1.0, false, [0.0; 8]);
        assert!(!d.stop_at_goal, "another rover's cache is not this one's goal");
        let east = std::f32::consts::FRAC_PI_2;
        assert!((d.direction_rad - east).abs() < 0.3, "it keeps heading for its own: {}", d.direction_rad);
    }

    #[test]
    fn a_look_at_the_same_pair_again_reuses_its_memberships() {
        let mut brain = Brain::new(Model::embedded_default(), 1, &BrainSection::default());
        let (a, b) = (pair(0), pair(3));
        brain.perceive(Some(&images(&a)));
        let from_a = brain.memberships();
        brain.perceive(Some(&images(&b)));
        let from_b = brain.memberships();
        assert_ne!(from_a, from_b, "two different views should give different memberships");
        assert_eq!(brain.repeated_looks, 0);
        brain.perceive(Some(&images(&b)));
        assert_eq!((brain.looks, brain.repeated_looks), (3, 1));
        assert_eq!(brain.memberships(), from_b);
        brain.perceive(Some(&images(&a)));
        assert_eq!(brain.repeated_looks, 1);
        assert_eq!(brain.memberships(), from_a, "levels 1–2 are a pure function of the pair");
    }

    #[test]
    fn only_a_rover_whose_brain_reads_the_view_asks_for_one() {
        let period = (BrainSection::default().perception_period_s / TICK_SECONDS).round() as u64;
        let looks = |config: &BrainSection, scouting: bool| {
            let mut brain = Brain::new(Model::embedded_default(), 1, config);
            (0..10 * period).filter(|&t| brain.wants_look(t, true, scouting, None)).count()
        };
        let bumper = BrainSection::default();
        assert_eq!(looks(&bumper, true), 10, "a scout looks once a period");
        assert_eq!(looks(&bumper, false), 0, "a rover that follows or fetches by its bumper reads no view");
        let steering = BrainSection { vision_steering: true, ..BrainSection::default() };
        assert_eq!(looks(&steering, false), 10, "memberships that steer are read by every rover");
        let mut parked = Brain::new(Model::embedded_default(), 1, &bumper);
        assert!(!parked.wants_look(0, false, true, None), "a rover standing still does not look");
    }

    #[test]
    fn lazy_levels_one_and_two_give_the_landmark_changes_of_eager_ones() {
        // `lazy` reads memberships only when a note needs them; `eager`
        // reads them after every look, as a rover that steers by them does.
        let config = BrainSection::default();
        let (mut lazy, mut eager) =
            (Brain::new(Model::embedded_default(), 1, &config), Brain::new(Model::embedded_default(), 1, &config));
        // Winners (`winners_of_the_test_pairs`): turn right, back up, turn left, back up, turn right.
        let pairs: Vec<Vec<u8>> = [0, 5, 26, 5, 9].into_iter().map(pair).collect();
        let mut last = winner(&eager.memberships());
        let mut changes = 0;
        for t in 0..400u32 {
            // Looks at some ticks (some repeated), scouting in stretches.
            let look = (t % 3 != 1).then(|| &pairs[((t * 7 + t / 11) % 5) as usize]);
            let scouting = (t / 17) % 3 != 0;
            for brain in [&mut lazy, &mut eager] {
                brain.perceive(look.map(|p| images(p)).as_ref());
            }
            let now = winner(&eager.memberships());
            let want = scouting.then_some((last, now));
            last = now;
            assert_eq!(lazy.note(scouting), want, "tick {t}");
            changes += usize::from(want.is_some_and(|(a, b)| a != b));
            if t % 29 == 0 {
                assert_eq!(lazy.noted_winner(), last, "tick {t}: the winner a checkpoint keeps");
            }
        }
        assert!(changes > 10, "the script should change the winner often: {changes}");
    }
}
