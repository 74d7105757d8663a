//! The rover's behaviours on the free-flow hierarchy (crate `ffh`): the
//! scout's *Find Cache* (the paper's Fig. 7), the retrieval rovers' *follow*
//! (Mataric), the FSOFM-derived avoidance, the bumper's escape legs they share, the detour out of traps, and the internal
//! stimuli *Night* and *Good Health*. Pure: values in, decisions out.

pub mod avoid;
pub mod detour;
pub mod escape;
pub mod find_cache;
pub mod follow;
pub mod health;

pub use avoid::Ground;
pub use detour::Detour;
pub use escape::{Escape, EscapeInputs};
pub use find_cache::{Decision, FindCache, FindCacheAction, FindCacheInputs};
pub use follow::{Follow, FollowDecision, FollowInputs, FollowTurn};
pub use health::{good_health, night, DaylightClock};
