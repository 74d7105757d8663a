//! The rover's decision loop for both roles: which task it is on (the
//! scout searches each hint circle, deploys a beacon at each cache and
//! reports it; a retrieval rover follows the scout, fetches the caches it is
//! sent to and carries them home), what it hears and says on the radio, and
//! ALLIANCE impatience. How it moves is the brain's ([`crate::brain`]): the
//! stereo pair through the wavelet level and the FSOFM into the FFH.

use protocol::clock::TICK_SECONDS;
use protocol::event::EventKind;
use protocol::link::Radio;
use protocol::lockstep::Participant;
use protocol::messages::{DispatchOrder, RadioMessage, RoverActivity};
use protocol::names::Role;
use protocol::wire::{ArmAction, Brief, Command, DriveCommand, Tick};

use crate::behaviors::Detour;
use crate::brain::{Brain, Target};
use crate::drive;
use crate::impatience::{Impatience, ImpatienceParams};
use crate::map::{Action as MapAction, LandmarkMap, ObstacleReading};
use crate::model::Model;

mod checkpoint;
mod fetch;
mod takeover;
pub use checkpoint::ControllerState;

/// Home, inside the world's 8 m return ring round the lander (the ring the rovers were deployed on).
const HOME_M: f32 = 6.5;

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
enum Task {
    /// Scout: searching the hint circle of `hint`, at waypoint `next` of `route`.
    Search {
        hint: usize,
        route: Vec<(f32, f32)>,
        next: usize,
    },
    /// Retrieval: waiting at the lander for an order.
    Wait,
    /// Retrieval: behind the scout toward its next site (the paper's §5).
    Follow {
        leader: u8,
    },
    /// Retrieval: driving to a cache to pick it up; `best_m` is the nearest
    /// it has come, `stalled_ticks` the awake ticks since it last came nearer.
    Fetch {
        cache: u8,
        x_m: f32,
        y_m: f32,
        #[serde(default)]
        best_m: Option<f32>,
        #[serde(default)]
        stalled_ticks: u64,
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
    /// Sites whose whole spiral was driven without a sighting.
    searched: Vec<bool>,
    /// Caches found that no rover has been sent for yet, as heard on the
    /// radio (found, then dispatched, picked up, returned or given up); not
    /// checkpointed: a restarted rover waits to hear it again.
    waiting: Vec<bool>,
    /// Where the scout's last beacon put it, and when (s).
    scout_heard: Option<(protocol::messages::Pose, f64)>,
    activity: RoverActivity,
    radio: Radio,
    events: Vec<EventKind>,
    /// Retrieval rovers: the motivation to take over the search of a site nobody searches.
    impatience: Impatience,
    /// Per site, the teammate that took its search over.
    claims: Vec<Option<u8>>,
    /// This rover searches (the scout, or a retrieval rover that took a site over).
    scouting: bool,
    brain: Brain,
    /// Last pose heard from each participant's beacon.
    heard: Vec<Option<protocol::messages::Pose>>,
    /// When each participant's beacon was last heard (s), and what it said
    /// the participant was doing; not checkpointed.
    heard_beacon: Vec<Option<(f64, RoverActivity)>>,
    /// Obstacles and caches met, linked by odometry (paper §3).
    landmarks: LandmarkMap,
    /// Landmarks up to this sequence number are on the air already.
    landmarks_sent: u16,
    /// The way out of traps the reactive behaviours cannot leave.
    detour: Detour,
    /// Whether the last tick's command moved the wheels.
    driving: bool,
    /// Search waypoints skipped because the way was stuck.
    pub skipped: u32,
    /// Odometry at the last route view, and route views sent.
    route_view_from: Option<protocol::messages::Pose>,
    route_views: u16,
}

/// The stuck approach to one search waypoint gives it up after this long.
const WAYPOINT_STUCK_S: f32 = 300.0;
/// A search waypoint this close is passed: the goal camera sees 10 m round,
/// so the last metres to a corner of the spiral add nothing to the search.
const WAYPOINT_PASSED_M: f32 = 4.0;
/// A crude-map label from which the ground counts as rocky: a rocky patch
/// adds three label steps to the one or two of ordinary slope and roughness
/// (the paper's 2 cm/s).
const ROCKY_LABEL: u8 = 5;
/// Bytes of a site view on the air: 0.5 bit a pixel of a 256 × 128 image.
const SITE_VIEW_BYTES: usize = 2048;
/// A scout heard within this long is searching still (a taker keeps clear of it).
const SCOUT_ALIVE_S: f64 = 600.0;
/// The scout sends a view of its route every this many metres of odometry.
const ROUTE_VIEW_M: f32 = 50.0;
/// Route views are numbered from here (site views carry their cache's number).
const ROUTE_VIEW_FIRST: u16 = 256;
/// A path segment goes out at most this often.
const PATH_PERIOD_TICKS: u64 = 600;

impl Controller {
    pub fn new(index: u8, role: Role) -> Self {
        Self::with_brain(index, role, Model::embedded_default(), &protocol::config::BrainSection::default(), 0)
    }

    /// A rover with its brain's model and settings; `seed` draws its explore legs.
    pub fn with_brain(index: u8, role: Role, model: Model, brain: &protocol::config::BrainSection, seed: u64) -> Self {
        Self {
            index,
            role,
            brief: None,
            task: Task::Wait,
            reported: Vec::new(),
            searched: Vec::new(),
            waiting: Vec::new(),
            scout_heard: None,
            activity: RoverActivity::Idle,
            radio: Radio::new(index, role),
            events: Vec::new(),
            impatience: Impatience::new(ImpatienceParams::default()),
            claims: Vec::new(),
            scouting: role == Role::Scout,
            brain: Brain::new(model, seed ^ (u64::from(index) << 32), brain),
            heard: Vec::new(),
            heard_beacon: Vec::new(),
            landmarks: LandmarkMap::new(index, protocol::messages::Pose::default()),
            landmarks_sent: 0,
            detour: Detour::default(),
            driving: false,
            skipped: 0,
            route_view_from: None,
            route_views: 0,
        }
    }

    fn send(&mut self, message: &RadioMessage) {
        if let Err(e) = self.radio.queue(message) {
            tracing::error!(error = %e, "cannot queue a radio message");
        }
    }

    fn handle_radio(&mut self, tick: &Tick<'_>) {
        let now_s = protocol::clock::tick_to_seconds(tick.tick);
        for frame in &tick.radio_in {
            let Some(message) = self.radio.accept(frame) else { continue };
            if let RadioMessage::Beacon { pose, role, activity, .. } = &message {
                if *role == Role::Scout && frame.sender != self.index {
                    self.scout_heard = Some((*pose, now_s));
                }
                let i = usize::from(frame.sender);
                if self.heard.len() <= i {
                    self.heard.resize(i + 1, None);
                }
                if self.heard_beacon.len() <= i {
                    self.heard_beacon.resize(i + 1, None);
                }
                self.heard[i] = Some(*pose);
                self.heard_beacon[i] = Some((now_s, *activity));
            }
            if let RadioMessage::Path { landmarks, .. } | RadioMessage::MapDelta { landmarks } = &message {
                if frame.sender != self.index {
                    if let Err(e) = self.landmarks.merge(landmarks, frame.sender) {
                        tracing::debug!(sender = frame.sender, error = %e, "a landmark segment did not merge");
                    }
                }
            }
            match message {
                RadioMessage::Beacon { role: Role::Scout, .. } => self.impatience.progress(now_s),
                RadioMessage::CacheFound { cache, .. } => {
                    if let Some(r) = self.reported.get_mut(usize::from(cache)) {
                        *r = true;
                    }
                }
                RadioMessage::Takeover { task } => self.hear_takeover(frame.sender, task, tick.sensors.pose, now_s),
                _ => {}
            }
            self.hear_waiting(&message);
            if let RadioMessage::Dispatch { to, order } = message {
                if to == self.index {
                    self.obey(order, tick.sensors.pose, now_s);
                }
            }
        }
    }

    /// The lander's order, where the rover's task lets it take one.
    fn obey(&mut self, order: DispatchOrder, pose: protocol::messages::Pose, now_s: f64) {
        match order {
            DispatchOrder::Retrieve { cache, x_m, y_m }
                if matches!(self.task, Task::Wait | Task::Follow { .. })
                    || (self.role == Role::Retrieval
                        && matches!(self.task, Task::Search { .. } | Task::Home | Task::Done)) =>
            {
                // A retrieval rover searching in the scout's stead fetches
                // what the lander sends it to (often the cache it just found,
                // the sighting that sent it home with no free site left). One
                // parked for good (`Done`) goes out again: the lander sends
                // its rovers home when every cache *known* so far is back, and
                // a scout still searching may find another after that.
                if self.role == Role::Retrieval {
                    self.scouting = false;
                }
                self.task = Task::Fetch { cache, x_m, y_m, best_m: None, stalled_ticks: 0 };
            }
            DispatchOrder::Follow { leader } if self.task == Task::Wait => {
                self.task = Task::Follow { leader };
            }
            DispatchOrder::Scout if matches!(self.task, Task::Wait | Task::Follow { .. }) && !self.scouting => {
                // The lander's strategy saw the scout lost: take a site's search over.
                self.take_over(pose, now_s);
            }
            DispatchOrder::GoHome if matches!(self.task, Task::Wait | Task::Follow { .. } | Task::Search { .. }) => {
                self.scouting = false;
                self.task = Task::Home;
            }
            _ => {}
        }
    }

    fn decide(&mut self, tick: &Tick<'_>, night: f32) -> (DriveCommand, ArmAction) {
        let s = tick.sensors;
        let lander = s.lander;
        // A scout reports every cache its goal camera sees, and marks it with a beacon.
        if self.scouting {
            if let Some(goal) = s.goal {
                let c = usize::from(goal.cache);
                if c < self.reported.len() && !self.reported[c] {
                    self.reported[c] = true;
                    let (x_m, y_m) = fix_position(s.pose, goal.range_m, goal.bearing_rad);
                    self.events.push(EventKind::CacheSighted {
                        cache: goal.cache,
                        x_m: round_cm(x_m),
                        y_m: round_cm(y_m),
                    });
                    self.send(&RadioMessage::CacheFound { cache: goal.cache, x_m, y_m });
                    self.record_cache(s, goal.cache);
                    // The view of the site, wavelet-compressed to 0.5 bit a pixel, for the lander and the rest.
                    if let Some(data) = self.brain.compressed_view(SITE_VIEW_BYTES) {
                        let view = u16::from(goal.cache);
                        self.send(&RadioMessage::Image { view, chunk: 0, chunks: 1, data });
                    }
                    if matches!(self.task, Task::Search { hint, .. } if hint == c) {
                        self.search_next_site(s.pose, protocol::clock::tick_to_seconds(tick.tick));
                    }
                    return (DriveCommand::default(), ArmAction::DeployBeacon);
                }
            }
        }
        let homing = self.homing(&s);
        let target = match &mut self.task {
            Task::Search { .. } if homing.is_some() => homing.unwrap_or(Target::Stay),
            Task::Search { hint, route, next } => {
                let hint = *hint;
                // A waypoint reached, or one the way to which stays stuck, is passed.
                if let Some(&(x, y)) = route.get(*next) {
                    let far = drive::distance(s.pose, x, y) >= WAYPOINT_PASSED_M;
                    if !far || self.brain.stuck_s() > WAYPOINT_STUCK_S {
                        self.skipped += u32::from(far);
                        *next += 1;
                    }
                }
                match route.get(*next) {
                    Some(&(x_m, y_m)) => Target::Waypoint { x_m, y_m },
                    None => {
                        // Searched the whole circle without a sighting: next site.
                        if let Some(done) = self.searched.get_mut(hint) {
                            *done = true;
                        }
                        self.search_next_site(s.pose, protocol::clock::tick_to_seconds(tick.tick));
                        Target::Stay
                    }
                }
            }
            Task::Follow { leader } => match self.heard.get(usize::from(*leader)).copied().flatten() {
                Some(p) => Target::Leader { x_m: p.x_m, y_m: p.y_m },
                None => Target::Stay,
            },
            Task::Fetch { .. } => match self.fetch(&s) {
                Ok(target) => target,
                Err(stop) => return stop,
            },
            Task::Carry { cache } => {
                if s.carrying.is_none() {
                    let cache = *cache;
                    self.send(&RadioMessage::Return { cache });
                    self.task = Task::Wait;
                    return (DriveCommand::default(), ArmAction::None);
                }
                if drive::distance(s.pose, lander.x_m, lander.y_m) < HOME_M {
                    return (DriveCommand::default(), ArmAction::Drop);
                }
                Target::Waypoint { x_m: lander.x_m, y_m: lander.y_m }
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
                    return (DriveCommand::default(), ArmAction::None);
                }
                Target::Waypoint { x_m: lander.x_m, y_m: lander.y_m }
            }
            Task::Wait | Task::Done => Target::Stay,
        };
        let target = self.detoured(target, &s);
        let rocky = self.brief.as_ref().is_some_and(|b| b.crude.label(s.pose.x_m, s.pose.y_m) >= ROCKY_LABEL);
        let rough = self.brief.as_ref().map_or([0.0; 8], |b| drive::rough_ahead(&b.crude, s.pose, ROCKY_LABEL));
        let (drive, decision) = self.brain.steer(&s, target, night, rocky, rough);
        self.driving = drive.speed_mps != 0.0;
        if tick.tick.is_multiple_of(600) {
            tracing::debug!(
                tick = tick.tick,
                action = decision.label(),
                speed_mps = drive.speed_mps,
                night,
                battery = s.battery,
                internal_c = s.internal_temp_c,
                memberships = ?self.brain.memberships(),
                rover = self.index,
                stuck_s = self.brain.stuck_s(),
                target = ?target,
                "brain"
            );
        }
        if decision.stop_at_goal {
            if let Task::Fetch { .. } = self.task {
                return (DriveCommand::default(), ArmAction::PickUp);
            }
        }
        self.note_obstacle(&s);
        self.route_view(&s);
        (drive, ArmAction::None)
    }

    /// The task's target, or the way round a trap ([`Detour`]) while one is under
    /// way. A leader is followed as it goes, and standing still is no trap.
    fn detoured(&mut self, target: Target, s: &protocol::wire::SensorFrame) -> Target {
        let (Target::Waypoint { x_m: gx, y_m: gy } | Target::Cache { x_m: gx, y_m: gy, .. }) = target else {
            return target;
        };
        let crude = self.brief.as_ref().map(|b| &b.crude);
        let label = |x: f32, y: f32| crude.map_or(0, |c| c.label(x, y));
        let legs = self.detour.legs;
        let driving = s.daylight && self.driving;
        let way = self.detour.step((s.pose.x_m, s.pose.y_m), (gx, gy), driving, TICK_SECONDS as f32, label);
        match way {
            Some((x_m, y_m)) => {
                if self.detour.legs != legs {
                    tracing::info!(x_m, y_m, goal_x_m = gx, goal_y_m = gy, "trapped: a detour round the obstacle");
                }
                Target::Waypoint { x_m, y_m }
            }
            None => target,
        }
    }

    /// Beacon guidance (DESIGN §5), searching: where the homing beacon of a
    /// cache nobody has reported says it lies, the site's own cache first.
    fn homing(&self, s: &protocol::wire::SensorFrame) -> Option<Target> {
        let Task::Search { hint, .. } = self.task else { return None };
        let unreported = |c: u8| !self.reported.get(usize::from(c)).copied().unwrap_or(true);
        let heard = s.beacons.iter().flatten().filter(|b| unreported(b.beacon));
        let b = heard.min_by_key(|b| usize::from(b.beacon) != hint)?;
        let (x_m, y_m) = fix_position(s.pose, b.range_m, b.bearing_rad);
        Some(Target::Waypoint { x_m, y_m })
    }

    /// A change of the FSOFM's winner from *Forward* to an avoidance is an
    /// obstacle landmark (paper §3: detail only at obstacles and goals).
    fn note_obstacle(&mut self, s: &protocol::wire::SensorFrame) {
        let Some((last, top)) = self.brain.note(self.scouting) else { return };
        if top != last {
            if let (Some(before), Some(after)) = (map_action(last), map_action(top)) {
                if before == MapAction::Forward && after != MapAction::Goal {
                    let (pitch, roll) = tilt(s.accel_mps2);
                    let reading = ObstacleReading {
                        relative_height_m: 0.2,
                        before,
                        after,
                        speed_before_mps: s.speed_mps,
                        speed_after_mps: 0.03,
                        heading_rad: s.pose.heading_rad,
                        pitch_rad: pitch,
                        roll_rad: roll,
                    };
                    let _ = self.landmarks.record_obstacle(s.odometry, &reading);
                }
            }
        }
    }

    /// Paper §5: wavelet-compressed views of the route, one every
    /// [`ROUTE_VIEW_M`] of odometry while scouting, at image priority (the
    /// lowest class, so they never delay a beacon or an order).
    fn route_view(&mut self, s: &protocol::wire::SensorFrame) {
        if !self.scouting {
            return;
        }
        let from = *self.route_view_from.get_or_insert(s.odometry);
        if drive::distance(s.odometry, from.x_m, from.y_m) < ROUTE_VIEW_M {
            return;
        }
        self.route_view_from = Some(s.odometry);
        if let Some(data) = self.brain.compressed_view(SITE_VIEW_BYTES) {
            let view = ROUTE_VIEW_FIRST.saturating_add(self.route_views);
            self.route_views = self.route_views.saturating_add(1);
            self.send(&RadioMessage::Image { view, chunk: 0, chunks: 1, data });
        }
    }

    fn record_cache(&mut self, s: protocol::wire::SensorFrame, cache: u8) {
        let m = self.brain.memberships();
        let top = map_action(crate::brain::winner(&m)).unwrap_or(MapAction::Goal);
        let reading = crate::map::CacheReading { cache: Some(cache), range_m: [0.0; 16], classes: [top; 8] };
        let _ = self.landmarks.record_cache(s.odometry, &reading);
    }

    fn activity(&self) -> RoverActivity {
        match self.task {
            Task::Search { .. } => RoverActivity::Searching,
            Task::Wait => RoverActivity::Idle,
            Task::Follow { .. } => RoverActivity::Following,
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
            self.searched = vec![false; brief.hints.len()];
            self.waiting = vec![false; brief.hints.len()];
            self.claims = vec![None; brief.hints.len()];
            self.brief = Some(brief.clone());
            self.task = if self.role == Role::Scout {
                self.next_search(tick.sensors.pose, protocol::clock::tick_to_seconds(tick.tick))
            } else {
                Task::Wait
            };
        }
        self.handle_radio(tick);
        let night = self.brain.observe_daylight(tick.tick, tick.sensors.daylight);
        if !tick.sensors.daylight && self.brief.is_some() {
            return self.sleep(tick.tick);
        }
        self.consider_takeover(tick.tick, tick.sensors.pose);
        self.brain.perceive(tick.images.as_ref());
        let (drive, arm) = self.decide(tick, night);
        // Looking goes on while a task is under way, resting or not: a rest
        // ends when the view or the rover's state changes.
        let moving = !matches!(self.task, Task::Wait | Task::Done);
        let goal_m = tick.sensors.goal.map(|g| g.range_m);
        let want_images = self.brain.wants_look(tick.tick, moving, self.scouting, goal_m);
        if tick.tick.is_multiple_of(PATH_PERIOD_TICKS) && self.landmarks.next_seq() != self.landmarks_sent {
            let landmarks = self.landmarks.segment_since(self.landmarks_sent);
            self.landmarks_sent = self.landmarks.next_seq();
            self.send(&RadioMessage::Path { first_tick: tick.tick, landmarks });
        }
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
            want_images,
            // The goal sighting in the sensor frame guides the approach; the
            // goal camera's picture would go unread.
            want_goal_image: false,
            radio_out: self.radio.frames(self.index),
            events: self.events.clone(),
            done: activity == RoverActivity::Done,
            retire: Vec::new(),
            asleep_until: None,
        }
    }
}

impl Controller {
    /// Night: every rover sleeps (the world holds it still). Nothing is
    /// sensed, decided or sent, and nothing changes inside, so the world may
    /// jump the clock to sunrise.
    fn sleep(&mut self, tick: u64) -> Command<'_> {
        let unacknowledged = self.radio.unacknowledged();
        let radio_out = self.radio.frames(self.index);
        // A message still waiting for its ack would be resent in the night: no sleep promise then.
        let quiet = radio_out.is_empty() && self.events.is_empty() && unacknowledged == 0;
        Command {
            tick,
            participant: self.index,
            radio_out,
            events: self.events.clone(),
            done: self.activity == RoverActivity::Done,
            asleep_until: quiet.then_some(u64::MAX),
            ..Command::default()
        }
    }
}

fn map_action(i: usize) -> Option<MapAction> {
    MapAction::from_code(i as u8).ok()
}

/// Pitch and roll from the accelerometer's gravity vector.
fn tilt(a: [f32; 3]) -> (f32, f32) {
    (a[0].atan2(a[2]), a[1].atan2(a[2]))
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

/// Where a fix at `range_m`, `bearing_rad` right of the heading, lies from `pose`.
fn fix_position(pose: protocol::messages::Pose, range_m: f32, bearing_rad: f32) -> (f32, f32) {
    let a = pose.heading_rad + bearing_rad;
    (pose.x_m + range_m * a.sin(), pose.y_m + range_m * a.cos())
}
