use super::*;

fn small() -> Model {
    let vision = VisionConfig { width: 8, height: 4, finest_level: 1, levels: 1 };
    let dim = vision.vector_len();
    let weights: Vec<f32> = (0..2 * dim).map(|i| (i % 7) as f32 * 0.1).collect();
    Model { vision, map: Fsofm::new(dim, vec![Action::TurnLeft, Action::Goal], &weights, 2.0).unwrap() }
}

#[test]
fn a_model_round_trips_through_its_bytes_within_the_quantisation() {
    let m = small();
    let back = Model::from_bytes(&m.to_bytes()).unwrap();
    assert_eq!(back, m, "the file holds the map as quantised");
    // Quantised to within half a step of the node's largest weight (0.6) over 255.
    let dim = m.vision.vector_len();
    for j in 0..2 {
        let (_, scale, codes) = back.map.node(j);
        for (i, &q) in codes.iter().enumerate() {
            let w = ((j * dim + i) % 7) as f32 * 0.1;
            assert!((f32::from(q) * scale - w).abs() <= 0.6 / 255.0 * 0.51, "node {j} weight {i}");
        }
    }
}

#[test]
fn truncated_other_version_and_other_length_are_named_errors() {
    let bytes = small().to_bytes();
    let e = Model::from_bytes(&bytes[..bytes.len() - 1]).unwrap_err();
    assert!(matches!(e, ModelError::Truncated { .. }), "{e}");
    let mut v2 = bytes.clone();
    v2[4] = 2;
    assert!(matches!(Model::from_bytes(&v2).unwrap_err(), ModelError::Version { found: 2, .. }));
    let mut len = bytes.clone();
    len[6] += 1;
    assert!(matches!(Model::from_bytes(&len).unwrap_err(), ModelError::Length { .. }));
    assert!(matches!(Model::from_bytes(b"PNG..").unwrap_err(), ModelError::Magic { .. }));
    let dir = std::env::temp_dir().join(format!("bsom-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("cut.bsom");
    std::fs::write(&path, &bytes[..30]).unwrap();
    let e = Model::load(&path).unwrap_err().to_string();
    assert!(e.starts_with(&path.display().to_string()) && e.contains("truncated"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_embedded_default_model_parses_with_the_papers_vector() {
    let m = Model::embedded_default();
    assert_eq!(m.map.dim(), m.vision.vector_len());
    assert_eq!(m.vision, VisionConfig::default());
}
