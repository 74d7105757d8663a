//! A rover: its brain as a pure participant of the lockstep. It knows the
//! world only through the ticks it is handed and the others only through
//! radio frames.

pub mod behaviors;
pub mod brain;
pub mod checkpoint;
pub mod controller;
pub mod drive;
pub mod fsofm;
pub mod impatience;
pub mod map;
pub mod model;
pub mod vision;

pub use controller::{Controller, Noop};

/// The model `[brain] model` names, or the one built in.
pub fn model_for(brain: &protocol::config::BrainSection) -> Result<model::Model, model::ModelError> {
    match &brain.model {
        Some(path) => model::Model::load(path),
        None => Ok(model::Model::embedded_default()),
    }
}

/// Half the spacing of the scout's search spiral: the goal camera's reach
/// it plans with.
pub const GOAL_CAMERA_SPACING_M: f32 = 8.0;
