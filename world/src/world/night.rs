//! The night clock jump (DESIGN §3): when it is night, the radio is quiet and
//! every participant still in the lockstep has promised to sleep past this
//! tick, the world steps the tick without them. Bodies, batteries, the
//! electronics box and the sun step exactly as in a tick that went round the
//! lockstep, so the event log is the same with the jump on or off.

use super::World;

impl World {
    /// This tick may be stepped without asking the participants.
    pub fn may_skip_tick(&self) -> bool {
        if !self.config.mission.clock_jump
            || self.daylight
            || self.tick == 0
            || self.ended.is_some()
            || self.options.bench_ticks.is_some()
            || !self.notices.is_empty()
            || !self.notices_out.is_empty()
            || !self.ether.quiet()
        {
            return false;
        }
        let tick = self.tick;
        self.staged.iter().zip(&self.gone).all(|(s, gone)| gone.is_some() || s.asleep_until.is_some_and(|u| tick < u))
    }

    /// Stages for every participant the command it promised for this tick:
    /// its last one, without arm action, frames, events or images.
    pub fn stage_asleep(&mut self) {
        for (s, gone) in self.staged.iter_mut().zip(&self.gone) {
            if gone.is_some() {
                continue;
            }
            s.fresh = true;
            s.arm = protocol::wire::ArmAction::None;
            s.want_images = false;
            s.want_goal_image = false;
            s.radio_used = 0;
            s.events.clear();
            s.retire.clear();
        }
    }
}
