use super::*;

#[test]
fn default_vector_is_the_papers_length() {
    assert_eq!(VisionConfig::default().vector_len(), 40_960);
    assert_eq!(VisionConfig { finest_level: 3, levels: 2, ..VisionConfig::default() }.vector_len(), 2_560);
    assert!(!VisionConfig { finest_level: 0, ..VisionConfig::default() }.is_valid());
    assert!(!VisionConfig { width: 250, ..VisionConfig::default() }.is_valid());
}

#[test]
fn a_vertical_edge_shows_in_the_vertical_detail_only_and_a_flat_image_gives_zeros() {
    let (w, h) = (256, 128);
    let mut pair = vec![100u8; 2 * w * h];
    // Left image: columns 0..=64 dark, 65.. bright: the edge falls inside a 2 × 2 block at column 64/65.
    for y in 0..h {
        for x in 0..=64 {
            pair[y * w + x] = 0;
        }
        for x in 65..w {
            pair[y * w + x] = 200;
        }
    }
    let mut vision = Vision::new(&VisionConfig::default());
    let mut out = vec![1.0; vision.vector_len()];
    vision.features(&pair, w, h, &mut out);
    let level1 = 128 * 64;
    let (hd, vd) = (&out[..level1], &out[level1..2 * level1]);
    assert!(hd.iter().all(|&v| v == 0.0));
    // Column 32 of level 1 holds pixels 64 and 65: |0 − 200|·2/4/128, shrunk, then pooled over 13 × 13
    // coefficients of which one column of 13 carries it; row 40 (image rows 80–81) has full weight,
    // row 10 (image rows 20–21) the far field's quarter.
    let edge = 200.0 / 256.0 - SHRINK;
    assert!((vd[40 * 128 + 32] - edge * 13.0 / 169.0).abs() < 1e-6, "{}", vd[40 * 128 + 32]);
    assert!((vd[10 * 128 + 32] - 0.25 * edge * 13.0 / 169.0).abs() < 1e-6, "{}", vd[10 * 128 + 32]);
    assert_eq!(vd.iter().filter(|&&v| v > 0.0).count(), 13 * 64);
    // The right image is flat: all its details vanish.
    assert!(out[out.len() / 2..].iter().all(|&v| v == 0.0));
}

#[test]
fn a_wrong_size_pair_gives_zeros_not_a_panic() {
    let mut vision = Vision::new(&VisionConfig::default());
    let mut out = vec![1.0; vision.vector_len()];
    vision.features(&[7u8; 100], 10, 5, &mut out);
    assert!(out.iter().all(|&v| v == 0.0));
}
