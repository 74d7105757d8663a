use super::*;

const SCOUT: u8 = 1;
const R1: u8 = 2;
const R2: u8 = 3;

fn rovers() -> Vec<RoverView> {
    vec![
        RoverView { rover: SCOUT, role: Role::Scout, alive: true, x_m: 500.0, y_m: 500.0 },
        RoverView { rover: R1, role: Role::Retrieval, alive: true, x_m: 501.0, y_m: 500.0 },
        RoverView { rover: R2, role: Role::Retrieval, alive: true, x_m: 502.0, y_m: 500.0 },
    ]
}

fn caches() -> Vec<CacheView> {
    [(0, 700.0, 500.0), (1, 350.0, 500.0), (2, 500.0, 900.0), (3, 500.0, 100.0)]
        .into_iter()
        .map(|(cache, x_m, y_m)| CacheView { cache, x_m, y_m, status: CacheStatus::Hinted })
        .collect()
}

/// Step until no new orders come (at most 5 steps), collecting them all.
fn settle(s: &mut Strategy, caches: &[CacheView], rovers: &[RoverView]) -> Vec<Decision> {
    let mut all = Vec::new();
    for _ in 0..5 {
        let out = s.step(&StrategyInputs { caches, rovers }).to_vec();
        if out.is_empty() {
            return all;
        }
        all.extend(out);
    }
    panic!("orders never settled: {all:?}");
}

fn set(caches: &mut [CacheView], cache: u8, status: CacheStatus) {
    caches.iter_mut().find(|c| c.cache == cache).expect("cache").status = status;
}

#[test]
fn the_papers_mission_strategy_step_by_step() {
    let mut s = Strategy::new();
    let mut c = caches();
    let mut r = rovers();

    // Deployed at the lander: the scout heads for the nearest site, one
    // retrieval rover follows it, the other waits.
    let orders = settle(&mut s, &c, &r);
    let first = match s.order(SCOUT) {
        Some(Decision::Scout { cache, .. }) => cache,
        other => panic!("scout order {other:?}"),
    };
    assert_eq!(first, 1, "site 1 is 150 m away, the nearest");
    assert_eq!(s.order(R1), Some(Decision::Follow { rover: R1, leader: SCOUT, toward: first }));
    assert_eq!(s.order(R2), None, "only one rover follows");
    assert_eq!(orders.len(), 2);

    // The scout finds the first cache: the follower is dispatched to it, the
    // scout heads for the next site, the other rover goes on an intersection path.
    set(&mut c, first, CacheStatus::Found);
    r[0].x_m = 350.0;
    r[1].x_m = 355.0;
    let orders = settle(&mut s, &c, &r);
    assert!(orders.contains(&Decision::Dispatch { rover: R1, cache: first }), "{orders:?}");
    let second = match s.order(SCOUT) {
        Some(Decision::Scout { cache, .. }) => cache,
        other => panic!("scout order {other:?}"),
    };
    assert_ne!(second, first);
    assert_eq!(s.order(R2), Some(Decision::Follow { rover: R2, leader: SCOUT, toward: second }));

    // Acquisition keeps R1 busy; its return frees it for the next found cache.
    set(&mut c, first, CacheStatus::Acquired);
    assert!(settle(&mut s, &c, &r).is_empty(), "nothing changes while R1 carries");
    set(&mut c, first, CacheStatus::Returned);
    set(&mut c, second, CacheStatus::Found);
    let orders = settle(&mut s, &c, &r);
    assert!(
        orders.iter().any(|d| matches!(d, Decision::Dispatch { cache, .. } if *cache == second)),
        "the second cache is fetched: {orders:?}"
    );

    // Everything known comes home: everyone goes home, once.
    for k in 0..4 {
        set(&mut c, k, CacheStatus::Returned);
    }
    let orders = settle(&mut s, &c, &r);
    for rover in [SCOUT, R1, R2] {
        assert!(orders.contains(&Decision::GoHome { rover }), "{rover} not sent home: {orders:?}");
    }
    assert!(settle(&mut s, &c, &r).is_empty());
}

#[test]
fn the_nearest_available_rover_gets_a_found_cache() {
    let mut s = Strategy::new();
    let mut c = caches();
    let mut r = rovers();
    settle(&mut s, &c, &r);
    // R1 follows the scout toward site 1; site 0 (east) is found by someone:
    // R2, nearer to it, gets it; R1 is not taken off the escort for it.
    r[2].x_m = 690.0;
    set(&mut c, 0, CacheStatus::Found);
    settle(&mut s, &c, &r);
    assert_eq!(s.order(R2), Some(Decision::Dispatch { rover: R2, cache: 0 }));
    assert!(matches!(s.order(R1), Some(Decision::Follow { .. })));
}

#[test]
fn a_dead_retrieval_rovers_found_cache_goes_to_another() {
    let mut s = Strategy::new();
    let mut c = caches();
    let mut r = rovers();
    settle(&mut s, &c, &r);
    set(&mut c, 1, CacheStatus::Found);
    settle(&mut s, &c, &r);
    assert_eq!(s.order(R1), Some(Decision::Dispatch { rover: R1, cache: 1 }));
    r[1].alive = false;
    settle(&mut s, &c, &r);
    assert_eq!(s.order(R1), None);
    assert_eq!(s.order(R2), Some(Decision::Dispatch { rover: R2, cache: 1 }));
}

#[test]
fn without_a_scout_each_retrieval_rover_takes_a_different_site_over() {
    let mut s = Strategy::new();
    let c = caches();
    let mut r = rovers();
    settle(&mut s, &c, &r);
    r[0].alive = false;
    settle(&mut s, &c, &r);
    let site = |k: u8| match s.order(k) {
        Some(Decision::Scout { cache, .. }) => cache,
        other => panic!("rover {k} does not search: {other:?}"),
    };
    // Nobody follows a rover that spirals through a site: both search, apart.
    let (a, b) = (site(R1), site(R2));
    assert_ne!(a, b, "two takers, two sites");
    assert!([a, b].contains(&1), "the nearest site is searched first: {a}, {b}");
    // A taker keeps its site while it is unfound, and the other keeps clear of it.
    assert!(settle(&mut s, &c, &r).is_empty());
    // A cache found: a taker leaves its search to fetch it.
    let mut c = c;
    set(&mut c, 2, CacheStatus::Found);
    let orders = settle(&mut s, &c, &r);
    assert!(orders.iter().any(|d| matches!(d, Decision::Dispatch { cache: 2, .. })), "{orders:?}");
}

#[test]
fn a_cache_given_up_is_tried_again_once_nothing_else_waits() {
    let mut s = Strategy::new();
    let mut c = caches();
    let mut r = rovers();
    r[2].alive = false;
    for k in 0..4 {
        set(&mut c, k, if k == 2 { CacheStatus::Lost } else { CacheStatus::Returned });
    }
    let orders = settle(&mut s, &c, &r);
    assert!(orders.contains(&Decision::Dispatch { rover: R1, cache: 2 }), "{orders:?}");
    assert!(!orders.contains(&Decision::GoHome { rover: R1 }), "not home while a cache is out: {orders:?}");
}

#[test]
fn the_strategy_graph_draws_every_node() {
    let s = Strategy::new();
    let dot = ffh::to_dot(s.graph(), "strategy");
    for n in s.graph().nodes() {
        assert!(dot.contains(&n.name), "missing {}", n.name);
    }
    assert!(s.graph().find("follow_scout").is_some());
}

#[test]
fn a_rover_whose_cache_is_given_up_is_free_for_the_next() {
    let mut s = Strategy::new();
    let mut c = caches();
    let mut r = rovers();
    set(&mut c, 1, CacheStatus::Found);
    settle(&mut s, &c, &r);
    assert_eq!(s.order(R1), Some(Decision::Dispatch { rover: R1, cache: 1 }));
    // R2 dead, so R1 is the only candidate; R1 gives cache 1 up.
    r[2].alive = false;
    set(&mut c, 1, CacheStatus::Lost);
    set(&mut c, 3, CacheStatus::Found);
    let orders = settle(&mut s, &c, &r);
    assert!(orders.contains(&Decision::Dispatch { rover: R1, cache: 3 }), "the found one first: {orders:?}");
    assert!(
        !orders.iter().any(|d| matches!(d, Decision::Dispatch { cache: 1, .. })),
        "the cache given up waits while a found one is out"
    );
}
