//! The kinds of node a free-flow hierarchy is made of, and the eight compass
//! bins a multidirectional node carries.
//!
//! A node's rule says how it combines the preferences on its incoming edges
//! (Tyrrell 1993's notation in the paper's Fig. 7: a filled rectangle is
//! additive, a filled triangle multiplicative, a plain rectangle Tyrrell's
//! rule, a T-circle a temporal penalty).

use std::f32::consts::{FRAC_PI_4, TAU};

/// Number of bins of a multidirectional node.
pub const BINS: usize = 8;

/// A node's handle, valid for the graph its builder made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(pub(crate) u16);

impl NodeId {
    /// Position of the node in declaration order.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// How many values a node carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Width {
    /// One value (held broadcast in all eight bins, so scalar sources feed
    /// directional nodes without a special case).
    Scalar,
    /// Eight values, one per compass direction in the world frame.
    Directional,
}

/// How a node turns its inputs into its activation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rule {
    /// Set by the caller before each evaluation (sensors, internal state).
    Stimulus,
    /// A fixed value, e.g. the paper's motivation 4.0 of Find Cache.
    Constant(f32),
    /// Sum of the weighted inputs.
    Additive,
    /// Product of the weighted inputs.
    Multiplicative,
    /// Tyrrell's rule A = (max P⁺ + α ΣP⁺)/(1+α) + (min P⁻ + β ΣP⁻)/(1+β):
    /// the strongest preference dominates, the others still count a little,
    /// so many weak votes cannot drown one strong one and vice versa.
    Tyrrell { alpha: f32, beta: f32 },
    /// `base^elapsed`, where elapsed is the time the watched action has been
    /// the winner without progress (see [`crate::Graph::advance`]). With a
    /// base below 1 feeding a multiplicative node, a stuck action fades.
    TemporalPenalty {
        base: f32,
        /// Elapsed seconds forgiven per second while the watched action is not
        /// the winner (0: only progress forgives).
        recovery_per_s: f32,
    },
}

impl Rule {
    /// Short symbol used in labels (Graphviz, logs).
    pub fn symbol(self) -> &'static str {
        match self {
            Rule::Stimulus => "stimulus",
            Rule::Constant(_) => "const",
            Rule::Additive => "Σ",
            Rule::Multiplicative => "Π",
            Rule::Tyrrell { .. } => "Tyrrell",
            Rule::TemporalPenalty { .. } => "T",
        }
    }

    pub(crate) fn combines(self) -> bool {
        matches!(self, Rule::Additive | Rule::Multiplicative | Rule::Tyrrell { .. })
    }
}

/// One node as declared.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    pub name: String,
    pub rule: Rule,
    pub width: Width,
    /// Action nodes take part in the selection.
    pub action: bool,
    /// For a temporal penalty: the action whose stuck time it measures.
    pub watches: Option<NodeId>,
}

/// One preference link. The source's value times `weight` is the preference
/// P_ij; for a directional source, `spread` of each neighbouring bin's value
/// is added first, so a preference for north also leans NE and NW (Fig. 3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    pub from: NodeId,
    pub to: NodeId,
    pub weight: f32,
    pub spread: f32,
}

/// The eight compass directions, clockwise from north, in the world frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Direction {
    N,
    NE,
    E,
    SE,
    S,
    SW,
    W,
    NW,
}

impl Direction {
    pub const ALL: [Direction; BINS] = [
        Direction::N,
        Direction::NE,
        Direction::E,
        Direction::SE,
        Direction::S,
        Direction::SW,
        Direction::W,
        Direction::NW,
    ];

    /// The bin of this direction.
    pub fn bin(self) -> usize {
        self as usize
    }

    pub fn from_bin(bin: usize) -> Direction {
        Self::ALL[bin % BINS]
    }

    /// Heading of the bin's centre, clockwise from north.
    pub fn heading_rad(self) -> f32 {
        self.bin() as f32 * FRAC_PI_4
    }

    /// The bin a heading (clockwise from north, any range) falls in.
    pub fn nearest(heading_rad: f32) -> Direction {
        let turns = heading_rad.rem_euclid(TAU) / FRAC_PI_4;
        Self::from_bin(turns.round() as usize)
    }

    pub fn as_str(self) -> &'static str {
        ["N", "NE", "E", "SE", "S", "SW", "W", "NW"][self.bin()]
    }
}

/// A cosine lobe toward `bearing_rad` (world, clockwise from north): each bin
/// gets `strength · max(0, cos(bin − bearing))`, so a bearing between two
/// bins shares itself between them and the lobe covers ±90°.
pub fn cosine_lobe(bearing_rad: f32, strength: f32) -> [f32; BINS] {
    // A lobe of no strength is `strength` (±0, as the products would give it)
    // in every bin; most of a tick's lobes are such (the stimuli of
    // obstacles not seen), and eight cosines each were a tenth of a rover's CPU.
    if strength == 0.0 {
        return [strength; BINS];
    }
    let mut out = [0.0; BINS];
    for (k, v) in out.iter_mut().enumerate() {
        *v = strength * (k as f32 * FRAC_PI_4 - bearing_rad).cos().max(0.0);
    }
    out
}

/// The heading of the peak of eight bins, refined between bins by a parabola
/// through the best bin and its two neighbours (so steering is smooth, not
/// stepped by 45°). Ties go to the first bin clockwise from north.
pub fn peak_heading(values: &[f32; BINS]) -> f32 {
    let best = argmax(values);
    let l = values[(best + BINS - 1) % BINS];
    let c = values[best];
    let r = values[(best + 1) % BINS];
    let curvature = l - 2.0 * c + r;
    let offset = if curvature < 0.0 { (0.5 * (l - r) / curvature).clamp(-0.5, 0.5) } else { 0.0 };
    ((best as f32 + offset) * FRAC_PI_4).rem_euclid(TAU)
}

/// Index of the largest value; ties go to the lowest index.
pub fn argmax(values: &[f32; BINS]) -> usize {
    let mut best = 0;
    for k in 1..BINS {
        if values[k] > values[best] {
            best = k;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_direction_wraps_and_rounds() {
        assert_eq!(Direction::nearest(0.0), Direction::N);
        assert_eq!(Direction::nearest(-0.1), Direction::N);
        assert_eq!(Direction::nearest(std::f32::consts::PI), Direction::S);
        assert_eq!(Direction::nearest(1.5 * std::f32::consts::PI), Direction::W);
        assert_eq!(Direction::nearest(TAU - 0.5), Direction::NW);
    }

    #[test]
    fn lobe_halfway_shares_two_bins_and_peak_lands_between() {
        let lobe = cosine_lobe(FRAC_PI_4 / 2.0, 1.0);
        assert!((lobe[0] - lobe[1]).abs() < 1e-6);
        assert_eq!(lobe[4], 0.0);
        let h = peak_heading(&lobe);
        assert!((h - FRAC_PI_4 / 2.0).abs() < 0.05, "peak {h}");
    }

    #[test]
    fn a_lobe_of_no_strength_is_the_zero_the_products_give_bit_for_bit() {
        for strength in [0.0f32, -0.0] {
            for bearing in [0.0f32, 1.3, -2.9, 7.0, f32::NAN, f32::INFINITY] {
                let fast = cosine_lobe(bearing, strength);
                for (k, v) in fast.iter().enumerate() {
                    let slow = strength * (k as f32 * FRAC_PI_4 - bearing).cos().max(0.0);
                    assert_eq!(v.to_bits(), slow.to_bits(), "strength {strength:?}, bearing {bearing}, bin {k}");
                }
            }
        }
    }
}
