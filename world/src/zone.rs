//! The mission's layout on the study zone: where the lander stands and where
//! the caches lie, from the mission seed. The lander lands on gentle ground;
//! caches lie wherever they fell, reachable or not, as in the paper.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use protocol::config::MissionConfig;

use crate::terrain::Terrain;

/// Steepest ground the lander sets down on (and its rovers roll off onto).
const LANDING_SLOPE_RAD: f64 = 0.14;

/// A cache container.
#[derive(Debug, Clone, PartialEq)]
pub struct Cache {
    pub x_m: f64,
    pub y_m: f64,
    /// Centre of the circle the rovers are told the cache lies in.
    pub hint_x_m: f64,
    pub hint_y_m: f64,
    pub state: CacheState,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CacheState {
    Lying,
    /// Carried by the participant of this index.
    Carried(u8),
    Returned,
}

/// The zone's fixed layout for one mission.
#[derive(Debug, Clone)]
pub struct Zone {
    pub size_m: f64,
    pub lander_x_m: f64,
    pub lander_y_m: f64,
    pub caches: Vec<Cache>,
}

impl Zone {
    /// Places the lander and the caches from the mission seed.
    pub fn generate(config: &MissionConfig, terrain: &Terrain, rng: &mut ChaCha8Rng) -> Self {
        let size = config.terrain.size_m;
        let m = &config.mission;
        // The lander lands well inside the zone so every cache fits around it,
        // on ground gentle enough for its rovers to roll off (a few tries).
        let margin = m.cache_max_distance_m.min(size / 2.0);
        let mut site = (size / 2.0, size / 2.0);
        for _ in 0..64 {
            site = (rng.gen_range(margin..=size - margin), rng.gen_range(margin..=size - margin));
            if (0..4).all(|k| terrain.slope_rad(site.0 + 2.0 * f64::from(k), site.1) < LANDING_SLOPE_RAD) {
                break;
            }
        }
        let (lander_x_m, lander_y_m) = site;
        let caches = (0..m.caches)
            .map(|_| {
                let r = rng.gen_range(m.cache_min_distance_m..m.cache_max_distance_m);
                let a = rng.gen_range(0.0..std::f64::consts::TAU);
                let x = (lander_x_m + r * a.sin()).clamp(0.0, size);
                let y = (lander_y_m + r * a.cos()).clamp(0.0, size);
                // The hint circle contains the cache, its centre up to the radius away.
                let hr = m.cache_hint_radius_m * rng.gen_range(0.0f64..1.0).sqrt();
                let ha = rng.gen_range(0.0..std::f64::consts::TAU);
                Cache {
                    x_m: x,
                    y_m: y,
                    hint_x_m: x + hr * ha.sin(),
                    hint_y_m: y + hr * ha.cos(),
                    state: CacheState::Lying,
                }
            })
            .collect();
        Self { size_m: size, lander_x_m, lander_y_m, caches }
    }
}
