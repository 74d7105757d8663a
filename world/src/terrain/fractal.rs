//! The generated base roughness: a sum of cubic B-spline lattice octaves
//! (spacings cell·2^i up to twice the zone) whose variances are solved so
//! that the ground — octaves plus the background landforms and the crater
//! population — has the Pathfinder RMS slopes at 1, 10 and 100 m.
//!
//! One Hurst exponent cannot give both decades (DESIGN §9), so the octave
//! variances follow a piecewise power law in the lattice spacing s, with a
//! knot at each baseline (1, 10, 100 m) and the site's large-scale Hurst
//! exponent beyond the last. On a fixed set of random pairs, the height
//! differences of the ground are Δ = Δ_landforms + Σ_i a_i·Δ_i with Δ_i those
//! of the unit octave i, so the mean squared difference at baseline L is a
//! quadratic form in the amplitudes over the Gram matrix of the Δs (cross
//! terms included: the few large octaves of one zone are not uncorrelated).
//! The three knot variances are found by Levenberg–Marquardt on
//! ln D(L) − ln target(L).

use super::heightfield::{bilinear, Grid};
use super::noise::{bspline_grid, stream_rng, Stream};
use super::roughness::{fit_plane, mean_square_of_slope, Field, Pairs, BASELINES_M, PATHFINDER_RMS_SLOPE_DEG};

/// Hurst exponent beyond the largest baseline (the site's large-scale relief).
const FAR_HURST: f64 = 0.6;
/// Random height differences per axis and baseline used to calibrate.
const PAIRS_PER_AXIS: usize = 20_000;

/// Octave lattice spacings: the grid cell doubled up to twice the zone.
fn spacings(cell_m: f64, extent_m: f64) -> Vec<f64> {
    let mut out = vec![cell_m];
    while out[out.len() - 1] * 2.0 <= 2.0 * extent_m {
        out.push(out[out.len() - 1] * 2.0);
    }
    out
}

/// ln(variance) of an octave as `constant + Σ_k weights[k]·θ_k`, θ_k = ln(variance) at knot k
/// (knots at the spacings `knots_m`): linear in log s between knots, the first segment
/// extended below, and s^(2·FAR_HURST) beyond the last knot.
fn log_variance_weights(s_m: f64, knots_m: &[f64]) -> (f64, Vec<f64>) {
    let u = s_m.log10();
    let knots: Vec<f64> = knots_m.iter().map(|k| k.log10()).collect();
    let n = knots.len();
    let mut w = vec![0.0; n];
    if u >= knots[n - 1] {
        w[n - 1] = 1.0;
        return ((u - knots[n - 1]) * 2.0 * FAR_HURST * std::f64::consts::LN_10, w);
    }
    let k = (0..n - 1).find(|&k| u < knots[k + 1]).unwrap_or(n - 2);
    let t = (u - knots[k]) / (knots[k + 1] - knots[k]);
    w[k] = 1.0 - t;
    w[k + 1] = t;
    (0.0, w)
}

/// Adds the calibrated octaves to `ground`, which already holds the background landforms;
/// `craters` is the crater population standing on it. Returns (spacing, amplitude) per octave, metres.
pub(crate) fn add_roughness(ground: &mut Grid, seed: u64, craters: Field) -> Vec<(f64, f64)> {
    let extent = ground.extent_m();
    let dims = (ground.cols, ground.rows);
    let cell = ground.cell_m;
    let mut rng = stream_rng(seed, Stream::Sampling, 1, 0);
    // Baselines the grid resolves and the zone holds twice over.
    let baselines: Vec<usize> =
        (0..3).filter(|&b| BASELINES_M[b] >= cell - 1e-9 && BASELINES_M[b] <= extent / 2.0).collect();
    let pairs: Vec<Pairs> =
        baselines.iter().map(|&b| Pairs::random(extent, BASELINES_M[b], PAIRS_PER_AXIS, &mut rng)).collect();

    // differences[c][l]: component c's height differences at baseline l; c = 0 the landforms.
    let landforms = |x: f64, y: f64| ground.sample(x, y) + craters(x, y);
    let plane = fit_plane(&landforms, extent);
    let mut differences: Vec<Vec<Vec<f64>>> = vec![pairs.iter().map(|p| p.differences(&landforms, plane)).collect()];

    let spacings = spacings(cell, extent);
    let (mut octave, mut scratch) = (Vec::new(), Vec::new());
    let mut generate = |i: usize, octave: &mut Vec<f32>| {
        let mut rng = stream_rng(seed, Stream::Octave, i as i64, 0);
        bspline_grid(&mut rng, dims, cell, spacings[i], octave, &mut scratch);
    };
    for i in 0..spacings.len() {
        generate(i, &mut octave);
        let field = |x: f64, y: f64| bilinear(&octave, dims, cell, x, y);
        let plane = fit_plane(&field, extent);
        differences.push(pairs.iter().map(|p| p.differences(&field, plane)).collect());
    }
    let gram: Vec<Vec<Vec<f64>>> = (0..pairs.len())
        .map(|l| {
            let n = differences[0][l].len() as f64;
            (0..differences.len())
                .map(|a| (0..differences.len()).map(|b| dot(&differences[a][l], &differences[b][l]) / n).collect())
                .collect()
        })
        .collect();
    drop(differences);
    let targets: Vec<f64> =
        baselines.iter().map(|&b| mean_square_of_slope(PATHFINDER_RMS_SLOPE_DEG[b], BASELINES_M[b])).collect();
    let knots: Vec<f64> = baselines.iter().map(|&b| BASELINES_M[b]).collect();
    let octaves: Vec<(f64, Vec<f64>)> = spacings.iter().map(|&s| log_variance_weights(s, &knots)).collect();
    let theta = fit_knots(&octaves, &gram, &targets);

    let amplitudes: Vec<(f64, f64)> =
        spacings.iter().zip(&octaves).map(|(&s, (c, w))| (s, (0.5 * (c + dot(w, &theta))).exp())).collect();
    for (i, &(_, a)) in amplitudes.iter().enumerate() {
        generate(i, &mut octave);
        for (h, o) in ground.data.iter_mut().zip(&octave) {
            *h += a as f32 * o;
        }
    }
    amplitudes
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Knot log-variances θ minimising Σ_l (ln D_l(θ) − ln target_l)², where
/// D_l(θ) = Σ_ab α_a α_b gram_l[a][b] with α_0 = 1 (the landforms) and
/// α_i = exp((c_i + w_i·θ)/2) for octave i = 1.., by Levenberg–Marquardt.
fn fit_knots(octaves: &[(f64, Vec<f64>)], gram: &[Vec<Vec<f64>>], targets: &[f64]) -> Vec<f64> {
    let n = targets.len();
    let model = |theta: &[f64]| -> (Vec<f64>, Vec<Vec<f64>>) {
        let alpha: Vec<f64> =
            std::iter::once(1.0).chain(octaves.iter().map(|(c, w)| (0.5 * (c + dot(w, theta))).exp())).collect();
        let mut residual = vec![0.0; n];
        let mut jacobian = vec![vec![0.0; n]; n];
        for l in 0..n {
            let g_alpha: Vec<f64> = gram[l].iter().map(|row| dot(row, &alpha)).collect();
            let d = dot(&alpha, &g_alpha);
            residual[l] = (d / targets[l]).ln();
            for (i, (_, w)) in octaves.iter().enumerate() {
                for k in 0..n {
                    jacobian[l][k] += alpha[i + 1] * w[k] * g_alpha[i + 1] / d;
                }
            }
        }
        (residual, jacobian)
    };
    let cost = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>();
    // Start from one power law of H = 0.75 through the first target.
    let mut theta: Vec<f64> = (0..n).map(|k| (targets[0] * 10f64.powi(k as i32 * 15 / 10)).ln()).collect();
    let (mut r, mut j) = model(&theta);
    let mut mu = 1e-3;
    for _ in 0..200 {
        if cost(&r) < 1e-12 {
            break;
        }
        let jtj: Vec<Vec<f64>> = (0..n)
            .map(|a| {
                (0..n).map(|b| (0..n).map(|l| j[l][a] * j[l][b]).sum::<f64>() + if a == b { mu } else { 0.0 }).collect()
            })
            .collect();
        let jtr: Vec<f64> = (0..n).map(|a| -(0..n).map(|l| j[l][a] * r[l]).sum::<f64>()).collect();
        let Some(step) = solve(jtj, jtr) else { break };
        let trial: Vec<f64> = theta.iter().zip(&step).map(|(t, s)| t + s).collect();
        let (tr, tj) = model(&trial);
        if cost(&tr) < cost(&r) {
            (theta, r, j) = (trial, tr, tj);
            mu = (mu / 3.0).max(1e-12);
        } else {
            mu *= 4.0;
        }
    }
    theta
}

/// Gaussian elimination with partial pivoting; None if singular.
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for k in 0..n {
        let pivot = (k..n).max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))?;
        if a[pivot][k].abs() < 1e-300 {
            return None;
        }
        a.swap(k, pivot);
        b.swap(k, pivot);
        let (upper, lower) = a.split_at_mut(k + 1);
        let pivot_row = &upper[k];
        for (i, row) in lower.iter_mut().enumerate() {
            let f = row[k] / pivot_row[k];
            for (x, p) in row[k..].iter_mut().zip(&pivot_row[k..]) {
                *x -= f * p;
            }
            b[k + 1 + i] -= f * b[k];
        }
    }
    let mut x = vec![0.0; n];
    for k in (0..n).rev() {
        x[k] = (b[k] - (k + 1..n).map(|j| a[k][j] * x[j]).sum::<f64>()) / a[k][k];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terrain_octaves_span_the_zone_with_a_piecewise_power_law() {
        let s = spacings(1.0, 1000.0);
        assert_eq!((s[0], s[s.len() - 1], s.len()), (1.0, 1024.0, 11));
        let knots = [1.0, 10.0, 100.0];
        assert_eq!(log_variance_weights(10.0, &knots), (0.0, vec![0.0, 1.0, 0.0]));
        let (c, w) = log_variance_weights(1000.0, &knots);
        assert!((c - 2.0 * FAR_HURST * std::f64::consts::LN_10).abs() < 1e-12 && w == [0.0, 0.0, 1.0]);
        let (_, w) = log_variance_weights(0.5, &knots);
        assert!(w[0] > 1.0 && w[1] < 0.0);
    }

    #[test]
    fn terrain_knot_fit_reaches_feasible_targets() {
        // Landforms plus three uncorrelated octaves that each see one baseline only: exact.
        let octaves = vec![(0.0, vec![1.0, 0.0, 0.0]), (0.0, vec![0.0, 1.0, 0.0]), (0.0, vec![0.0, 0.0, 1.0])];
        let diagonal =
            |v: [f64; 4]| (0..4).map(|a| (0..4).map(|b| if a == b { v[a] } else { 0.0 }).collect()).collect();
        let gram: Vec<Vec<Vec<f64>>> =
            vec![diagonal([0.5, 1.0, 0.0, 0.1]), diagonal([0.0, 0.0, 1.0, 0.2]), diagonal([0.0, 0.0, 0.0, 1.0])];
        let theta = fit_knots(&octaves, &gram, &[2.0, 3.0, 4.0]);
        let var: Vec<f64> = theta.iter().map(|t| t.exp()).collect();
        assert!((var[2] - 4.0).abs() < 1e-4 && (0.5 + var[0] + 0.4 - 2.0).abs() < 1e-4, "{var:?}");
    }
}
