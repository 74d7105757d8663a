//! The perception figures of `bismarc bench`: the median time of one
//! perception step (wavelet of a stereo pair + FSOFM recall with the
//! embedded model) and the floor memory sets for it, the bytes of weights
//! one recall reads over the memcpy bandwidth measured in the same run.

use std::time::Instant;

use rover::model::Model;
use rover::vision::Vision;

/// Bytes copied to measure the bandwidth: far larger than any L2 (and L3 share).
const COPY_BYTES: usize = 64 << 20;

pub struct PerceptionCost {
    pub perception_step_us: f64,
    /// Medians of the step's two parts, measured apart.
    pub wavelet_us: f64,
    pub recall_us: f64,
    pub memory_floor_us: f64,
    pub memcpy_gbps: f64,
    pub weight_bytes: usize,
}

/// Median over `steps` perception steps on pairs rendered at spread poses.
pub fn measure(steps: usize) -> anyhow::Result<PerceptionCost> {
    let config = protocol::config::MissionConfig::default();
    let terrain = world::terrain::Terrain::new(&config.terrain)?;
    let mut cams = world::view::Cameras::default();
    let size = terrain.size_m();
    let pairs: Vec<Vec<u8>> = (0..8)
        .map(|k| {
            let f = f64::from(k);
            cams.render(&terrain, size * (0.3 + 0.05 * f), size * (0.6 - 0.04 * f), f * 0.8, &[], false);
            cams.stereo_image.clone()
        })
        .collect();
    let (w, h) = (cams.stereo_model.width, cams.stereo_model.height);
    let model = Model::embedded_default();
    let mut vision = Vision::new(&model.vision);
    let mut v = vec![0f32; vision.vector_len()];
    let (mut steps_us, mut wavelet_us, mut recall_us) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..steps.max(1) {
        let t = Instant::now();
        vision.features(&pairs[i % pairs.len()], w, h, &mut v);
        let mid = Instant::now();
        std::hint::black_box(model.map.recall(&v));
        let end = Instant::now();
        steps_us.push((end - t).as_secs_f64() * 1e6);
        wavelet_us.push((mid - t).as_secs_f64() * 1e6);
        recall_us.push((end - mid).as_secs_f64() * 1e6);
    }
    let perception_step_us = median(&mut steps_us);
    let memcpy_gbps = memcpy_gbps();
    let weight_bytes = model.map.weight_bytes();
    Ok(PerceptionCost {
        perception_step_us,
        wavelet_us: median(&mut wavelet_us),
        recall_us: median(&mut recall_us),
        memory_floor_us: weight_bytes as f64 / (memcpy_gbps * 1e3),
        memcpy_gbps,
        weight_bytes,
    })
}

/// Best of a few copies of a buffer larger than L2, GB/s (bytes copied per second, read side).
fn memcpy_gbps() -> f64 {
    let src = vec![1u8; COPY_BYTES];
    let mut dst = vec![0u8; COPY_BYTES];
    dst.copy_from_slice(&src);
    let best = (0..5)
        .map(|_| {
            let t = Instant::now();
            dst.copy_from_slice(std::hint::black_box(&src));
            std::hint::black_box(&dst);
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min);
    COPY_BYTES as f64 / best / 1e9
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}
