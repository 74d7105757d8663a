use crate::{to_dot, BuildError, Direction, GraphBuilder, Rule, Width};

const TYRRELL: Rule = Rule::Tyrrell { alpha: 0.5, beta: 0.5 };

/// The paper's Fig. 3: a strong negative preference for north (spread to its
/// neighbours) with a weak lean away from it, and a weak goal to the west.
fn fig3() -> (crate::Graph, crate::NodeId, crate::NodeId) {
    let mut b = GraphBuilder::new();
    let avoid = b.stimulus("avoid_obstacle", Width::Directional);
    let goal = b.stimulus("approach_goal", Width::Directional);
    let mv = b.action("move", TYRRELL, Width::Directional);
    b.edge_spread(avoid, mv, 1.0, 0.5).edge_spread(goal, mv, 1.0, 0.5);
    let mut g = b.build().expect("valid graph");
    let mut avoid_bins = [0.0; 8];
    avoid_bins[Direction::N.bin()] = -1.0;
    avoid_bins[Direction::S.bin()] = 0.1;
    g.set_bins(avoid, avoid_bins);
    (g, avoid, goal)
}

#[test]
fn fig3_avoid_alone_goes_south() {
    let (mut g, _, goal) = fig3();
    g.set_bins(goal, [0.0; 8]);
    let s = g.evaluate();
    assert_eq!(s.direction, Some(Direction::S));
}

#[test]
fn fig3_avoid_north_and_weak_goal_west_goes_west_not_south() {
    let (mut g, _, goal) = fig3();
    let mut goal_bins = [0.0; 8];
    goal_bins[Direction::W.bin()] = 0.2;
    g.set_bins(goal, goal_bins);
    let s = g.evaluate();
    assert_eq!(s.direction, Some(Direction::W));
    let mv = g.find("move").expect("move node");
    let bins = g.bins(mv);
    // North is strongly refused: −1 on its own (spread adds nothing there).
    assert!((bins[Direction::N.bin()] - (-1.0)).abs() < 1e-6);
    // South keeps only avoidance's weak lean: 0.1; west gets the goal's 0.2.
    assert!((bins[Direction::S.bin()] - 0.1).abs() < 1e-6);
    assert!((bins[Direction::W.bin()] - 0.2).abs() < 1e-6);
    let heading = s.heading_rad.expect("directional");
    assert!((heading - Direction::W.heading_rad()).abs() < 0.4, "heading {heading}");
}

#[test]
fn tyrrell_rule_on_hand_computed_numbers() {
    // P⁺ = {0.6, 0.3}, P⁻ = {−0.2, −0.5}, α = 0.5, β = 0.25:
    // (0.6 + 0.5·0.9)/1.5 = 0.7 and (−0.5 + 0.25·(−0.7))/1.25 = −0.54 → 0.16.
    let mut b = GraphBuilder::new();
    let ins: Vec<_> = ["a", "b", "c", "d"].iter().map(|n| b.stimulus(n, Width::Scalar)).collect();
    let t = b.action("t", Rule::Tyrrell { alpha: 0.5, beta: 0.25 }, Width::Scalar);
    for &i in &ins {
        b.edge(i, t, 1.0);
    }
    let mut g = b.build().expect("valid graph");
    for (&i, v) in ins.iter().zip([0.6, 0.3, -0.2, -0.5]) {
        g.set(i, v);
    }
    g.evaluate();
    assert!((g.activation(t) - 0.16).abs() < 1e-6, "{}", g.activation(t));
    // Only positives: (0.6 + 0.5·0.9)/1.5 = 0.7 exactly, no negative side.
    g.set(ins[2], 0.0);
    g.set(ins[3], 0.0);
    g.evaluate();
    assert!((g.activation(t) - 0.7).abs() < 1e-6);
}

#[test]
fn additive_and_multiplicative_nodes_with_weights() {
    let mut b = GraphBuilder::new();
    let four = b.constant("four", 4.0);
    let x = b.stimulus("x", Width::Scalar);
    let sum = b.action("sum", Rule::Additive, Width::Scalar);
    let prod = b.action("prod", Rule::Multiplicative, Width::Scalar);
    b.edge(four, sum, 1.0).edge(x, sum, -2.0).edge(four, prod, 1.0).edge(x, prod, 0.5);
    let mut g = b.build().expect("valid graph");
    g.set(x, 0.5);
    g.evaluate();
    assert!((g.activation(sum) - 3.0).abs() < 1e-6);
    assert!((g.activation(prod) - 1.0).abs() < 1e-6);
}

/// Approach = drive × penalty(0.9^t) against a constant Explore of 0.5.
fn stuck_pair(recovery: f32) -> (crate::Graph, crate::NodeId, crate::NodeId) {
    let mut b = GraphBuilder::new();
    let drive = b.constant("drive", 1.0);
    let half = b.constant("half", 0.5);
    let approach = b.action("approach", Rule::Multiplicative, Width::Scalar);
    let explore = b.action("explore", Rule::Additive, Width::Scalar);
    let penalty = b.temporal_penalty("patience", 0.9, recovery, approach);
    b.edge(drive, approach, 1.0).edge(penalty, approach, 1.0).edge(half, explore, 1.0);
    (b.build().expect("valid graph"), approach, explore)
}

#[test]
fn temporal_penalty_makes_a_stuck_action_lose_within_bounded_time() {
    let (mut g, approach, explore) = stuck_pair(0.0);
    let dt = 0.1;
    let mut t = 0.0;
    let mut lost_at = None;
    while t < 60.0 {
        let s = g.evaluate();
        if s.action == explore {
            lost_at = Some(t);
            break;
        }
        assert_eq!(s.action, approach);
        g.advance(dt, false);
        t += dt;
    }
    // 0.9^t < 0.5 once t > ln 0.5 / ln 0.9 = 6.58 s.
    let lost_at = lost_at.expect("the stuck action must lose");
    assert!((6.5..=6.8).contains(&lost_at), "lost at {lost_at}");
    // Without recovery the stuck action stays beaten.
    for _ in 0..100 {
        assert_eq!(g.evaluate().action, explore);
        g.advance(dt, false);
    }
}

#[test]
fn progress_keeps_the_penalty_away_and_recovery_forgives() {
    let (mut g, approach, _) = stuck_pair(0.5);
    let penalty = g.find("patience").expect("penalty");
    for _ in 0..1000 {
        assert_eq!(g.evaluate().action, approach);
        g.advance(0.1, true);
    }
    assert_eq!(g.elapsed_s(penalty), 0.0);
    for _ in 0..100 {
        g.evaluate();
        g.advance(0.1, false);
    }
    // Lost after ~6.6 s stuck; since then elapsed recovers 0.5 s per second.
    assert_eq!(g.winner(), g.find("explore"));
    let e = g.elapsed_s(penalty);
    assert!(e > 5.0 && e < 6.6, "elapsed {e}");
    g.reset_penalties(approach);
    assert_eq!(g.elapsed_s(penalty), 0.0);
    assert_eq!(g.evaluate().action, approach);
}

#[test]
fn persistence_stops_dithering_between_near_equals() {
    let mut b = GraphBuilder::new();
    let x = b.stimulus("x", Width::Scalar);
    let y = b.stimulus("y", Width::Scalar);
    let ax = b.action("ax", Rule::Additive, Width::Scalar);
    let ay = b.action("ay", Rule::Additive, Width::Scalar);
    b.edge(x, ax, 1.0).edge(y, ay, 1.0).persistence(0.1);
    let mut g = b.build().expect("valid graph");
    g.set(x, 1.0);
    g.set(y, 0.9);
    assert_eq!(g.evaluate().action, ax);
    g.set(y, 1.05);
    assert_eq!(g.evaluate().action, ax, "5 % better is inside the 10 % margin");
    g.set(y, 1.2);
    assert_eq!(g.evaluate().action, ay);
}

#[test]
fn builder_rejects_bad_graphs() {
    let mut b = GraphBuilder::new();
    let a = b.action("a", Rule::Additive, Width::Scalar);
    let c = b.node("c", Rule::Additive, Width::Scalar);
    b.edge(a, c, 1.0).edge(c, a, 1.0);
    assert!(matches!(b.build(), Err(BuildError::Cycle(_))));

    let mut b = GraphBuilder::new();
    let d = b.stimulus("d", Width::Directional);
    let a = b.action("a", Rule::Additive, Width::Scalar);
    b.edge(d, a, 1.0);
    assert!(matches!(b.build(), Err(BuildError::WidthMismatch { .. })));

    let mut b = GraphBuilder::new();
    b.action("a", Rule::Tyrrell { alpha: 1.0, beta: 1.0 }, Width::Scalar);
    assert_eq!(b.build().err(), Some(BuildError::NoInputs("a".into())));

    let mut b = GraphBuilder::new();
    b.stimulus("s", Width::Scalar);
    b.stimulus("s", Width::Scalar);
    assert_eq!(b.build().err(), Some(BuildError::DuplicateName("s".into())));

    let mut b = GraphBuilder::new();
    let s = b.stimulus("s", Width::Scalar);
    b.temporal_penalty("p", 0.9, 0.0, s);
    assert!(matches!(b.build(), Err(BuildError::WatchesNonAction { .. })));
}

#[test]
fn evaluation_keeps_every_buffer_capacity() {
    let (mut g, _, goal) = fig3();
    let before = g.buffer_capacities();
    for k in 0..100 {
        g.set_bins(goal, crate::cosine_lobe(k as f32 * 0.1, 0.3));
        g.evaluate();
        g.advance(0.1, k % 2 == 0);
    }
    assert_eq!(g.buffer_capacities(), before);
}

#[test]
fn dot_names_every_node_and_edge() {
    let (g, _, _) = stuck_pair(0.0);
    let dot = to_dot(&g, "stuck pair");
    assert!(dot.starts_with("digraph \"stuck pair\" {"));
    assert!(dot.trim_end().ends_with('}'));
    for n in g.nodes() {
        assert!(dot.contains(&format!("\"{}\\n", n.name)), "missing {}", n.name);
    }
    assert_eq!(dot.matches("->").count(), g.edges().len() + 1, "edges plus the watch link");
    assert!(dot.contains("shape=circle"), "the penalty is a T-circle");
}
