//! The multidirectional stimuli derived from the FSOFM's action memberships
//! (the paper: "the multidirectional stimuli that feed the *Move Actions*
//! output node are directly derived from the output nodes of the FSOFM"),
//! shared by every moving behaviour so all of them avoid the same way.
//!
//! Each avoidance class is a strong refusal (a negative cosine lobe) toward
//! where its view says the obstacle is, and a weak lean toward the way out,
//! both turned from the rover frame into the world frame by the heading: the
//! pattern of the paper's Fig. 3.

use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use ffh::{cosine_lobe, Graph, GraphBuilder, NodeId, Rule, Width, BINS};

/// Index of each FSOFM action in a membership vector.
pub const FORWARD: usize = 0;
pub const TURN_RIGHT: usize = 1;
pub const TURN_LEFT: usize = 2;
pub const BACK_UP: usize = 3;
pub const EITHER_DIRECTION: usize = 4;
pub const GOAL: usize = 5;

/// Strength of the lean toward the way out, relative to the refusal.
const ESCAPE: f32 = 0.3;
/// How much the bumper (a rock too tall to climb, already touched) refuses.
const BUMPER: f32 = 1.5;
/// How strongly an escape leg ([`super::escape`]) pulls: three times a
/// goal's pull once through the steering's weight 2, so the leg wins while
/// it lasts and the goal only bends it.
const ESCAPE_PULL: f32 = 1.5;
/// How much smooth ground ahead (no rocky cells of the crude map, where the
/// rover would crawl at 2 cm/s) is preferred: through the steering's weight
/// 2 it equals a goal's pull, so the rover bends up to 45° off its goal to
/// stay on smooth ground. A preference, not a refusal: it lowers no direction,
/// so the rover never stops for it, and ground alike all round adds nothing.
const SMOOTH: f32 = 0.5;

/// The obstacle stimuli of a graph and the node that sums them.
#[derive(Debug, Clone, Copy)]
pub struct ObstacleNodes {
    /// Left field occluded (the FSOFM says turn right).
    pub left_occluded: NodeId,
    /// Right field occluded (turn left).
    pub right_occluded: NodeId,
    /// Total occlusion (back up).
    pub total_occlusion: NodeId,
    /// Obstacle centred (either direction).
    pub centred: NodeId,
    pub bumper: NodeId,
    /// The bearing of the escape leg under way, if any.
    pub escape: NodeId,
    /// Smooth ground ahead per compass direction (the crude map).
    pub smooth_ground: NodeId,
    /// Clear view ahead (forward): a preference to keep going.
    pub clear_ahead: NodeId,
    /// *Avoid Obstacle*: the sum of the refusals.
    pub avoid_obstacle: NodeId,
}

impl ObstacleNodes {
    /// Declare the stimuli and the additive *Avoid Obstacle* node.
    pub fn declare(b: &mut GraphBuilder) -> Self {
        let left_occluded = b.stimulus("left_field_occluded", Width::Directional);
        let right_occluded = b.stimulus("right_field_occluded", Width::Directional);
        let total_occlusion = b.stimulus("total_occlusion", Width::Directional);
        let centred = b.stimulus("obstacle_centred", Width::Directional);
        let bumper = b.stimulus("bumper", Width::Directional);
        let escape = b.stimulus("escape_leg", Width::Directional);
        let smooth_ground = b.stimulus("smooth_ground", Width::Directional);
        let clear_ahead = b.stimulus("clear_ahead", Width::Directional);
        let avoid_obstacle = b.node("avoid_obstacle", Rule::Additive, Width::Directional);
        for s in [left_occluded, right_occluded, total_occlusion, centred, bumper, escape, smooth_ground] {
            b.edge(s, avoid_obstacle, 1.0);
        }
        Self {
            left_occluded,
            right_occluded,
            total_occlusion,
            centred,
            bumper,
            escape,
            smooth_ground,
            clear_ahead,
            avoid_obstacle,
        }
    }

    /// Set the stimuli from this tick's memberships, heading (world,
    /// clockwise from north), bumper, escape leg and the ground ahead.
    pub fn set(&self, g: &mut Graph, memberships: &[f32; 6], heading_rad: f32, blocked: bool, ground: &Ground) {
        let escape_rad = ground.escape_rad;
        let m = |i: usize| if memberships[i].is_finite() { memberships[i].clamp(0.0, 1.0) } else { 0.0 };
        let h = heading_rad;
        g.set_bins(self.left_occluded, refusal(h - FRAC_PI_4, &[h + FRAC_PI_2], m(TURN_RIGHT)));
        g.set_bins(self.right_occluded, refusal(h + FRAC_PI_4, &[h - FRAC_PI_2], m(TURN_LEFT)));
        g.set_bins(self.total_occlusion, refusal(h, &[h + PI], m(BACK_UP)));
        g.set_bins(self.centred, refusal(h, &[h - FRAC_PI_2, h + FRAC_PI_2], m(EITHER_DIRECTION)));
        g.set_bins(self.bumper, refusal(h, &[h + PI], if blocked { BUMPER } else { 0.0 }));
        g.set_bins(self.clear_ahead, cosine_lobe(h, m(FORWARD)));
        let leg = match escape_rad {
            Some(e) if e.is_finite() => cosine_lobe(e, ESCAPE_PULL),
            _ => [0.0; BINS],
        };
        g.set_bins(self.escape, leg);
        let unit = |v: f32| if v.is_finite() { v.clamp(0.0, 1.0) } else { 0.0 };
        // Smoother than the roughest way counts: ground the same all round adds nothing.
        let roughest = ground.rough_ahead.iter().copied().map(unit).fold(0.0, f32::max);
        let mut smooth = [0.0; BINS];
        for (o, v) in smooth.iter_mut().zip(ground.rough_ahead) {
            *o = SMOOTH * (roughest - unit(v));
        }
        g.set_bins(self.smooth_ground, smooth);
    }
}

/// What the bumper and the crude map add to the view: the escape leg under
/// way ([`super::escape`]) and the rough ground ahead per compass bin.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Ground {
    pub escape_rad: Option<f32>,
    pub rough_ahead: [f32; BINS],
}

/// `strength` × (−lobe toward the obstacle + ESCAPE × lobes toward the ways out, shared).
pub fn refusal(obstacle_rad: f32, escapes: &[f32], strength: f32) -> [f32; BINS] {
    let mut out = cosine_lobe(obstacle_rad, -strength);
    let share = ESCAPE * strength / escapes.len().max(1) as f32;
    for &e in escapes {
        for (o, v) in out.iter_mut().zip(cosine_lobe(e, share)) {
            *o += v;
        }
    }
    out
}

/// The FSOFM action of highest membership (ties: the first).
pub fn top_membership(memberships: &[f32; 6]) -> usize {
    let mut best = 0;
    for i in 1..memberships.len() {
        if memberships[i] > memberships[best] {
            best = i;
        }
    }
    best
}

/// Whether that action is one of the four that turn away from an obstacle.
pub fn is_avoidance(action: usize) -> bool {
    matches!(action, TURN_RIGHT | TURN_LEFT | BACK_UP | EITHER_DIRECTION)
}

/// The signed smallest angle from `from_rad` to `to_rad`, in (−π, π].
pub fn angle_between(from_rad: f32, to_rad: f32) -> f32 {
    let d = (to_rad - from_rad).rem_euclid(std::f32::consts::TAU);
    if d > PI {
        d - std::f32::consts::TAU
    } else {
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ffh::Direction;

    #[test]
    fn refusal_is_strong_toward_the_obstacle_and_weak_toward_the_way_out() {
        let r = refusal(0.0, &[PI], 1.0);
        assert!((r[Direction::N.bin()] + 1.0).abs() < 1e-6);
        assert!((r[Direction::S.bin()] - ESCAPE).abs() < 1e-6);
        assert!(r[Direction::NE.bin()] < 0.0 && r[Direction::NW.bin()] < 0.0);
    }

    #[test]
    fn angle_between_takes_the_short_way() {
        assert!((angle_between(0.1, 6.2) - (6.2 - 0.1 - std::f32::consts::TAU)).abs() < 1e-5);
        assert!((angle_between(3.0, -3.0) - (std::f32::consts::TAU - 6.0)).abs() < 1e-5);
    }
}
