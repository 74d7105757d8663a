use super::*;

/// A rover-like test picture: sky, a horizon, shaded ground with rocks and fine grit.
fn scene(w: usize, h: usize, seed: u64) -> Vec<u8> {
    let mut s = seed | 1;
    let mut rand = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    };
    let rocks: Vec<(f64, f64, f64)> = (0..12)
        .map(|_| {
            (
                (rand() % w as u64) as f64,
                (h / 2) as f64 + (rand() % (h as u64 / 2).max(1)) as f64,
                2.0 + (rand() % 9) as f64,
            )
        })
        .collect();
    let mut px = vec![0u8; w * h];
    for y in 0..h {
        for x in 0..w {
            let horizon = h as f64 * 0.4 + 6.0 * (x as f64 * 0.05).sin();
            let mut v = if (y as f64) < horizon {
                200.0 - y as f64 * 0.5
            } else {
                90.0 + (y as f64 - horizon) * 0.6 + 10.0 * ((x as f64 * 0.3).sin() * (y as f64 * 0.2).cos())
            };
            for (rx, ry, r) in &rocks {
                let d2 = (x as f64 - rx).powi(2) + (y as f64 - ry).powi(2);
                if d2 < r * r {
                    v = 150.0 - 8.0 * (x as f64 - rx);
                }
            }
            v += (rand() % 9) as f64 - 4.0;
            px[y * w + x] = v.clamp(0.0, 255.0) as u8;
        }
    }
    px
}

#[test]
fn a_large_budget_is_near_lossless() {
    let (w, h) = (256, 128);
    let img = scene(w, h, 3);
    let bytes = encode(&img, w as u16, h as u16, w * h * 2).expect("valid input");
    let out = decode(&bytes).expect("own stream");
    assert_eq!((usize::from(out.width), usize::from(out.height)), (w, h));
    let q = psnr(&img, &out.pixels);
    assert!(q > 45.0, "PSNR {q:.2} dB at a generous budget");
}

#[test]
fn more_budget_more_quality_never_more_bytes() {
    let (w, h) = (256, 128);
    let img = scene(w, h, 5);
    let mut last = 0.0;
    for bpp in [0.1, 0.25, 0.5, 1.0, 2.0, 4.0] {
        let budget = (bpp * (w * h) as f64 / 8.0) as usize;
        let bytes = encode(&img, w as u16, h as u16, budget).expect("valid input");
        assert!(bytes.len() <= budget, "{} bytes over a budget of {budget}", bytes.len());
        assert!(bytes.len() + 8 >= budget, "{} bytes leave most of {budget} unused", bytes.len());
        let q = psnr(&img, &decode(&bytes).expect("own stream").pixels);
        assert!(q > last, "{bpp} bpp: {q:.2} dB not above {last:.2} dB");
        last = q;
    }
}

#[test]
fn encoding_is_deterministic() {
    let img = scene(96, 64, 9);
    let a = encode(&img, 96, 64, 700).expect("valid input");
    let b = encode(&img, 96, 64, 700).expect("valid input");
    assert_eq!(a, b);
}

#[test]
fn a_prefix_decodes_to_a_coarser_image() {
    let (w, h) = (128, 64);
    let img = scene(w, h, 11);
    let full = encode(&img, w as u16, h as u16, 2000).expect("valid input");
    let q_full = psnr(&img, &decode(&full).expect("own stream").pixels);
    let q_half = psnr(&img, &decode(&full[..1000]).expect("a prefix").pixels);
    let q_tenth = psnr(&img, &decode(&full[..200]).expect("a prefix").pixels);
    assert!(q_full > q_half && q_half > q_tenth, "{q_full:.2} > {q_half:.2} > {q_tenth:.2} dB");
    // The prefix is about as good as encoding to that budget directly.
    let direct = psnr(&img, &decode(&encode(&img, w as u16, h as u16, 1000).expect("valid")).expect("own").pixels);
    assert!((direct - q_half).abs() < 0.5, "prefix {q_half:.2} dB vs direct {direct:.2} dB");
}

#[test]
fn odd_and_tiny_sizes_round_trip() {
    for (w, h) in [(1, 1), (3, 7), (17, 5), (33, 65)] {
        let img = scene(w, h, 2);
        let out = decode(&encode(&img, w as u16, h as u16, w * h * 4 + 64).expect("valid")).expect("own");
        assert!(psnr(&img, &out.pixels) > 45.0, "{w}x{h}");
    }
}

#[test]
fn bad_input_is_a_typed_error() {
    assert_eq!(
        encode(&[0; 10], 4, 4, 100),
        Err(CodecError::SizeMismatch { width: 4, height: 4, expected: 16, found: 10 })
    );
    assert_eq!(encode(&[], 0, 4, 100), Err(CodecError::BadSize { width: 0, height: 4 }));
    assert_eq!(encode(&[0; 16], 4, 4, 5), Err(CodecError::BudgetTooSmall { budget: 5 }));
    assert_eq!(decode(&[1, 2, 3]), Err(CodecError::TruncatedHeader { found: 3 }));
    let mut bytes = encode(&[7; 64], 8, 8, 64).expect("valid");
    bytes[0] = 9;
    assert_eq!(decode(&bytes), Err(CodecError::UnsupportedVersion { found: 9 }));
    bytes[0] = CODEC_VERSION;
    bytes[5] = 40;
    assert!(matches!(decode(&bytes), Err(CodecError::BadHeader { levels: 40, .. })));
    let huge = [CODEC_VERSION, 0xff, 0xff, 0xff, 0xff, 0, 0, 0, 0, 0, 0];
    assert!(matches!(decode(&huge), Err(CodecError::BadSize { .. })));
}

#[test]
fn garbage_never_panics() {
    let mut s = 0x9e37_79b9_7f4a_7c15u64;
    let mut rand = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    };
    let valid = encode(&scene(64, 32, 1), 64, 32, 400).expect("valid");
    for round in 0..300 {
        let len = (rand() % 600) as usize;
        let mut bytes: Vec<u8> = (0..len).map(|_| rand() as u8).collect();
        if round % 2 == 0 && bytes.len() > HEADER_LEN {
            // A plausible small header over random data, so the walk itself is exercised.
            bytes[..HEADER_LEN].copy_from_slice(&valid[..HEADER_LEN]);
            bytes[1] = (rand() % 80) as u8 + 1;
            bytes[3] = (rand() % 80) as u8 + 1;
            bytes[2] = 0;
            bytes[4] = 0;
            bytes[5] = (rand() % 7) as u8;
            bytes[6] = (rand() % 32) as u8;
        }
        if round % 3 == 0 && !bytes.is_empty() {
            // Bit flips and cuts of a real stream.
            bytes = valid.clone();
            let k = (rand() as usize) % bytes.len();
            bytes[k] ^= 1 << (rand() % 8);
            bytes.truncate((rand() as usize) % (valid.len() + 1));
        }
        if let Ok(img) = decode(&bytes) {
            assert_eq!(img.pixels.len(), usize::from(img.width) * usize::from(img.height));
        }
    }
}
