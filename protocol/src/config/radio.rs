//! `[radio]`: the link's rate, the channel (range, line of sight, loss) and
//! the acknowledgement timing.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RadioSection {
    /// Bits per second of simulated time each modem may put on the air.
    pub bit_rate_bps: u64,
    /// Farthest a frame carries, metres; unset: every antenna hears every other (the paper).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub range_m: Option<f64>,
    /// Whether the terrain between two antennas blocks a frame (off: the paper's link).
    pub line_of_sight: bool,
    /// Antenna height above the ground, for the line of sight, metres.
    pub antenna_height_m: f64,
    /// Chance that a frame is lost to one receiver, drawn per (frame, receiver) from the mission seed.
    pub loss_probability: f64,
    /// Simulated seconds a sender waits for the acknowledgement of a reliable message before it resends.
    pub ack_timeout_s: f64,
    /// Resends of one reliable message before the sender gives up on it.
    pub max_retries: u32,
}

impl Default for RadioSection {
    fn default() -> Self {
        Self {
            bit_rate_bps: 1_000_000,
            range_m: None,
            line_of_sight: false,
            antenna_height_m: 1.0,
            loss_probability: 0.0,
            ack_timeout_s: 3.0,
            max_retries: 20,
        }
    }
}

impl RadioSection {
    /// Ranges serde cannot check; negated comparisons so that NaN fails them.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub(super) fn check(&self) -> Result<(), (&'static str, String)> {
        if self.bit_rate_bps == 0 {
            return Err(("radio.bit_rate_bps", "must be > 0".into()));
        }
        if let Some(r) = self.range_m {
            if !(r > 0.0 && r.is_finite()) {
                return Err(("radio.range_m", format!("must be a positive number of metres, found {r}")));
            }
        }
        if !(self.antenna_height_m >= 0.0 && self.antenna_height_m <= 100.0) {
            return Err(("radio.antenna_height_m", format!("must be in [0, 100] m, found {}", self.antenna_height_m)));
        }
        if !(self.loss_probability >= 0.0 && self.loss_probability < 1.0) {
            return Err(("radio.loss_probability", format!("must be in [0, 1), found {}", self.loss_probability)));
        }
        if !(self.ack_timeout_s >= 0.2 && self.ack_timeout_s <= 3600.0) {
            return Err((
                "radio.ack_timeout_s",
                format!("must be in [0.2, 3600] s (an answer takes two ticks), found {}", self.ack_timeout_s),
            ));
        }
        if self.max_retries > 1000 {
            return Err(("radio.max_retries", format!("must be at most 1000, found {}", self.max_retries)));
        }
        Ok(())
    }
}
