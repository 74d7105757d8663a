//! The lander: staging site and supervisor. It deploys the rovers, runs the
//! radio station in the lockstep, watches every process, and keeps the
//! durable mission record. It knows rovers only through messages and
//! process handles.

pub mod fleet;
pub mod report;
pub mod station;
pub mod strategy;
pub mod supervisor;
