//! The FSOFM level of the visual brain: a labelled fuzzy self-organizing
//! feature map (fuzzy Kohonen clustering network). Each node is a prototype
//! vector labelled with one of the six visual classes; a recall gives every
//! node a fuzzy c-means membership from its distance to the input, and an
//! action's membership is the sum over its class's nodes, so the six sum to 1.
//!
//! Classes → actions: clear → go forward, left-field occluded → turn right,
//! right-field occluded → turn left, total occlusion → back up, centered
//! obstacle → pick either direction, cache in view → stop (goal).
//!
//! Run time: the weights are kept as the model file holds them, one byte a
//! weight with a scale per node (w = scale·q), in one contiguous block
//! (nodes × dim); a recall is one pass over it, dot products with 32
//! accumulators that the compiler vectorises, ‖x − w‖² = ‖x‖² + ‖w‖² −
//! 2·scale·x·q with ‖w‖² kept. Why bytes: a recall reads every weight, so
//! its cost is the block's size; as bytes it is a quarter of `f32` weights
//! (4 MB instead of 16 for the default 96 nodes), which is also a quarter of
//! the rover's biggest allocation. It allocates nothing. Training (in `f32`)
//! lives with the CLI (`bismarc train`).

/// The six actions, in the order of [`Action::ALL`] and of a recall's memberships.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Action {
    Forward,
    TurnRight,
    TurnLeft,
    BackUp,
    EitherDirection,
    Goal,
}

impl Action {
    pub const ALL: [Action; 6] =
        [Action::Forward, Action::TurnRight, Action::TurnLeft, Action::BackUp, Action::EitherDirection, Action::Goal];

    /// Position in [`Action::ALL`] and in a recall.
    pub fn index(self) -> usize {
        self as usize
    }

    pub fn from_index(i: usize) -> Option<Action> {
        Self::ALL.get(i).copied()
    }

    /// The visual class that calls for this action.
    pub fn class_name(self) -> &'static str {
        match self {
            Action::Forward => "clear",
            Action::TurnRight => "left-field occluded",
            Action::TurnLeft => "right-field occluded",
            Action::BackUp => "total occlusion",
            Action::EitherDirection => "centered",
            Action::Goal => "goal",
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Action::Forward => "go forward",
            Action::TurnRight => "turn right",
            Action::TurnLeft => "turn left",
            Action::BackUp => "back up",
            Action::EitherDirection => "pick either direction",
            Action::Goal => "stop (goal)",
        }
    }
}

/// Most nodes a map holds (a recall keeps its distances on the stack).
pub const MAX_NODES: usize = 256;

/// A labelled fuzzy map: `nodes` prototypes of `dim` values each, quantised.
#[derive(Clone, Debug, PartialEq)]
pub struct Fsofm {
    dim: usize,
    classes: Vec<Action>,
    /// Node j's weights are `scales[j] · codes[j·dim + i]`.
    scales: Vec<f32>,
    codes: Vec<u8>,
    norms: Vec<f32>,
    fuzzifier: f32,
}

impl Fsofm {
    /// A map from its node classes and weights (`classes.len()` × `dim`, row
    /// by row, negative ones taken as 0), quantised to a byte a weight with a
    /// scale per node (the node's largest weight is 255); `None` when the
    /// sizes disagree, there are no or too many nodes, or the fuzzifier is not above 1.
    pub fn new(dim: usize, classes: Vec<Action>, weights: &[f32], fuzzifier: f32) -> Option<Self> {
        if dim == 0 || weights.len() != classes.len() * dim {
            return None;
        }
        let mut scales = Vec::with_capacity(classes.len());
        let mut codes = Vec::with_capacity(weights.len());
        for w in weights.chunks_exact(dim) {
            let max = w.iter().copied().fold(0f32, f32::max);
            let scale = if max > 0.0 { max / 255.0 } else { 1.0 };
            scales.push(scale);
            codes.extend(w.iter().map(|&v| (v.max(0.0) / scale).round().min(255.0) as u8));
        }
        Self::from_codes(dim, classes, scales, codes, fuzzifier)
    }

    /// A map from quantised nodes (as the model file holds them); `None` as for [`Self::new`],
    /// or when a scale is not finite and positive.
    pub fn from_codes(
        dim: usize,
        classes: Vec<Action>,
        scales: Vec<f32>,
        codes: Vec<u8>,
        fuzzifier: f32,
    ) -> Option<Self> {
        let ok = dim > 0
            && !classes.is_empty()
            && classes.len() <= MAX_NODES
            && scales.len() == classes.len()
            && codes.len() == classes.len() * dim
            && scales.iter().all(|s| s.is_finite() && *s > 0.0)
            && fuzzifier > 1.0
            && fuzzifier.is_finite();
        ok.then(|| {
            let norms = codes.chunks_exact(dim).zip(&scales).map(|(q, &s)| s * s * dot_codes(q, q)).collect();
            Self { dim, classes, scales, codes, norms, fuzzifier }
        })
    }

    pub fn dim(&self) -> usize {
        self.dim
    }

    pub fn node_count(&self) -> usize {
        self.classes.len()
    }

    pub fn classes(&self) -> &[Action] {
        &self.classes
    }

    /// Node j: its class, its scale and its quantised weights.
    pub fn node(&self, j: usize) -> (Action, f32, &[u8]) {
        (self.classes[j], self.scales[j], &self.codes[j * self.dim..(j + 1) * self.dim])
    }

    pub fn fuzzifier(&self) -> f32 {
        self.fuzzifier
    }

    /// Bytes of weights one recall reads.
    pub fn weight_bytes(&self) -> usize {
        self.codes.len()
    }

    /// Squared distances from `vector` to every node, into `out[..node_count]`.
    pub fn distances(&self, vector: &[f32], out: &mut [f32]) {
        let xx = dot(vector, vector);
        let nodes = self.codes.chunks_exact(self.dim).zip(&self.scales).zip(&self.norms);
        for (d, ((q, &scale), &ww)) in out.iter_mut().zip(nodes) {
            *d = (xx + ww - 2.0 * scale * dot_bytes(vector, q)).max(0.0);
        }
    }

    /// Memberships of the six actions (indexed like [`Action::ALL`], summing
    /// to 1) for `vector` of [`Self::dim`] values; a vector of another length
    /// gets the uniform memberships.
    pub fn recall(&self, vector: &[f32]) -> [f32; 6] {
        let mut d = [0f32; MAX_NODES];
        if vector.len() != self.dim {
            return [1.0 / 6.0; 6];
        }
        let n = self.node_count();
        self.distances(vector, &mut d[..n]);
        let mut u = [0f32; MAX_NODES];
        memberships(&d[..n], self.fuzzifier, &mut u[..n]);
        let mut out = [0f32; 6];
        for (&c, &m) in self.classes.iter().zip(&u[..n]) {
            out[c.index()] += m;
        }
        out
    }
}

/// Fuzzy c-means memberships from squared distances: u_i ∝ (1/d_i²)^(1/(m−1)),
/// computed relative to the nearest node so nothing overflows; a node at
/// distance 0 takes all.
pub fn memberships(d2: &[f32], fuzzifier: f32, out: &mut [f32]) {
    let nearest = d2.iter().copied().fold(f32::INFINITY, f32::min);
    let p = 1.0 / (fuzzifier - 1.0);
    if nearest.is_nan() || nearest <= f32::MIN_POSITIVE {
        for (u, &d) in out.iter_mut().zip(d2) {
            *u = if d <= nearest { 1.0 } else { 0.0 };
        }
    } else {
        for (u, &d) in out.iter_mut().zip(d2) {
            *u = (nearest / d).powf(p);
        }
    }
    let sum: f32 = out.iter().sum();
    for u in out.iter_mut() {
        *u /= sum;
    }
}

/// The class with the largest membership.
pub fn best(memberships: &[f32; 6]) -> Action {
    let mut i = 0;
    for k in 1..6 {
        if memberships[k] > memberships[i] {
            i = k;
        }
    }
    Action::ALL[i]
}

/// Dot product with eight independent accumulators, so the loop vectorises
/// without reassociating floats behind our back.
pub fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0f32; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f32 = ca.remainder().iter().zip(cb.remainder()).map(|(x, y)| x * y).sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    acc.iter().sum::<f32>() + tail
}

/// [`dot`] of floats with bytes (the bytes widened lane by lane), in four
/// independent 8-lane sums: with one, every step waits on the last add
/// (measured, `bismarc bench --only perception`: recall 320 → 262 µs; the
/// rest is the 4 MB read, at about the speed of memory here).
fn dot_bytes(a: &[f32], b: &[u8]) -> f32 {
    const LANES: usize = 32;
    let mut acc = [0f32; LANES];
    let (ca, cb) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let tail: f32 = ca.remainder().iter().zip(cb.remainder()).map(|(x, &y)| x * f32::from(y)).sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..LANES {
            acc[k] += x[k] * f32::from(y[k]);
        }
    }
    acc.iter().sum::<f32>() + tail
}

/// Σ q², exactly (in integers: at most 65,025 a term).
fn dot_codes(a: &[u8], b: &[u8]) -> f32 {
    a.iter().zip(b).map(|(&x, &y)| u64::from(x) * u64::from(y)).sum::<u64>() as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_class_map() -> Fsofm {
        let classes = vec![Action::Forward, Action::Forward, Action::Goal];
        let weights = vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 1.0];
        Fsofm::new(3, classes, &weights, 2.0).unwrap()
    }

    #[test]
    fn memberships_sum_to_one_and_follow_the_nearest_class() {
        let map = two_class_map();
        let u = map.recall(&[0.9, 0.9, 1.0]);
        assert!((u.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        assert_eq!(best(&u), Action::Goal);
        assert!(u[Action::Goal.index()] > 0.8);
        assert_eq!(u[Action::BackUp.index()], 0.0);
        let u = map.recall(&[0.1, 0.0, 0.0]);
        assert_eq!(best(&u), Action::Forward);
        // Exactly on a node: it takes everything.
        assert_eq!(map.recall(&[1.0, 1.0, 1.0])[Action::Goal.index()], 1.0);
    }

    #[test]
    fn bad_shapes_are_refused_and_a_wrong_length_vector_gets_uniform_memberships() {
        assert!(Fsofm::new(3, vec![Action::Goal], &[0.0; 4], 2.0).is_none());
        assert!(Fsofm::new(3, vec![Action::Goal], &[0.0; 3], 1.0).is_none());
        assert!(Fsofm::from_codes(3, vec![Action::Goal], vec![0.0], vec![1; 3], 2.0).is_none(), "zero scale");
        assert_eq!(two_class_map().recall(&[1.0]), [1.0 / 6.0; 6]);
    }

    #[test]
    fn dot_matches_the_plain_sum() {
        let a: Vec<f32> = (0..37).map(|i| i as f32 * 0.5).collect();
        let b: Vec<f32> = (0..37).map(|i| 1.0 - i as f32 * 0.1).collect();
        let plain: f32 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!((dot(&a, &b) - plain).abs() < 1e-3);
        let q: Vec<u8> = (0..37).map(|i| (i * 7 % 256) as u8).collect();
        let plain: f32 = a.iter().zip(&q).map(|(x, &y)| x * f32::from(y)).sum();
        assert!((dot_bytes(&a, &q) - plain).abs() < 1e-2 * plain.abs(), "{} vs {plain}", dot_bytes(&a, &q));
        assert_eq!(Action::from_index(3), Some(Action::BackUp));
        assert_eq!(Action::ALL.map(Action::index), [0, 1, 2, 3, 4, 5]);
    }
}
