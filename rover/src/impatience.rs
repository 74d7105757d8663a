//! Robot impatience (Parker's ALLIANCE, DESIGN §9): a waiting rover's
//! motivation to take over a teammate's task grows slowly while the teammate
//! reports progress and fast once it has been silent longer than τ; it
//! activates the takeover at θ:
//!
//! m(t) = [m(t−1) + impatience(t)] · sensory_feedback · activity_suppression
//!        · impatience_reset · acquiescence

/// Parameters, in simulated seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpatienceParams {
    /// Growth per second while the teammate reports progress.
    pub slow_per_s: f64,
    /// Growth per second once the teammate has been silent longer than `silence_s`.
    pub fast_per_s: f64,
    /// τ: how long a silence is tolerated.
    pub silence_s: f64,
    /// θ: motivation at which the behaviour activates.
    pub threshold: f64,
}

impl Default for ImpatienceParams {
    fn default() -> Self {
        // A scout beacons every 10 s: two minutes of silence is a lost scout,
        // and one more minute of fast growth reaches θ.
        Self { slow_per_s: 1.0 / 7200.0, fast_per_s: 1.0 / 60.0, silence_s: 120.0, threshold: 1.0 }
    }
}

/// One rover's motivation toward one task.
#[derive(Debug, Clone, PartialEq)]
pub struct Impatience {
    params: ImpatienceParams,
    motivation: f64,
    /// Sim time the teammate was last heard making progress.
    last_progress_s: f64,
}

/// What the rover knows this step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Inputs {
    /// The task still needs doing (sensory feedback).
    pub task_open: bool,
    /// The rover is busy with something else (activity suppression).
    pub busy: bool,
    /// Someone else took the task over (impatience reset).
    pub taken_by_other: bool,
}

impl Impatience {
    pub fn new(params: ImpatienceParams) -> Self {
        Self { params, motivation: 0.0, last_progress_s: 0.0 }
    }

    /// The teammate reported progress at `now_s`.
    pub fn progress(&mut self, now_s: f64) {
        self.last_progress_s = now_s;
    }

    pub fn motivation(&self) -> f64 {
        self.motivation
    }

    /// The state a checkpoint keeps: motivation and the last progress heard (sim s).
    pub fn state(&self) -> (f64, f64) {
        (self.motivation, self.last_progress_s)
    }

    /// Continues from a checkpoint's [`Impatience::state`].
    pub fn restore(&mut self, (motivation, last_progress_s): (f64, f64)) {
        self.motivation = motivation;
        self.last_progress_s = last_progress_s;
    }

    /// Advances by `dt_s`; returns true when the takeover activates.
    pub fn step(&mut self, now_s: f64, dt_s: f64, inputs: Inputs) -> bool {
        let p = &self.params;
        let rate = if now_s - self.last_progress_s > p.silence_s { p.fast_per_s } else { p.slow_per_s };
        let gate = |open: bool| if open { 1.0 } else { 0.0 };
        self.motivation = (self.motivation + rate * dt_s)
            * gate(inputs.task_open)
            * gate(!inputs.busy)
            * gate(!inputs.taken_by_other);
        self.motivation >= p.threshold
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const WAITING: Inputs = Inputs { task_open: true, busy: false, taken_by_other: false };

    fn steps_to_activate(imp: &mut Impatience, heartbeat_every_s: Option<f64>) -> Option<f64> {
        let dt = 0.1;
        for k in 0..200_000 {
            let now = k as f64 * dt;
            if let Some(period) = heartbeat_every_s {
                if (now % period) < dt {
                    imp.progress(now);
                }
            }
            if imp.step(now, dt, WAITING) {
                return Some(now);
            }
        }
        None
    }

    #[test]
    fn a_silent_teammate_is_taken_over_after_tau_plus_the_fast_climb() {
        let mut imp = Impatience::new(ImpatienceParams::default());
        let t = steps_to_activate(&mut imp, None).expect("activates");
        // τ = 120 s of slow growth (≈ 0.017), then ≈ 59 s at 1/60 per s.
        assert!((170.0..185.0).contains(&t), "{t}");
    }

    #[test]
    fn a_teammate_that_reports_progress_is_left_alone_for_hours() {
        let mut imp = Impatience::new(ImpatienceParams::default());
        let t = steps_to_activate(&mut imp, Some(10.0)).expect("slow impatience still grows");
        assert!(t > 7000.0, "{t}");
    }

    #[test]
    fn busy_closed_or_taken_tasks_reset_the_motivation() {
        let mut imp = Impatience::new(ImpatienceParams::default());
        for k in 0..1500 {
            imp.step(f64::from(k) * 0.1, 0.1, WAITING);
        }
        assert!(imp.motivation() > 0.0);
        imp.step(150.0, 0.1, Inputs { busy: true, ..WAITING });
        assert_eq!(imp.motivation(), 0.0);
        imp.step(150.1, 0.1, WAITING);
        imp.step(150.2, 0.1, Inputs { taken_by_other: true, ..WAITING });
        assert_eq!(imp.motivation(), 0.0);
    }
}
