//! The world: time master of the lockstep, owner of the zone, the rovers'
//! bodies, their sensors and the radio ether. A rover knows the world only
//! through the [`Tick`](protocol::wire::Tick)s it is handed.

pub mod bandwidth;
pub mod body;
pub mod ether;
pub mod instruments;
pub mod map;
pub mod mirror;
pub mod plot;
pub mod sensors;
pub mod shell;
pub mod sol;
pub mod terrain;
pub mod view;
pub mod vitals;
pub mod world;
pub mod zone;

pub use world::{World, WorldOptions};
