//! The rover's per-tick path — decode nothing, perceive (wavelet + FSOFM
//! recall), step the FFH, steer, answer — allocates nothing after start-up:
//! counted by a global allocator wrapper. The `unsafe` is the `GlobalAlloc`
//! contract itself, forwarded unchanged to the system allocator; this test
//! binary is the only place it exists.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use protocol::lockstep::Participant;
use protocol::messages::Pose;
use protocol::names::Role;
use protocol::wire::{Brief, CacheHint, Images, SensorFrame, Tick};

struct Counting;

thread_local! {
    /// Allocations made by this thread (the harness's threads must not count).
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        // SAFETY: same layout contract as the caller's, forwarded.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn sensors(tick: u64) -> SensorFrame {
    let pose = Pose { x_m: 100.0 + tick as f32 * 0.01, y_m: 100.0, heading_rad: 0.3 };
    SensorFrame {
        pose,
        odometry: pose,
        accel_mps2: [0.1, 0.0, 3.71],
        battery: 0.9,
        internal_temp_c: 20.0,
        daylight: true,
        speed_mps: 0.3,
        ..SensorFrame::default()
    }
}

#[test]
fn a_driving_and_looking_tick_allocates_nothing() {
    // The paper's look rate (0.5 s), so the counted ticks hold many looks.
    let brain = protocol::config::BrainSection { perception_period_s: 0.5, ..Default::default() };
    let mut rover = rover::Controller::with_brain(0, Role::Scout, rover::model::Model::embedded_default(), &brain, 0);
    // A textured stereo pair: sky above, gravel below, a rock on the right.
    let (w, h) = (256usize, 128usize);
    let mut stereo = vec![0u8; 2 * w * h];
    for (i, p) in stereo.iter_mut().enumerate() {
        let (x, y) = (i % w, (i / w) % h);
        *p = if y < 50 {
            200
        } else if x > 180 && y > 70 {
            60
        } else {
            (90 + (x * 7 + y * 13) % 40) as u8
        };
    }
    let brief = Brief {
        zone_m: 1000.0,
        lander: Pose { x_m: 100.0, y_m: 100.0, heading_rad: 0.0 },
        hints: vec![CacheHint { cache: 0, x_m: 400.0, y_m: 400.0, radius_m: 200.0 }],
        top_speed_mps: 0.3,
        // No beacon inside the counted ticks: a message on the air is event traffic, not the tick.
        beacon_period_ticks: 1_000_000,
        crude: protocol::wire::CrudeBrief::default(),
        ack: protocol::link::AckParams::default(),
    };
    let mut tick = Tick { tick: 0, brief: Some(brief), sensors: sensors(0), images: None, ..tick_default() };
    let mut looks = 0;
    let (mut counted, mut quiet) = (0, 0);
    for t in 0..1_200u64 {
        tick.tick = t;
        tick.sensors = sensors(t);
        if t == 1 {
            tick.brief = None;
        }
        let want = {
            let before = allocations();
            let command = rover.step(&tick);
            let want = command.want_images;
            // A tick that puts a message on the air (a landmark segment) is event traffic, not the tick.
            if t >= 200 && command.radio_out.is_empty() {
                counted += allocations() - before;
                quiet += 1;
            }
            want
        };
        looks += u32::from(want);
        tick.images = want.then(|| Images {
            width: w as u16,
            height: h as u16,
            stereo: &stereo,
            goal_width: 0,
            goal_height: 0,
            goal: &[],
        });
    }
    assert!(looks >= 200, "the rover looked {looks} times in 1,200 ticks (every 0.5 s while driving)");
    assert!(quiet >= 990, "only {quiet} of 1,000 ticks sent nothing");
    assert_eq!(counted, 0, "{quiet} ticks of driving and looking allocated {counted} times");
}

fn tick_default() -> Tick<'static> {
    Tick {
        tick: 0,
        brief: None,
        sensors: SensorFrame::default(),
        images: None,
        radio_in: Vec::new(),
        link: protocol::wire::LinkStatus::default(),
        notices: Vec::new(),
    }
}
