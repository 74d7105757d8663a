//! *Follow* (Mataric 1992): a retrieval rover trails the scout. Leader
//! ahead-right → turn right, ahead-left → turn left, otherwise straight, and
//! always combined with the same obstacle avoidance as Find Cache, by
//! Tyrrell's rule in a small free-flow hierarchy:
//!
//! ```text
//! leader_direction ─────────────────────────────┐
//! obstacle stimuli ─Σ─ avoid_obstacle ─┐        ├─ follow (Tyrrell, 8 dir)
//! clear_ahead ─────────────────────────┴─Σ─ steering ─Π(leader_known)─ steer ─┘
//! wait_bias 0.05 ─ wait
//! ```
//!
//! Mataric's three cases name the turn (the leader more than half a bin off
//! the heading is a turn toward its side); the pull itself points at the
//! leader. A pull set relative to the heading (±45°, or straight on) has no
//! direction it settles on once avoidance or the smooth-ground preference
//! bends it: every step asks for a new turn and the follower crawls at the
//! turning speed. Pointed at the leader it settles where the pulls balance,
//! and goes at cruise speed once it heads there.

use std::f32::consts::FRAC_PI_8;

use ffh::{cosine_lobe, Graph, GraphBuilder, NodeId, Rule, Width};

use super::avoid::{angle_between, is_avoidance, top_membership, Ground, ObstacleNodes, FORWARD};
use super::find_cache::{ROCKY_SPEED_MPS, TOP_SPEED_MPS, TURN_SPEED_MPS};

/// Closer than this to the leader the follower waits (no tailgating).
pub const FOLLOW_GAP_M: f32 = 5.0;

#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FollowInputs {
    /// FSOFM memberships: Forward, TurnRight, TurnLeft, BackUp, EitherDirection, Goal.
    pub memberships: [f32; 6],
    /// World frame, clockwise from north.
    pub heading_rad: f32,
    /// Toward the leader (its beacon or path), world frame.
    pub leader_bearing_rad: Option<f32>,
    pub leader_distance_m: Option<f32>,
    pub rocky: bool,
    pub blocked: bool,
    /// The escape leg under way and the rough ground ahead.
    pub ground: Ground,
}

/// Mataric's three cases, plus waiting when there is no one to follow.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FollowTurn {
    Left,
    Straight,
    Right,
    Wait,
}

impl FollowTurn {
    pub fn as_str(self) -> &'static str {
        match self {
            FollowTurn::Left => "follow_left",
            FollowTurn::Straight => "follow_straight",
            FollowTurn::Right => "follow_right",
            FollowTurn::Wait => "follow_wait",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FollowDecision {
    /// World frame, clockwise from north.
    pub direction_rad: f32,
    pub speed_mps: f32,
    /// What Mataric's rule asked for (avoidance may bend the direction further).
    pub turn: FollowTurn,
}

impl FollowDecision {
    pub fn label(&self) -> &'static str {
        self.turn.as_str()
    }
}

/// The follow behaviour's graph.
#[derive(Debug, Clone)]
pub struct Follow {
    graph: Graph,
    leader_direction: NodeId,
    leader_known: NodeId,
    obstacles: ObstacleNodes,
    trail_leader: NodeId,
}

impl Default for Follow {
    fn default() -> Self {
        Self::new()
    }
}

impl Follow {
    pub fn new() -> Self {
        let mut b = GraphBuilder::new();
        let leader_direction = b.stimulus("leader_direction", Width::Directional);
        let leader_known = b.stimulus("leader_known", Width::Scalar);
        let wait_bias = b.constant("wait_bias", 0.05);
        let obstacles = ObstacleNodes::declare(&mut b);
        let steering = b.node("steering", Rule::Additive, Width::Directional);
        b.edge(obstacles.avoid_obstacle, steering, 2.0).edge(obstacles.clear_ahead, steering, 0.25);
        let steer = b.node("steer", Rule::Multiplicative, Width::Directional);
        b.edge(leader_known, steer, 1.0).edge(steering, steer, 1.0);
        let follow = b.action("follow", Rule::Tyrrell { alpha: 0.5, beta: 0.5 }, Width::Directional);
        b.edge(leader_direction, follow, 1.0).edge(steer, follow, 1.0);
        let wait = b.action("wait", Rule::Additive, Width::Scalar);
        b.edge(wait_bias, wait, 1.0);
        let graph = b.build().expect("the follow graph is well formed (checked by its tests)");
        Self { graph, leader_direction, leader_known, obstacles, trail_leader: follow }
    }

    pub fn graph(&self) -> &Graph {
        &self.graph
    }

    pub fn step(&mut self, inputs: &FollowInputs) -> FollowDecision {
        let h = inputs.heading_rad;
        let leader = match (inputs.leader_bearing_rad, inputs.leader_distance_m) {
            (Some(b), d) if b.is_finite() && d.is_none_or(|d| d.is_nan() || d >= FOLLOW_GAP_M) => Some(b),
            _ => None,
        };
        let turn = match leader {
            None => FollowTurn::Wait,
            Some(b) => {
                let off = angle_between(h, b);
                if off > FRAC_PI_8 {
                    FollowTurn::Right
                } else if off < -FRAC_PI_8 {
                    FollowTurn::Left
                } else {
                    FollowTurn::Straight
                }
            }
        };
        let g = &mut self.graph;
        g.set_bins(self.leader_direction, leader.map_or([0.0; ffh::BINS], |a| cosine_lobe(a, 1.0)));
        g.set(self.leader_known, if leader.is_some() { 1.0 } else { 0.0 });
        self.obstacles.set(g, &inputs.memberships, h, inputs.blocked, &inputs.ground);
        let selection = g.evaluate();
        if selection.action != self.trail_leader {
            return FollowDecision { direction_rad: h, speed_mps: 0.0, turn: FollowTurn::Wait };
        }
        let direction_rad = selection.heading_rad.unwrap_or(h);
        let forward =
            if inputs.memberships[FORWARD].is_finite() { inputs.memberships[FORWARD].clamp(0.0, 1.0) } else { 0.0 };
        let mut speed_mps = (TOP_SPEED_MPS * forward).max(TURN_SPEED_MPS);
        // A turn is a heading off the chosen direction, as in Find Cache.
        if angle_between(h, direction_rad).abs() > FRAC_PI_8
            || is_avoidance(top_membership(&inputs.memberships))
            || inputs.blocked
        {
            speed_mps = speed_mps.min(TURN_SPEED_MPS);
        }
        if inputs.rocky {
            speed_mps = speed_mps.min(ROCKY_SPEED_MPS);
        }
        FollowDecision { direction_rad, speed_mps, turn }
    }
}

#[cfg(test)]
mod tests {
    use std::f32::consts::{FRAC_PI_2, FRAC_PI_4};

    use super::*;

    fn inputs(leader_off_rad: f32) -> FollowInputs {
        FollowInputs {
            memberships: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            heading_rad: FRAC_PI_2,
            leader_bearing_rad: Some(FRAC_PI_2 + leader_off_rad),
            leader_distance_m: Some(30.0),
            rocky: false,
            blocked: false,
            ground: Ground::default(),
        }
    }

    #[test]
    fn mataric_rule_right_left_straight() {
        let mut f = Follow::new();
        let d = f.step(&inputs(0.6));
        assert_eq!(d.turn, FollowTurn::Right);
        assert!(angle_between(FRAC_PI_2, d.direction_rad) > 0.3);
        assert!((d.speed_mps - TURN_SPEED_MPS).abs() < 1e-6);
        let d = f.step(&inputs(-0.6));
        assert_eq!(d.turn, FollowTurn::Left);
        assert!(angle_between(FRAC_PI_2, d.direction_rad) < -0.3);
        let d = f.step(&inputs(0.1));
        assert_eq!(d.turn, FollowTurn::Straight);
        assert!(angle_between(FRAC_PI_2 + 0.1, d.direction_rad).abs() < 0.05, "toward the leader");
        assert!((d.speed_mps - TOP_SPEED_MPS).abs() < 1e-6);
    }

    #[test]
    fn avoidance_overrides_straight_into_a_rock() {
        let mut f = Follow::new();
        let mut i = inputs(0.0);
        // The right field is occluded: the FSOFM says turn left.
        i.memberships = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
        let d = f.step(&i);
        assert_eq!(d.turn, FollowTurn::Straight);
        assert!(angle_between(FRAC_PI_2, d.direction_rad) < -0.3, "bent left: {}", d.direction_rad);
        assert!((d.speed_mps - TURN_SPEED_MPS).abs() < 1e-6);
    }

    #[test]
    fn no_leader_or_too_close_waits() {
        let mut f = Follow::new();
        let mut i = inputs(0.0);
        i.leader_bearing_rad = None;
        let d = f.step(&i);
        assert_eq!((d.turn, d.speed_mps), (FollowTurn::Wait, 0.0));
        let mut i = inputs(0.0);
        i.leader_distance_m = Some(2.0);
        assert_eq!(f.step(&i).turn, FollowTurn::Wait);
        i.rocky = true;
        i.leader_distance_m = Some(20.0);
        assert!((f.step(&i).speed_mps - ROCKY_SPEED_MPS).abs() < 1e-6);
    }

    #[test]
    fn bent_by_smooth_ground_the_follower_settles_and_cruises() {
        // The leader far to the north-east; rough ground all along the west:
        // the smooth-ground preference bends the way, and the follower must
        // still settle on one heading and drive at cruise speed.
        let mut f = Follow::new();
        let mut i = inputs(0.0);
        i.heading_rad = 0.0;
        i.leader_bearing_rad = Some(FRAC_PI_4);
        i.leader_distance_m = Some(200.0);
        i.ground.rough_ahead = [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0];
        let (mut fast, mut last) = (0, None);
        for step in 0..600 {
            let d = f.step(&i);
            // The drive's turn: 1.2 per radian of error, at most 0.5 rad/s, 0.1 s a step.
            let turn = (angle_between(i.heading_rad, d.direction_rad) * 1.2).clamp(-0.5, 0.5);
            i.heading_rad += turn * 0.1;
            if step >= 300 {
                fast += usize::from((d.speed_mps - TOP_SPEED_MPS).abs() < 1e-6);
                last = Some(d.direction_rad);
            }
        }
        assert_eq!(fast, 300, "cruise speed once settled");
        let settled = last.expect("steps ran");
        assert!(angle_between(i.heading_rad, settled).abs() < 0.05, "heads where it steers");
        assert!(angle_between(FRAC_PI_4, settled).abs() < FRAC_PI_4, "toward the leader: {settled}");
    }
}
