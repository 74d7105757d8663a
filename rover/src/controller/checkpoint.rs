//! What a rover's controller keeps across a restart of its process
//! (DESIGN §8): its task, what it knows of the mission (the brief, the
//! sites reported, searched and taken over by whom, where the others were),
//! its landmark map, its impatience and its radio's ids. The brain (vision,
//! FSOFM, FFH) starts afresh from the model and the seed: it holds nothing
//! the mission needs.

use serde::{Deserialize, Serialize};

use protocol::config::BrainSection;
use protocol::messages::{Pose, RoverActivity};
use protocol::names::Role;
use protocol::wire::Brief;

use super::{Controller, Task};
use crate::map::{LandmarkMap, MapError, MapSnapshot};
use crate::model::Model;

/// A controller as a plain value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerState {
    index: u8,
    role: Role,
    brief: Brief,
    task: Task,
    reported: Vec<bool>,
    activity: RoverActivity,
    /// The radio's next reliable and fragment ids.
    radio_ids: (u16, u16),
    impatience: (f64, f64),
    /// Sites searched in vain, and per site the teammate that took it over.
    searched: Vec<bool>,
    claims: Vec<Option<u8>>,
    scouting: bool,
    heard: Vec<Option<Pose>>,
    landmarks: MapSnapshot,
    landmarks_sent: u16,
    last_action: u32,
    skipped: u32,
}

impl ControllerState {
    pub fn index(&self) -> u8 {
        self.index
    }

    pub fn role(&self) -> Role {
        self.role
    }
}

impl Controller {
    /// The state to checkpoint; `None` before the brief came (nothing to carry on with yet).
    pub fn checkpoint(&mut self) -> Option<ControllerState> {
        Some(ControllerState {
            index: self.index,
            role: self.role,
            brief: self.brief.clone()?,
            task: self.task.clone(),
            reported: self.reported.clone(),
            activity: self.activity,
            radio_ids: self.radio.ids(),
            impatience: self.impatience.state(),
            searched: self.searched.clone(),
            claims: self.claims.clone(),
            scouting: self.scouting,
            heard: self.heard.clone(),
            landmarks: self.landmarks.snapshot(),
            landmarks_sent: self.landmarks_sent,
            last_action: self.brain.noted_winner() as u32,
            skipped: self.skipped,
        })
    }

    /// The activity the rover last announced (a change of it is worth a checkpoint).
    pub fn announced_activity(&self) -> RoverActivity {
        self.activity
    }

    /// A controller that carries on from `state`, with a fresh brain of `model`.
    pub fn restored(state: ControllerState, model: Model, brain: &BrainSection, seed: u64) -> Result<Self, MapError> {
        let mut c = Controller::with_brain(state.index, state.role, model, brain, seed);
        c.landmarks = LandmarkMap::from_snapshot(&state.landmarks)?;
        c.radio.resume(state.brief.ack, state.radio_ids);
        c.brief = Some(state.brief);
        c.task = state.task;
        c.reported = state.reported;
        c.activity = state.activity;
        c.impatience.restore(state.impatience);
        c.searched = state.searched;
        c.claims = state.claims;
        c.scouting = state.scouting;
        c.heard = state.heard;
        c.landmarks_sent = state.landmarks_sent;
        c.brain.restore_noted(state.last_action as usize);
        c.skipped = state.skipped;
        Ok(c)
    }

    /// A restarted rover with nothing to carry on from: it stays where it is, done.
    pub fn give_up(&mut self) {
        self.task = Task::Done;
    }
}
