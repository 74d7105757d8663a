//! A retrieval rover's way to the cache it was sent for: beacon guidance
//! from afar, the reported position for the last stretch, the pick-up, and
//! giving the cache up when the way does not lead there.

use protocol::clock::TICK_SECONDS;
use protocol::event::EventKind;
use protocol::messages::{DispatchOrder, RadioMessage};
use protocol::wire::{ArmAction, BeaconFix, DriveCommand, SensorFrame};

use super::{fix_position, Controller, Task};
use crate::brain::Target;
use crate::drive;

/// Within this of the cache's reported position the arm reaches for it.
const ARRIVE_M: f32 = 1.0;
/// Within this of a cache's beacon, a fetching rover steers by the cache's reported position.
const BEACON_NEAR_M: f32 = 12.0;
/// A rover sent for a cache gives it up when it has driven this long without
/// coming [`FETCH_PROGRESS_M`] nearer *and* another found cache waits for a
/// free rover: the temporal penalty of the whole approach (paper §5: Mission
/// 329 left a cache "totally surrounded by rocky terrain"). Without it one
/// rover circled a boulder field for the rest of the week while the caches
/// still out there waited in vain (campaign missions 6 and 53). Only driving
/// counts (not a rest for the battery or the evening). With nothing else to
/// do it keeps trying: rocks slow some approaches for more than a sol, and
/// they end with the cache (missions 1 and 3, which a give-up on time
/// alone lost).
const FETCH_PATIENCE_S: f64 = 7_200.0;
const FETCH_PROGRESS_M: f32 = 1.0;

impl Controller {
    /// Keeps [`Controller::waiting`]: which found caches no rover was sent for yet.
    pub(super) fn hear_waiting(&mut self, message: &RadioMessage) {
        let (cache, waits) = match *message {
            RadioMessage::CacheFound { cache, .. } => (cache, true),
            RadioMessage::Dispatch { order: DispatchOrder::Retrieve { cache, .. }, .. }
            | RadioMessage::Acquisition { cache, .. }
            | RadioMessage::Return { cache }
            | RadioMessage::Unreachable { cache } => (cache, false),
            _ => return,
        };
        if let Some(w) = self.waiting.get_mut(usize::from(cache)) {
            *w = waits;
        }
    }

    /// One awake tick of `Task::Fetch`: where to drive, or the command that
    /// ends the tick (pick up, or stop after a change of task).
    pub(super) fn fetch(&mut self, s: &SensorFrame) -> Result<Target, (DriveCommand, ArmAction)> {
        let Task::Fetch { cache, x_m, y_m, best_m, stalled_ticks } = &mut self.task else {
            return Ok(Target::Stay);
        };
        let (cache, x_m, y_m) = (*cache, *x_m, *y_m);
        let driving = self.driving;
        // Whatever the arm holds goes home (it lifts the nearest cache in
        // reach): the lander hears which one it was.
        if let Some(held) = s.carrying {
            self.send(&RadioMessage::Acquisition { cache: held, pose: s.pose });
            self.task = Task::Carry { cache: held };
            return Err((DriveCommand::default(), ArmAction::None));
        }
        let d = drive::distance(s.pose, x_m, y_m);
        if d < ARRIVE_M {
            return Err((DriveCommand::default(), ArmAction::PickUp));
        }
        if best_m.is_none_or(|b| d < b - FETCH_PROGRESS_M) {
            (*best_m, *stalled_ticks) = (Some(d), 0);
        } else if driving {
            *stalled_ticks += 1;
        }
        let others_wait = self.waiting.iter().any(|&w| w);
        if *stalled_ticks as f64 * TICK_SECONDS > FETCH_PATIENCE_S && others_wait {
            tracing::warn!(cache, nearest_m = best_m.unwrap_or(d), "gave up a cache it came no nearer to");
            self.events.push(EventKind::CacheAbandoned { cache });
            self.send(&RadioMessage::Unreachable { cache });
            self.task = Task::Wait;
            return Err((DriveCommand::default(), ArmAction::None));
        }
        // The scout's beacon guides from afar. It stands where the cache was
        // first sighted, up to the goal camera's range short of it, so the last
        // stretch goes by the reported position (and the goal camera once it sees
        // the cache): a rover that parked at the beacon could stay just out of sight.
        let far = |b: &&BeaconFix| b.beacon == cache && b.range_m > BEACON_NEAR_M;
        Ok(match s.beacons.iter().flatten().find(far) {
            Some(b) => {
                let (bx, by) = fix_position(s.pose, b.range_m, b.bearing_rad);
                Target::Cache { cache, x_m: bx, y_m: by }
            }
            None => Target::Cache { cache, x_m, y_m },
        })
    }
}

#[cfg(test)]
mod tests {
    use protocol::messages::{DispatchOrder, Pose, RadioMessage};
    use protocol::names::Role;
    use protocol::wire::{ArmAction, SensorFrame};

    use super::{Controller, Task, FETCH_PATIENCE_S};
    use protocol::event::EventKind;

    fn sent_for_cache_3_at(x_m: f32) -> Controller {
        let mut c = Controller::new(1, Role::Retrieval);
        c.driving = true;
        c.waiting = vec![false; 4];
        // Cache 0 found, and no rover sent for it yet.
        c.hear_waiting(&RadioMessage::CacheFound { cache: 0, x_m: 10.0, y_m: 0.0 });
        c.obey(DispatchOrder::Retrieve { cache: 3, x_m, y_m: 0.0 }, Pose::default(), 0.0);
        assert!(matches!(c.task, Task::Fetch { cache: 3, .. }));
        c
    }

    fn at(x_m: f32) -> SensorFrame {
        SensorFrame { pose: Pose { x_m, y_m: 0.0, heading_rad: 0.0 }, daylight: true, ..SensorFrame::default() }
    }

    const TICKS_OF_PATIENCE: usize = (FETCH_PATIENCE_S * 10.0) as usize;

    #[test]
    fn a_rover_that_comes_no_nearer_gives_its_cache_up_after_its_patience() {
        let mut c = sent_for_cache_3_at(50.0);
        for _ in 0..TICKS_OF_PATIENCE {
            assert!(c.fetch(&at(0.0)).is_ok(), "still patient");
        }
        assert!(c.events.is_empty());
        let mut gave_up = false;
        for _ in 0..20 {
            gave_up |= c.fetch(&at(0.0)).is_err();
        }
        assert!(gave_up, "it waits no longer than its patience");
        assert_eq!(c.task, Task::Wait, "free for another order");
        assert_eq!(c.events, vec![EventKind::CacheAbandoned { cache: 3 }]);
    }

    #[test]
    fn a_slow_approach_that_keeps_coming_nearer_is_not_given_up() {
        let mut c = sent_for_cache_3_at(5000.0);
        // A metre and a bit every 100 s: 1 cm/s, the speed of the last approach.
        for k in 0..2 * TICKS_OF_PATIENCE {
            let x = 0.0105 * (k / 1000 * 1000) as f32 / 10.0;
            assert!(c.fetch(&at(x)).is_ok(), "gave up at {x} m");
        }
        assert!(matches!(c.task, Task::Fetch { cache: 3, .. }));
    }

    #[test]
    fn with_no_other_cache_waiting_a_rover_keeps_trying() {
        let mut c = sent_for_cache_3_at(50.0);
        let order = DispatchOrder::Retrieve { cache: 0, x_m: 10.0, y_m: 0.0 };
        c.hear_waiting(&RadioMessage::Dispatch { to: 2, order });
        for _ in 0..2 * TICKS_OF_PATIENCE {
            assert!(c.fetch(&at(0.0)).is_ok(), "cache 0 has its rover: nothing else to do");
        }
        // Cache 1 found with every other rover busy: now it gives up at once.
        c.hear_waiting(&RadioMessage::CacheFound { cache: 1, x_m: 0.0, y_m: 10.0 });
        assert!(c.fetch(&at(0.0)).is_err());
        assert_eq!(c.task, Task::Wait);
    }

    #[test]
    fn only_driving_wears_the_patience_out() {
        let mut c = sent_for_cache_3_at(50.0);
        c.driving = false;
        for _ in 0..2 * TICKS_OF_PATIENCE {
            assert!(c.fetch(&at(0.0)).is_ok(), "a rover at rest (the battery, the evening) is not stuck");
        }
        assert!(matches!(c.task, Task::Fetch { cache: 3, .. }));
    }

    #[test]
    fn at_the_cache_the_arm_reaches_for_it_and_what_it_lifts_goes_home() {
        let mut c = sent_for_cache_3_at(50.0);
        assert_eq!(c.fetch(&at(49.5)).err().map(|(_, arm)| arm), Some(ArmAction::PickUp));
        // The arm lifted cache 2 (nearer than 3): that one goes home, and the lander hears so.
        let held = SensorFrame { carrying: Some(2), ..at(49.5) };
        assert!(c.fetch(&held).is_err());
        assert_eq!(c.task, Task::Carry { cache: 2 });
    }
}
