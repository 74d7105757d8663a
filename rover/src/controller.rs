//! The rover's decision loop for both roles.
//!
//! PLACEHOLDER: replaced by "Rover brain: the paper's three levels (wavelet →
//! FSOFM → FFH)". Until then a scout drives to each cache's hint circle and
//! spirals until its goal camera sees the cache, then reports it; a retrieval
//! rover waits for the lander's dispatch, fetches the cache and brings it home.

use protocol::event::EventKind;
use protocol::link::Radio;
use protocol::lockstep::Participant;
use protocol::messages::{DispatchOrder, RadioMessage, RoverActivity};
use protocol::names::Role;
use protocol::wire::{ArmAction, Brief, Command, DriveCommand, Tick};

use crate::drive;
use crate::impatience::{Impatience, ImpatienceParams, Inputs};

const ARRIVE_M: f32 = 1.0;
const HOME_M: f32 = 2.0;

#[derive(Debug, Clone, PartialEq)]
enum Task {
    /// Scout: searching the hint circle of `hint`, at waypoint `next` of `route`.
    Search {
        hint: usize,
        route: Vec<(f32, f32)>,
        next: usize,
    },
    /// Retrieval: waiting at the lander for an order.
    Wait,
    /// Retrieval: driving to a cache to pick it up.
    Fetch {
        cache: u8,
        x_m: f32,
        y_m: f32,
    },
    /// Carrying `cache` to the lander.
    Carry {
        cache: u8,
    },
    Home,
    Done,
}

/// One rover's controller: a pure state machine, one tick in, one command out.
pub struct Controller {
    index: u8,
    role: Role,
    brief: Option<Brief>,
    task: Task,
    reported: Vec<bool>,
    activity: RoverActivity,
    radio: Radio,
    events: Vec<EventKind>,
    /// Retrieval rovers: the motivation to take over the scout's search.
    impatience: Impatience,
    /// Someone else took the search over.
    taken_by_other: bool,
    /// This rover took the search over.
    scouting: bool,
    /// Bumper reflex: back up, turn, go round (ticks left in each phase).
    avoid: Option<(u32, u32, u32)>,
    /// Which way the next avoidance turns (alternates, so no rock traps it).
    avoid_right: bool,
}

/// Bumper reflex, in ticks: back up 2 s, turn 3 s, drive on 6 s.
const AVOID: (u32, u32, u32) = (20, 30, 60);

/// The one task a retrieval rover can take over: scouting the remaining sites.
pub const SCOUT_TASK: u8 = 0;

impl Controller {
    pub fn new(index: u8, role: Role) -> Self {
        Self {
            index,
            role,
            brief: None,
            task: Task::Wait,
            reported: Vec::new(),
            activity: RoverActivity::Idle,
            radio: Radio::new(index, role),
            events: Vec::new(),
            impatience: Impatience::new(ImpatienceParams::default()),
            taken_by_other: false,
            scouting: role == Role::Scout,
            avoid: None,
            avoid_right: index.is_multiple_of(2),
        }
    }

    fn send(&mut self, message: &RadioMessage) {
        if let Err(e) = self.radio.queue(message) {
            tracing::error!(error = %e, "cannot queue a radio message");
        }
    }

    fn next_search(&self, from: usize) -> Task {
        let Some(brief) = &self.brief else {
            return Task::Done;
        };
        let spacing = 2.0 * crate::GOAL_CAMERA_SPACING_M;
        match brief.hints.iter().enumerate().skip(from).find(|(i, _)| !self.reported[*i]) {
            Some((i, h)) => Task::Search { hint: i, route: drive::spiral(h.x_m, h.y_m, spacing, h.radius_m), next: 0 },
            None => Task::Home,
        }
    }

    fn handle_radio(&mut self, tick: &Tick<'_>) {
        let now_s = protocol::clock::tick_to_seconds(tick.tick);
        for frame in &tick.radio_in {
            let Some(message) = self.radio.accept(frame) else { continue };
            match message {
                RadioMessage::Beacon { role: Role::Scout, .. } => self.impatience.progress(now_s),
                RadioMessage::CacheFound { cache, .. } => {
                    if let Some(r) = self.reported.get_mut(usize::from(cache)) {
                        *r = true;
                    }
                }
                RadioMessage::Takeover { task: SCOUT_TASK } if frame.sender != self.index => {
                    // The lower index keeps a search both started on the same tick.
                    if !self.scouting || frame.sender < self.index {
                        self.taken_by_other = true;
                        if self.scouting && self.role == Role::Retrieval {
                            // Home, and then wait for orders (the Home task ends the scouting).
                            self.task = Task::Home;
                        }
                    }
                }
                _ => {}
            }
            if let RadioMessage::Dispatch { to, order } = message {
                if to != self.index {
                    continue;
                }
                match order {
                    DispatchOrder::Retrieve { cache, x_m, y_m } if self.task == Task::Wait => {
                        self.task = Task::Fetch { cache, x_m, y_m };
                    }
                    DispatchOrder::GoHome if matches!(self.task, Task::Wait | Task::Search { .. }) => {
                        self.scouting = false;
                        self.task = Task::Home;
                    }
                    _ => {}
                }
            }
        }
    }

    /// The bumper reflex (PLACEHOLDER until the brain's Avoid Obstacle behaviour).
    fn avoid(&mut self, blocked: bool) -> Option<DriveCommand> {
        if blocked && self.avoid.is_none() {
            self.avoid = Some(AVOID);
            self.avoid_right = !self.avoid_right;
        }
        let (back, turn, on) = self.avoid.as_mut()?;
        let sign = if self.avoid_right { 1.0 } else { -1.0 };
        let cmd = if *back > 0 {
            *back -= 1;
            DriveCommand { speed_mps: -0.05, turn_rate_radps: 0.0 }
        } else if *turn > 0 {
            *turn -= 1;
            DriveCommand { speed_mps: 0.0, turn_rate_radps: 0.5 * sign }
        } else if *on > 0 {
            *on -= 1;
            DriveCommand { speed_mps: 0.2, turn_rate_radps: 0.0 }
        } else {
            self.avoid = None;
            return None;
        };
        if blocked && *back == 0 && *turn == 0 {
            // Blocked again while going round: start over the other way.
            self.avoid = Some(AVOID);
            self.avoid_right = !self.avoid_right;
        }
        Some(cmd)
    }

    fn decide(&mut self, tick: &Tick<'_>) -> (DriveCommand, ArmAction) {
        let s = tick.sensors;
        if let Some(cmd) = self.avoid(s.blocked) {
            return (cmd, ArmAction::None);
        }
        let top = self.brief.as_ref().map_or(0.3, |b| b.top_speed_mps);
        let lander = s.lander;
        // A scout reports every cache its goal camera sees.
        if self.scouting {
            if let Some(goal) = s.goal {
                let c = usize::from(goal.cache);
                if c < self.reported.len() && !self.reported[c] {
                    self.reported[c] = true;
                    let a = s.pose.heading_rad + goal.bearing_rad;
                    let (x_m, y_m) = (s.pose.x_m + goal.range_m * a.sin(), s.pose.y_m + goal.range_m * a.cos());
                    self.events.push(EventKind::CacheSighted {
                        cache: goal.cache,
                        x_m: round_cm(x_m),
                        y_m: round_cm(y_m),
                    });
                    self.send(&RadioMessage::CacheFound { cache: goal.cache, x_m, y_m });
                    if matches!(self.task, Task::Search { hint, .. } if hint == c) {
                        self.task = self.next_search(0);
                    }
                    return (DriveCommand::default(), ArmAction::DeployBeacon);
                }
            }
        }
        match &mut self.task {
            Task::Search { hint, route, next } => {
                let hint = *hint;
                if let Some(&(x, y)) = route.get(*next) {
                    if drive::distance(s.pose, x, y) < ARRIVE_M {
                        *next += 1;
                    }
                    (drive::toward(s.pose, x, y, top), ArmAction::None)
                } else {
                    // Searched the whole circle without a sighting: next site.
                    self.task = self.next_search(hint + 1);
                    (DriveCommand::default(), ArmAction::None)
                }
            }
            Task::Fetch { cache, x_m, y_m } => {
                if s.carrying == Some(*cache) {
                    let cache = *cache;
                    self.send(&RadioMessage::Acquisition { cache, pose: s.pose });
                    self.task = Task::Carry { cache };
                    (DriveCommand::default(), ArmAction::None)
                } else if drive::distance(s.pose, *x_m, *y_m) < ARRIVE_M {
                    (DriveCommand::default(), ArmAction::PickUp)
                } else {
                    (drive::toward(s.pose, *x_m, *y_m, top), ArmAction::None)
                }
            }
            Task::Carry { cache } => {
                if s.carrying.is_none() {
                    let cache = *cache;
                    self.send(&RadioMessage::Return { cache });
                    self.task = Task::Wait;
                    (DriveCommand::default(), ArmAction::None)
                } else if drive::distance(s.pose, lander.x_m, lander.y_m) < HOME_M {
                    (DriveCommand::default(), ArmAction::Drop)
                } else {
                    (drive::toward(s.pose, lander.x_m, lander.y_m, top), ArmAction::None)
                }
            }
            Task::Home => {
                if drive::distance(s.pose, lander.x_m, lander.y_m) < HOME_M {
                    // A retrieval rover home from a search it took over waits for orders again.
                    self.task = if self.role == Role::Retrieval && self.scouting {
                        self.scouting = false;
                        Task::Wait
                    } else {
                        Task::Done
                    };
                    (DriveCommand::default(), ArmAction::None)
                } else {
                    (drive::toward(s.pose, lander.x_m, lander.y_m, top), ArmAction::None)
                }
            }
            Task::Wait | Task::Done => (DriveCommand::default(), ArmAction::None),
        }
    }

    /// ALLIANCE: a waiting retrieval rover that has not heard the scout for
    /// too long takes over the search of the sites not yet reported.
    fn consider_takeover(&mut self, tick: u64) {
        if self.role != Role::Retrieval || self.scouting || self.brief.is_none() {
            return;
        }
        let inputs = Inputs {
            task_open: self.reported.iter().any(|r| !r),
            busy: self.task != Task::Wait,
            taken_by_other: self.taken_by_other,
        };
        let now_s = protocol::clock::tick_to_seconds(tick);
        if self.impatience.step(now_s, protocol::clock::TICK_SECONDS, inputs) {
            tracing::warn!(motivation = self.impatience.motivation(), "the scout is silent: taking over its search");
            self.scouting = true;
            self.events.push(EventKind::Takeover { task: "scout".to_owned() });
            self.send(&RadioMessage::Takeover { task: SCOUT_TASK });
            self.task = self.next_search(0);
        }
    }

    fn activity(&self) -> RoverActivity {
        match self.task {
            Task::Search { .. } => RoverActivity::Searching,
            Task::Wait => RoverActivity::Idle,
            Task::Fetch { .. } => RoverActivity::Approaching,
            Task::Carry { .. } => RoverActivity::Carrying,
            Task::Home => RoverActivity::Homing,
            Task::Done => RoverActivity::Done,
        }
    }
}

impl Participant for Controller {
    fn step<'s>(&'s mut self, tick: &Tick<'_>) -> Command<'s> {
        self.radio.begin(tick);
        self.events.clear();
        if let Some(brief) = &tick.brief {
            self.reported = vec![false; brief.hints.len()];
            self.brief = Some(brief.clone());
            self.task = if self.role == Role::Scout { self.next_search(0) } else { Task::Wait };
        }
        self.handle_radio(tick);
        self.consider_takeover(tick.tick);
        let (drive, arm) = self.decide(tick);
        let activity = self.activity();
        let period = self.brief.as_ref().map_or(100, |b| u64::from(b.beacon_period_ticks));
        if activity != self.activity || tick.tick % period == u64::from(self.index) % period {
            if activity != self.activity {
                self.events.push(EventKind::ActivityChanged { activity });
                self.activity = activity;
            }
            let s = tick.sensors;
            self.send(&RadioMessage::Beacon { role: self.role, pose: s.pose, activity, battery: s.battery });
        }
        Command {
            tick: tick.tick,
            participant: self.index,
            drive,
            arm,
            want_images: false,
            radio_out: self.radio.frames(self.index),
            events: self.events.clone(),
            done: activity == RoverActivity::Done,
            retire: Vec::new(),
        }
    }
}

fn round_cm(v: f32) -> f64 {
    (f64::from(v) * 100.0).round() / 100.0
}

/// The bench's stand-in brain: answers every tick with an empty command.
pub struct Noop {
    pub index: u8,
}

impl Participant for Noop {
    fn step<'s>(&'s mut self, tick: &Tick<'_>) -> Command<'s> {
        Command { tick: tick.tick, participant: self.index, ..Command::default() }
    }
}
