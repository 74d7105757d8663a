//! The wire between bismarc's processes: what a world, a rover and a lander
//! may say to each other, how it is named, the simulation clock they share,
//! the radio link model, and the transports that carry it all.
//!
//! This crate depends on none of bismarc's other crates; every actor depends
//! on it. Sensor frames flow world → rover inside [`wire::Tick`]; commands and
//! the frames a modem puts on the air flow rover → world inside
//! [`wire::Command`]; the world is the radio ether that hands the frames to
//! the other participants in their next ticks.

pub mod clock;
pub mod codec;
pub mod config;
pub mod event;
pub mod fault;
pub mod link;
pub mod lockstep;
pub mod messages;
pub mod names;
pub mod process;
pub mod report;
pub mod transport;
pub mod wire;

/// The version every envelope starts with. Bump it on any change of a wire type.
pub const PROTOCOL_VERSION: u16 = 1;
