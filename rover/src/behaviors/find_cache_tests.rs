use std::f32::consts::{FRAC_PI_2, PI};

use ffh::Direction;

use super::*;
use crate::behaviors::avoid::{BACK_UP, TURN_LEFT};

fn clear_day() -> FindCacheInputs {
    FindCacheInputs {
        memberships: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        heading_rad: FRAC_PI_2,
        goal_bearing_rad: Some(FRAC_PI_2),
        goal_distance_m: Some(150.0),
        night: 1.0,
        good_health: 1.0,
        dt_s: 0.1,
        progress: true,
        ..FindCacheInputs::default()
    }
}

#[test]
fn graph_has_the_papers_nodes() {
    let fc = FindCache::new(1);
    for name in [
        "motivation",
        "night",
        "good_health",
        "find_cache",
        "approach_goal",
        "explore",
        "avoid_obstacle",
        "approach_patience",
        "rest",
    ] {
        assert!(fc.graph().find(name).is_some(), "missing {name}");
    }
    let fc_node = fc.graph().find("find_cache").expect("node");
    assert_eq!(fc.graph().node(fc_node).rule, Rule::Multiplicative);
}

#[test]
fn clear_view_toward_a_known_goal_approaches_at_top_speed() {
    let mut fc = FindCache::new(1);
    let d = fc.step(&clear_day());
    assert_eq!(d.action, FindCacheAction::ApproachGoal);
    assert!(angle_between(d.direction_rad, FRAC_PI_2).abs() < 0.05, "direction {}", d.direction_rad);
    assert!((d.speed_mps - TOP_SPEED_MPS).abs() < 1e-6);
    assert!(!d.stop_at_goal);
}

#[test]
fn fig3_obstacle_ahead_north_and_goal_west_goes_west_not_south() {
    let mut fc = FindCache::new(1);
    let mut inputs = clear_day();
    inputs.heading_rad = 0.0;
    inputs.memberships = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0];
    inputs.goal_bearing_rad = Some(1.5 * PI);
    let d = fc.step(&inputs);
    assert_eq!(d.action, FindCacheAction::ApproachGoal);
    assert_eq!(Direction::nearest(d.direction_rad), Direction::W, "direction {}", d.direction_rad);
    assert!((d.speed_mps - TURN_SPEED_MPS).abs() < 1e-6, "avoidance is a turn");
}

#[test]
fn obstacle_on_the_right_bends_the_approach_left() {
    let mut fc = FindCache::new(1);
    let mut inputs = clear_day();
    inputs.heading_rad = 0.0;
    inputs.goal_bearing_rad = Some(0.0);
    inputs.memberships = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
    let d = fc.step(&inputs);
    let off = angle_between(0.0, d.direction_rad);
    assert!(off < -0.3, "should turn left of north, got {off}");
    assert_eq!(TURN_LEFT, 2);
}

#[test]
fn a_stuck_approach_loses_to_explore_within_bounded_time() {
    let mut fc = FindCache::new(7);
    let mut inputs = clear_day();
    inputs.progress = false;
    let mut t = 0.0f32;
    let mut lost_at = None;
    while t < 3600.0 {
        let d = fc.step(&inputs);
        if d.action == FindCacheAction::Explore {
            lost_at = Some(t);
            break;
        }
        assert_eq!(d.action, FindCacheAction::ApproachGoal);
        t += inputs.dt_s;
    }
    let lost_at = lost_at.expect("a stuck approach must give up within an hour");
    assert!((1000.0..=2400.0).contains(&lost_at), "gave up after {lost_at} s");
    assert!(fc.approach_stuck_s() > 1000.0);
    // Hysteresis: it does not flip straight back.
    for _ in 0..600 {
        assert_eq!(fc.step(&inputs).action, FindCacheAction::Explore);
    }
    // A new goal forgives the old one.
    fc.new_goal();
    assert_eq!(fc.approach_stuck_s(), 0.0);
    assert_eq!(fc.step(&inputs).action, FindCacheAction::ApproachGoal);
}

#[test]
fn an_approach_making_progress_never_gives_up() {
    let mut fc = FindCache::new(7);
    let inputs = clear_day();
    for _ in 0..30_000 {
        assert_eq!(fc.step(&inputs).action, FindCacheAction::ApproachGoal);
    }
    assert_eq!(fc.approach_stuck_s(), 0.0);
}

#[test]
fn late_in_the_day_or_in_ill_health_it_rests() {
    let mut fc = FindCache::new(1);
    let mut inputs = clear_day();
    inputs.night = 0.01;
    let d = fc.step(&inputs);
    assert_eq!(d.action, FindCacheAction::Rest);
    assert_eq!(d.speed_mps, 0.0);
    let mut fc = FindCache::new(1);
    inputs.night = 1.0;
    inputs.good_health = 0.0;
    assert_eq!(fc.step(&inputs).action, FindCacheAction::Rest);
    // Rocky ground rests earlier in the day than clear ground.
    let mut inputs = clear_day();
    inputs.night = 0.08;
    assert_eq!(FindCache::new(1).step(&inputs).action, FindCacheAction::ApproachGoal);
    inputs.rocky = true;
    assert_eq!(FindCache::new(1).step(&inputs).action, FindCacheAction::Rest);
}

#[test]
fn speeds_follow_the_paper() {
    let mut inputs = clear_day();
    inputs.rocky = true;
    assert!((FindCache::new(1).step(&inputs).speed_mps - ROCKY_SPEED_MPS).abs() < 1e-6);

    let mut inputs = clear_day();
    inputs.goal_bearing_rad = Some(FRAC_PI_2 + PI);
    assert!((FindCache::new(1).step(&inputs).speed_mps - TURN_SPEED_MPS).abs() < 1e-6, "goal behind: a turn");

    let mut inputs = clear_day();
    inputs.visual_goal = true;
    inputs.goal_distance_m = Some(6.0);
    inputs.memberships = [0.3, 0.0, 0.0, 0.0, 0.0, 0.7];
    let d = FindCache::new(1).step(&inputs);
    assert_eq!(d.action, FindCacheAction::ApproachGoal);
    assert!((d.speed_mps - GOAL_SPEED_MPS).abs() < 1e-6);

    inputs.goal_distance_m = Some(0.8);
    let d = FindCache::new(1).step(&inputs);
    assert!(d.stop_at_goal);
    assert_eq!(d.speed_mps, 0.0);
    assert_eq!(d.label(), "at_goal");

    let mut inputs = clear_day();
    inputs.memberships = [0.5, 0.1, 0.1, 0.1, 0.1, 0.1];
    assert!((FindCache::new(1).step(&inputs).speed_mps - 0.15).abs() < 1e-6, "half confident: half speed");
    assert_eq!(BACK_UP, 3);
}

#[test]
fn without_a_goal_it_explores_in_seeded_directions() {
    let mut inputs = clear_day();
    inputs.goal_bearing_rad = None;
    inputs.goal_distance_m = None;
    let run = |seed: u64| {
        let mut fc = FindCache::new(seed);
        let mut dirs = Vec::new();
        for k in 0..20_000 {
            let d = fc.step(&inputs);
            assert_eq!(d.action, FindCacheAction::Explore);
            if k % 6000 == 0 {
                dirs.push(d.direction_rad);
            }
        }
        dirs
    };
    let a = run(3);
    assert_eq!(a, run(3), "same seed, same directions");
    assert_ne!(a, run(4), "another seed, other directions");
    assert!(a.windows(2).any(|w| (w[0] - w[1]).abs() > 1e-3), "a new leg every {EXPLORE_LEG_S} s: {a:?}");
}

#[test]
fn stepping_keeps_the_graph_buffers() {
    let mut fc = FindCache::new(1);
    let before = fc.graph().buffer_capacities();
    let mut inputs = clear_day();
    for k in 0..1000 {
        inputs.heading_rad = k as f32 * 0.01;
        inputs.blocked = k % 50 == 0;
        fc.step(&inputs);
    }
    assert_eq!(fc.graph().buffer_capacities(), before);
}

#[test]
fn nonsense_inputs_do_not_panic_and_do_not_move() {
    let mut fc = FindCache::new(1);
    let inputs = FindCacheInputs {
        memberships: [f32::NAN; 6],
        heading_rad: 0.0,
        goal_bearing_rad: Some(f32::NAN),
        night: f32::NAN,
        good_health: f32::INFINITY,
        dt_s: f32::NAN,
        ..FindCacheInputs::default()
    };
    let d = fc.step(&inputs);
    assert_eq!(d.action, FindCacheAction::Rest);
    assert!(d.direction_rad.is_finite());
}

#[test]
fn dot_draws_every_node_of_find_cache() {
    let fc = FindCache::new(1);
    let dot = ffh::to_dot(fc.graph(), "Find Cache");
    assert!(dot.starts_with("digraph"));
    for (i, n) in fc.graph().nodes().iter().enumerate() {
        assert!(dot.contains(&format!("n{i} [label=\"{}", n.name)), "missing {}", n.name);
    }
    assert_eq!(dot.matches(" -> ").count(), fc.graph().edges().len() + 1, "edges and the penalty's watch link");
}

#[test]
fn an_escape_leg_outweighs_the_goal_ahead_until_it_ends() {
    let mut fc = FindCache::new(1);
    // Blocked with the goal straight ahead (east); the leg points south-south-east.
    let leg = PI - 0.3;
    let mut inputs = clear_day();
    inputs.blocked = true;
    inputs.ground.escape_rad = Some(leg);
    let d = fc.step(&inputs);
    assert_eq!(d.action, FindCacheAction::ApproachGoal);
    assert!(angle_between(leg, d.direction_rad).abs() < 0.5, "toward the leg: {}", d.direction_rad);
    // The leg over, the goal wins again.
    inputs.blocked = false;
    inputs.ground.escape_rad = None;
    let d = fc.step(&inputs);
    assert!(angle_between(FRAC_PI_2, d.direction_rad).abs() < 0.1);
}

#[test]
fn rough_ground_ahead_bends_the_path_to_smooth_ground_without_stopping() {
    let mut fc = FindCache::new(1);
    let mut inputs = clear_day();
    // Goal east; the crude map rates east and north-east rough, south-east smooth.
    inputs.ground.rough_ahead = [0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let d = fc.step(&inputs);
    assert_eq!(d.action, FindCacheAction::ApproachGoal);
    let off = angle_between(FRAC_PI_2, d.direction_rad);
    assert!(off > 0.2 && off < 0.9, "bent toward the south-east: {off}");
    assert!(d.speed_mps > 0.0);
    // Rough all round: straight on.
    inputs.ground.rough_ahead = [1.0; 8];
    let d = fc.step(&inputs);
    assert!(angle_between(FRAC_PI_2, d.direction_rad).abs() < 0.1);
}
