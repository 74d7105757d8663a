use protocol::messages::{Pose, RadioMessage};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;

/// Worst per-axis error of a decimetre-quantized position.
const HALF_DM: f32 = LINK_STEP_M / 2.0 + 1e-4;

fn pose(x: f32, y: f32) -> Pose {
    Pose { x_m: x, y_m: y, heading_rad: 0.0 }
}

fn action(rng: &mut ChaCha8Rng) -> Action {
    Action::ALL[rng.gen_range(0..6)]
}

fn obstacle_reading(rng: &mut ChaCha8Rng) -> ObstacleReading {
    ObstacleReading {
        relative_height_m: rng.gen_range(-0.5..1.5),
        before: action(rng),
        after: action(rng),
        speed_before_mps: rng.gen_range(0.0..0.3),
        speed_after_mps: rng.gen_range(0.0..0.3),
        heading_rad: rng.gen_range(-7.0..7.0),
        pitch_rad: rng.gen_range(-0.3..0.3),
        roll_rad: rng.gen_range(-0.3..0.3),
    }
}

fn cache_reading(rng: &mut ChaCha8Rng, cache: Option<u8>) -> CacheReading {
    let mut range_m = [f32::INFINITY; RANGE_SECTORS];
    for r in &mut range_m {
        if rng.gen_bool(0.7) {
            *r = rng.gen_range(0.2..23.0);
        }
    }
    let mut classes = [Action::Forward; CLASS_SECTORS];
    for c in &mut classes {
        *c = action(rng);
    }
    CacheReading { cache, range_m, classes }
}

/// A scout map of `n` landmarks along a random walk; returns the map and the
/// poses each landmark was recorded at.
fn scout_map(seed: u64, n: usize) -> (LandmarkMap, Vec<Pose>, usize, usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut map = LandmarkMap::new(0, pose(500.0, 500.0));
    let (mut x, mut y) = (500.0f32, 500.0f32);
    let (mut no, mut nc) = (0, 0);
    let mut poses = Vec::new();
    for i in 0..n {
        x = (x + rng.gen_range(-40.0..40.0)).clamp(0.0, 1000.0);
        y = (y + rng.gen_range(-40.0..40.0)).clamp(0.0, 1000.0);
        let p = pose(x, y);
        if rng.gen_bool(0.2) {
            map.record_cache(p, &cache_reading(&mut rng, Some(i as u8))).unwrap();
            nc += 1;
        } else {
            map.record_obstacle(p, &obstacle_reading(&mut rng)).unwrap();
            no += 1;
        }
        poses.push(p);
    }
    (map, poses, no, nc)
}

#[test]
fn payloads_are_exactly_four_and_twelve_bytes() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let o = Obstacle::quantize(&obstacle_reading(&mut rng));
    let c = CacheSweep::quantize(&cache_reading(&mut rng, Some(3)));
    assert_eq!(o.to_bytes().len(), 4);
    assert_eq!(Obstacle::BYTES, 4);
    assert_eq!(c.to_bytes().len(), 12);
    assert_eq!(CacheSweep::BYTES, 12);
    // Tag + link beside the payload: 9 and 17 bytes a record, 9 a header.
    assert_eq!(segment_len(1, 0) - segment_len(0, 0), 1 + 4 + 4);
    assert_eq!(segment_len(0, 1) - segment_len(0, 0), 1 + 4 + 12);
    assert_eq!(segment_len(0, 0), SEGMENT_HEADER_BYTES);
}

#[test]
fn segment_size_follows_the_formula() {
    for seed in 0..20 {
        let n = 1 + seed as usize * 7;
        let (map, _, no, nc) = scout_map(seed, n);
        let bytes = map.segment_since(0);
        assert_eq!(bytes.len(), segment_len(no, nc), "seed {seed}");
        assert_eq!(bytes.len(), 9 + 9 * no + 17 * nc);
    }
    let (map, _, _, _) = scout_map(3, 10);
    assert!(map.segment_since(10).is_empty(), "nothing new, nothing sent");
    assert!(map.segment_since(400).is_empty());
}

#[test]
fn obstacle_payload_round_trips_every_field() {
    for before in Action::ALL {
        for after in Action::ALL {
            for (h, sb, sa, hd, p, r) in [(-128, 0, 3, 0, -7, 7), (127, 3, 0, 63, 7, -7), (0, 1, 2, 31, 0, 0)] {
                let o = Obstacle {
                    height_q: h,
                    before,
                    after,
                    speed_before: [SpeedClass::Stopped, SpeedClass::Crawl, SpeedClass::Slow, SpeedClass::Cruise][sb],
                    speed_after: [SpeedClass::Stopped, SpeedClass::Crawl, SpeedClass::Slow, SpeedClass::Cruise][sa],
                    heading_q: hd,
                    pitch_q: p,
                    roll_q: r,
                };
                assert_eq!(Obstacle::from_bytes(o.to_bytes()), Ok(o));
            }
        }
    }
}

#[test]
fn obstacle_quantization_stays_within_a_step() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..500 {
        let r = obstacle_reading(&mut rng);
        let o = Obstacle::quantize(&r);
        assert!((o.relative_height_m() - r.relative_height_m).abs() <= HEIGHT_STEP_M / 2.0 + 1e-5);
        let turn = std::f32::consts::TAU;
        let dh = (o.heading_rad() - r.heading_rad).rem_euclid(turn);
        assert!(dh.min(turn - dh) <= turn / 128.0 + 1e-4, "heading {} vs {}", o.heading_rad(), r.heading_rad);
        assert!((f32::from(o.pitch_q) * SLOPE_STEP_RAD - r.pitch_rad).abs() <= SLOPE_STEP_RAD / 2.0 + 1e-5);
        assert_eq!(SpeedClass::from_speed(0.30), SpeedClass::Cruise);
        assert_eq!(SpeedClass::from_speed(0.01), SpeedClass::Crawl);
        assert_eq!(SpeedClass::from_speed(0.03), SpeedClass::Slow);
    }
}

#[test]
fn cache_payload_round_trips_and_quantizes_ranges() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for i in 0..300 {
        let reading = cache_reading(&mut rng, (i % 5 != 0).then_some(i as u8));
        let c = CacheSweep::quantize(&reading);
        assert_eq!(CacheSweep::from_bytes(c.to_bytes()), Ok(c));
        assert_eq!(c.cache(), reading.cache);
        for (q, r) in c.range_q.iter().zip(reading.range_m) {
            if r.is_finite() {
                let back = RANGE_UNIT_M * f32::from(*q).powi(2);
                // Class k covers 0.1·(k±½)² m: the gap grows with range.
                let k = f32::from(*q);
                assert!((back - r).abs() <= RANGE_UNIT_M * (k + 0.25) + 0.1, "{r} -> {q}");
            } else {
                assert_eq!(*q, 0);
            }
        }
        assert_eq!(c.distance(&c, 0), 0);
    }
    assert_eq!(range_class(30.0), 0);
    assert_eq!(range_class(0.0), 1);
}

#[test]
fn merged_map_recovers_positions_within_quantization() {
    let (scout, poses, _, _) = scout_map(7, 60);
    let mut retrieval = LandmarkMap::new(1, pose(500.0, 500.0));
    assert_eq!(retrieval.merge(&scout.segment_since(0), 0), Ok(60));
    assert_eq!(retrieval.len(), 60);
    for (seq, p) in poses.iter().enumerate() {
        let id = LandmarkId { rover: 0, seq: seq as u16 };
        let got = retrieval.get(id).unwrap();
        assert!((got.x_m() - p.x_m).abs() <= HALF_DM, "x {} vs {}", got.x_m(), p.x_m);
        assert!((got.y_m() - p.y_m).abs() <= HALF_DM, "y {} vs {}", got.y_m(), p.y_m);
        assert_eq!(got.payload, scout.get(id).unwrap().payload);
        assert_eq!(retrieval.lookup(got.key()).filter(|l| l.id == id).count(), 1);
    }
}

#[test]
fn deltas_merge_in_pieces_repeat_harmlessly_and_survive_a_lost_one() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut scout = LandmarkMap::new(0, pose(10.0, 10.0));
    let mut deltas = Vec::new();
    let mut sent = 0;
    let mut truth = Vec::new();
    for step in 0u8..5 {
        for k in 0u8..4 {
            let p = pose(10.0 + 13.37 * f32::from(step * 4 + k), 10.0 + 7.77 * f32::from(k));
            scout.record_obstacle(p, &obstacle_reading(&mut rng)).unwrap();
            truth.push(p);
        }
        deltas.push(scout.segment_since(sent));
        sent = scout.next_seq();
    }
    let mut all = LandmarkMap::new(2, Pose::default());
    for d in &deltas {
        assert_eq!(all.merge(d, 0), Ok(4));
        assert_eq!(all.merge(d, 0), Ok(0), "a repeated delta adds nothing");
    }
    let mut lossy = LandmarkMap::new(3, Pose::default());
    for (i, d) in deltas.iter().enumerate() {
        if i != 2 {
            assert_eq!(lossy.merge(d, 0), Ok(4));
        }
    }
    assert_eq!(lossy.len(), 16);
    // The delta after the lost one is still placed right: it carries its anchor.
    for seq in 12..16u16 {
        let lm = lossy.get(LandmarkId { rover: 0, seq }).unwrap();
        let p = truth[seq as usize];
        assert!((lm.x_m() - p.x_m).abs() <= HALF_DM && (lm.y_m() - p.y_m).abs() <= HALF_DM);
    }
    // Concatenated segments merge as one message.
    let mut cat = Vec::new();
    for d in &deltas {
        cat.extend_from_slice(d);
    }
    let mut at_once = LandmarkMap::new(4, Pose::default());
    assert_eq!(at_once.merge(&cat, 0), Ok(20));
    assert_eq!(at_once.landmarks(), all.landmarks());
}

#[test]
fn segments_ride_in_radio_messages() {
    let (scout, _, _, _) = scout_map(11, 12);
    let msg = RadioMessage::MapDelta { landmarks: scout.segment_since(0) };
    let mut buf = Vec::new();
    msg.encode_into(&mut buf).unwrap();
    let RadioMessage::MapDelta { landmarks } = RadioMessage::decode(&buf).unwrap() else { panic!("wrong variant") };
    let mut other = LandmarkMap::new(5, Pose::default());
    assert_eq!(other.merge(&landmarks, 0), Ok(12));
}

#[test]
fn same_seed_same_bytes() {
    assert_eq!(scout_map(21, 30).0.segment_since(0), scout_map(21, 30).0.segment_since(0));
    assert_ne!(scout_map(21, 30).0.segment_since(0), scout_map(22, 30).0.segment_since(0));
}

#[test]
fn bad_segments_are_typed_errors() {
    let (scout, _, _, _) = scout_map(5, 8);
    let good = scout.segment_since(0);
    let mut m = LandmarkMap::new(1, Pose::default());
    assert_eq!(m.merge(&good, 1), Err(MapError::OwnRover(1)));
    assert!(matches!(m.merge(&good[..good.len() - 1], 0), Err(MapError::Truncated { .. })));
    let mut bad = good.clone();
    bad[0] = 0x00;
    assert_eq!(m.merge(&bad, 0), Err(MapError::BadFormat(0)));
    let mut bad = good.clone();
    bad[SEGMENT_HEADER_BYTES] = b'X';
    assert_eq!(m.merge(&bad, 0), Err(MapError::BadTag(b'X')));
    let mut bad = good.clone();
    bad[3] = 0;
    bad[4] = 0;
    assert_eq!(m.merge(&bad, 0), Err(MapError::EmptySegment));
    let mut bad = good.clone();
    bad[1] = 0xFF;
    bad[2] = 0xFF;
    assert!(matches!(m.merge(&bad, 0), Err(MapError::SeqOverflow { .. })));
    // A good segment followed by garbage is rejected whole.
    let mut bad = good.clone();
    bad.push(SEGMENT_FORMAT);
    assert!(m.merge(&bad, 0).is_err());
    assert!(m.is_empty(), "failed merges leave the map unchanged");
    assert_eq!(m.merge(&[], 0), Ok(0));
}

#[test]
fn garbage_never_panics_and_never_half_merges() {
    let mut rng = ChaCha8Rng::seed_from_u64(0xBAD);
    let (scout, _, _, _) = scout_map(6, 20);
    let good = scout.segment_since(0);
    let mut m = LandmarkMap::new(1, Pose::default());
    let (mut errs, mut oks) = (0, 0);
    for i in 0..20_000 {
        let bytes: Vec<u8> = if i % 2 == 0 {
            let n = rng.gen_range(0..120);
            let mut v: Vec<u8> = (0..n).map(|_| rng.gen()).collect();
            if i % 4 == 0 && !v.is_empty() {
                v[0] = SEGMENT_FORMAT; // get past the first check more often
            }
            v
        } else {
            // A valid segment with a few flipped bits, maybe cut short.
            let mut v = good.clone();
            for _ in 0..rng.gen_range(1..4) {
                let at = rng.gen_range(0..v.len());
                v[at] ^= 1 << rng.gen_range(0..8);
            }
            v.truncate(rng.gen_range(0..=v.len()));
            v
        };
        let before = m.len();
        match m.merge(&bytes, 9) {
            Ok(n) => {
                oks += 1;
                assert_eq!(m.len(), before + n);
            }
            Err(_) => {
                errs += 1;
                assert_eq!(m.len(), before);
            }
        }
    }
    assert!(errs > 10_000, "most garbage must be rejected ({errs} errors, {oks} accepted)");
}

#[test]
fn index_finds_landmarks_by_fsofm_response() {
    let mut m = LandmarkMap::new(0, Pose::default());
    let rock = ObstacleReading {
        relative_height_m: 0.3,
        before: Action::Forward,
        after: Action::TurnLeft,
        speed_before_mps: 0.3,
        speed_after_mps: 0.03,
        heading_rad: 0.0,
        pitch_rad: 0.0,
        roll_rad: 0.0,
    };
    let a = m.record_obstacle(pose(1.0, 1.0), &rock).unwrap();
    let b = m.record_obstacle(pose(5.0, 1.0), &ObstacleReading { before: Action::TurnRight, ..rock }).unwrap();
    let c = m.record_obstacle(pose(9.0, 1.0), &ObstacleReading { after: Action::BackUp, ..rock }).unwrap();
    let key = m.get(a).unwrap().key();
    assert_eq!(m.lookup(key).map(|l| l.id).collect::<Vec<_>>(), vec![a]);
    let left: Vec<_> = m.lookup_response(Kind::Obstacle, Action::TurnLeft).map(|l| l.id).collect();
    assert_eq!(left, vec![a, b]);
    assert_eq!(m.lookup_response(Kind::Obstacle, Action::BackUp).map(|l| l.id).collect::<Vec<_>>(), vec![c]);
    assert_eq!(m.lookup_response(Kind::Cache, Action::Goal).count(), 0);
}

/// Copies a sweep with `changes` sectors off by one range class (sensor noise).
fn noisy(c: &CacheSweep, rng: &mut ChaCha8Rng, changes: usize) -> CacheSweep {
    let mut n = *c;
    for _ in 0..changes {
        let s = rng.gen_range(0..RANGE_SECTORS);
        n.range_q[s] = if n.range_q[s] >= 15 { 14 } else { n.range_q[s] + 1 };
    }
    n
}

#[test]
fn retrieval_rover_corrects_drift_on_a_scout_cache() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for trial in 0..50 {
        let mut scout = LandmarkMap::new(0, pose(500.0, 500.0));
        let truth = pose(rng.gen_range(100.0..900.0), rng.gen_range(100.0..900.0));
        let reading = cache_reading(&mut rng, None);
        // Decoys: other caches nearby with other sweeps, and obstacles.
        for _ in 0..5 {
            let p = pose(truth.x_m + rng.gen_range(-30.0..30.0), truth.y_m + rng.gen_range(-30.0..30.0));
            scout.record_cache(p, &cache_reading(&mut rng, None)).unwrap();
            scout.record_obstacle(p, &obstacle_reading(&mut rng)).unwrap();
        }
        let id = scout.record_cache(truth, &reading).unwrap();
        let mut rover = LandmarkMap::new(1, pose(500.0, 500.0));
        rover.merge(&scout.segment_since(0), 0).unwrap();

        // The retrieval rover's odometry has drifted by several metres.
        let drift = (rng.gen_range(-6.0..6.0), rng.gen_range(-6.0..6.0));
        let odo = pose(truth.x_m + drift.0, truth.y_m + drift.1);
        let seen = noisy(&CacheSweep::quantize(&reading), &mut rng, 3);
        let fix = rover.relocalize(&Payload::Cache(seen), odo).unwrap_or_else(|| panic!("trial {trial}: no fix"));
        assert_eq!(fix.landmark, id);
        let p = fix.apply(odo);
        assert!((p.x_m - truth.x_m).abs() <= HALF_DM, "trial {trial}: x {} vs {}", p.x_m, truth.x_m);
        assert!((p.y_m - truth.y_m).abs() <= HALF_DM, "trial {trial}: y {} vs {}", p.y_m, truth.y_m);
        let before = drift.0.hypot(drift.1);
        assert!((p.x_m - truth.x_m).hypot(p.y_m - truth.y_m) < before.max(0.08));
    }
}

#[test]
fn rotated_sweep_within_heading_tolerance_still_matches() {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let mut scout = LandmarkMap::new(0, Pose::default());
    let reading = cache_reading(&mut rng, None);
    let id = scout.record_cache(pose(50.0, 50.0), &reading).unwrap();
    let mut seen = CacheSweep::quantize(&reading);
    seen.range_q.rotate_left(1); // 22.5° of heading drift
    let mut rover = LandmarkMap::new(1, Pose::default());
    rover.merge(&scout.segment_since(0), 0).unwrap();
    assert_eq!(rover.relocalize(&Payload::Cache(seen), pose(52.0, 49.0)).map(|f| f.landmark), Some(id));
}

#[test]
fn no_fix_when_out_of_gate_unlike_or_wrong_cache() {
    let mut rng = ChaCha8Rng::seed_from_u64(19);
    let mut scout = LandmarkMap::new(0, Pose::default());
    let reading = cache_reading(&mut rng, Some(4));
    scout.record_cache(pose(200.0, 200.0), &reading).unwrap();
    let mut rover = LandmarkMap::new(1, Pose::default());
    rover.merge(&scout.segment_since(0), 0).unwrap();
    let seen = CacheSweep::quantize(&reading);
    assert!(rover.relocalize(&Payload::Cache(seen), pose(203.0, 198.0)).is_some());
    assert!(rover.relocalize(&Payload::Cache(seen), pose(260.0, 200.0)).is_none(), "beyond the drift gate");
    let wrong = CacheSweep { cache: 5, ..seen };
    assert!(rover.relocalize(&Payload::Cache(wrong), pose(203.0, 198.0)).is_none(), "another cache's beacon");
    let mut unlike = CacheSweep { cache: UNKNOWN_CACHE, ..seen };
    for (i, q) in unlike.range_q.iter_mut().enumerate() {
        *q = if *q == 0 { 2 } else { 0 } + (i as u8 % 2);
    }
    assert!(rover.relocalize(&Payload::Cache(unlike), pose(203.0, 198.0)).is_none(), "a different sweep");
    let rock = Obstacle::quantize(&obstacle_reading(&mut rng));
    assert!(rover.relocalize(&Payload::Obstacle(rock), pose(200.0, 200.0)).is_none(), "wrong kind");
}

#[test]
fn obstacle_fix_and_the_which_oak_tree_ambiguity() {
    let rock = ObstacleReading {
        relative_height_m: 0.42,
        before: Action::Forward,
        after: Action::TurnRight,
        speed_before_mps: 0.3,
        speed_after_mps: 0.03,
        heading_rad: 1.0,
        pitch_rad: 0.05,
        roll_rad: -0.02,
    };
    let mut scout = LandmarkMap::new(0, Pose::default());
    let id = scout.record_obstacle(pose(100.04, 80.03), &rock).unwrap();
    let mut rover = LandmarkMap::new(1, Pose::default());
    rover.merge(&scout.segment_since(0), 0).unwrap();
    let seen = Obstacle::quantize(&ObstacleReading { relative_height_m: 0.45, heading_rad: 2.0, ..rock });
    let odo = pose(103.0, 78.5);
    let fix = rover.relocalize(&Payload::Obstacle(seen), odo).unwrap();
    assert_eq!(fix.landmark, id);
    let p = fix.apply(odo);
    assert!((p.x_m - 100.04).abs() <= HALF_DM && (p.y_m - 80.03).abs() <= HALF_DM);

    // A twin rock equally far the other way: which one? No correction.
    let mut twins = scout.clone();
    twins.record_obstacle(pose(106.0, 77.0), &rock).unwrap();
    let mut rover = LandmarkMap::new(1, Pose::default());
    rover.merge(&twins.segment_since(0), 0).unwrap();
    assert!(rover.relocalize(&Payload::Obstacle(seen), odo).is_none());
    // The same rock recorded twice (two rovers) is one place, not a rival.
    let mut again = scout.clone();
    again.record_obstacle(pose(100.1, 80.0), &rock).unwrap();
    let mut rover = LandmarkMap::new(1, Pose::default());
    rover.merge(&again.segment_since(0), 0).unwrap();
    assert!(rover.relocalize(&Payload::Obstacle(seen), odo).is_some());
}
