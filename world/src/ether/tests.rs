use std::sync::Arc;

use protocol::config::RadioSection;
use protocol::link::{frame_crc, Offered, MAX_FRAME_DATA};
use protocol::messages::MessageClass;
use protocol::wire::RadioFrame;

use super::{AirFrame, Ether};

fn offer(e: &mut Ether, sender: u8, class: MessageClass, payload: &[u8]) -> Offered {
    e.offer(sender, &RadioFrame { sender, seq: 0, class, crc: 0, payload })
}

/// Runs one tick; returns what each of `n` participants hears in the next.
fn step(e: &mut Ether, tick: u64, n: u8) -> Vec<Vec<(u8, MessageClass, usize)>> {
    e.run_tick(tick);
    e.begin_tick(tick + 1);
    (0..n).map(|r| e.frames_for(r).map(|f| (f.sender, f.class, f.payload.len())).collect()).collect()
}

#[test]
fn the_ideal_ether_reaches_everyone_but_the_sender() {
    let mut e = Ether::new(3, &RadioSection::default(), 1, true);
    offer(&mut e, 1, MessageClass::Beacon, &[1, 2, 3]);
    let heard = step(&mut e, 0, 3);
    assert_eq!(heard[0], [(1, MessageClass::Beacon, 3)]);
    assert!(heard[1].is_empty());
    assert_eq!(heard[2], heard[0]);
    let f = e.frames_for(0).next().expect("due");
    assert_eq!(f.crc, frame_crc(&[1, 2, 3]), "the world stamps the CRC");
}

#[test]
fn range_and_a_ridge_cut_receivers_off_and_lost_frames_are_still_stamped() {
    let radio = RadioSection { range_m: Some(300.0), line_of_sight: true, ..RadioSection::default() };
    // A 5 m ridge along x = 100.
    let ridge = Arc::new(|x: f64, _y: f64| if (99.0..101.0).contains(&x) { 5.0 } else { 0.0 });
    let mut e = Ether::new(4, &radio, 1, true).with_height(ridge);
    e.place(0, (0.0, 0.0));
    e.place(1, (50.0, 0.0)); // in sight
    e.place(2, (200.0, 0.0)); // behind the ridge
    e.place(3, (0.0, 400.0)); // out of range
    offer(&mut e, 0, MessageClass::Beacon, &[7; 20]);
    let heard = step(&mut e, 0, 4);
    assert_eq!(heard.iter().map(Vec::len).collect::<Vec<_>>(), [0, 1, 0, 0]);
    let sent: &[AirFrame] = &e.due;
    assert_eq!(sent.len(), 1);
    assert!(!sent[0].lost);
    assert_eq!(sent[0].missed_by(4).collect::<Vec<_>>(), [2, 3]);
    // Only the one behind the ridge left to hear: the frame is lost, yet on the air.
    e.place(1, (0.0, 500.0));
    offer(&mut e, 0, MessageClass::Beacon, &[7; 20]);
    step(&mut e, 1, 4);
    assert!(e.due[0].lost && e.due[0].heard_by == 0);
    assert_eq!(e.report(0).frames, 2, "a lost frame took its airtime");
}

#[test]
fn seeded_loss_is_the_same_every_run_and_near_its_rate() {
    let radio = RadioSection { loss_probability: 0.3, ..RadioSection::default() };
    let run = |seed| {
        let mut e = Ether::new(3, &radio, seed, false);
        let mut masks = Vec::new();
        for t in 0..400 {
            offer(&mut e, (t % 3) as u8, MessageClass::Control, &[1; 8]);
            e.run_tick(t);
            e.begin_tick(t + 1);
            masks.extend(e.due.iter().map(|f| f.heard_by));
        }
        masks
    };
    let a = run(9);
    assert_eq!(a, run(9));
    assert_ne!(a, run(10));
    let lost: u32 = a.iter().map(|m| 2 - m.count_ones()).sum();
    let rate = f64::from(lost) / (2.0 * a.len() as f64);
    assert!((rate - 0.3).abs() < 0.06, "{rate}");
}

/// A flood of images on rover 0's link delays neither its own heartbeats nor
/// rover 1's by more than one frame time: each arrives the tick after it was sent.
#[test]
fn heartbeats_cross_a_flood_within_one_frame_time() {
    let mut e = Ether::new(3, &RadioSection::default(), 1, false);
    let image = vec![0x5a; MAX_FRAME_DATA];
    let mut images_heard = 0;
    for t in 0..200u64 {
        for _ in 0..12 {
            offer(&mut e, 0, MessageClass::Image, &image);
        }
        if t % 10 == 3 {
            offer(&mut e, 0, MessageClass::Control, &[0xc0; 10]);
            offer(&mut e, 1, MessageClass::Control, &[0xc1; 10]);
        }
        let heard = step(&mut e, t, 3);
        images_heard += heard[2].iter().filter(|f| f.1 == MessageClass::Image).count();
        let beats = heard[2].iter().filter(|f| f.1 == MessageClass::Control).count();
        assert_eq!(beats, if t % 10 == 3 { 2 } else { 0 }, "tick {t}: {:?}", heard[2]);
    }
    let r = e.report(0);
    assert!(r.peak_bits_per_s > 990_000 && r.peak_bits_per_s <= 1_000_000, "{}", r.peak_bits_per_s);
    assert!(images_heard > 1000 && r.by_class["image"].dropped > 0);
    assert_eq!(r.by_class["control"].frames, 20);
}
