//! The channel between two antennas: range, terrain line of sight and a
//! seeded loss draw. Pure: the world hands in positions and a height query.
//!
//! Loss is a hash of (seed, sender, frame, receiver), not a stream of random
//! numbers, so whether a frame is lost to a receiver does not depend on the
//! order the world asks in, nor on how the processes are laid out.

use crate::config::RadioSection;

/// Metres between the terrain samples of a line-of-sight check.
pub const SIGHT_STEP_M: f64 = 2.0;

/// A point on the ground (zone frame, metres).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Spot {
    pub x_m: f64,
    pub y_m: f64,
}

impl Spot {
    pub fn distance_m(self, other: Spot) -> f64 {
        (self.x_m - other.x_m).hypot(self.y_m - other.y_m)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Channel {
    /// `None`: every antenna hears every other.
    pub range_m: Option<f64>,
    pub line_of_sight: bool,
    pub antenna_height_m: f64,
    pub loss_probability: f64,
    pub seed: u64,
}

impl Channel {
    pub fn new(radio: &RadioSection, seed: u64) -> Self {
        Self {
            range_m: radio.range_m,
            line_of_sight: radio.line_of_sight,
            antenna_height_m: radio.antenna_height_m,
            loss_probability: radio.loss_probability,
            seed,
        }
    }

    /// The paper's link: everyone in range, nothing lost.
    pub fn ideal(&self) -> bool {
        self.range_m.is_none() && !self.line_of_sight && self.loss_probability <= 0.0
    }

    pub fn in_range(&self, a: Spot, b: Spot) -> bool {
        self.range_m.is_none_or(|r| a.distance_m(b) <= r)
    }

    /// Whether the straight line between the two antennas clears the ground
    /// `height(x, y)`, sampled every [`SIGHT_STEP_M`] (ends excluded).
    pub fn clear_sight(&self, a: Spot, b: Spot, height: impl Fn(f64, f64) -> f64) -> bool {
        let za = height(a.x_m, a.y_m) + self.antenna_height_m;
        let zb = height(b.x_m, b.y_m) + self.antenna_height_m;
        let steps = (a.distance_m(b) / SIGHT_STEP_M).ceil() as u32;
        (1..steps).all(|k| {
            let t = f64::from(k) / f64::from(steps);
            let ground = height(a.x_m + t * (b.x_m - a.x_m), a.y_m + t * (b.y_m - a.y_m));
            ground < za + t * (zb - za)
        })
    }

    /// Whether frame `frame` of `sender` is lost to `receiver` by chance alone.
    pub fn lost(&self, sender: u8, frame: u64, receiver: u8) -> bool {
        if self.loss_probability <= 0.0 {
            return false;
        }
        let key = mix(mix(self.seed ^ 0x6c6f_7373) ^ frame) ^ (u64::from(sender) << 8 | u64::from(receiver));
        // 53 uniform bits → [0, 1).
        ((mix(key) >> 11) as f64 / (1u64 << 53) as f64) < self.loss_probability
    }
}

/// splitmix64's finaliser: a bijective mix of 64 bits.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    fn channel(loss: f64) -> Channel {
        Channel { range_m: Some(100.0), line_of_sight: true, antenna_height_m: 1.0, loss_probability: loss, seed: 7 }
    }

    #[test]
    fn a_ridge_blocks_and_flat_ground_does_not() {
        let c = channel(0.0);
        let (a, b) = (Spot { x_m: 0.0, y_m: 0.0 }, Spot { x_m: 80.0, y_m: 0.0 });
        assert!(c.clear_sight(a, b, |_, _| 0.0));
        // A 3 m wall halfway.
        assert!(!c.clear_sight(a, b, |x, _| if (39.0..41.0).contains(&x) { 3.0 } else { 0.0 }));
        // A 0.5 m bump stays under the 1 m antennas' line.
        assert!(c.clear_sight(a, b, |x, _| if (39.0..41.0).contains(&x) { 0.5 } else { 0.0 }));
        assert!(c.in_range(a, b));
        assert!(!c.in_range(a, Spot { x_m: 100.1, y_m: 0.0 }));
    }

    #[test]
    fn the_default_channel_is_ideal() {
        let c = Channel::new(&RadioSection::default(), 1);
        assert!(c.ideal());
        assert!(!c.lost(0, 0, 1));
    }

    proptest! {
        #[test]
        fn loss_is_a_pure_function_near_its_probability(seed in any::<u64>(), p in 0.05f64..0.95) {
            let c = Channel { seed, ..channel(p) };
            let n = 4000u64;
            let lost = (0..n).filter(|f| c.lost(1, *f, 2)).count() as f64;
            // 4000 draws: 5 standard deviations of a binomial are under 0.04.
            prop_assert!((lost / n as f64 - p).abs() < 0.04, "{lost} of {n} at p = {p}");
            prop_assert_eq!(c.lost(1, 17, 2), c.lost(1, 17, 2));
        }

        #[test]
        fn sight_is_symmetric_on_any_ridge(x in 5.0f64..95.0, h in 0.0f64..4.0, y in -50.0f64..50.0) {
            let c = channel(0.0);
            let ridge = |px: f64, _| if (px - x).abs() < 1.5 { h } else { 0.0 };
            let (a, b) = (Spot { x_m: 0.0, y_m: 0.0 }, Spot { x_m: 100.0, y_m: y });
            prop_assert_eq!(c.clear_sight(a, b, ridge), c.clear_sight(b, a, ridge));
            if h < 1.0 {
                prop_assert!(c.clear_sight(a, b, ridge));
            }
        }
    }
}
