//! What the rovers' beacon receivers hear: the beacons the scout deployed,
//! and the homing beacon of every cache container still lying where it is
//! (DESIGN §5: the scout finds a cache by beacon guidance over the last
//! 200 m, then visual guidance inside 10 m; `mission.cache_beacons`).
//!
//! A cache the scout has marked is heard once, by the beacon it deployed:
//! the two mark the same cache a few metres apart, and a receiver reports
//! only its nearest few fixes, which should be different caches.

use super::World;
use crate::sensors::Beacon;
use crate::zone::CacheState;

impl World {
    /// Rebuilds the list heard this tick (no allocation once it has grown).
    pub(super) fn refresh_heard(&mut self) {
        self.heard.clear();
        self.heard.extend_from_slice(&self.beacons);
        if !self.config.mission.cache_beacons {
            return;
        }
        for (k, c) in self.zone.caches.iter().enumerate() {
            let id = k as u8;
            if c.state == CacheState::Lying && !self.beacons.iter().any(|b| b.id == id) {
                self.heard.push(Beacon { id, x_m: c.x_m, y_m: c.y_m });
            }
        }
    }
}
