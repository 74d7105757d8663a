//! Rover checkpoints on disk, and the participant that writes them and
//! resumes from them (`fleet.on_rover_death = "restart"`, DESIGN §8).
//!
//! A checkpoint is the controller's state as tick `w` began, written at the
//! start of step `w` on a daylight tick when the announced activity changed
//! or `fleet.checkpoint_period_s` passed (so the same ticks with the night
//! clock jump on or off). File: `checkpoints/<name>.{a,b}.bin` in the run
//! folder, an 8-byte magic, a u16 format version and the u64 tick (LE), then
//! the postcard body; written to a temp file and renamed.
//!
//! Two slots, because the write of step `w` may be cut short by a kill
//! falling on tick `w` (the lander's SIGKILL races the rover's step). Every
//! write of a step before the death tick `d` is complete, since the world
//! sent tick `d` only after the rover answered tick `d - 1`; so a resumed
//! rover takes the newest checkpoint with `w < d`, the same one in every
//! layout of the processes, and deletes the other slot.

use std::path::{Path, PathBuf};

use protocol::config::BrainSection;
use protocol::event::EventKind;
use protocol::lockstep::Participant;
use protocol::messages::RoverActivity;
use protocol::wire::{Command, Notice, Tick};

use crate::controller::{Controller, ControllerState};
use crate::model::Model;

const MAGIC: &[u8; 8] = b"BSMRCKPT";
/// Bumped whenever [`ControllerState`] changes shape.
pub const FORMAT_VERSION: u16 = 1;
const HEADER_BYTES: usize = 8 + 2 + 8;
const SLOTS: [&str; 2] = ["a", "b"];

#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: not a rover checkpoint")]
    Magic { path: PathBuf },
    #[error("{path}: checkpoint format {found}, this build reads {FORMAT_VERSION}")]
    Version { path: PathBuf, found: u16 },
    #[error("{path}: malformed checkpoint: {message}")]
    Malformed { path: PathBuf, message: String },
}

/// One rover's two checkpoint slots in `dir`.
#[derive(Debug, Clone)]
pub struct CheckpointStore {
    dir: PathBuf,
    name: String,
}

impl CheckpointStore {
    /// The folder under a run folder that holds every rover's checkpoints.
    pub fn dir_in(run_dir: &Path) -> PathBuf {
        run_dir.join("checkpoints")
    }

    pub fn new(dir: PathBuf, name: &str) -> Self {
        Self { dir, name: name.to_owned() }
    }

    fn path(&self, slot: usize) -> PathBuf {
        self.dir.join(format!("{}.{}.bin", self.name, SLOTS[slot]))
    }

    /// Writes `state` as of tick `tick` into `slot`, atomically; `buf` is reused.
    pub fn write(
        &self,
        slot: usize,
        tick: u64,
        state: &ControllerState,
        buf: &mut Vec<u8>,
    ) -> Result<(), CheckpointError> {
        let path = self.path(slot);
        let io = |source| CheckpointError::Io { path: path.clone(), source };
        buf.clear();
        buf.extend_from_slice(MAGIC);
        buf.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        buf.extend_from_slice(&tick.to_le_bytes());
        let body = std::mem::take(buf);
        *buf = postcard::to_extend(state, body)
            .map_err(|e| CheckpointError::Malformed { path: path.clone(), message: e.to_string() })?;
        std::fs::create_dir_all(&self.dir).map_err(io)?;
        let tmp = path.with_extension("bin.tmp");
        std::fs::write(&tmp, &buf[..]).map_err(io)?;
        std::fs::rename(&tmp, &path).map_err(io)
    }

    /// Reads one slot: `None` if it does not exist.
    pub fn read(&self, slot: usize) -> Result<Option<(u64, ControllerState)>, CheckpointError> {
        let path = self.path(slot);
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => return Err(CheckpointError::Io { path, source }),
        };
        if bytes.len() < HEADER_BYTES || &bytes[..8] != MAGIC {
            return Err(CheckpointError::Magic { path });
        }
        let found = u16::from_le_bytes([bytes[8], bytes[9]]);
        if found != FORMAT_VERSION {
            return Err(CheckpointError::Version { path, found });
        }
        let mut tick = [0u8; 8];
        tick.copy_from_slice(&bytes[10..HEADER_BYTES]);
        let state: ControllerState = postcard::from_bytes(&bytes[HEADER_BYTES..])
            .map_err(|e| CheckpointError::Malformed { path: path.clone(), message: e.to_string() })?;
        Ok(Some((u64::from_le_bytes(tick), state)))
    }

    /// The newest checkpoint taken before tick `died_at`, with its slot. A
    /// slot that cannot be read is logged and passed over.
    pub fn newest_before(&self, died_at: u64) -> Option<(usize, u64, ControllerState)> {
        (0..SLOTS.len())
            .filter_map(|slot| match self.read(slot) {
                Ok(found) => found.map(|(tick, state)| (slot, tick, state)),
                Err(e) => {
                    tracing::warn!(error = %e, "a checkpoint slot is unusable");
                    None
                }
            })
            .filter(|(_, tick, _)| *tick < died_at)
            .max_by_key(|(_, tick, _)| *tick)
    }

    /// Removes a slot (from a timeline that died).
    pub fn remove(&self, slot: usize) {
        if let Err(e) = std::fs::remove_file(self.path(slot)) {
            if e.kind() != std::io::ErrorKind::NotFound {
                tracing::warn!(path = %self.path(slot).display(), error = %e, "cannot remove a stale checkpoint");
            }
        }
    }
}

/// What a restored controller is made of besides its checkpoint.
#[derive(Clone)]
pub struct BrainSpec {
    pub model: Model,
    pub brain: BrainSection,
    pub seed: u64,
}

/// A rover's controller that checkpoints itself and, when the world says
/// it is back after its process died (`Notice::Resumed`), carries on from
/// its last checkpoint. The same code runs in a restarted `bismarc-rover`
/// and in a thread of the in-process twin.
pub struct Resumable {
    controller: Controller,
    index: u8,
    spec: BrainSpec,
    store: CheckpointStore,
    period_ticks: u64,
    /// Tick and announced activity of the last checkpoint written.
    last: Option<(u64, RoverActivity)>,
    /// The slot the next checkpoint goes into.
    next_slot: usize,
    buf: Vec<u8>,
    /// The `restarted` event, for the first command after a resume.
    restarted: Option<EventKind>,
    name: String,
}

impl Resumable {
    pub fn new(
        controller: Controller,
        index: u8,
        spec: BrainSpec,
        store: CheckpointStore,
        period_ticks: u64,
        name: &str,
    ) -> Self {
        Self {
            controller,
            index,
            spec,
            store,
            period_ticks: period_ticks.max(1),
            last: None,
            next_slot: 0,
            buf: Vec::with_capacity(4096),
            restarted: None,
            name: name.to_owned(),
        }
    }

    fn resumed_notice(&self, tick: &Tick<'_>) -> Option<u64> {
        tick.notices.iter().find_map(|n| match *n {
            Notice::Resumed { participant, died_at } if participant == self.index => Some(died_at),
            _ => None,
        })
    }

    fn resume(&mut self, died_at: u64) {
        let found = self.store.newest_before(died_at);
        let checkpoint_tick = found.as_ref().map(|(_, t, _)| *t);
        let restored = found.and_then(|(slot, tick, state)| {
            if state.index() != self.index {
                tracing::error!(found = state.index(), "the checkpoint is another participant's");
                return None;
            }
            match Controller::restored(state, self.spec.model.clone(), &self.spec.brain, self.spec.seed) {
                Ok(c) => Some((slot, tick, c)),
                Err(e) => {
                    tracing::error!(error = %e, "the checkpoint's landmark map is unusable");
                    None
                }
            }
        });
        match restored {
            Some((slot, tick, controller)) => {
                tracing::warn!(died_at, checkpoint_tick = tick, "resuming from the last checkpoint");
                self.controller = controller;
                // The other slot may hold a step of the timeline that died.
                self.store.remove(1 - slot);
                self.next_slot = 1 - slot;
                self.last = Some((tick, self.controller.announced_activity()));
            }
            None => {
                tracing::error!(died_at, "no usable checkpoint before the death: the rover stays idle");
                self.controller.give_up();
                (0..SLOTS.len()).for_each(|s| self.store.remove(s));
                self.last = None;
            }
        }
        self.restarted = Some(EventKind::Restarted {
            rover: self.name.clone(),
            died_tick: died_at,
            checkpoint_tick: checkpoint_tick.filter(|_| self.last.is_some()),
        });
    }

    /// Writes a checkpoint as tick `tick` begins, if one is due.
    fn checkpoint_if_due(&mut self, tick: &Tick<'_>) {
        if !tick.sensors.daylight {
            return;
        }
        let activity = self.controller.announced_activity();
        let due = self.last.is_none_or(|(t, a)| a != activity || tick.tick >= t + self.period_ticks);
        if !due {
            return;
        }
        let Some(state) = self.controller.checkpoint() else { return };
        match self.store.write(self.next_slot, tick.tick, &state, &mut self.buf) {
            Ok(()) => {
                tracing::debug!(tick = tick.tick, slot = self.next_slot, bytes = self.buf.len(), "checkpoint written");
                self.next_slot = 1 - self.next_slot;
            }
            Err(e) => tracing::error!(error = %e, "cannot write a checkpoint"),
        }
        self.last = Some((tick.tick, activity));
    }
}

impl Participant for Resumable {
    fn step<'s>(&'s mut self, tick: &Tick<'_>) -> Command<'s> {
        if let Some(died_at) = self.resumed_notice(tick) {
            self.resume(died_at);
        } else {
            self.checkpoint_if_due(tick);
        }
        let restarted = self.restarted.take();
        let mut command = self.controller.step(tick);
        if let Some(event) = restarted {
            command.events.insert(0, event);
        }
        command
    }
}
