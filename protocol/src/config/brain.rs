//! `[brain]`: the rover brain's run-time settings.

use serde::{Deserialize, Serialize};

/// The rover brain's run-time settings (the model's own shape is in its file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BrainSection {
    /// A trained FSOFM model (`bismarc train --out`); default: the one built into the rover.
    pub model: Option<std::path::PathBuf>,
    /// Simulated seconds between two looks (stereo pair → wavelet → FSOFM)
    /// while driving. The default 5 s is one look per 1.5 m at top speed,
    /// inside the stereo pair's 2.5 m look-ahead, so every stretch of the
    /// route is seen before it is driven; with bumper steering (the default)
    /// the looks feed the landmark map and the site views, not the motion.
    /// Steering by vision wants a shorter period (the paper's 0.5 s).
    pub perception_period_s: f64,
    /// Inside this range of a goal the rover looks every tick. Default 0 (off):
    /// with bumper steering the looks do not steer, and the 1 cm/s approach
    /// inside 10 m would look some 10,000 times for nothing; the goal camera
    /// guides the approach. Set 10 with `vision_steering = true`.
    pub close_range_m: f64,
    /// Steer by the FSOFM's memberships. Off (the default until the trained
    /// map generalizes, see the model's held-out recall): the FFH's obstacle
    /// stimuli come from the bumper alone, and the FSOFM still runs at the
    /// perception rate for the landmark map and the logs.
    pub vision_steering: bool,
}

impl Default for BrainSection {
    fn default() -> Self {
        Self { model: None, perception_period_s: 5.0, close_range_m: 0.0, vision_steering: false }
    }
}
