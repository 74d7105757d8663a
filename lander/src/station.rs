//! The lander's radio station: a lockstep participant that does not move.
//! It hears every rover, keeps the mission record, and dispatches.
//!
//! PLACEHOLDER: replaced by "Radio and mission control" (the paper's §5
//! strategy as an FFH, impatience). Until then: every cache the scout
//! reports goes to the first idle retrieval rover; when the scout is done and
//! every reported cache is home, everyone is sent home.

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
use protocol::wire::{Command, Notice, Tick};

/// What the station asks of the lander's supervisor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SupervisorOrder {
    /// An injected `kill`: SIGKILL the participant's process now.
    Kill(u8),
    /// An injected `hang`: SIGSTOP it.
    Stop(u8),
    /// The world declared it hung: SIGKILL it as `hung`.
    Hung(u8),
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
}

/// Makes the mission record durable.
type RecordSink = Box<dyn FnMut(&MissionRecord) + Send>;

pub struct Station {
    index: u8,
    participants: Vec<ParticipantSpec>,
    record: MissionRecord,
    /// Caches reported but not yet given to a rover.
    queue: Vec<u8>,
    /// Retrieval rover index → the cache it is busy with.
    busy: BTreeMap<u8, u8>,
    scouts_done: BTreeSet<u8>,
    /// Each rover's activity as its last beacon said.
    activity: BTreeMap<u8, RoverActivity>,
    /// A retrieval rover that took the scout's search over, and whether it finished it.
    takeover: Option<(u8, bool)>,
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
            queue: Vec::new(),
            busy: BTreeMap::new(),
            scouts_done: BTreeSet::new(),
            activity: BTreeMap::new(),
            takeover: None,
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
                if self.record.found.insert(cache, (x_m, y_m)).is_none() {
                    self.queue.push(cache);
                    return true;
                }
            }
            RadioMessage::Acquisition { cache, .. } => {
                let name = self.participants.get(usize::from(sender)).map(|p| p.name.clone()).unwrap_or_default();
                return self.record.acquired.insert(cache, name).is_none();
            }
            RadioMessage::Return { cache } => {
                self.busy.remove(&sender);
                return self.record.returned.insert(cache);
            }
            RadioMessage::Beacon { activity, .. } => {
                if activity == RoverActivity::Done && self.role(sender) == Some(Role::Scout) {
                    self.scouts_done.insert(sender);
                }
                if let Some((owner, finished)) = &mut self.takeover {
                    if *owner == sender && matches!(activity, RoverActivity::Idle | RoverActivity::Done) {
                        *finished = true;
                    }
                }
                self.activity.insert(sender, activity);
            }
            RadioMessage::Takeover { .. } => {
                let name = self.participants.get(usize::from(sender)).map(|p| p.name.clone()).unwrap_or_default();
                tracing::warn!(rover = %name, "took over the scout's search");
                // Two that start on the same tick: the lower index keeps the search.
                if self.takeover.is_none_or(|(owner, _)| sender < owner) {
                    self.takeover = Some((sender, false));
                }
            }
            _ => {}
        }
        false
    }

    fn dispatch(&mut self) {
        while let Some(&cache) = self.queue.first() {
            let idle = self.participants.iter().enumerate().map(|(i, p)| (i as u8, p)).find(|(i, p)| {
                p.role == Role::Retrieval
                    && !self.busy.contains_key(i)
                    && self.activity.get(i).is_none_or(|a| *a == RoverActivity::Idle)
            });
            let Some((rover, spec)) = idle else { return };
            let name = spec.name.clone();
            self.queue.remove(0);
            self.busy.insert(rover, cache);
            let (x_m, y_m) = self.record.found[&cache];
            self.send(&RadioMessage::Dispatch { to: rover, order: DispatchOrder::Retrieve { cache, x_m, y_m } });
            self.events.push(EventKind::Dispatched { rover: name, cache: Some(cache) });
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
            let Notice::Hung { participant } = *n;
            self.order(SupervisorOrder::Hung(participant));
        }
        self.inject_faults(tick.tick);
        let mut changed = false;
        for frame in &tick.radio_in {
            if let Some(m) = self.radio.accept(frame) {
                changed |= self.hear(frame.sender, m);
            }
        }
        if changed {
            if let Some(f) = &mut self.on_record {
                f(&self.record);
            }
        }
        self.dispatch();
        let scouts = self.participants.iter().filter(|p| p.role == Role::Scout).count();
        let all_home = self.queue.is_empty() && self.busy.is_empty();
        let scouted = self.scouts_done.len() == scouts || self.takeover.is_some_and(|(_, finished)| finished);
        if !self.sent_home && scouted && all_home {
            self.sent_home = true;
            for (i, p) in self.participants.clone().iter().enumerate() {
                if p.role == Role::Retrieval {
                    self.send(&RadioMessage::Dispatch { to: i as u8, order: DispatchOrder::GoHome });
                    self.events.push(EventKind::Dispatched { rover: p.name.clone(), cache: None });
                }
            }
        }
        Command {
            tick: tick.tick,
            participant: self.index,
            radio_out: self.radio.frames(self.index),
            events: self.events.clone(),
            retire: self.retire.clone(),
            ..Command::default()
        }
    }
}
