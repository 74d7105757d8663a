//! The restart policy (`fleet.on_rover_death = "restart"`, DESIGN §8): a
//! rover whose *process* died (`killed`, `hung`) is taken back into the
//! lockstep `fleet.restart_delay_s` of simulated time later, at the same tick
//! in every layout of the processes. Meanwhile its body stands still where
//! it was, holding what it held, its battery and electronics stepping on; a
//! body that dies meanwhile (battery, …) stays dead. The lander's station is
//! told first (`Notice::Restart`, so that the lander starts a new process),
//! then the rover and the station when it is back (`Notice::Resumed`).

use protocol::event::{DeathCause, EventKind};
use protocol::names::Role;
use protocol::wire::Notice;

use super::World;
use crate::zone::CacheState;

impl World {
    /// Schedules participant `p`'s return if the policy allows it; true if it does.
    pub(super) fn schedule_restart(&mut self, p: u8, cause: DeathCause) -> bool {
        let i = usize::from(p);
        let fleet = &self.config.fleet;
        if self.participants[i].role == Role::Lander
            || !fleet.on_rover_death.restarts(cause)
            || self.restarts[i] >= fleet.max_restarts
            || self.bodies[i].as_ref().is_none_or(|b| !b.alive())
        {
            return false;
        }
        let rejoin_at = self.tick + fleet.restart_delay_ticks();
        self.rejoin[i] = Some((self.tick, rejoin_at));
        self.notices.push(Notice::Restart { participant: p, died_at: self.tick, rejoin_at });
        true
    }

    /// The body of a rover awaiting its restart died of `cause`: it stays dead.
    pub(super) fn body_died_awaiting_restart(&mut self, p: u8, cause: DeathCause) {
        let i = usize::from(p);
        if self.rejoin[i].is_none() || matches!(cause, DeathCause::Killed | DeathCause::Hung) {
            return;
        }
        self.rejoin[i] = None;
        self.gone[i] = Some((self.tick, cause));
        self.kill_body(i, cause);
        let rover = self.participants[i].name.clone();
        self.world_event(EventKind::RoverDied { rover, cause });
    }

    /// The body of participant `i` is dead: it drops what it carries.
    pub(super) fn kill_body(&mut self, i: usize, cause: DeathCause) {
        if let Some(body) = &mut self.bodies[i] {
            body.death = Some((self.tick, cause));
            if let Some(c) = body.carrying.take() {
                self.zone.caches[usize::from(c)].state = CacheState::Lying;
            }
        }
    }

    /// At the start of a tick: hands out the notices raised during the last
    /// one, and takes back every rover whose restart falls on this tick.
    pub(super) fn deliver_notices(&mut self) {
        std::mem::swap(&mut self.notices_out, &mut self.notices);
        self.notices.clear();
        for i in 0..self.rejoin.len() {
            let Some((died_at, at)) = self.rejoin[i] else { continue };
            if at != self.tick {
                continue;
            }
            self.rejoin[i] = None;
            self.gone[i] = None;
            self.restarts[i] += 1;
            self.staged[i] = super::Staged::default();
            self.notices_out.push(Notice::Resumed { participant: i as u8, died_at });
            tracing::info!(tick = self.tick, participant = %self.participants[i].name, "a restarted rover rejoins the lockstep");
        }
    }

    /// The notices participant `p` (a rover) gets this tick: its `Resumed`, if it is back.
    pub(super) fn notices_for(&self, p: u8) -> Vec<Notice> {
        if self.rejoining(p) {
            self.notices_out
                .iter()
                .filter(|n| matches!(n, Notice::Resumed { participant, .. } if *participant == p))
                .copied()
                .collect()
        } else {
            Vec::new()
        }
    }

    /// Participant `p` rejoins the lockstep this tick (its new process may still be starting).
    pub fn rejoining(&self, p: u8) -> bool {
        self.notices_out.iter().any(|n| matches!(n, Notice::Resumed { participant, .. } if *participant == p))
    }

    /// How often participant `p` was restarted.
    pub fn restarts(&self, p: u8) -> u32 {
        self.restarts[usize::from(p)]
    }
}
