//! The lander's radio station: a lockstep participant that does not move.
//! It hears every rover, keeps the mission record, and gives the orders of
//! the paper's §5 strategy ([`crate::strategy`], an FFH): a retrieval rover
//! follows the scout, the nearest free one fetches each cache found, and
//! everyone goes home when every known cache is returned — or when the
//! search is over and every found cache is home.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::mpsc::Sender;

use protocol::config::ParticipantSpec;
use protocol::event::DeathCause;
use protocol::event::EventKind;
use protocol::fault::{Fault, FaultKind};
use protocol::link::Radio;
use protocol::lockstep::Participant;
use protocol::messages::{DispatchOrder, RadioMessage, RoverActivity};
use protocol::names::Role;
use protocol::wire::{CacheHint, Command, Notice, Tick};

use crate::strategy::{CacheStatus, CacheView, Decision, RoverView, Strategy, StrategyInputs};

/// A rover not heard for this many daylight ticks (30 min) counts as lost.
const SILENT_TICKS: u64 = 18_000;
/// Orders are reconsidered at least this often (daylight ticks).
const ORDER_PERIOD_TICKS: u64 = 100;

/// What the station asks of the lander's supervisor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SupervisorOrder {
    /// An injected `kill`: SIGKILL the participant's process now.
    Kill(u8),
    /// An injected `hang`: SIGSTOP it.
    Stop(u8),
    /// The world declared it hung: SIGKILL it as `hung`.
    Hung(u8),
    /// The world takes it back (restart policy): start a new process for it.
    Restart(u8),
}

/// The durable facts of the mission as the lander heard them.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MissionRecord {
    /// Cache → where the scout reported it.
    pub found: BTreeMap<u8, (f32, f32)>,
    /// Cache → which rover picked it up.
    pub acquired: BTreeMap<u8, String>,
    /// Caches brought home.
    pub returned: BTreeSet<u8>,
    /// Caches given up by the rover sent for them, until one is sent again.
    #[serde(default)]
    pub lost: BTreeSet<u8>,
}

/// Makes the mission record durable.
type RecordSink = Box<dyn FnMut(&MissionRecord) + Send>;

pub struct Station {
    index: u8,
    participants: Vec<ParticipantSpec>,
    record: MissionRecord,
    strategy: Strategy,
    hints: Vec<CacheHint>,
    lander: (f32, f32),
    /// Each rover's last beaconed position, and the daylight tick it was last heard.
    positions: BTreeMap<u8, (f32, f32)>,
    last_heard: BTreeMap<u8, u64>,
    /// Daylight ticks seen (the night is skipped alike with the clock jump on or off).
    day_ticks: u64,
    /// Rovers the station killed, or the world declared hung.
    dead: BTreeSet<u8>,
    scouts_done: BTreeSet<u8>,
    /// Each rover's activity as its last beacon said.
    activity: BTreeMap<u8, RoverActivity>,
    /// Retrieval rovers that took a site's search over, and whether each has finished.
    takers: BTreeMap<u8, bool>,
    sent_home: bool,
    radio: Radio,
    events: Vec<EventKind>,
    /// Where orders for the supervisor go, if anywhere (not in the in-process twin).
    orders: Option<Sender<SupervisorOrder>>,
    /// Injected kill and hang faults, with the participant they hit.
    faults: Vec<(u8, Fault)>,
    retire: Vec<(u8, DeathCause)>,
    /// Called whenever the record changes, to make it durable.
    on_record: Option<RecordSink>,
}

impl Station {
    pub fn new(index: u8, participants: Vec<ParticipantSpec>) -> Self {
        Self {
            index,
            participants,
            record: MissionRecord::default(),
            strategy: Strategy::new(),
            hints: Vec::new(),
            lander: (0.0, 0.0),
            positions: BTreeMap::new(),
            last_heard: BTreeMap::new(),
            day_ticks: 0,
            dead: BTreeSet::new(),
            scouts_done: BTreeSet::new(),
            activity: BTreeMap::new(),
            takers: BTreeMap::new(),
            sent_home: false,
            radio: Radio::new(index, Role::Lander),
            events: Vec::new(),
            orders: None,
            faults: Vec::new(),
            retire: Vec::new(),
            on_record: None,
        }
    }

    /// Sends supervisor orders (injected faults, hung participants) to `tx`.
    pub fn with_orders(mut self, tx: Sender<SupervisorOrder>) -> Self {
        self.orders = Some(tx);
        self
    }

    /// Carries out the `kill` and `hang` faults among `faults` at their sim times.
    pub fn with_faults(mut self, faults: &[Fault]) -> Self {
        self.faults = faults
            .iter()
            .filter(|f| matches!(f.kind, FaultKind::Kill | FaultKind::Hang))
            .filter_map(|f| f.resolve(&self.participants).map(|p| (p, f.clone())))
            .collect();
        self
    }

    fn order(&self, order: SupervisorOrder) {
        if let Some(tx) = &self.orders {
            let _ = tx.send(order);
        }
    }

    fn inject_faults(&mut self, tick: u64) {
        let due: Vec<(u8, Fault)> = self.faults.iter().filter(|(_, f)| f.tick_starts(tick)).cloned().collect();
        for (p, f) in due {
            let target = self.participants[usize::from(p)].name.clone();
            tracing::warn!(fault = %f, participant = %target, "injecting a fault");
            self.events.push(EventKind::FaultInjected { kind: f.kind.as_str().to_owned(), target });
            match f.kind {
                FaultKind::Kill => {
                    self.dead.insert(p);
                    self.retire.push((p, DeathCause::Killed));
                    self.order(SupervisorOrder::Kill(p));
                }
                FaultKind::Hang => self.order(SupervisorOrder::Stop(p)),
                FaultKind::Cut | FaultKind::Flood => {}
            }
        }
    }

    /// Persists the mission record through `f` whenever it changes.
    pub fn with_record_sink(mut self, f: impl FnMut(&MissionRecord) + Send + 'static) -> Self {
        self.on_record = Some(Box::new(f));
        self
    }

    pub fn record(&self) -> &MissionRecord {
        &self.record
    }

    fn role(&self, p: u8) -> Option<Role> {
        self.participants.get(usize::from(p)).map(|s| s.role)
    }

    fn hear(&mut self, sender: u8, message: RadioMessage) -> bool {
        match message {
            RadioMessage::CacheFound { cache, x_m, y_m } => {
                return self.record.found.insert(cache, (x_m, y_m)).is_none();
            }
            RadioMessage::Acquisition { cache, .. } => {
                let name = self.participants.get(usize::from(sender)).map(|p| p.name.clone()).unwrap_or_default();
                return self.record.acquired.insert(cache, name).is_none();
            }
            RadioMessage::Return { cache } => {
                return self.record.returned.insert(cache);
            }
            RadioMessage::Unreachable { cache } => {
                return self.record.lost.insert(cache);
            }
            RadioMessage::Beacon { activity, pose, .. } => {
                self.positions.insert(sender, (pose.x_m, pose.y_m));
                if activity == RoverActivity::Done && self.role(sender) == Some(Role::Scout) {
                    self.scouts_done.insert(sender);
                }
                if let Some(finished) = self.takers.get_mut(&sender) {
                    *finished = matches!(activity, RoverActivity::Idle | RoverActivity::Done);
                }
                self.activity.insert(sender, activity);
            }
            RadioMessage::Takeover { task } => {
                let name = self.participants.get(usize::from(sender)).map(|p| p.name.clone()).unwrap_or_default();
                tracing::warn!(rover = %name, site = task, "took over a site's search");
                self.takers.insert(sender, false);
            }
            _ => {}
        }
        false
    }

    fn alive(&self, rover: u8) -> bool {
        !self.dead.contains(&rover) && self.last_heard.get(&rover).is_none_or(|&t| self.day_ticks - t < SILENT_TICKS)
    }

    /// One step of the strategy; its new orders go on the air.
    fn dispatch(&mut self) {
        let caches: Vec<CacheView> = self
            .hints
            .iter()
            .map(|h| {
                let (x_m, y_m) = self.record.found.get(&h.cache).copied().unwrap_or((h.x_m, h.y_m));
                let status = if self.record.returned.contains(&h.cache) {
                    CacheStatus::Returned
                } else if self.record.acquired.contains_key(&h.cache) {
                    CacheStatus::Acquired
                } else if self.record.lost.contains(&h.cache) {
                    CacheStatus::Lost
                } else if self.record.found.contains_key(&h.cache) {
                    CacheStatus::Found
                } else {
                    CacheStatus::Hinted
                };
                CacheView { cache: h.cache, x_m, y_m, status }
            })
            .collect();
        let home = self.lander;
        let rovers: Vec<RoverView> = (0..self.participants.len() as u8)
            .filter(|&i| self.role(i).is_some_and(|r| r != Role::Lander))
            .map(|i| {
                let (x_m, y_m) = self.positions.get(&i).copied().unwrap_or(home);
                RoverView { rover: i, role: self.participants[usize::from(i)].role, alive: self.alive(i), x_m, y_m }
            })
            .collect();
        let decisions = self.strategy.step(&StrategyInputs { caches: &caches, rovers: &rovers }).to_vec();
        for d in decisions {
            let rover = d.rover();
            let name = self.participants[usize::from(rover)].name.clone();
            let is_retrieval = self.role(rover) == Some(Role::Retrieval);
            let order = match d {
                Decision::Dispatch { cache, .. } => {
                    let Some(&(x_m, y_m)) = self.record.found.get(&cache) else { continue };
                    // Sent for again: found, no longer given up (until its rover gives it up too).
                    self.record.lost.remove(&cache);
                    self.events.push(EventKind::Dispatched { rover: name, cache: Some(cache) });
                    DispatchOrder::Retrieve { cache, x_m, y_m }
                }
                Decision::Follow { leader, .. } if is_retrieval => DispatchOrder::Follow { leader },
                Decision::Scout { .. } if is_retrieval => DispatchOrder::Scout,
                Decision::GoHome { .. } if is_retrieval => {
                    self.events.push(EventKind::Dispatched { rover: name, cache: None });
                    DispatchOrder::GoHome
                }
                // The scout keeps its own search and comes home by itself.
                _ => continue,
            };
            tracing::info!(rover, order = d.label(), "strategy order");
            self.send(&RadioMessage::Dispatch { to: rover, order });
        }
    }

    fn send(&mut self, message: &RadioMessage) {
        if let Err(e) = self.radio.queue(message) {
            tracing::error!(error = %e, "cannot queue a radio message");
        }
    }
}

impl Participant for Station {
    fn step<'s>(&'s mut self, tick: &Tick<'_>) -> Command<'s> {
        self.radio.begin(tick);
        self.events.clear();
        self.retire.clear();
        for n in &tick.notices {
            match *n {
                Notice::Hung { participant } => {
                    self.dead.insert(participant);
                    self.order(SupervisorOrder::Hung(participant));
                }
                Notice::Restart { participant, .. } => self.order(SupervisorOrder::Restart(participant)),
                Notice::Resumed { participant, .. } => {
                    // Back from its checkpoint: a rover like the others again.
                    self.dead.remove(&participant);
                    self.last_heard.remove(&participant);
                }
            }
        }
        self.inject_faults(tick.tick);
        if let Some(brief) = &tick.brief {
            self.hints.clone_from(&brief.hints);
            self.lander = (brief.lander.x_m, brief.lander.y_m);
        }
        let daylight = tick.sensors.daylight;
        self.day_ticks += u64::from(daylight);
        let mut changed = false;
        let mut heard = false;
        for frame in &tick.radio_in {
            self.last_heard.insert(frame.sender, self.day_ticks);
            if let Some(m) = self.radio.accept(frame) {
                heard = true;
                changed |= self.hear(frame.sender, m);
            }
        }
        if changed {
            if let Some(f) = &mut self.on_record {
                f(&self.record);
            }
        }
        if heard || (daylight && self.day_ticks.is_multiple_of(ORDER_PERIOD_TICKS)) {
            self.dispatch();
        }
        let scouts = self.participants.iter().filter(|p| p.role == Role::Scout).count();
        let all_home = self.record.found.keys().all(|c| self.record.returned.contains(c));
        // Every taker finished (or dead): nobody searches any more.
        let takers_done = !self.takers.is_empty() && self.takers.iter().all(|(&r, &done)| done || !self.alive(r));
        let scouted = self.scouts_done.len() == scouts || takers_done;
        if !self.sent_home && scouted && all_home {
            self.sent_home = true;
            for (i, p) in self.participants.clone().iter().enumerate() {
                if p.role == Role::Retrieval {
                    self.send(&RadioMessage::Dispatch { to: i as u8, order: DispatchOrder::GoHome });
                    self.events.push(EventKind::Dispatched { rover: p.name.clone(), cache: None });
                }
            }
        }
        let unacknowledged = self.radio.unacknowledged();
        let radio_out = self.radio.frames(self.index);
        // Nothing heard, said, awaiting an ack or done: the station sleeps until its next fault.
        let quiet = unacknowledged == 0
            && tick.radio_in.is_empty()
            && tick.notices.is_empty()
            && radio_out.is_empty()
            && self.events.is_empty()
            && self.retire.is_empty();
        let next_fault = self.faults.iter().map(|(_, f)| f.start_tick()).filter(|&t| t > tick.tick).min();
        Command {
            tick: tick.tick,
            participant: self.index,
            radio_out,
            events: self.events.clone(),
            retire: self.retire.clone(),
            asleep_until: quiet.then_some(next_fault.unwrap_or(u64::MAX)),
            ..Command::default()
        }
    }
}
