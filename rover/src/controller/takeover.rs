//! ALLIANCE per site (Parker 1998): each cache site's search is a task of
//! its own. A retrieval rover that has grown impatient takes over the search
//! of one site and says so (`Takeover { task: site }`); every rover keeps who
//! holds which site, so an impatient teammate takes a *different* site
//! rather than trailing a rover that has no route to lead it along. Two that
//! claim one site on the same tick settle it by index: the lower keeps it and
//! the other takes the next open one.

use protocol::event::EventKind;
use protocol::messages::{Pose, RadioMessage, RoverActivity};
use protocol::names::Role;

use super::{Controller, Task, ROCKY_LABEL, SCOUT_ALIVE_S};
use crate::drive;
use crate::impatience::Inputs;

impl Controller {
    /// A site neither reported nor searched in vain.
    fn site_open(&self, i: usize) -> bool {
        !self.reported.get(i).copied().unwrap_or(true) && !self.searched.get(i).copied().unwrap_or(false)
    }

    /// Another rover holds the search of site `i`, has been heard lately, and
    /// its beacon says it searches (or sleeps): a claim dies with its
    /// claimant, and lapses when the claimant is sent to fetch a cache or
    /// goes home. Why the second: a searcher that sights a cache claims the
    /// next site and is then sent to fetch the cache; its claim kept the site
    /// from everyone else until the lander, seeing every taker back, sent all
    /// home with the site unsearched (campaign seed 1, mission 13 of
    /// `59c9ad9`). A rover never heard since this one's start or restart
    /// counts as alive and searching.
    fn claimed_by_other(&self, i: usize, now_s: f64) -> bool {
        let holds = |r: u8| {
            self.heard_beacon.get(usize::from(r)).copied().flatten().is_none_or(|(t, activity)| {
                now_s - t < SCOUT_ALIVE_S && matches!(activity, RoverActivity::Searching | RoverActivity::Sleeping)
            })
        };
        self.claims.get(i).copied().flatten().is_some_and(|r| r != self.index && holds(r))
    }

    /// The next site to search from `pose`: the nearest open one no
    /// teammate holds; a retrieval rover searching while the scout lives
    /// takes the one farthest from the scout instead. The scout, whose
    /// search every site is, falls back on sites a teammate holds once no
    /// other is open (a taker may die on the way).
    pub(super) fn next_search(&self, pose: Pose, now_s: f64) -> Task {
        let Some(brief) = &self.brief else {
            return Task::Done;
        };
        let away = match self.scout_heard {
            Some((p, t)) if self.role == Role::Retrieval && now_s - t < SCOUT_ALIVE_S => Some((p.x_m, p.y_m)),
            _ => None,
        };
        let from = (pose.x_m, pose.y_m);
        let free = |i: usize| self.site_open(i) && !self.claimed_by_other(i, now_s);
        let site = drive::next_site(&brief.hints, free, from, away).or_else(|| {
            (self.role == Role::Scout)
                .then(|| drive::next_site(&brief.hints, |i| self.site_open(i), from, None))
                .flatten()
        });
        match site {
            Some(i) => {
                let h = &brief.hints[i];
                let spacing = 2.0 * crate::GOAL_CAMERA_SPACING_M;
                let mut route = drive::spiral(h.x_m, h.y_m, spacing, h.radius_m);
                // The cache is anywhere in the circle alike, and rocky ground is
                // crossed at 2 cm/s against 30: the smooth ground is searched
                // first, the rocky waypoints after it (each part in spiral order).
                route.sort_by_key(|&(x, y)| brief.crude.label(x, y) >= ROCKY_LABEL);
                Task::Search { hint: i, route, next: 0 }
            }
            None => Task::Home,
        }
    }

    /// Moves on to the next site; a retrieval rover claims it on the radio.
    pub(super) fn search_next_site(&mut self, pose: Pose, now_s: f64) {
        self.task = self.next_search(pose, now_s);
        if let (Role::Retrieval, Task::Search { hint, .. }) = (self.role, &self.task) {
            let site = *hint as u8;
            self.send(&RadioMessage::Takeover { task: site });
        }
    }

    /// A teammate took over the search of `site`.
    pub(super) fn hear_takeover(&mut self, sender: u8, site: u8, pose: Pose, now_s: f64) {
        let i = usize::from(site);
        if sender == self.index || i >= self.claims.len() {
            return;
        }
        let mine = self.scouting && matches!(self.task, Task::Search { hint, .. } if hint == i);
        if mine && self.index < sender {
            return;
        }
        if self.claims[i].is_none_or(|r| sender < r) {
            self.claims[i] = Some(sender);
        }
        if mine && self.role == Role::Retrieval {
            self.search_next_site(pose, now_s);
        }
    }

    /// ALLIANCE: a waiting retrieval rover grows impatient with the sites
    /// nobody searches (fast once the scout has been silent too long) and
    /// takes the search of one of them over.
    pub(super) fn consider_takeover(&mut self, tick: u64, pose: Pose) {
        if self.role != Role::Retrieval || self.scouting || self.brief.is_none() {
            return;
        }
        let now_s = protocol::clock::tick_to_seconds(tick);
        let open = (0..self.reported.len()).filter(|&i| self.site_open(i));
        let (mut any, mut free) = (false, false);
        for i in open {
            any = true;
            free |= !self.claimed_by_other(i, now_s);
        }
        let inputs = Inputs { task_open: any, busy: self.task != Task::Wait, taken_by_other: !free };
        if self.impatience.step(now_s, protocol::clock::TICK_SECONDS, inputs) {
            tracing::warn!(motivation = self.impatience.motivation(), "impatient: taking over a site's search");
            self.take_over(pose, now_s);
        }
    }

    /// Starts searching the next free site in the scout's stead, if one is left.
    pub(super) fn take_over(&mut self, pose: Pose, now_s: f64) {
        if let Task::Search { hint, .. } = self.next_search(pose, now_s) {
            self.scouting = true;
            self.events.push(EventKind::Takeover { task: format!("search of site {hint}") });
            self.search_next_site(pose, now_s);
        }
    }
}

#[cfg(test)]
mod tests {
    use protocol::messages::{Pose, RoverActivity};
    use protocol::names::Role;
    use protocol::wire::{Brief, CacheHint, CrudeBrief};

    use super::super::{Controller, Task};

    /// A retrieval rover at the lander (0, 0) with four sites: 0 nearest, then 1, 2, 3.
    fn rover(index: u8) -> Controller {
        let mut c = Controller::new(index, Role::Retrieval);
        let hints: Vec<CacheHint> = [(0.0, 100.0), (150.0, 0.0), (0.0, -200.0), (-250.0, 0.0)]
            .iter()
            .enumerate()
            .map(|(i, &(x_m, y_m))| CacheHint { cache: i as u8, x_m, y_m, radius_m: 50.0 })
            .collect();
        let n = hints.len();
        c.brief = Some(Brief {
            zone_m: 1000.0,
            lander: Pose::default(),
            hints,
            top_speed_mps: 0.3,
            beacon_period_ticks: 100,
            crude: CrudeBrief { cols: 1, rows: 1, cell_m: 1000.0, labels: vec![0] },
            ack: protocol::link::AckParams::default(),
        });
        c.reported = vec![false; n];
        c.searched = vec![false; n];
        c.claims = vec![None; n];
        c
    }

    fn site(c: &Controller) -> Option<usize> {
        match c.task {
            Task::Search { hint, .. } => Some(hint),
            _ => None,
        }
    }

    /// Steps the rover's impatience, the scout silent, until it takes a site over.
    fn wait_until_impatient(c: &mut Controller) {
        for tick in 0..10_000 {
            c.consider_takeover(tick, Pose::default());
            if c.scouting {
                return;
            }
        }
        panic!("never grew impatient");
    }

    #[test]
    fn a_second_taker_searches_another_site_than_the_first() {
        let mut first = rover(1);
        let mut second = rover(2);
        wait_until_impatient(&mut first);
        assert_eq!(site(&first), Some(0), "the nearest site");
        // The second hears the first's claim before its own patience runs out.
        second.hear_takeover(1, 0, Pose::default(), 0.0);
        wait_until_impatient(&mut second);
        assert_eq!(site(&second), Some(1), "the nearest site nobody holds");
    }

    #[test]
    fn two_claims_of_one_site_on_one_tick_go_to_the_lower_index() {
        let mut low = rover(1);
        let mut high = rover(2);
        wait_until_impatient(&mut low);
        wait_until_impatient(&mut high);
        assert_eq!((site(&low), site(&high)), (Some(0), Some(0)));
        low.hear_takeover(2, 0, Pose::default(), 1.0);
        high.hear_takeover(1, 0, Pose::default(), 1.0);
        assert_eq!(site(&low), Some(0), "the lower index keeps it");
        assert_eq!(site(&high), Some(1), "the other moves on");
        // Its new claim reaches the first, which keeps clear of site 1 from now on.
        low.hear_takeover(2, 1, Pose::default(), 1.0);
        low.searched[0] = true;
        low.search_next_site(Pose::default(), 2.0);
        assert_eq!(site(&low), Some(2));
    }

    #[test]
    fn with_every_open_site_held_the_rover_stays_patient() {
        let mut c = rover(2);
        for s in 0..4 {
            c.hear_takeover(1, s, Pose::default(), 0.0);
        }
        for tick in 0..10_000 {
            c.consider_takeover(tick, Pose::default());
        }
        assert!(!c.scouting);
        assert_eq!(c.task, Task::Wait);
    }

    #[test]
    fn a_site_is_searched_on_smooth_ground_first() {
        let mut c = rover(1);
        // West of x = 500 smooth (label 0), east of it rocky (label 7).
        let brief = c.brief.as_mut().expect("briefed");
        brief.hints = vec![CacheHint { cache: 0, x_m: 500.0, y_m: 250.0, radius_m: 60.0 }];
        brief.crude = CrudeBrief { cols: 2, rows: 1, cell_m: 500.0, labels: vec![0x70] };
        let Task::Search { route, .. } = c.next_search(Pose::default(), 0.0) else { panic!("no search") };
        let first_rocky = route.iter().position(|p| p.0 >= 500.0).expect("some rocky waypoints");
        assert!(first_rocky > route.len() / 3, "the smooth half comes first: {first_rocky} of {}", route.len());
        assert!(route[first_rocky..].iter().all(|p| p.0 >= 500.0), "then only the rocky part");
    }

    #[test]
    fn a_searcher_heads_for_the_homing_beacon_of_an_unreported_cache_its_sites_first() {
        use crate::brain::Target;
        use protocol::wire::{BeaconFix, SensorFrame};
        let mut c = rover(1);
        wait_until_impatient(&mut c);
        assert_eq!(site(&c), Some(0));
        let mut s = SensorFrame { pose: Pose { x_m: 10.0, y_m: 0.0, heading_rad: 0.0 }, ..SensorFrame::default() };
        assert_eq!(c.homing(&s), None, "nothing heard: the spiral goes on");
        // Cache 2 dead ahead at 50 m, cache 0 (the site's) 100 m to the right (east).
        s.beacons[0] = Some(BeaconFix { beacon: 2, range_m: 50.0, bearing_rad: 0.0 });
        s.beacons[1] = Some(BeaconFix { beacon: 0, range_m: 100.0, bearing_rad: std::f32::consts::FRAC_PI_2 });
        let Some(Target::Waypoint { x_m, y_m }) = c.homing(&s) else { panic!("no homing target") };
        assert!((x_m - 110.0).abs() < 1e-3 && y_m.abs() < 1e-3, "to the site's own cache: {x_m}, {y_m}");
        // Once cache 0 is reported, the other one heard.
        c.reported[0] = true;
        let Some(Target::Waypoint { x_m, y_m }) = c.homing(&s) else { panic!("no homing target") };
        assert!((x_m - 10.0).abs() < 1e-3 && (y_m - 50.0).abs() < 1e-3, "{x_m}, {y_m}");
        c.reported[2] = true;
        assert_eq!(c.homing(&s), None, "reported caches are not chased again");
    }

    #[test]
    fn a_claim_dies_with_its_claimant() {
        let mut c = rover(2);
        for s in 0..4 {
            c.hear_takeover(1, s, Pose::default(), 0.0);
        }
        // Rover 1 was heard at t = 0 s, searching, and not since.
        c.heard_beacon = vec![None, Some((0.0, RoverActivity::Searching))];
        assert!(c.claimed_by_other(0, 100.0), "heard lately: its claims hold");
        assert!(!c.claimed_by_other(0, 700.0), "silent ten minutes: its claims are void");
        let Task::Search { hint, .. } = c.next_search(Pose::default(), 700.0) else { panic!("no site taken") };
        assert_eq!(hint, 0, "the nearest site, though the silent rover held it");
    }

    #[test]
    fn a_retrieval_rover_parked_for_good_goes_out_for_a_cache_found_later() {
        use protocol::messages::DispatchOrder;
        // Campaign seed 1, mission 2: every cache known then was home, so
        // the lander parked its rovers; the scout found the fourth a sol
        // later, and the rover it sent stayed parked: 3 of 4, all alive.
        let mut c = rover(2);
        c.task = Task::Done;
        c.obey(DispatchOrder::Retrieve { cache: 3, x_m: -250.0, y_m: 0.0 }, Pose::default(), 0.0);
        assert_eq!(c.task, Task::Fetch { cache: 3, x_m: -250.0, y_m: 0.0, best_m: None, stalled_ticks: 0 });
        // Sending it home again parks nothing it is fetching.
        c.obey(DispatchOrder::GoHome, Pose::default(), 1.0);
        assert!(matches!(c.task, Task::Fetch { cache: 3, .. }));
        // A scout that is done stays done.
        let mut scout = Controller::new(0, Role::Scout);
        scout.task = Task::Done;
        scout.obey(DispatchOrder::Retrieve { cache: 3, x_m: 0.0, y_m: 0.0 }, Pose::default(), 0.0);
        assert_eq!(scout.task, Task::Done);
    }

    #[test]
    fn a_claim_lapses_while_its_claimant_fetches_a_cache() {
        let mut c = rover(2);
        c.hear_takeover(1, 0, Pose::default(), 0.0);
        c.heard_beacon = vec![None, Some((0.0, RoverActivity::Searching))];
        assert!(c.claimed_by_other(0, 10.0), "a searcher's claim holds");
        c.heard_beacon[1] = Some((0.0, RoverActivity::Sleeping));
        assert!(c.claimed_by_other(0, 10.0), "and holds through the night");
        c.heard_beacon[1] = Some((0.0, RoverActivity::Approaching));
        assert!(!c.claimed_by_other(0, 10.0), "sent to fetch a cache, it searches no more");
        let Task::Search { hint, .. } = c.next_search(Pose::default(), 10.0) else { panic!("no site taken") };
        assert_eq!(hint, 0);
    }
}
