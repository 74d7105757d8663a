//! *Find Cache*: the scout's free-flow hierarchy (the paper's Fig. 7).
//!
//! The motivation 4.0 is multiplied by the internal stimuli *Night* and *Good
//! Health* into the *Find Cache* node, whose activation flows into two moving
//! actions and competes with resting:
//!
//! ```text
//! motivation 4.0, night, good_health ─Π─ find_cache
//! goal_known, visual_goal ×0.5, goal_membership ×0.5 ─Σ─ goal_evidence
//! find_cache, goal_evidence, approach_patience ─Π─ approach_drive
//! find_cache ×0.25 ─Π─ explore_drive
//! obstacle stimuli ─Σ─ avoid_obstacle;  avoid_obstacle ×2, clear_ahead ×0.25 ─Σ─ steering (8 dir)
//! approach_drive × goal_direction ─Π─ goal_pull;   approach_drive × steering ─Π─ approach_steer
//! explore_drive × explore_direction ─Π─ explore_pull; explore_drive × steering ─Π─ explore_steer
//! goal_pull, approach_steer ─Tyrrell─ approach_goal  (action, 8 dir)
//! explore_pull, explore_steer ─Tyrrell─ explore      (action, 8 dir)
//! rest_bias 0.1, rocky ×0.3 ─Σ─ rest                  (action)
//! approach_patience = 0.999^elapsed (T-circle), watching approach_goal
//! ```
//!
//! *Avoid Obstacle* and the preference to keep going are scaled by each
//! action's own drive, like its pull, so how strongly an obstacle bends the
//! path does not depend on the time of day or on how keen the action is. The temporal penalty fades a
//! stuck approach (the paper's Mission 329) until *Explore*, seeded random
//! legs, takes over; resting wins late in the day or in ill health.

use std::f32::consts::{FRAC_PI_8, TAU};

use ffh::{cosine_lobe, Graph, GraphBuilder, NodeId, Rule, Width};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::avoid::{angle_between, is_avoidance, top_membership, Ground, ObstacleNodes, FORWARD, GOAL};

/// The paper's motivational input to Find Cache.
pub const MOTIVATION: f32 = 4.0;
/// Speeds of the paper's §4.
pub const TURN_SPEED_MPS: f32 = 0.03;
pub const GOAL_SPEED_MPS: f32 = 0.01;
pub const ROCKY_SPEED_MPS: f32 = 0.02;
pub const TOP_SPEED_MPS: f32 = 0.30;
/// Visual guidance range: inside it the approach crawls at 1 cm/s.
pub const VISUAL_RANGE_M: f32 = 10.0;
/// Within this of a seen cache the scout stops (the arm's reach).
pub const STOP_AT_GOAL_M: f32 = 1.0;
/// A heading error beyond this is a turn (half a compass bin).
pub const TURN_THRESHOLD_RAD: f32 = FRAC_PI_8;
/// Temporal penalty of the approach per stuck second: 0.999^t halves in ~11.5 min.
pub const APPROACH_PATIENCE: f32 = 0.999;
/// Stuck seconds forgiven per second while the approach is not the winner.
pub const APPROACH_RECOVERY_PER_S: f32 = 0.25;
/// Explore's share of the Find Cache drive (it wins when no goal is known,
/// or once a stuck approach has faded below it).
pub const EXPLORE_SHARE: f32 = 0.25;
/// Seconds of exploring before a new random direction is drawn.
pub const EXPLORE_LEG_S: f32 = 600.0;
/// Selection hysteresis: a challenger must beat the winner by 10 %.
pub const PERSISTENCE: f32 = 0.1;
const TYRRELL: Rule = Rule::Tyrrell { alpha: 0.5, beta: 0.5 };

/// What the scout senses this tick, already reduced to the graph's stimuli.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FindCacheInputs {
    /// FSOFM memberships: Forward, TurnRight, TurnLeft, BackUp, EitherDirection, Goal.
    pub memberships: [f32; 6],
    /// World frame, clockwise from north.
    pub heading_rad: f32,
    /// Toward the cache (hint centre, beacon or camera), world frame.
    pub goal_bearing_rad: Option<f32>,
    pub goal_distance_m: Option<f32>,
    /// The goal camera sees the cache.
    pub visual_goal: bool,
    pub rocky: bool,
    /// The bumper touched a rock too tall to climb.
    pub blocked: bool,
    /// The escape leg under way and the rough ground ahead.
    pub ground: Ground,
    /// The *Night* stimulus (see [`super::health::night`]).
    pub night: f32,
    /// The *Good Health* stimulus (see [`super::health::good_health`]).
    pub good_health: f32,
    pub dt_s: f32,
    /// The current action got closer to its goal this step (for the
    /// approach: the goal distance reached a new minimum).
    pub progress: bool,
}

/// The action Find Cache chose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FindCacheAction {
    ApproachGoal,
    Explore,
    Rest,
}

impl FindCacheAction {
    pub fn as_str(self) -> &'static str {
        match self {
            FindCacheAction::ApproachGoal => "approach_goal",
            FindCacheAction::Explore => "explore",
            FindCacheAction::Rest => "rest",
        }
    }
}

/// What to do this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// World frame, clockwise from north (the heading to hold when resting).
    pub direction_rad: f32,
    pub speed_mps: f32,
    /// Close enough to the seen cache: stop and pick it up.
    pub stop_at_goal: bool,
    pub action: FindCacheAction,
    /// The winning action's activation (for logs).
    pub activation: f32,
}

impl Decision {
    /// Label for logs.
    pub fn label(&self) -> &'static str {
        if self.stop_at_goal {
            "at_goal"
        } else {
            self.action.as_str()
        }
    }
}

/// The graph's nodes the rover writes or reads.
#[derive(Debug, Clone, Copy)]
struct Nodes {
    night: NodeId,
    good_health: NodeId,
    goal_known: NodeId,
    visual_goal: NodeId,
    goal_membership: NodeId,
    rocky: NodeId,
    goal_direction: NodeId,
    explore_direction: NodeId,
    obstacles: ObstacleNodes,
    approach_goal: NodeId,
    explore: NodeId,
    rest: NodeId,
}

/// Build the Find Cache graph (the one place it is defined).
fn build() -> (Graph, Nodes) {
    let mut b = GraphBuilder::new();
    let motivation = b.constant("motivation", MOTIVATION);
    let night = b.stimulus("night", Width::Scalar);
    let good_health = b.stimulus("good_health", Width::Scalar);
    let goal_known = b.stimulus("goal_known", Width::Scalar);
    let visual_goal = b.stimulus("visual_goal", Width::Scalar);
    let goal_membership = b.stimulus("goal_membership", Width::Scalar);
    let rocky = b.stimulus("rocky", Width::Scalar);
    let rest_bias = b.constant("rest_bias", 0.1);
    let goal_direction = b.stimulus("goal_direction", Width::Directional);
    let explore_direction = b.stimulus("explore_direction", Width::Directional);
    let obstacles = ObstacleNodes::declare(&mut b);

    let find_cache = b.node("find_cache", Rule::Multiplicative, Width::Scalar);
    b.edge(motivation, find_cache, 1.0).edge(night, find_cache, 1.0).edge(good_health, find_cache, 1.0);
    let goal_evidence = b.node("goal_evidence", Rule::Additive, Width::Scalar);
    b.edge(goal_known, goal_evidence, 1.0).edge(visual_goal, goal_evidence, 0.5).edge(
        goal_membership,
        goal_evidence,
        0.5,
    );
    let steering = b.node("steering", Rule::Additive, Width::Directional);
    b.edge(obstacles.avoid_obstacle, steering, 2.0).edge(obstacles.clear_ahead, steering, 0.25);

    let approach_goal = b.action("approach_goal", TYRRELL, Width::Directional);
    let explore = b.action("explore", TYRRELL, Width::Directional);
    let rest = b.action("rest", Rule::Additive, Width::Scalar);

    let patience = b.temporal_penalty("approach_patience", APPROACH_PATIENCE, APPROACH_RECOVERY_PER_S, approach_goal);
    let approach_drive = b.node("approach_drive", Rule::Multiplicative, Width::Scalar);
    b.edge(find_cache, approach_drive, 1.0).edge(goal_evidence, approach_drive, 1.0).edge(
        patience,
        approach_drive,
        1.0,
    );
    let goal_pull = b.node("goal_pull", Rule::Multiplicative, Width::Directional);
    b.edge(approach_drive, goal_pull, 1.0).edge(goal_direction, goal_pull, 1.0);
    let approach_steer = b.node("approach_steer", Rule::Multiplicative, Width::Directional);
    b.edge(approach_drive, approach_steer, 1.0).edge(steering, approach_steer, 1.0);
    b.edge(goal_pull, approach_goal, 1.0).edge(approach_steer, approach_goal, 1.0);

    let explore_drive = b.node("explore_drive", Rule::Multiplicative, Width::Scalar);
    b.edge(find_cache, explore_drive, EXPLORE_SHARE);
    let explore_pull = b.node("explore_pull", Rule::Multiplicative, Width::Directional);
    b.edge(explore_drive, explore_pull, 1.0).edge(explore_direction, explore_pull, 1.0);
    let explore_steer = b.node("explore_steer", Rule::Multiplicative, Width::Directional);
    b.edge(explore_drive, explore_steer, 1.0).edge(steering, explore_steer, 1.0);
    b.edge(explore_pull, explore, 1.0).edge(explore_steer, explore, 1.0);

    b.edge(rest_bias, rest, 1.0).edge(rocky, rest, 0.3);
    b.persistence(PERSISTENCE);

    let graph = b.build().expect("the Find Cache graph is well formed (checked by its tests)");
    let nodes = Nodes {
        night,
        good_health,
        goal_known,
        visual_goal,
        goal_membership,
        rocky,
        goal_direction,
        explore_direction,
        obstacles,
        approach_goal,
        explore,
        rest,
    };
    (graph, nodes)
}

/// The scout's Find Cache behaviour: the graph, its penalty clock and the
/// seeded explore directions.
#[derive(Debug, Clone)]
pub struct FindCache {
    graph: Graph,
    nodes: Nodes,
    rng: ChaCha8Rng,
    explore_bearing_rad: f32,
    explore_leg_s: f32,
}

impl FindCache {
    pub fn new(seed: u64) -> Self {
        let (graph, nodes) = build();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let explore_bearing_rad = rng.gen_range(0.0..TAU);
        Self { graph, nodes, rng, explore_bearing_rad, explore_leg_s: 0.0 }
    }

    /// The hierarchy, for drawing (`bismarc ffh --dot`) and inspection.
    pub fn graph(&self) -> &Graph {
        &self.graph
    }

    /// The goal changed (a new site): forget how long the last one was stuck.
    pub fn new_goal(&mut self) {
        self.graph.reset_penalties(self.nodes.approach_goal);
    }

    /// Seconds the approach has been stuck, as its temporal penalty counts them.
    pub fn approach_stuck_s(&self) -> f32 {
        self.graph.find("approach_patience").map_or(0.0, |p| self.graph.elapsed_s(p))
    }

    pub fn step(&mut self, inputs: &FindCacheInputs) -> Decision {
        let n = self.nodes;
        let g = &mut self.graph;
        let unit = |v: f32| if v.is_finite() { v.clamp(0.0, 1.0) } else { 0.0 };
        g.set(n.night, unit(inputs.night));
        g.set(n.good_health, unit(inputs.good_health));
        g.set(n.goal_known, if inputs.goal_bearing_rad.is_some() { 1.0 } else { 0.0 });
        g.set(n.visual_goal, if inputs.visual_goal { 1.0 } else { 0.0 });
        g.set(n.goal_membership, unit(inputs.memberships[GOAL]));
        g.set(n.rocky, if inputs.rocky { 1.0 } else { 0.0 });
        let goal_bins = match inputs.goal_bearing_rad {
            Some(b) if b.is_finite() => cosine_lobe(b, 1.0),
            _ => [0.0; ffh::BINS],
        };
        g.set_bins(n.goal_direction, goal_bins);
        g.set_bins(n.explore_direction, cosine_lobe(self.explore_bearing_rad, 1.0));
        n.obstacles.set(g, &inputs.memberships, inputs.heading_rad, inputs.blocked, &inputs.ground);

        let selection = g.evaluate();
        let dt = if inputs.dt_s.is_finite() { inputs.dt_s.max(0.0) } else { 0.0 };
        g.advance(dt, inputs.progress);

        let action = if selection.action == n.approach_goal {
            FindCacheAction::ApproachGoal
        } else if selection.action == n.explore {
            FindCacheAction::Explore
        } else {
            debug_assert_eq!(selection.action, n.rest);
            FindCacheAction::Rest
        };
        if action == FindCacheAction::Explore {
            self.explore_leg_s += dt;
            if self.explore_leg_s >= EXPLORE_LEG_S || inputs.blocked {
                self.explore_bearing_rad = self.rng.gen_range(0.0..TAU);
                self.explore_leg_s = 0.0;
            }
        }
        let direction_rad = selection.heading_rad.unwrap_or(inputs.heading_rad);
        let stop_at_goal = inputs.visual_goal && inputs.goal_distance_m.is_some_and(|d| d <= STOP_AT_GOAL_M);
        let speed_mps =
            if stop_at_goal || action == FindCacheAction::Rest { 0.0 } else { speed(inputs, action, direction_rad) };
        Decision { direction_rad, speed_mps, stop_at_goal, action, activation: selection.activation }
    }
}

/// The paper's speeds: the slowest that applies of 1 cm/s near the goal,
/// 2 cm/s on rocks, 3 cm/s in a turn, and in the clear up to 30 cm/s scaled by
/// the FSOFM's confidence in Forward (never below the turning speed).
fn speed(inputs: &FindCacheInputs, action: FindCacheAction, direction_rad: f32) -> f32 {
    let forward =
        if inputs.memberships[FORWARD].is_finite() { inputs.memberships[FORWARD].clamp(0.0, 1.0) } else { 0.0 };
    let mut v = (TOP_SPEED_MPS * forward).max(TURN_SPEED_MPS);
    let turning = angle_between(inputs.heading_rad, direction_rad).abs() > TURN_THRESHOLD_RAD
        || is_avoidance(top_membership(&inputs.memberships))
        || inputs.blocked;
    if turning {
        v = v.min(TURN_SPEED_MPS);
    }
    if inputs.rocky {
        v = v.min(ROCKY_SPEED_MPS);
    }
    let near_goal = inputs.visual_goal || inputs.goal_distance_m.is_some_and(|d| d <= VISUAL_RANGE_M);
    if action == FindCacheAction::ApproachGoal && near_goal {
        v = v.min(GOAL_SPEED_MPS);
    }
    v
}

#[cfg(test)]
#[path = "find_cache_tests.rs"]
mod tests;
