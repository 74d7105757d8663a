//! *Detour*: the way out of a trap the reactive behaviours cannot leave.
//!
//! Avoidance, the bumper's escape legs and the approach's temporal penalty
//! all act within a few metres. In a field of rocks taller than the
//! clearance, or in a bay of a scarp, they can keep a rover bouncing for
//! days in one spot, each leg bringing it back toward the goal (seen in
//! `bismarc run --seed 21`: the scout spent five sols in a 10 m patch of
//! rocks with its cache 130 m beyond). So the task level watches the one
//! figure that matters, the distance to the goal. When it has not shrunk by
//! [`PROGRESS_M`] in [`TRAPPED_S`] of driving, the rover drives to a waypoint
//! off to one side: [`SIDE_RAD`] beside the goal's bearing, on the side the
//! crude map rates smoother (then the other side on the next try), and
//! [`LEG_M`] × tries away, up to [`MAX_LEG_M`]. Then the goal resumes. A leg
//! stops short of the first crude-map cell labelled [`STEEP_LABEL`] or more
//! (22.5° of slope and up, where the tilt reflex would turn the rover back
//! anyway): detours into crater walls tipped rovers over.
//!
//! [`TRAPPED_S`] is longer than the approach penalty's half-life (11.5 min),
//! so the FFH's own *Explore* has had its chance first. Pure: the same
//! inputs give the same detours.

/// Less progress than this toward the goal is none.
pub const PROGRESS_M: f32 = 3.0;
/// Driving time without progress that makes a trap.
pub const TRAPPED_S: f32 = 1200.0;
/// Angle between the goal's bearing and the detour's.
pub const SIDE_RAD: f32 = 1.75;
/// Length of the first detour leg, and of each further try's increment.
pub const LEG_M: f32 = 15.0;
pub const MAX_LEG_M: f32 = 60.0;
/// Crude-map label (2.5° of slope a step) a detour leg does not enter.
pub const STEEP_LABEL: u8 = 9;
/// Points read along a candidate leg.
const SAMPLES: usize = 10;
/// A leg cut shorter than this by steep ground is no way out.
const MIN_LEG_M: f32 = 5.0;
/// A detour leg not reached in this long ends anyway.
pub const LEG_TIMEOUT_S: f32 = 1500.0;
/// Within this of the detour's waypoint it is reached.
const REACHED_M: f32 = 3.0;
/// A goal that moved less than this is the same goal (a beacon's fix wanders with its noise).
const SAME_GOAL_M: f32 = 25.0;
/// Progress that forgives earlier tries.
const FORGIVEN_M: f32 = 30.0;

/// The detour watch for one rover.
#[derive(Debug, Clone, Default)]
pub struct Detour {
    goal: Option<(f32, f32)>,
    best_m: f32,
    since_best_s: f32,
    /// Distance to the goal when the last detour began.
    trapped_at_m: f32,
    tries: u32,
    leg: Option<Leg>,
    /// Detour legs started, for logs and tests.
    pub legs: u64,
}

#[derive(Debug, Clone, Copy)]
struct Leg {
    x_m: f32,
    y_m: f32,
    elapsed_s: f32,
}

impl Detour {
    /// One tick toward `goal` from (x, y): the detour's waypoint while one is
    /// under way. `driving`: the rover means to move this tick (daylight,
    /// awake, not resting), so only such time counts as stuck. `rough`: whether
    /// the crude map's label at a point (0 smooth and flat … 15 impassable).
    pub fn step(
        &mut self,
        (x_m, y_m): (f32, f32),
        goal: (f32, f32),
        driving: bool,
        dt_s: f32,
        label: impl Fn(f32, f32) -> u8,
    ) -> Option<(f32, f32)> {
        let dt = if dt_s.is_finite() { dt_s.max(0.0) } else { 0.0 };
        if self.goal.is_none_or(|g| (g.0 - goal.0).hypot(g.1 - goal.1) > SAME_GOAL_M) {
            *self = Self { goal: Some(goal), best_m: f32::INFINITY, legs: self.legs, ..Self::default() };
        }
        let d = (goal.0 - x_m).hypot(goal.1 - y_m);
        if let Some(leg) = &mut self.leg {
            if driving {
                leg.elapsed_s += dt;
            }
            if (leg.x_m - x_m).hypot(leg.y_m - y_m) > REACHED_M && leg.elapsed_s < LEG_TIMEOUT_S {
                return Some((leg.x_m, leg.y_m));
            }
            self.leg = None;
            self.best_m = d;
            self.since_best_s = 0.0;
            return None;
        }
        if d < self.best_m - PROGRESS_M || self.best_m.is_infinite() {
            self.best_m = d;
            self.since_best_s = 0.0;
            if d < self.trapped_at_m - FORGIVEN_M {
                self.tries = 0;
            }
        } else if driving {
            self.since_best_s += dt;
        }
        if self.since_best_s < TRAPPED_S {
            return None;
        }
        self.tries += 1;
        self.trapped_at_m = d;
        self.since_best_s = 0.0;
        let length = (LEG_M * self.tries as f32).min(MAX_LEG_M);
        let bearing = (goal.0 - x_m).atan2(goal.1 - y_m);
        // A candidate leg: how far it goes before steep ground, and the labels it crosses.
        let leg = |side: f32| {
            let (sin, cos) = (bearing + side * SIDE_RAD).sin_cos();
            let mut reach = length;
            let mut cost = 0u32;
            for k in 1..=SAMPLES {
                let r = length * k as f32 / SAMPLES as f32;
                let l = label(x_m + r * sin, y_m + r * cos);
                if l >= STEEP_LABEL {
                    reach = length * (k - 1) as f32 / SAMPLES as f32;
                    break;
                }
                cost += u32::from(l);
            }
            (x_m + reach * sin, y_m + reach * cos, reach, cost)
        };
        let (left, right) = (leg(-1.0), leg(1.0));
        let left_better = (left.2 >= MIN_LEG_M, u32::MAX - left.3) >= (right.2 >= MIN_LEG_M, u32::MAX - right.3);
        let (smoother, other) = if left_better { (left, right) } else { (right, left) };
        // Odd tries take the smoother side, even ones the other, if it leads anywhere.
        let pick = if self.tries % 2 == 1 || other.2 < MIN_LEG_M { smoother } else { other };
        if pick.2 < MIN_LEG_M {
            // Steep ground both ways: no detour now; the watch starts again.
            return None;
        }
        self.legs += 1;
        self.leg = Some(Leg { x_m: pick.0, y_m: pick.1, elapsed_s: 0.0 });
        Some((pick.0, pick.1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f32 = 0.1;

    /// Steps a rover that never moves from (0, 0) toward a goal 100 m north
    /// for `seconds`; the detours it is sent on.
    fn stuck_for(d: &mut Detour, seconds: f32, label: impl Fn(f32, f32) -> u8 + Copy) -> Vec<(f32, f32)> {
        let mut legs = Vec::new();
        for _ in 0..(seconds / DT) as usize {
            if let Some(p) = d.step((0.0, 0.0), (0.0, 100.0), true, DT, label) {
                if legs.last() != Some(&p) {
                    legs.push(p);
                }
            }
        }
        legs
    }

    #[test]
    fn progress_keeps_the_rover_on_its_goal() {
        let mut d = Detour::default();
        for k in 0..200_000 {
            // 1 cm/s, the slowest approach: 3 m in 300 s, well inside the trap time.
            let y = k as f32 * 0.001;
            assert_eq!(d.step((0.0, y), (0.0, 1000.0), true, DT, |_, _| 0), None, "at {y} m");
        }
        assert_eq!(d.legs, 0);
    }

    #[test]
    fn a_trapped_rover_detours_to_the_smoother_side_then_the_other_and_farther() {
        let mut d = Detour::default();
        // East of x = 0 is rough (rocky, not steep).
        let rough = |x: f32, _: f32| if x > 0.0 { 5 } else { 0 };
        assert!(stuck_for(&mut d, TRAPPED_S - 1.0, rough).is_empty(), "not before the trap time");
        let legs = stuck_for(&mut d, LEG_TIMEOUT_S + TRAPPED_S + 10.0, rough);
        assert_eq!(legs.len(), 2, "{legs:?}");
        let (x0, y0) = legs[0];
        assert!(x0 < -10.0 && y0 < 0.0, "first to the smooth west side, a little back: {legs:?}");
        assert!((x0.hypot(y0) - LEG_M).abs() < 1e-3);
        let (x1, _) = legs[1];
        assert!(x1 > 20.0, "then east, farther: {legs:?}");
    }

    #[test]
    fn time_resting_or_asleep_is_not_stuck_time() {
        let mut d = Detour::default();
        for _ in 0..(10.0 * TRAPPED_S / DT) as usize {
            assert_eq!(d.step((0.0, 0.0), (0.0, 100.0), false, DT, |_, _| 0), None);
        }
    }

    #[test]
    fn a_new_goal_forgets_the_old_one() {
        let mut d = Detour::default();
        stuck_for(&mut d, TRAPPED_S - 10.0, |_, _| 0);
        // A beacon fix wandering by a few metres is the same goal; a new site is not.
        assert_eq!(d.step((0.0, 0.0), (3.0, 98.0), true, DT, |_, _| 0), None);
        assert_eq!(d.step((0.0, 0.0), (500.0, 0.0), true, 20.0, |_, _| 0), None, "a fresh watch");
        assert_eq!(d.legs, 0);
    }

    #[test]
    fn a_detour_stops_short_of_steep_ground_and_skips_a_side_that_is_all_steep() {
        let mut d = Detour::default();
        // A crater wall 8 m west; east is steep from the start.
        let wall = |x: f32, _: f32| if (-8.0..=1.0).contains(&x) { 0 } else { STEEP_LABEL };
        let legs = stuck_for(&mut d, 2.0 * (LEG_TIMEOUT_S + TRAPPED_S), wall);
        assert!(!legs.is_empty());
        for &(x, _) in &legs {
            assert!(x > -8.0 && x < 0.0, "never onto the wall nor east: {legs:?}");
        }
    }
}
