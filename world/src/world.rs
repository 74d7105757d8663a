//! The world's pure core: it owns the clock, the zone, every rover's body and
//! the radio ether. Per tick: hand each participant its [`Tick`], stage each
//! participant's [`Command`] (order does not matter), then [`World::advance`].

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use protocol::clock::{tick_to_seconds, TICK_SECONDS};
use protocol::config::{MissionConfig, ParticipantSpec};
use protocol::event::{DeathCause, EventKind, MissionEvent, Outcome};
use protocol::fault::FaultKind;
use protocol::messages::{MessageClass, Pose};
use protocol::names::Role;

use protocol::wire::{ArmAction, Brief, CacheHint, Command, DriveCommand, Notice, SensorFrame, Tick};

use std::sync::Arc;

use crate::body::{Body, Mobility};
use crate::ether::Ether;
use crate::instruments::{Instruments, Motion};
use crate::sensors::{Beacon, PlanarPose, SceneObject};
use crate::sol::{AirTemperature, SolError, Sun, SunState};
use crate::terrain::{Terrain, TerrainError};
use crate::view::Cameras;
use crate::vitals::Vitals;
use crate::zone::{CacheState, Zone};
use views::Rendered;

/// How close a rover must be to pick a cache up, or to the lander to drop it
/// home: within the ring the rovers were deployed on (2–6 m out), since rocks
/// may keep a rover from getting closer from another side than it left by.
const PICK_UP_RANGE_M: f64 = 1.5;
const HOME_RANGE_M: f64 = 8.0;
/// Junk frames a flooding modem offers per tick: 8 × 2,055 bytes, more than a tick's 12,500.
const FLOOD_FRAMES_PER_TICK: usize = 8;
/// Source name of the world's own events.
pub const WORLD_SOURCE: &str = "world";

/// How a world is run (not part of the mission's configuration).
#[derive(Debug, Clone, Default)]
pub struct WorldOptions {
    /// Mission seed: starts, cache sites, sensor noise.
    pub seed: u64,
    /// Keep every frame of a tick for the zenoh mirror.
    pub mirror: bool,
    /// Bench only: attach a stereo payload of this many bytes to every tick.
    pub bench_payload_bytes: usize,
    /// Bench only: end after this many ticks instead of the mission's end.
    pub bench_ticks: Option<u64>,
    /// Injected faults; the world carries out `cut` and `flood` (the lander the rest).
    pub faults: Vec<protocol::fault::Fault>,
}

/// What a participant asked for this tick, kept until [`World::advance`]
/// applies every command in participant order.
#[derive(Debug, Clone, Default)]
struct Staged {
    drive: DriveCommand,
    arm: ArmAction,
    done: bool,
    /// This tick's command arrived.
    fresh: bool,
    want_images: bool,
    want_goal_image: bool,
    /// Frames to put on the air; buffers reused from tick to tick.
    radio: Vec<(MessageClass, Vec<u8>)>,
    radio_used: usize,
    events: Vec<EventKind>,
    retire: Vec<(u8, DeathCause)>,
    /// The participant's promise to sleep (only kept for a quiet command).
    asleep_until: Option<u64>,
}

/// Why a world could not be built from its configuration.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    #[error(transparent)]
    Sun(#[from] SolError),
    #[error(transparent)]
    Terrain(#[from] TerrainError),
}

pub struct World {
    terrain: Arc<Terrain>,
    /// Each rover's cameras, made on its first request for images.
    cameras: Vec<Option<Box<Cameras>>>,
    /// Whether participant i's images were rendered for the current tick:
    /// none, the stereo pair, or the pair and the goal image.
    rendered: Vec<Rendered>,
    /// Beacons the scout deployed, where they stand.
    beacons: Vec<Beacon>,
    /// What the rovers' receivers hear this tick (see `homing.rs`).
    heard: Vec<Beacon>,
    /// Each rover's instruments; `None` for the lander's station.
    instruments: Vec<Option<Instruments>>,
    /// Scratch list of the objects a camera sees.
    scene_objects: Vec<SceneObject>,
    mobility: Mobility,
    sun: Sun,
    air: AirTemperature,
    /// The sun at the current tick.
    sun_now: SunState,
    daylight: bool,
    /// Energy and warmth of each rover; `None` for the lander's station.
    vitals: Vec<Option<Vitals>>,
    config: MissionConfig,
    options: WorldOptions,
    participants: Vec<ParticipantSpec>,
    zone: Zone,
    /// One per participant; `None` for the lander's radio station.
    bodies: Vec<Option<Body>>,
    /// Participants out of the lockstep, with the tick and cause.
    gone: Vec<Option<(u64, DeathCause)>>,
    staged: Vec<Staged>,
    ether: Ether,
    tick: u64,
    max_ticks: u64,
    brief: Brief,
    /// This tick's events, stamped; `seqs[i]` per participant, the world last.
    events: Vec<MissionEvent>,
    seqs: Vec<u32>,
    /// Notices raised this tick, for the next one.
    notices: Vec<Notice>,
    /// Notices the participants are handed this tick.
    notices_out: Vec<Notice>,
    /// Under the restart policy: participants whose process is to come back,
    /// with their death tick and the tick they rejoin at; and restarts so far.
    rejoin: Vec<Option<(u64, u64)>>,
    restarts: Vec<u32>,
    bench_payload: Vec<u8>,
    /// Faults the world carries out, with the participant they hit.
    faults: Vec<(u8, protocol::fault::Fault)>,
    ended: Option<Outcome>,
}

mod arm;
mod faults;
mod homing;
mod night;
mod report;
mod restart;
mod views;

impl World {
    pub fn new(
        config: &MissionConfig,
        participants: Vec<ParticipantSpec>,
        options: WorldOptions,
    ) -> Result<Self, BuildError> {
        Self::on_terrain(config, Arc::new(Terrain::new(&config.terrain)?), participants, options)
    }

    /// A world on a terrain already built (campaigns share one study zone).
    pub fn on_terrain(
        config: &MissionConfig,
        terrain: Arc<Terrain>,
        participants: Vec<ParticipantSpec>,
        options: WorldOptions,
    ) -> Result<Self, BuildError> {
        let sun = Sun::new(&config.site)?;
        let air = crate::vitals::air();
        let sun_now = sun.at(0.0);
        let air_c = air.celsius(&sun_now);
        let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
        let zone = Zone::generate(config, &terrain, &mut rng);
        let bodies = participants
            .iter()
            .enumerate()
            .map(|(i, p)| {
                (p.role != Role::Lander).then(|| {
                    // Rovers stand in a row beside the lander, facing north.
                    Body::new(zone.lander_x_m + 2.0 * (i as f64 + 1.0), zone.lander_y_m, 0.0)
                })
            })
            .collect();
        let n = participants.len();
        let brief = Brief {
            zone_m: zone.size_m as f32,
            lander: Pose { x_m: zone.lander_x_m as f32, y_m: zone.lander_y_m as f32, heading_rad: 0.0 },
            hints: zone
                .caches
                .iter()
                .enumerate()
                .map(|(i, c)| CacheHint {
                    cache: i as u8,
                    x_m: c.hint_x_m as f32,
                    y_m: c.hint_y_m as f32,
                    radius_m: config.mission.cache_hint_radius_m as f32,
                })
                .collect(),
            top_speed_mps: config.rover.top_speed_mps as f32,
            beacon_period_ticks: (config.rover.beacon_period_s / TICK_SECONDS).round().max(1.0) as u32,
            crude: {
                let map = terrain.crude_map();
                protocol::wire::CrudeBrief {
                    cols: map.cols as u16,
                    rows: map.rows as u16,
                    cell_m: crate::terrain::CRUDE_CELL_M as f32,
                    labels: map.encode(),
                }
            },
            ack: protocol::link::AckParams::new(&config.radio),
        };
        let max_ticks = options.bench_ticks.unwrap_or_else(|| config.max_sim_time().ticks());
        let vitals =
            participants.iter().map(|p| (p.role != Role::Lander).then(|| Vitals::new(config, air_c))).collect();
        let mobility = Mobility {
            top_speed_mps: config.rover.top_speed_mps,
            tip_over_rad: config.rover.tip_over_slope_deg.to_radians(),
        };
        let mut world = Self {
            terrain: Arc::clone(&terrain),
            cameras: (0..participants.len()).map(|_| None).collect(),
            rendered: vec![Rendered::None; participants.len()],
            beacons: Vec::new(),
            heard: Vec::new(),
            instruments: Vec::new(),
            scene_objects: Vec::new(),
            mobility,
            daylight: sun_now.elevation_rad > 0.0,
            sun,
            air,
            sun_now,
            vitals,
            ether: Ether::new(n, &config.radio, options.seed, options.mirror)
                .on_terrain(Arc::clone(&terrain), (zone.lander_x_m, zone.lander_y_m)),
            config: config.clone(),
            bench_payload: vec![0x5a; options.bench_payload_bytes],
            options,
            participants,
            zone,
            bodies,
            gone: vec![None; n],
            staged: vec![Staged::default(); n],
            tick: 0,
            max_ticks,
            brief,
            events: Vec::new(),
            seqs: vec![0; n + 1],
            notices: Vec::new(),
            notices_out: Vec::new(),
            rejoin: vec![None; n],
            restarts: vec![0; n],
            faults: Vec::new(),
            ended: None,
        };
        world.faults = world
            .options
            .faults
            .iter()
            .filter_map(|f| f.resolve(&world.participants).map(|p| (p, f.clone())))
            .collect();
        world.world_event(EventKind::MissionStarted {
            seed: world.options.seed,
            zone_m: world.zone.size_m,
            caches: world.config.mission.caches,
            participants: world.participants.iter().map(|p| p.name.clone()).collect(),
        });
        for (i, c) in world.zone.caches.clone().iter().enumerate() {
            world.world_event(EventKind::CachePlaced {
                cache: i as u8,
                x_m: round_cm(c.x_m),
                y_m: round_cm(c.y_m),
                hint_x_m: round_cm(c.hint_x_m),
                hint_y_m: round_cm(c.hint_y_m),
                hint_radius_m: world.config.mission.cache_hint_radius_m,
            });
        }
        world.instruments = world
            .bodies
            .iter()
            .enumerate()
            .map(|(i, b)| {
                b.as_ref().map(|b| {
                    let start = PlanarPose { x_m: b.x_m, y_m: b.y_m, heading_rad: b.heading_rad };
                    Instruments::new(world.options.seed, i as u8, start)
                })
            })
            .collect();
        world.ether.begin_tick(0);
        Ok(world)
    }

    pub fn tick(&self) -> u64 {
        self.tick
    }

    pub fn participants(&self) -> &[ParticipantSpec] {
        &self.participants
    }

    /// Whether participant `p` is still in the lockstep.
    pub fn in_lockstep(&self, p: u8) -> bool {
        self.gone[usize::from(p)].is_none()
    }

    /// The mission's end, once reached.
    pub fn ended(&self) -> Option<Outcome> {
        self.ended
    }

    /// The tick participant `p` gets now.
    pub fn tick_for(&self, p: u8) -> Tick<'_> {
        let i = usize::from(p);
        let sensors = match &self.bodies[i] {
            Some(body) => self.sense(body, self.vitals[i].as_ref(), self.instruments.get(i).and_then(Option::as_ref)),
            None => SensorFrame {
                pose: self.brief.lander,
                lander: self.brief.lander,
                battery: 1.0,
                daylight: self.daylight,
                ..SensorFrame::default()
            },
        };
        let images = self.images_for(i);
        let is_station = self.participants[i].role == Role::Lander;
        Tick {
            tick: self.tick,
            brief: (self.tick == 0).then(|| self.brief.clone()),
            sensors,
            images,
            radio_in: self.ether.frames_for(p).collect(),
            link: self.ether.status(p),
            notices: if is_station { self.notices_out.clone() } else { self.notices_for(p) },
        }
    }

    /// Takes participant `p`'s command for this tick. Staging is independent
    /// of the order commands arrive in; [`World::advance`] applies them in
    /// participant order.
    pub fn stage(&mut self, p: u8, command: &Command<'_>) {
        let i = usize::from(p);
        if self.gone[i].is_some() || command.tick != self.tick {
            return;
        }
        let s = &mut self.staged[i];
        s.drive = command.drive;
        s.arm = command.arm;
        s.done = command.done;
        s.want_images = command.want_images;
        s.want_goal_image = command.want_goal_image;
        s.fresh = true;
        s.radio_used = 0;
        for frame in &command.radio_out {
            if s.radio_used == s.radio.len() {
                s.radio.push((frame.class, Vec::with_capacity(frame.payload.len())));
            }
            let (class, payload) = &mut s.radio[s.radio_used];
            *class = frame.class;
            payload.clear();
            payload.extend_from_slice(frame.payload);
            s.radio_used += 1;
        }
        s.events.clear();
        s.events.extend(command.events.iter().cloned());
        s.retire.clear();
        if self.participants[i].role == Role::Lander {
            s.retire.extend(command.retire.iter().copied());
        }
        let quiet = command.arm == ArmAction::None
            && command.radio_out.is_empty()
            && command.events.is_empty()
            && command.retire.is_empty()
            && !command.want_images
            && !command.want_goal_image;
        s.asleep_until = command.asleep_until.filter(|_| quiet);
    }

    /// Applies this tick's commands in participant order: first the lander's
    /// retirements, so that a victim's command of this tick never counts,
    /// whichever arrived first; then everyone's frames and events.
    fn apply_commands(&mut self) {
        for i in 0..self.staged.len() {
            if self.staged[i].fresh {
                for (victim, cause) in std::mem::take(&mut self.staged[i].retire) {
                    if usize::from(victim) < self.participants.len() {
                        self.mark_gone(victim, cause);
                    }
                }
            }
        }
        for i in 0..self.staged.len() {
            let p = i as u8;
            if !self.staged[i].fresh || self.gone[i].is_some() {
                continue;
            }
            if !self.fault_active(p, FaultKind::Cut) {
                let s = &self.staged[i];
                for (class, payload) in &s.radio[..s.radio_used] {
                    let frame = protocol::wire::RadioFrame { sender: p, seq: 0, class: *class, crc: 0, payload };
                    self.ether.offer(p, &frame);
                }
            }
            for kind in std::mem::take(&mut self.staged[i].events) {
                self.push_event(i, kind);
            }
        }
    }

    /// Participant `p` left the lockstep at this tick (its process died or hung).
    pub fn mark_gone(&mut self, p: u8, cause: DeathCause) {
        let i = usize::from(p);
        if self.gone[i].is_some() {
            self.body_died_awaiting_restart(p, cause);
            return;
        }
        self.gone[i] = Some((self.tick, cause));
        self.staged[i] = Staged::default();
        // A body whose process comes back stands still where it was, holding what it holds.
        if !self.schedule_restart(p, cause) {
            self.kill_body(i, cause);
        }
        if cause == DeathCause::Hung {
            self.notices.push(Notice::Hung { participant: p });
        }
        let rover = self.participants[i].name.clone();
        self.world_event(EventKind::RoverDied { rover, cause });
    }

    /// Ends the mission now with `outcome` (the user stopped it).
    pub fn stop(&mut self, outcome: Outcome) {
        if self.ended.is_none() {
            self.finish(outcome);
        }
    }

    /// Applies the staged commands, moves every body, checks the mission's
    /// end, and returns this tick's events ordered (tick, source, seq).
    pub fn advance(&mut self) -> &[MissionEvent] {
        let dt = TICK_SECONDS;
        self.apply_commands();
        self.refresh_heard();
        for i in 0..self.participants.len() {
            let (drive_cmd, arm) = (self.staged[i].drive, self.staged[i].arm);
            let (Some(body), Some(vitals)) = (self.bodies[i].as_mut(), self.vitals[i].as_mut()) else {
                continue;
            };
            // Forced sleep at night, and no motion without charge.
            let asleep = !self.daylight;
            let drive = if asleep || !vitals.has_charge() { DriveCommand::default() } else { drive_cmd };
            let (distance0, heading0) = (body.distance_m, body.heading_rad);
            if let Some(cause) = body.drive(self.tick, drive, &self.terrain, self.mobility, dt) {
                self.mark_gone(i as u8, cause);
                continue;
            }
            if let Some(inst) = self.instruments[i].as_mut() {
                let mut turned = body.heading_rad - heading0;
                if turned > std::f64::consts::PI {
                    turned -= std::f64::consts::TAU;
                } else if turned < -std::f64::consts::PI {
                    turned += std::f64::consts::TAU;
                }
                let motion = Motion {
                    x_m: body.x_m,
                    y_m: body.y_m,
                    heading_rad: body.heading_rad,
                    moved_m: (body.distance_m - distance0) * f64::from(drive.speed_mps).signum(),
                    turned_rad: turned,
                    slip: body.slip,
                    speed_mps: body.speed_mps,
                };
                inst.step(dt, &motion, &self.terrain, &self.sun_now, &self.heard);
            }
            let air_c = self.air.celsius(&self.sun_now);
            let step = vitals.step(dt, &self.sun_now, air_c, asleep, body.speed_mps);
            if step.dead && body.alive() {
                self.mark_gone(i as u8, DeathCause::Battery);
                continue;
            }
            let Some(body) = self.bodies[i].as_mut() else { continue };
            if let Some(c) = body.carrying {
                let cache = &mut self.zone.caches[usize::from(c)];
                cache.x_m = body.x_m;
                cache.y_m = body.y_m;
            }
            if body.alive() {
                self.apply_arm(i, arm);
            }
        }
        if self.ended.is_none() {
            self.check_end();
        }
        self.render_requested();
        self.flood();
        self.ether.place_all(self.bodies.iter().map(|b| b.as_ref().map(|b| (b.x_m, b.y_m))));
        self.ether.run_tick(self.tick);
        MissionEvent::sort(&mut self.events);
        &self.events
    }

    /// Starts the next tick: clears the last tick's events and staged commands.
    pub fn next_tick(&mut self) {
        self.events.clear();
        for s in &mut self.staged {
            s.arm = ArmAction::None;
            s.fresh = false;
            s.radio_used = 0;
        }
        self.tick += 1;
        self.deliver_notices();
        self.ether.begin_tick(self.tick);
        self.sun_now = self.sun.at(tick_to_seconds(self.tick));
        let daylight = self.sun_now.elevation_rad > 0.0;
        if daylight != self.daylight {
            self.daylight = daylight;
            self.world_event(if daylight { EventKind::Sunrise } else { EventKind::Sunset });
        }
    }

    /// Frames put on the air this tick, for the mirror.
    pub fn sent_this_tick(&self) -> &[crate::ether::AirFrame] {
        self.ether.sent_this_tick()
    }

    fn returned(&self) -> u32 {
        self.zone.caches.iter().filter(|c| c.state == CacheState::Returned).count() as u32
    }

    fn check_end(&mut self) {
        let total = self.zone.caches.len() as u32;
        let returned = self.returned();
        let rovers = self.participants.iter().enumerate().filter(|(_, p)| p.role != Role::Lander);
        let (mut alive, mut done) = (0, 0);
        for (i, _) in rovers {
            // A rover awaiting its restart counts as alive and not done.
            if self.gone[i].is_none() || self.rejoin[i].is_some() {
                alive += 1;
                done += usize::from(self.staged[i].done);
            }
        }
        if self.options.bench_ticks.is_some() {
            if self.tick + 1 >= self.max_ticks {
                self.finish(Outcome::Success);
            }
        } else if alive == 0 || done == alive {
            self.finish(Outcome::from_counts(returned, total));
        } else if self.tick + 1 >= self.max_ticks {
            self.finish(if returned == total { Outcome::Success } else { Outcome::Timeout });
        }
    }

    fn finish(&mut self, outcome: Outcome) {
        self.ended = Some(outcome);
        let caches_returned = self.returned();
        let caches_total = self.zone.caches.len() as u32;
        self.world_event(EventKind::MissionEnded { outcome, caches_returned, caches_total });
    }

    fn world_event(&mut self, kind: EventKind) {
        let source = self.participants.len();
        self.push_event(source, kind);
    }

    fn push_event(&mut self, source: usize, kind: EventKind) {
        let name = self.participants.get(source).map_or(WORLD_SOURCE, |p| p.name.as_str());
        let seq = self.seqs[source];
        self.seqs[source] += 1;
        self.events.push(MissionEvent::new(self.tick, name, seq, kind));
    }

    /// What map.png draws: the zone, caches and every rover's path.
    pub fn zone(&self) -> &Zone {
        &self.zone
    }

    /// Bits per class on the air, per span of `protocol::link::SERIES_TICKS` ticks.
    pub fn bandwidth_series(&self, p: u8) -> &[[u32; 4]] {
        self.ether.series(p)
    }

    pub fn terrain(&self) -> &Terrain {
        &self.terrain
    }

    pub fn hint_radius_m(&self) -> f64 {
        self.config.mission.cache_hint_radius_m
    }

    pub fn paths(&self) -> impl Iterator<Item = (&ParticipantSpec, &Body)> {
        self.participants.iter().zip(&self.bodies).filter_map(|(p, b)| b.as_ref().map(|b| (p, b)))
    }
}

fn round_cm(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}
