//! What a rover's arm and beacon dispenser do: pick a cache up, drop it
//! (home at the lander, or where it stands), deploy a beacon by a cache.

use protocol::event::EventKind;
use protocol::wire::ArmAction;

use super::{round_cm, World, HOME_RANGE_M, PICK_UP_RANGE_M};
use crate::sensors::Beacon;
use crate::zone::CacheState;

impl World {
    pub(super) fn apply_arm(&mut self, i: usize, arm: ArmAction) {
        let name = self.participants[i].name.clone();
        let Some(body) = self.bodies[i].as_mut() else {
            return;
        };
        match arm {
            ArmAction::None => {}
            ArmAction::PickUp if body.carrying.is_none() => {
                let nearest = self
                    .zone
                    .caches
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| c.state == CacheState::Lying)
                    .map(|(k, c)| (k, body.distance_to(c.x_m, c.y_m)))
                    .filter(|(_, d)| *d <= PICK_UP_RANGE_M)
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                if let Some((k, _)) = nearest {
                    self.zone.caches[k].state = CacheState::Carried(i as u8);
                    body.carrying = Some(k as u8);
                    self.world_event(EventKind::CachePicked { cache: k as u8, rover: name });
                }
            }
            ArmAction::PickUp => {}
            ArmAction::Drop => {
                let Some(k) = body.carrying.take() else {
                    return;
                };
                let home = body.distance_to(self.zone.lander_x_m, self.zone.lander_y_m) <= HOME_RANGE_M;
                let cache = &mut self.zone.caches[usize::from(k)];
                if home {
                    cache.state = CacheState::Returned;
                    self.world_event(EventKind::CacheReturned { cache: k, rover: name });
                } else {
                    cache.state = CacheState::Lying;
                }
            }
            ArmAction::DeployBeacon => {
                let (x, y) = (body.x_m, body.y_m);
                let near = self.zone.caches.iter().position(|c| {
                    c.state == CacheState::Lying
                        && (c.x_m - x).hypot(c.y_m - y) <= self.config.rover.goal_camera_range_m
                });
                if let Some(k) = near {
                    self.beacons.push(Beacon { id: k as u8, x_m: x, y_m: y });
                    self.world_event(EventKind::BeaconDeployed { cache: k as u8, x_m: round_cm(x), y_m: round_cm(y) });
                }
            }
        }
    }
}
