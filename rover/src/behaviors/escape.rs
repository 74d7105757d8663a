//! *Escape*: what a rover does when its bumper says a rock too tall to
//! climb is in the way. It turns away by a seeded angle (100°–140°, toward
//! the side its goal lies on), drives a short leg that way, and goes on;
//! met again soon after, the same rock is skirted on the same side (a leg
//! further round), and after a run of legs the other side is tried. The
//! leg's direction is a multidirectional stimulus of the shared avoidance
//! ([`super::avoid::ObstacleNodes`]), so the FFH still picks the motion:
//! the leg outweighs the goal's pull while it lasts, and the goal's lobe
//! still bends it.
//!
//! The accelerometer adds a reflex the terrain demands (tip-over at 35°):
//! tilted past [`STEEP_RAD`], the rover turns round and drives a leg back
//! the way it came, off the slope it was climbing onto.
//!
//! Pure and seeded: the same bumper hits give the same legs.

use std::f32::consts::{FRAC_PI_4, FRAC_PI_8};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::avoid::angle_between;

/// Distance driven along one escape leg, metres (the rover is 0.6 m across).
pub const LEG_M: f32 = 2.0;
/// A leg that has not covered its distance in this long ends anyway.
pub const LEG_TIMEOUT_S: f32 = 90.0;
/// A block within this long of the last leg's end is the same obstacle.
pub const SAME_OBSTACLE_S: f32 = 30.0;
/// Legs on one side before the other side is tried.
pub const LEGS_PER_SIDE: u32 = 4;
/// Tilt (from the accelerometer) past which the rover backs off the slope: 22°.
pub const STEEP_RAD: f32 = 0.384;
/// The leg back off a slope, metres.
pub const STEEP_LEG_M: f32 = 3.0;
/// The turn away from the blocked heading, radians (100°–140°).
const TURN_MIN_RAD: f32 = 1.745;
const TURN_MAX_RAD: f32 = 2.443;

/// What the escape behaviour senses this tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EscapeInputs {
    /// World frame, clockwise from north.
    pub heading_rad: f32,
    /// Where the current task wants to go, if anywhere.
    pub goal_bearing_rad: Option<f32>,
    /// The bumper touched a rock too tall to climb.
    pub blocked: bool,
    /// Ground speed made good (odometry).
    pub speed_mps: f32,
    /// How far the body is tilted from level (accelerometer), radians.
    pub tilt_rad: f32,
    pub dt_s: f32,
}

/// The escape leg in progress, if any, and its memory of recent ones.
#[derive(Debug, Clone)]
pub struct Escape {
    rng: ChaCha8Rng,
    leg: Option<Leg>,
    /// +1 turns clockwise (right), −1 counter-clockwise.
    side: f32,
    /// Legs in a row on the same obstacle.
    legs_in_row: u32,
    since_leg_s: f32,
    /// Legs started, for logs and tests.
    pub legs: u64,
}

#[derive(Debug, Clone, Copy)]
struct Leg {
    bearing_rad: f32,
    travelled_m: f32,
    elapsed_s: f32,
    length_m: f32,
    /// A leg back off a slope (another steep reading does not start a new one).
    steep: bool,
}

impl Escape {
    pub fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x6573_6361_7065),
            leg: None,
            side: 1.0,
            legs_in_row: 0,
            since_leg_s: f32::INFINITY,
            legs: 0,
        }
    }

    /// One tick; returns the bearing of the leg under way (world frame).
    pub fn step(&mut self, i: &EscapeInputs) -> Option<f32> {
        let dt = if i.dt_s.is_finite() { i.dt_s.max(0.0) } else { 0.0 };
        if i.tilt_rad.is_finite() && i.tilt_rad > STEEP_RAD && !self.leg.is_some_and(|l| l.steep) {
            self.leg = Some(Leg {
                bearing_rad: i.heading_rad + std::f32::consts::PI,
                travelled_m: 0.0,
                elapsed_s: 0.0,
                length_m: STEEP_LEG_M,
                steep: true,
            });
            self.legs += 1;
        } else if i.blocked {
            match &mut self.leg {
                None => self.start(i),
                // Blocked again once the turn is done: a leg further round.
                Some(leg) if angle_between(i.heading_rad, leg.bearing_rad).abs() < FRAC_PI_8 => {
                    leg.bearing_rad += self.side * FRAC_PI_4;
                    leg.travelled_m = 0.0;
                }
                Some(_) => {}
            }
        }
        let leg = self.leg.as_mut()?;
        leg.travelled_m += if i.speed_mps.is_finite() { i.speed_mps.abs() * dt } else { 0.0 };
        leg.elapsed_s += dt;
        let bearing = leg.bearing_rad;
        if leg.travelled_m >= leg.length_m || leg.elapsed_s >= LEG_TIMEOUT_S {
            self.leg = None;
            self.since_leg_s = 0.0;
        }
        Some(bearing)
    }

    /// Time since the last leg ended advances while no leg is under way.
    pub fn idle(&mut self, dt_s: f32) {
        if self.leg.is_none() && dt_s.is_finite() {
            self.since_leg_s += dt_s.max(0.0);
        }
    }

    fn start(&mut self, i: &EscapeInputs) {
        if self.since_leg_s < SAME_OBSTACLE_S {
            self.legs_in_row += 1;
            if self.legs_in_row >= LEGS_PER_SIDE {
                self.side = -self.side;
                self.legs_in_row = 0;
            }
        } else {
            self.legs_in_row = 0;
            self.side = match i.goal_bearing_rad.map(|g| angle_between(i.heading_rad, g)) {
                Some(off) if off.abs() > 0.05 => off.signum(),
                _ => {
                    if self.rng.gen_bool(0.5) {
                        1.0
                    } else {
                        -1.0
                    }
                }
            };
        }
        let turn = self.rng.gen_range(TURN_MIN_RAD..TURN_MAX_RAD);
        self.leg = Some(Leg {
            bearing_rad: i.heading_rad + self.side * turn,
            travelled_m: 0.0,
            elapsed_s: 0.0,
            length_m: LEG_M,
            steep: false,
        });
        self.legs += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blocked(heading_rad: f32, goal: Option<f32>) -> EscapeInputs {
        EscapeInputs { heading_rad, goal_bearing_rad: goal, blocked: true, speed_mps: 0.0, tilt_rad: 0.0, dt_s: 0.1 }
    }

    #[test]
    fn a_block_starts_a_leg_toward_the_goal_side_that_ends_after_its_distance() {
        let mut e = Escape::new(1);
        let b = e.step(&blocked(0.0, Some(0.5))).expect("a leg");
        assert!(b > 1.7 && b < 2.5, "turned right by 100–140°: {b}");
        let mut free = EscapeInputs { heading_rad: b, speed_mps: 0.3, dt_s: 0.1, ..EscapeInputs::default() };
        let mut ticks = 0;
        while e.step(&free).is_some() {
            ticks += 1;
            assert!(ticks < 100, "the leg ends after 2 m");
        }
        assert!((60..=70).contains(&ticks), "{ticks} ticks for 2 m at 0.3 m/s");
        free.speed_mps = 0.0;
        assert_eq!(e.step(&free), None);
        let b = Escape::new(1).step(&blocked(0.0, Some(-0.5))).expect("a leg");
        assert!(b < -1.7 && b > -2.5, "turned left: {b}");
    }

    #[test]
    fn blocked_again_on_the_leg_goes_further_round_and_later_tries_the_other_side() {
        let mut e = Escape::new(3);
        let b0 = e.step(&blocked(0.0, Some(0.5))).expect("a leg");
        // Still turning toward the leg: no change.
        assert_eq!(e.step(&blocked(0.5, Some(0.5))), Some(b0));
        // Turned and blocked again: 45° further round.
        let b1 = e.step(&blocked(b0, Some(0.5))).expect("a leg");
        assert!((b1 - b0 - FRAC_PI_4).abs() < 1e-5);
        // Legs that keep meeting the obstacle switch sides after LEGS_PER_SIDE.
        let mut sides = Vec::new();
        for _ in 0..(2 * LEGS_PER_SIDE) {
            let mut t = 0;
            while e.step(&EscapeInputs { heading_rad: 0.0, speed_mps: 0.3, dt_s: 0.1, ..Default::default() }).is_some()
            {
                t += 1;
                assert!(t < 1000);
            }
            e.idle(1.0);
            let b = e.step(&blocked(0.0, Some(0.5))).expect("a leg");
            sides.push(b.signum());
        }
        assert!(sides.contains(&1.0) && sides.contains(&-1.0), "{sides:?}");
    }

    #[test]
    fn a_steep_tilt_turns_the_rover_round_for_a_longer_leg() {
        let mut e = Escape::new(1);
        let level = EscapeInputs { heading_rad: 1.0, speed_mps: 0.3, dt_s: 0.1, ..Default::default() };
        assert_eq!(e.step(&level), None);
        let steep = EscapeInputs { tilt_rad: 0.45, ..level };
        let b = e.step(&steep).expect("a leg back");
        assert!((b - 1.0 - std::f32::consts::PI).abs() < 1e-5);
        // Still steep while turning: the same leg, not a new one.
        assert_eq!(e.step(&EscapeInputs { heading_rad: 2.0, ..steep }), Some(b));
        let mut ticks = 1;
        while e.step(&level).is_some() {
            ticks += 1;
            assert!(ticks < 200);
        }
        assert!((95..=105).contains(&ticks), "{ticks} ticks for 3 m at 0.3 m/s");
    }
}
