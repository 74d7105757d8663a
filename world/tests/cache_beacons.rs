//! Every cache container lying in the zone is heard by its homing beacon
//! within 200 m (DESIGN §5), at about its true range and bearing; with
//! `mission.cache_beacons` off, nothing is heard before the scout deploys one.

use protocol::config::MissionConfig;
use protocol::names::Role;
use protocol::wire::{Command, DriveCommand};
use world::{World, WorldOptions};

/// A small zone whose four caches all lie within 100 m of the lander, after
/// a few ticks of rovers standing still; each rover's fixes and true pose.
fn fixes(cache_beacons: bool) -> (World, Vec<(protocol::messages::Pose, Vec<protocol::wire::BeaconFix>)>) {
    let mut config = MissionConfig::default();
    config.terrain.size_m = 300.0;
    config.mission.cache_max_distance_m = 100.0;
    config.mission.cache_beacons = cache_beacons;
    let participants = config.participants();
    let n = participants.len() as u8;
    let mut world = World::new(&config, participants, WorldOptions { seed: 9, ..WorldOptions::default() }).unwrap();
    for t in 0..3 {
        for p in 0..n {
            world.stage(p, &Command { tick: t, participant: p, drive: DriveCommand::default(), ..Command::default() });
        }
        world.advance();
        world.next_tick();
    }
    let rovers = (0..n)
        .filter(|&p| world.participants()[usize::from(p)].role != Role::Lander)
        .map(|p| world.tick_for(p).sensors)
        .map(|s| (s.pose, s.beacons.iter().flatten().copied().collect()))
        .collect();
    (world, rovers)
}

#[test]
fn each_lying_cache_is_heard_at_its_range_and_bearing() {
    let (world, rovers) = fixes(true);
    let caches = &world.zone().caches;
    assert_eq!(rovers.len(), 3, "scout and two retrieval rovers");
    for (pose, heard) in &rovers {
        assert_eq!(heard.len(), caches.len(), "every cache within 200 m is heard: {heard:?}");
        for fix in heard {
            let c = &caches[usize::from(fix.beacon)];
            let (dx, dy) = (c.x_m - f64::from(pose.x_m), c.y_m - f64::from(pose.y_m));
            let range = dx.hypot(dy);
            assert!((f64::from(fix.range_m) - range).abs() < 5.0, "range {} against {range}", fix.range_m);
            let a = f64::from(pose.heading_rad + fix.bearing_rad);
            let (x, y) = (
                f64::from(pose.x_m) + f64::from(fix.range_m) * a.sin(),
                f64::from(pose.y_m) + f64::from(fix.range_m) * a.cos(),
            );
            assert!(
                (x - c.x_m).hypot(y - c.y_m) < 10.0,
                "fix of cache {} points {:.1} m off",
                fix.beacon,
                (x - c.x_m).hypot(y - c.y_m)
            );
        }
        let mut ids: Vec<u8> = heard.iter().map(|f| f.beacon).collect();
        ids.sort_unstable();
        ids.dedup();
        assert_eq!(ids.len(), heard.len(), "one fix a cache");
    }
}

#[test]
fn without_cache_beacons_nothing_is_heard_before_the_scout_deploys_one() {
    let (_, rovers) = fixes(false);
    assert!(rovers.iter().all(|(_, heard)| heard.is_empty()), "{rovers:?}");
}
