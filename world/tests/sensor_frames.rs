//! The same seed gives the same sensor frames, images included, byte for
//! byte; another seed does not.

use protocol::config::MissionConfig;
use protocol::wire::{self, Command, Downstream, DriveCommand};
use world::{World, WorldOptions};

/// Every participant's encoded tick for `ticks` ticks of rovers that drive,
/// turn and look every tenth tick.
fn frames(seed: u64, ticks: u64) -> Vec<Vec<u8>> {
    let mut config = MissionConfig::default();
    config.terrain.size_m = 300.0;
    config.mission.cache_max_distance_m = 100.0;
    "1997-07-04T20:40:40Z".clone_into(&mut config.site.start_utc);
    let participants = config.participants();
    let n = participants.len();
    let mut world =
        World::new(&config, participants, WorldOptions { seed, ..WorldOptions::default() }).expect("a world");
    let mut out = Vec::new();
    let mut buf = Vec::new();
    for t in 0..ticks {
        for p in 0..n as u8 {
            wire::encode_vec(&Downstream::Tick(world.tick_for(p)), &mut buf).expect("encodes");
            out.push(buf.clone());
        }
        for p in 0..n as u8 {
            let command = Command {
                tick: t,
                participant: p,
                drive: DriveCommand { speed_mps: 0.3, turn_rate_radps: 0.02 * f32::from(p) },
                want_images: t % 10 == 0,
                ..Command::default()
            };
            world.stage(p, &command);
        }
        world.advance();
        world.next_tick();
    }
    out
}

#[test]
fn same_seed_same_sensor_frames_byte_for_byte() {
    let a = frames(5, 60);
    let b = frames(5, 60);
    assert_eq!(a.len(), b.len());
    assert!(a == b, "two worlds of one seed told their rovers different things");
    // Images were rendered and delivered: some ticks carry a stereo pair.
    assert!(a.iter().any(|f| f.len() > 64 * 1024), "no tick carried images");
    let c = frames(6, 60);
    assert!(a != c, "another seed must give another mission");
}
