//! Training the labelled fuzzy Kohonen map (pure: no I/O).
//!
//! 1. Initialisation per class: its nodes start at distinct training
//!    vectors of that class, drawn by the seed.
//! 2. Fuzzy Kohonen clustering (Bezdek's FKCN) within each class: batch
//!    epochs in which every node moves to the mean of its class's vectors
//!    weighted by u^m_t, with the fuzzifier m_t falling from 2 to 1.1 and the
//!    step (learning rate) from 1 to 0.5, so the nodes spread over the class
//!    from a soft to a nearly crisp partition.
//! 3. Supervised refinement (LVQ): online epochs in which a vector the map
//!    recalls wrongly pulls the nearest node of its class towards it and
//!    pushes the nearest node of the wrong class away (a recalled one pulls
//!    its node a little), with a decaying rate, until the map *as saved*
//!    (clamped to ≥ 0 and quantised) recalls every training vector.
//!
//! Recall is argmax of the six action memberships, the same figure the rover uses.
//!
//! Sixteen nodes a class: with eight, LVQ stopped at 98 % training recall
//! after 150 epochs (`bismarc train --pairs 500 --seed 11`); sixteen reach
//! 100 % in about 70, and the map (96 × 40,960 bytes) stays under 4 MB.

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rover::fsofm::{best, dot, memberships, Action, Fsofm, MAX_NODES};
use rover::model::Model;
use rover::vision::VisionConfig;

pub struct Params {
    pub nodes_per_class: usize,
    pub fuzzifier: f32,
    pub fkcn_epochs: usize,
    pub max_lvq_epochs: usize,
    pub seed: u64,
}

impl Default for Params {
    fn default() -> Self {
        Self { nodes_per_class: 16, fuzzifier: 1.1, fkcn_epochs: 12, max_lvq_epochs: 150, seed: 1 }
    }
}

/// The trained model (as saved: clamped and quantised) and the epochs it took.
pub struct Trained {
    pub model: Model,
    pub epochs: usize,
    pub train_recall: f64,
}

/// Trains on `vectors` (n × dim, row by row) labelled `labels`; `progress`
/// hears (epoch, most epochs, training recall so far) after each epoch.
pub fn train(
    vision: VisionConfig,
    vectors: &[f32],
    labels: &[Action],
    params: &Params,
    progress: &mut dyn FnMut(usize, usize, f64),
) -> Trained {
    let dim = vision.vector_len();
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let row = |i: usize| &vectors[i * dim..(i + 1) * dim];
    let mut classes = Vec::new();
    let mut weights = Vec::new();
    let total = params.fkcn_epochs + params.max_lvq_epochs;
    let k = params.nodes_per_class.clamp(1, MAX_NODES / 6);
    for class in Action::ALL {
        let mut members: Vec<usize> = (0..labels.len()).filter(|&i| labels[i] == class).collect();
        if members.is_empty() {
            continue;
        }
        members.shuffle(&mut rng);
        let mut nodes: Vec<f32> = (0..k).flat_map(|j| row(members[j % members.len()]).to_vec()).collect();
        fkcn(&mut nodes, dim, &members, &row, params.fkcn_epochs);
        classes.extend(std::iter::repeat_n(class, k));
        weights.extend(nodes);
    }
    let mut epoch = params.fkcn_epochs;
    progress(epoch, total, f64::NAN);
    let mut order: Vec<usize> = (0..labels.len()).collect();
    let mut d = vec![0f32; classes.len()];
    let mut u = vec![0f32; classes.len()];
    let mut norms: Vec<f32> = weights.chunks_exact(dim).map(|w| dot(w, w)).collect();
    let mut saved = saved_model(vision, &classes, &weights, params.fuzzifier);
    let mut recall = recall_of(&saved.map, vectors, labels);
    progress(epoch, total, recall);
    while recall < 1.0 && epoch < total {
        let lvq = epoch - params.fkcn_epochs;
        let rate = 0.05 * 0.97f32.powi(lvq as i32) + 0.005;
        order.shuffle(&mut rng);
        for &i in &order {
            let x = row(i);
            let xx = dot(x, x);
            for ((dj, w), &ww) in d.iter_mut().zip(weights.chunks_exact(dim)).zip(&norms) {
                *dj = (xx + ww - 2.0 * dot(x, w)).max(0.0);
            }
            memberships(&d, params.fuzzifier, &mut u);
            let mut per_action = [0f32; 6];
            for (&c, &m) in classes.iter().zip(&u) {
                per_action[c.index()] += m;
            }
            let nearest_of = |want: bool| {
                (0..classes.len()).filter(|&j| (classes[j] == labels[i]) == want).min_by(|&a, &b| d[a].total_cmp(&d[b]))
            };
            let (Some(good), bad) = (nearest_of(true), nearest_of(false)) else { continue };
            if best(&per_action) == labels[i] {
                step(&mut weights[good * dim..(good + 1) * dim], x, 0.1 * rate);
            } else {
                step(&mut weights[good * dim..(good + 1) * dim], x, rate);
                if let Some(bad) = bad {
                    step(&mut weights[bad * dim..(bad + 1) * dim], x, -rate);
                    norms[bad] = dot(&weights[bad * dim..(bad + 1) * dim], &weights[bad * dim..(bad + 1) * dim]);
                }
            }
            norms[good] = dot(&weights[good * dim..(good + 1) * dim], &weights[good * dim..(good + 1) * dim]);
        }
        epoch += 1;
        saved = saved_model(vision, &classes, &weights, params.fuzzifier);
        recall = recall_of(&saved.map, vectors, labels);
        progress(epoch, total, recall);
    }
    Trained { model: saved, epochs: epoch, train_recall: recall }
}

/// Batch fuzzy Kohonen epochs over one class's vectors.
fn fkcn<'a>(nodes: &mut [f32], dim: usize, members: &[usize], row: &dyn Fn(usize) -> &'a [f32], epochs: usize) {
    let k = nodes.len() / dim;
    let mut d = vec![0f32; k];
    let mut u = vec![0f32; k];
    let mut sums = vec![0f32; nodes.len()];
    let mut mass = vec![0f32; k];
    for t in 0..epochs {
        let frac = if epochs > 1 { t as f32 / (epochs - 1) as f32 } else { 1.0 };
        let m = 2.0 - 0.9 * frac;
        let rate = 1.0 - 0.5 * frac;
        sums.fill(0.0);
        mass.fill(0.0);
        for &i in members {
            let x = row(i);
            let xx = dot(x, x);
            for (dj, w) in d.iter_mut().zip(nodes.chunks_exact(dim)) {
                *dj = (xx + dot(w, w) - 2.0 * dot(x, w)).max(0.0);
            }
            memberships(&d, m, &mut u);
            for j in 0..k {
                let a = u[j].powf(m);
                mass[j] += a;
                for (s, &v) in sums[j * dim..(j + 1) * dim].iter_mut().zip(x) {
                    *s += a * v;
                }
            }
        }
        for j in 0..k {
            if mass[j] > 0.0 {
                let inv = 1.0 / mass[j];
                for (w, &s) in nodes[j * dim..(j + 1) * dim].iter_mut().zip(&sums[j * dim..(j + 1) * dim]) {
                    *w += rate * (s * inv - *w);
                }
            }
        }
    }
}

/// w ← w + rate·(x − w), kept ≥ 0 (the vector's values are).
fn step(w: &mut [f32], x: &[f32], rate: f32) {
    for (w, &v) in w.iter_mut().zip(x) {
        *w = (*w + rate * (v - *w)).max(0.0);
    }
}

/// The map as it will be saved: clamped to ≥ 0 and through the file's quantisation.
fn saved_model(vision: VisionConfig, classes: &[Action], weights: &[f32], fuzzifier: f32) -> Model {
    let map = Fsofm::new(vision.vector_len(), classes.to_vec(), weights, fuzzifier).expect("shapes are consistent");
    Model { vision, map }
}

/// Fraction of `vectors` the map recalls as their label.
pub fn recall_of(map: &Fsofm, vectors: &[f32], labels: &[Action]) -> f64 {
    let dim = map.dim();
    let hits =
        labels.iter().enumerate().filter(|&(i, &l)| best(&map.recall(&vectors[i * dim..(i + 1) * dim])) == l).count();
    hits as f64 / labels.len().max(1) as f64
}
