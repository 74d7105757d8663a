//! The mission strategy of the paper's §5, coded as a free-flow hierarchy.
//!
//! 1. All rovers deploy at the lander.
//! 2. The scout heads for the first cache site (sending coarse path
//!    information); one retrieval rover follows it (Mataric's follow).
//! 3. On arrival the scout broadcasts wavelet-compressed views of the site,
//!    deploys a beacon and heads for the next site, still broadcasting its
//!    path; the follower is dispatched to the cache it led it to, and another
//!    available retrieval rover is sent on an intersection path with the scout.
//! 4. Each retrieval rover broadcasts acquisition and return.
//! 5. When every known cache is returned (or lost), everyone goes home.
//!
//! The radio parts (path, views, beacon, acquisition and return messages)
//! are the rovers' own behaviours; the lander's part is *who does what next*.
//! Each step the same small hierarchy is evaluated once per rover with that
//! rover's stimuli; its winning action becomes an order. Orders that compete
//! for one thing (a found cache, the place behind the scout) are granted by
//! activation, strongest first, so the nearest available rover gets the cache.
//! Pure: inputs in, new orders out; it remembers only the orders it gave.

use ffh::{Graph, GraphBuilder, NodeId, Rule, Width};
use protocol::names::Role;

/// Where a cache stands, as the lander knows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CacheStatus {
    /// Only its hint circle is known.
    Hinted,
    /// The scout found it and put a beacon beside it.
    Found,
    /// A retrieval rover picked it up.
    Acquired,
    Returned,
    /// Given up by the rover sent for it (it came no nearer while another
    /// found cache waited): fetched again only once no found cache waits.
    Lost,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CacheView {
    pub cache: u8,
    /// Hint centre, or the found position once found.
    pub x_m: f32,
    pub y_m: f32,
    pub status: CacheStatus,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoverView {
    /// The rover's lockstep index (what a `Dispatch` is addressed to).
    pub rover: u8,
    pub role: Role,
    pub alive: bool,
    pub x_m: f32,
    pub y_m: f32,
}

/// Everything the strategy looks at in one step.
#[derive(Debug, Clone, Copy)]
pub struct StrategyInputs<'a> {
    pub caches: &'a [CacheView],
    pub rovers: &'a [RoverView],
}

/// An order for one rover.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Decision {
    /// Head for site `cache` and search it (the scout, or a rover taking over).
    Scout {
        rover: u8,
        cache: u8,
    },
    /// Follow `leader`, which heads for site `toward`: behind it from the
    /// start, or on an intersection path toward that site.
    Follow {
        rover: u8,
        leader: u8,
        toward: u8,
    },
    /// Fetch found cache `cache` and bring it home.
    Dispatch {
        rover: u8,
        cache: u8,
    },
    GoHome {
        rover: u8,
    },
}

impl Decision {
    pub fn rover(self) -> u8 {
        match self {
            Decision::Scout { rover, .. }
            | Decision::Follow { rover, .. }
            | Decision::Dispatch { rover, .. }
            | Decision::GoHome { rover } => rover,
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            Decision::Scout { .. } => "scout",
            Decision::Follow { .. } => "follow",
            Decision::Dispatch { .. } => "dispatch",
            Decision::GoHome { .. } => "go_home",
        }
    }
}

/// Preference of retrieving over following, so a found cache is never left
/// for the sake of escorting.
const RETRIEVE_WEIGHT: f32 = 2.0;
/// Going home outranks everything once nothing is left.
const HOME_WEIGHT: f32 = 3.0;
/// Taking over the search ranks below retrieving found caches.
const TAKE_OVER_WEIGHT: f32 = 0.8;
/// The scale of "near" when several rovers could fetch a cache, m.
const NEAR_M: f32 = 500.0;

#[derive(Debug, Clone, Copy)]
struct Nodes {
    alive: NodeId,
    is_scout: NodeId,
    is_retrieval: NodeId,
    available: NodeId,
    sites_left: NodeId,
    no_sites_left: NodeId,
    found_unclaimed: NodeId,
    scout_unescorted: NodeId,
    scout_lost: NodeId,
    all_done: NodeId,
    scout_next_site: NodeId,
    scout_home: NodeId,
    retrieve: NodeId,
    follow_scout: NodeId,
    take_over: NodeId,
    go_home: NodeId,
}

fn build() -> (Graph, Nodes) {
    let mut b = GraphBuilder::new();
    let mission = b.constant("mission", 1.0);
    let alive = b.stimulus("alive", Width::Scalar);
    let is_scout = b.stimulus("is_scout", Width::Scalar);
    let is_retrieval = b.stimulus("is_retrieval", Width::Scalar);
    let available = b.stimulus("available", Width::Scalar);
    let sites_left = b.stimulus("sites_left", Width::Scalar);
    let no_sites_left = b.stimulus("no_sites_left", Width::Scalar);
    let found_unclaimed = b.stimulus("found_unclaimed_nearness", Width::Scalar);
    let scout_unescorted = b.stimulus("scout_unescorted", Width::Scalar);
    let scout_lost = b.stimulus("scout_lost", Width::Scalar);
    let all_done = b.stimulus("all_known_returned", Width::Scalar);
    let wait_bias = b.constant("wait_bias", 0.1);

    let live_scout = b.node("live_scout", Rule::Multiplicative, Width::Scalar);
    b.edge(mission, live_scout, 1.0).edge(alive, live_scout, 1.0).edge(is_scout, live_scout, 1.0);
    let free_retrieval = b.node("free_retrieval", Rule::Multiplicative, Width::Scalar);
    b.edge(mission, free_retrieval, 1.0).edge(alive, free_retrieval, 1.0).edge(is_retrieval, free_retrieval, 1.0);
    b.edge(available, free_retrieval, 1.0);

    let scout_next_site = b.action("scout_next_site", Rule::Multiplicative, Width::Scalar);
    b.edge(live_scout, scout_next_site, 1.0).edge(sites_left, scout_next_site, 1.0);
    let scout_home = b.action("scout_home", Rule::Multiplicative, Width::Scalar);
    b.edge(live_scout, scout_home, 0.5).edge(no_sites_left, scout_home, 1.0);
    let retrieve = b.action("retrieve_found_cache", Rule::Multiplicative, Width::Scalar);
    b.edge(free_retrieval, retrieve, RETRIEVE_WEIGHT).edge(found_unclaimed, retrieve, 1.0);
    let follow_scout = b.action("follow_scout", Rule::Multiplicative, Width::Scalar);
    b.edge(free_retrieval, follow_scout, 1.0).edge(scout_unescorted, follow_scout, 1.0);
    let take_over = b.action("take_over_search", Rule::Multiplicative, Width::Scalar);
    b.edge(free_retrieval, take_over, TAKE_OVER_WEIGHT)
        .edge(scout_lost, take_over, 1.0)
        .edge(sites_left, take_over, 1.0);
    let go_home = b.action("go_home", Rule::Multiplicative, Width::Scalar);
    b.edge(all_done, go_home, HOME_WEIGHT).edge(alive, go_home, 1.0);
    let wait = b.action("wait", Rule::Multiplicative, Width::Scalar);
    b.edge(wait_bias, wait, 1.0).edge(alive, wait, 1.0);

    let graph = b.build().expect("the strategy graph is well formed (checked by its tests)");
    let nodes = Nodes {
        alive,
        is_scout,
        is_retrieval,
        available,
        sites_left,
        no_sites_left,
        found_unclaimed,
        scout_unescorted,
        scout_lost,
        all_done,
        scout_next_site,
        scout_home,
        retrieve,
        follow_scout,
        take_over,
        go_home,
    };
    (graph, nodes)
}

/// One rover's wish this step, before claims are settled.
#[derive(Debug, Clone, Copy)]
struct Wish {
    activation: f32,
    decision: Decision,
}

/// The lander's mission strategy.
#[derive(Debug, Clone)]
pub struct Strategy {
    graph: Graph,
    nodes: Nodes,
    /// The order in force per rover index.
    orders: [Option<Decision>; 256],
    wishes: Vec<Wish>,
    out: Vec<Decision>,
}

impl Default for Strategy {
    fn default() -> Self {
        Self::new()
    }
}

fn b(v: bool) -> f32 {
    if v {
        1.0
    } else {
        0.0
    }
}

fn distance(r: &RoverView, c: &CacheView) -> f32 {
    (r.x_m - c.x_m).hypot(r.y_m - c.y_m)
}

impl Strategy {
    pub fn new() -> Self {
        let (graph, nodes) = build();
        Self { graph, nodes, orders: [None; 256], wishes: Vec::with_capacity(32), out: Vec::with_capacity(32) }
    }

    /// The hierarchy, for drawing (`bismarc ffh --dot --graph strategy`).
    pub fn graph(&self) -> &Graph {
        &self.graph
    }

    /// The order in force for `rover`.
    pub fn order(&self, rover: u8) -> Option<Decision> {
        self.orders[rover as usize]
    }

    /// One step: the orders that are new or changed since the last step.
    pub fn step(&mut self, inputs: &StrategyInputs<'_>) -> &[Decision] {
        self.out.clear();
        self.wishes.clear();
        // A dead rover's order lapses (its cache, if only found, is free again).
        for r in inputs.rovers.iter().filter(|r| !r.alive) {
            self.orders[r.rover as usize] = None;
        }
        for r in inputs.rovers.iter().filter(|r| r.alive) {
            if let Some(w) = self.wish(inputs, r) {
                self.wishes.push(w);
            }
        }
        // Strongest first; ties by rover index, so the outcome is deterministic.
        self.wishes
            .sort_by(|a, b| b.activation.total_cmp(&a.activation).then(a.decision.rover().cmp(&b.decision.rover())));
        for k in 0..self.wishes.len() {
            let d = self.wishes[k].decision;
            if self.orders[d.rover() as usize] == Some(d) || !self.still_free(inputs, d) {
                continue;
            }
            self.orders[d.rover() as usize] = Some(d);
            self.out.push(d);
        }
        &self.out
    }

    /// Whether what `d` claims is still unclaimed by another rover's order.
    fn still_free(&self, inputs: &StrategyInputs<'_>, d: Decision) -> bool {
        match d {
            Decision::Dispatch { rover, cache } => !self.claimed_by_other(inputs, cache, rover),
            Decision::Follow { rover, leader, .. } => !self.escorted_by_other(inputs, leader, rover),
            // One searcher a site: a takeover is granted only for a site no one else searches.
            Decision::Scout { rover, cache } => {
                inputs.rovers.iter().any(|r| r.rover == rover && r.role == Role::Scout)
                    || !self.searched_by_other(inputs, cache, rover)
            }
            Decision::GoHome { .. } => true,
        }
    }

    fn claimed_by_other(&self, inputs: &StrategyInputs<'_>, cache: u8, me: u8) -> bool {
        inputs.rovers.iter().any(|r| {
            r.rover != me
                && r.alive
                && self.orders[r.rover as usize] == Some(Decision::Dispatch { rover: r.rover, cache })
        })
    }

    fn escorted_by_other(&self, inputs: &StrategyInputs<'_>, leader: u8, me: u8) -> bool {
        inputs.rovers.iter().any(|r| {
            r.rover != me
                && r.alive
                && matches!(self.orders[r.rover as usize], Some(Decision::Follow { leader: l, .. }) if l == leader)
        })
    }

    /// Another live rover was sent to search site `cache` in the scout's stead.
    fn searched_by_other(&self, inputs: &StrategyInputs<'_>, cache: u8, me: u8) -> bool {
        inputs.rovers.iter().any(|r| {
            r.rover != me
                && r.alive
                && r.role != Role::Scout
                && matches!(self.orders[r.rover as usize], Some(Decision::Scout { cache: c, .. }) if c == cache)
        })
    }

    /// The live scout, the one rover worth following: its route leads to a
    /// site, while a rover that took a site over spirals through it.
    fn live_scout<'a>(inputs: &StrategyInputs<'a>) -> Option<&'a RoverView> {
        inputs.rovers.iter().find(|r| r.alive && r.role == Role::Scout)
    }

    /// A rover is committed while it fetches a cache not yet returned or lost.
    fn committed(&self, inputs: &StrategyInputs<'_>, rover: u8) -> bool {
        match self.orders[rover as usize] {
            Some(Decision::Dispatch { cache, .. }) => inputs
                .caches
                .iter()
                .any(|c| c.cache == cache && matches!(c.status, CacheStatus::Found | CacheStatus::Acquired)),
            // A search in the scout's stead gives way to a found cache (often the one it just found).
            _ => false,
        }
    }

    fn wish(&mut self, inputs: &StrategyInputs<'_>, r: &RoverView) -> Option<Wish> {
        let n = self.nodes;
        let scout = Self::live_scout(inputs);
        let is_scout = r.role == Role::Scout || matches!(self.orders[r.rover as usize], Some(Decision::Scout { .. }));
        // A rover taking over searches a site no other taker has.
        let nearest_site = inputs
            .caches
            .iter()
            .filter(|c| c.status == CacheStatus::Hinted)
            .filter(|c| r.role == Role::Scout || !self.searched_by_other(inputs, c.cache, r.rover))
            .min_by(|a, b| distance(r, a).total_cmp(&distance(r, b)).then(a.cache.cmp(&b.cache)));
        let any_site = nearest_site.is_some();
        let nearest_found = inputs
            .caches
            .iter()
            .filter(|c| c.status == CacheStatus::Found && !self.claimed_by_other(inputs, c.cache, r.rover))
            .min_by(|a, b| distance(r, a).total_cmp(&distance(r, b)).then(a.cache.cmp(&b.cache)))
            // A cache given up is tried again (by the nearest free rover) once no found one waits.
            .or_else(|| {
                let given_up =
                    |c: &&CacheView| c.status == CacheStatus::Lost && !self.claimed_by_other(inputs, c.cache, r.rover);
                inputs.caches.iter().filter(given_up).min_by(|a, b| distance(r, a).total_cmp(&distance(r, b)))
            });
        let all_done = inputs.caches.iter().all(|c| c.status == CacheStatus::Returned);
        let scout_target = scout.and_then(|s| match self.orders[s.rover as usize] {
            Some(Decision::Scout { cache, .. }) => Some((s.rover, cache)),
            _ => None,
        });
        let unescorted = scout_target.is_some_and(|(s, _)| s != r.rover && !self.escorted_by_other(inputs, s, r.rover));
        let available = r.alive && r.role != Role::Scout && !self.committed(inputs, r.rover);

        let g = &mut self.graph;
        g.set(n.alive, b(r.alive));
        g.set(n.is_scout, b(is_scout));
        g.set(n.is_retrieval, b(r.role == Role::Retrieval));
        g.set(n.available, b(available));
        g.set(n.sites_left, b(any_site));
        g.set(n.no_sites_left, b(!any_site));
        g.set(n.found_unclaimed, nearest_found.map_or(0.0, |c| 1.0 / (1.0 + distance(r, c) / NEAR_M)));
        g.set(n.scout_unescorted, b(unescorted));
        g.set(n.scout_lost, b(scout.is_none()));
        g.set(n.all_done, b(all_done));
        let s = g.evaluate();
        let rover = r.rover;
        let decision = if s.action == n.scout_next_site || s.action == n.take_over {
            // Keep heading for the current site while it is still unfound.
            match self.orders[rover as usize] {
                Some(d @ Decision::Scout { cache, .. })
                    if inputs.caches.iter().any(|c| c.cache == cache && c.status == CacheStatus::Hinted) =>
                {
                    Some(d)
                }
                _ => nearest_site.map(|c| Decision::Scout { rover, cache: c.cache }),
            }
        } else if s.action == n.retrieve {
            nearest_found.map(|c| Decision::Dispatch { rover, cache: c.cache })
        } else if s.action == n.follow_scout {
            scout_target.map(|(leader, toward)| Decision::Follow { rover, leader, toward })
        } else if s.action == n.go_home || s.action == n.scout_home {
            Some(Decision::GoHome { rover })
        } else {
            None
        };
        decision.map(|decision| Wish { activation: s.activation, decision })
    }
}

#[cfg(test)]
#[path = "strategy_tests.rs"]
mod tests;
