//! Acceptance tests of the terrain (statistical, seeded; each states its tolerance).

use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use protocol::config::{MissionConfig, TerrainSection};

use super::*;

fn default_terrain() -> Terrain {
    Terrain::new(&TerrainSection::default()).expect("the default terrain builds")
}

fn scratch_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("bismarc-terrain-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Least-squares line y = a + b·x.
fn line_fit(points: &[(f64, f64)]) -> (f64, f64) {
    let n = points.len() as f64;
    let (mx, my) = (points.iter().map(|p| p.0).sum::<f64>() / n, points.iter().map(|p| p.1).sum::<f64>() / n);
    let sxy: f64 = points.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = points.iter().map(|(x, _)| (x - mx).powi(2)).sum();
    let b = sxy / sxx;
    (my - b * mx, b)
}

/// Fits F(D) = k·exp(−q·D) to the rocks of 100 patches of 10 m × 10 m on a 100 m lattice.
fn fit_rock_abundance(terrain: &Terrain) -> (f64, f64, usize) {
    let mut rocks = Vec::new();
    let mut area = 0.0;
    for j in 0..10 {
        for i in 0..10 {
            let (x, y) = (f64::from(i) * 100.0 + 45.0, f64::from(j) * 100.0 + 45.0);
            terrain.rocks_in(x, y, x + 10.0, y + 10.0, &mut rocks);
            area += 100.0;
        }
    }
    let mut points = Vec::new();
    for s in 0.. {
        let d = 0.1 + 0.05 * f64::from(s);
        let big: Vec<&Rock> = rocks.iter().filter(|r| r.diameter_m >= d).collect();
        if big.len() < 50 {
            break;
        }
        let f: f64 = big.iter().map(|r| std::f64::consts::PI * r.diameter_m.powi(2) / 4.0).sum::<f64>() / area;
        points.push((d, f.ln()));
    }
    assert!(points.len() >= 5, "too few diameters to fit: {}", points.len());
    let (a, b) = line_fit(&points);
    (a.exp(), -b, rocks.len())
}

#[test]
fn terrain_rock_area_fraction_fits_golombek_rapp() {
    // Acceptance 1: fitted k within 10 % of the configured k (the fit's own spread
    // over seeds is about 3 %); fitted q within 25 % of q(k) = 1.79 + 0.152/k.
    for k in [0.07, 0.19] {
        for rocky_fraction in [0.15, 0.0] {
            let cfg = TerrainSection { rock_k: k, rocky_fraction, ..TerrainSection::default() };
            let terrain = Terrain::new(&cfg).unwrap();
            let (k_fit, q_fit, n) = fit_rock_abundance(&terrain);
            let q = golombek_rapp_q(k);
            eprintln!(
                "rock k {k} (rocky {rocky_fraction}): fitted k {k_fit:.4}, q {q_fit:.3} (model {q:.3}), {n} rocks"
            );
            assert!((k_fit / k - 1.0).abs() <= 0.10, "k {k}: fitted {k_fit}");
            assert!((q_fit / q - 1.0).abs() <= 0.25, "k {k}: fitted q {q_fit}, model {q}");
        }
    }
}

/// RMS slope in degrees of the ground at baseline `l`, after removing the best-fit
/// plane of a 100 × 100 sample, over 50,000 random pairs per axis (independent of
/// the terrain's own measurement).
fn measured_rms_slope_deg(terrain: &Terrain, l: f64, rng: &mut ChaCha8Rng) -> f64 {
    let s = terrain.size_m();
    let (mut sx, mut sy, mut sxx) = (0.0, 0.0, 0.0);
    for j in 0..100 {
        for i in 0..100 {
            let (x, y) = ((f64::from(i) + 0.5) * s / 100.0, (f64::from(j) + 0.5) * s / 100.0);
            let h = terrain.ground_height_m(x, y);
            sx += (x - s / 2.0) * h;
            sy += (y - s / 2.0) * h;
            sxx += (x - s / 2.0).powi(2);
        }
    }
    let (gx, gy) = (sx / sxx, sy / sxx);
    let mut sum = 0.0;
    let n = 50_000;
    for _ in 0..n {
        let (x, y) = (rng.gen::<f64>() * (s - l), rng.gen::<f64>() * s);
        sum += ((terrain.ground_height_m(x + l, y) - terrain.ground_height_m(x, y) - gx * l) / l).powi(2);
        let (x, y) = (rng.gen::<f64>() * s, rng.gen::<f64>() * (s - l));
        sum += ((terrain.ground_height_m(x, y + l) - terrain.ground_height_m(x, y) - gy * l) / l).powi(2);
    }
    (sum / (2 * n) as f64).sqrt().atan().to_degrees()
}

#[test]
fn terrain_default_rms_slopes_match_pathfinder() {
    // Acceptance 2: within 25 % of 5.4°, 2.5°, 1.7° at 1, 10, 100 m. Checked on the
    // default seed and two others; the terrain's own measurement agrees within 5 %.
    for seed in [1, 2, 3] {
        let terrain = Terrain::new(&TerrainSection { seed, ..TerrainSection::default() }).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(99);
        let own = terrain.roughness();
        for (b, (&l, &target)) in roughness::BASELINES_M.iter().zip(&roughness::PATHFINDER_RMS_SLOPE_DEG).enumerate() {
            let slope = measured_rms_slope_deg(&terrain, l, &mut rng);
            eprintln!(
                "seed {seed}: RMS slope at {l} m: {slope:.2}° (target {target}°, own {:.2}°)",
                own.rms_slope_deg[b]
            );
            assert!((slope / target - 1.0).abs() <= 0.25, "seed {seed}, {l} m: {slope}°");
            assert!((own.rms_slope_deg[b] / slope - 1.0).abs() <= 0.05);
        }
        eprintln!("seed {seed}: fitted Hurst exponent {:.3}", terrain.fitted_hurst());
        assert!((0.5..1.0).contains(&terrain.fitted_hurst()));
    }
}

#[test]
fn terrain_default_zone_has_its_crater_population_and_relief() {
    // Acceptance 3 is checked on the population (craters.rs); here the terrain uses it.
    let terrain = default_terrain();
    let population = craters::population(1, 1000.0, 200.0, MAX_CRATER_DIAMETER_M);
    assert_eq!(terrain.craters(), &population[..]);
    // A few tens of metres of relief (accepted: 10 to 100 m).
    let (lo, hi) = terrain.base_range_m();
    eprintln!("default zone relief: {:.1} m ({lo:.1} to {hi:.1})", hi - lo);
    assert!((10.0..100.0).contains(&(hi - lo)), "{lo} {hi}");
    let start = std::time::Instant::now();
    let _ = default_terrain();
    eprintln!("default terrain built in {:.0} ms", start.elapsed().as_secs_f64() * 1e3);
}

#[test]
fn a_small_box_reads_its_generation_cells_and_finds_what_a_full_scan_finds() {
    // The cell index of a tile must give the rocks, and their order, of a
    // scan over the whole tile.
    let t = default_terrain();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut found = 0;
    for k in 0..300 {
        let (x, y) = (rng.gen::<f64>() * 990.0, rng.gen::<f64>() * 990.0);
        // Boxes from a few centimetres to two tiles, some on cell and tile edges.
        let side = [0.05, 0.6, 2.5, 3.6, 7.0, 21.0][k % 6];
        let (x, y) = if k % 5 == 0 { ((x / 2.5).round() * 2.5, (y / 10.0).round() * 10.0) } else { (x, y) };
        let mut got = Vec::new();
        t.rocks_in(x, y, x + side, y + side, &mut got);
        let mut want = Vec::new();
        let mut tile = Vec::new();
        let span = |a: f64, b: f64| ((a / TILE_M).floor() as i64).max(0)..=((b / TILE_M).floor() as i64).min(99);
        for ty in span(y, y + side) {
            for tx in span(x, x + side) {
                tile.clear();
                RockTile::rocks_of(&t.rocks, &t.patches, (tx, ty), &mut tile);
                want.extend(tile.iter().filter(|r| r.x_m >= x && r.x_m < x + side && r.y_m >= y && r.y_m < y + side));
            }
        }
        assert_eq!(got, want, "box {k} at ({x}, {y}) of side {side}");
        found += got.len();
    }
    assert!(found > 1000, "{found}");
}

#[test]
fn a_camera_gets_every_rock_it_can_make_out_in_the_order_of_a_plain_query() {
    let t = default_terrain();
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let (mut kept, mut all) = (0, 0);
    for k in 0..60 {
        let (x, y) = (20.0 + rng.gen::<f64>() * 940.0, 20.0 + rng.gen::<f64>() * 940.0);
        let per_m = [0.05, 0.01, 0.2][k % 3];
        let (x0, y0) = (x - 18.75 + rng.gen::<f64>() * 10.0, y - 18.75);
        let (x1, y1) = (x0 + 37.5, y0 + 37.5);
        let mut plain = Vec::new();
        t.rocks_in(x0, y0, x1, y1, &mut plain);
        let mut seen = Vec::new();
        t.rocks_seen(x0, y0, x1, y1, Sight { eye: (x, y), per_m }, &mut seen);
        let visible = |r: &Rock| r.diameter_m >= per_m * (r.x_m - x).hypot(r.y_m - y);
        // The plain query's visible rocks, in its order, all in `seen`, and `seen` a subsequence of it.
        let mut rest = plain.iter();
        for r in &seen {
            assert!(rest.any(|p| p == r), "view {k}: a rock out of order or not in the box");
        }
        let want: Vec<&Rock> = plain.iter().filter(|r| visible(r)).collect();
        let got: Vec<&Rock> = seen.iter().filter(|r| visible(r)).collect();
        assert_eq!(got, want, "view {k}");
        kept += seen.len();
        all += plain.len();
    }
    assert!(kept * 3 < all, "the tiers should leave out most rocks: {kept} of {all}");
}

#[test]
fn terrain_is_deterministic_whatever_the_query_order() {
    // Acceptance 4: bit-for-bit equality, exact.
    let (a, b) = (default_terrain(), default_terrain());
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let points: Vec<(f64, f64)> = (0..2000).map(|_| (rng.gen::<f64>() * 1000.0, rng.gen::<f64>() * 1000.0)).collect();
    let boxes: Vec<[f64; 4]> = points[..40].iter().map(|&(x, y)| [x, y, x + 7.0, y + 13.0]).collect();
    let rocks = |t: &Terrain, order: &mut dyn Iterator<Item = &[f64; 4]>| {
        let mut all: Vec<(usize, Vec<Rock>)> = Vec::new();
        for bx in order {
            let mut out = Vec::new();
            t.rocks_in(bx[0], bx[1], bx[2], bx[3], &mut out);
            all.push((boxes.iter().position(|c| c == bx).unwrap(), out));
        }
        all.sort_by_key(|(k, _)| *k);
        all
    };
    let forward = rocks(&a, &mut boxes.iter());
    // Churn b's cache first, then query in reverse order.
    for &(x, y) in &points[..600] {
        let _ = b.height_m(x, y);
    }
    let backward = rocks(&b, &mut boxes.iter().rev());
    assert_eq!(forward, backward);
    assert!(forward.iter().map(|(_, r)| r.len()).sum::<usize>() > 1000);
    for &(x, y) in points.iter().rev() {
        assert_eq!(a.height_m(x, y).to_bits(), b.height_m(x, y).to_bits());
        assert_eq!(a.rocky(x, y), b.rocky(x, y));
    }
    let patch = a.surface(100.0, 100.0, 130.0, 120.0);
    for k in 0..500 {
        let (x, y) = (95.0 + f64::from(k % 25) * 1.47, 98.0 + f64::from(k / 25) * 1.21);
        assert_eq!(patch.height_m(x, y).to_bits(), a.height_m(x, y).to_bits());
    }
    let c = Terrain::new(&TerrainSection { seed: 2, ..TerrainSection::default() }).unwrap();
    let differ = points.iter().filter(|&&(x, y)| a.ground_height_m(x, y) != c.ground_height_m(x, y)).count();
    assert!(differ > 1990, "{differ}");
    let (mut ra, mut rc) = (Vec::new(), Vec::new());
    a.rocks_in(0.0, 0.0, 10.0, 10.0, &mut ra);
    c.rocks_in(0.0, 0.0, 10.0, 10.0, &mut rc);
    assert_ne!(ra, rc);
}

fn dem_config(path: &Path, json: &HeightJson, size_m: f64) -> TerrainSection {
    TerrainSection {
        dem: Some(path.to_owned()),
        size_m,
        cell_size_m: json.cell_m,
        height_scale_m: json.height_scale_m,
        height_offset_m: json.height_offset_m,
        craters_per_km2: 0.0,
        ..TerrainSection::default()
    }
}

#[test]
fn terrain_dem_round_trip_and_bad_dems() {
    // Acceptance 5: heights agree within one count (plus f32 rounding, 1e-4 m).
    let source = Terrain::new(&TerrainSection { size_m: 200.0, seed: 4, ..TerrainSection::default() }).unwrap();
    let dir = scratch_dir("dem");
    export(&source, &dir, (0.0, 0.0, 200.0, 200.0), 1.0).unwrap();
    let json: HeightJson = serde_json::from_str(&std::fs::read_to_string(dir.join("height.json")).unwrap()).unwrap();
    assert_eq!((json.width_px, json.height_px, json.origin_m), (201, 201, [0.0, 0.0]));
    let png_path = dir.join("height.png");
    let loaded = Terrain::new(&dem_config(&png_path, &json, 200.0)).unwrap();
    assert_eq!(loaded.dem(), Some(png_path.as_path()));
    let mut worst = 0.0f64;
    for j in 0..=200 {
        for i in 0..=200 {
            let (x, y) = (f64::from(i), f64::from(j));
            worst = worst.max((loaded.ground_height_m(x, y) - source.ground_height_m(x, y)).abs());
        }
    }
    assert!(worst <= json.height_scale_m + 1e-4, "worst {worst} m, count {} m", json.height_scale_m);
    for file in ["rocks.csv", "craters.csv"] {
        let text = std::fs::read_to_string(dir.join(file)).unwrap();
        assert!(text.starts_with("x_m,y_m,diameter_m,"), "{file}");
        assert!(text.lines().count() > 1, "{file}");
    }

    // The same counts as a binary PGM load to the same heights.
    let counts = dem::decode(&std::fs::read(&png_path).unwrap()).unwrap();
    let mut pgm = format!("P5\n{} {}\n65535\n", counts.width, counts.height).into_bytes();
    pgm.extend(counts.data.iter().flat_map(|c| c.to_be_bytes()));
    let pgm_path = dir.join("height.pgm");
    std::fs::write(&pgm_path, pgm).unwrap();
    let from_pgm = Terrain::new(&dem_config(&pgm_path, &json, 200.0)).unwrap();
    assert_eq!(from_pgm.ground_height_m(17.5, 33.25), loaded.ground_height_m(17.5, 33.25));

    // Bad DEMs: each error names the file, the field and the problem.
    let text_png = dir.join("notes.png");
    std::fs::write(&text_png, "not an image\n").unwrap();
    let eight_bit = dir.join("eight.png");
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, 201, 201);
    encoder.set_color(png::ColorType::Grayscale);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.write_header().unwrap().write_image_data(&vec![7u8; 201 * 201]).unwrap();
    std::fs::write(&eight_bit, bytes).unwrap();
    let cases = [
        (dir.join("missing.png"), 200.0, "cannot be read"),
        (text_png, 200.0, "neither a PNG nor"),
        (eight_bit, 200.0, "8-bit"),
        (png_path.clone(), 400.0, "201×201 pixels"),
    ];
    for (path, size_m, problem) in cases {
        let e = Terrain::new(&dem_config(&path, &json, size_m)).unwrap_err().to_string();
        assert!(e.contains(&path.display().to_string()) && e.contains("terrain.dem") && e.contains(problem), "{e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn terrain_crude_map_labels_slopes() {
    // Acceptance 6: 4-bit labels, ceil(cells/2) bytes, steep cells above flat ones.
    let terrain = default_terrain();
    let map = terrain.crude_map();
    assert_eq!((map.cols, map.rows), (200, 200));
    assert!(map.labels().iter().all(|&l| l <= 15));
    assert_eq!(map.encode().len(), (200 * 200usize).div_ceil(2));
    assert_eq!(CrudeMap::decode(200, 200, &map.encode()).as_ref(), Some(map));
    let (mut steep, mut flat) = (Vec::new(), Vec::new());
    for j in 0..200 {
        for i in 0..200 {
            let (x, y) = (f64::from(i) * 5.0 + 2.5, f64::from(j) * 5.0 + 2.5);
            let slope = terrain.slope_rad(x, y).to_degrees();
            let label = f64::from(map.label(x, y));
            if slope > 20.0 {
                steep.push(label);
            } else if slope < 3.0 && !terrain.rocky(x, y) {
                flat.push(label);
            }
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    eprintln!(
        "crude map: {} steep cells mean label {:.1}, {} flat {:.1}",
        steep.len(),
        mean(&steep),
        flat.len(),
        mean(&flat)
    );
    assert!(steep.len() > 20 && flat.len() > 1000);
    assert!(mean(&steep) > mean(&flat) + 5.0);
    assert!(mean(&flat) < 4.0);
}

#[test]
fn terrain_paper_zone_concentrates_500_m_in_steep_features() {
    // The paper's Fig. 9 zone: 450–650 m of elevation range, and at least 70 % of the
    // elevation change (the integral of |∇h|) on the ≤ 35 % of the area steeper than 20°.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../deploy/fleets/paper-zone.toml");
    let config = MissionConfig::from_file(&path).unwrap();
    let terrain = Terrain::new(&config.terrain).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (mut lo, mut hi, mut total, mut steep_change, mut steep_area) = (f64::MAX, f64::MIN, 0.0, 0.0, 0);
    let n = 40_000;
    for _ in 0..n {
        let (x, y) = (rng.gen::<f64>() * 1000.0, rng.gen::<f64>() * 1000.0);
        let h = terrain.ground_height_m(x, y);
        (lo, hi) = (lo.min(h), hi.max(h));
        let [gx, gy] = terrain.gradient(x, y);
        let g = gx.hypot(gy);
        total += g;
        if g.atan().to_degrees() > 20.0 {
            steep_change += g;
            steep_area += 1;
        }
    }
    let (share, area) = (steep_change / total, f64::from(steep_area) / f64::from(n));
    eprintln!(
        "paper zone: range {:.0} m, {:.0} % of the change on {:.0} % of the area",
        hi - lo,
        share * 100.0,
        area * 100.0
    );
    assert!((450.0..650.0).contains(&(hi - lo)), "{lo} {hi}");
    assert!(share >= 0.7 && area <= 0.35, "{share} {area}");
    assert!(terrain.craters().iter().any(|c| c.diameter_m > 200.0));
    let map = terrain.crude_map();
    assert!(map.labels().iter().filter(|&&l| l >= IMPASSABLE).count() > 1000);
}

#[test]
fn terrain_hillshade_is_lit_from_the_north_west() {
    // Pixels on slopes facing the sun are brighter: the correlation of luminance with
    // the Lambert factor of the ground's gradient exceeds 0.5 (the elevation tint
    // takes the rest of the variance).
    let terrain = Terrain::new(&TerrainSection { size_m: 300.0, ..TerrainSection::default() }).unwrap();
    let image = hillshade_rgb(&terrain, 300);
    assert_eq!((image.width, image.height, image.pixels.len()), (300, 300, 300 * 300 * 3));
    let sun = [-(0.5f64.sqrt()) * 0.5f64.sqrt(), 0.5, 0.5f64.sqrt()];
    let (mut lum, mut lit) = (Vec::new(), Vec::new());
    for r in (0..300).step_by(3) {
        for c in (0..300).step_by(3) {
            // The image's own footprint: pixel-centre differences one pixel (1 m) either side, heights ×3.
            let (x, y) = (f64::from(c) + 0.5, 300.0 - f64::from(r) - 0.5);
            let h = |dx: f64, dy: f64| terrain.ground_height_m(x + dx, y + dy);
            let (gx, gy) = (1.5 * (h(1.0, 0.0) - h(-1.0, 0.0)), 1.5 * (h(0.0, 1.0) - h(0.0, -1.0)));
            lit.push((-gx * sun[0] - gy * sun[1] + sun[2]) / (gx * gx + gy * gy + 1.0).sqrt());
            lum.push(image.get(c, r).iter().map(|&v| f64::from(v)).sum::<f64>());
        }
    }
    let n = lum.len() as f64;
    let (ml, mt) = (lum.iter().sum::<f64>() / n, lit.iter().sum::<f64>() / n);
    let cov: f64 = lum.iter().zip(&lit).map(|(a, b)| (a - ml) * (b - mt)).sum();
    let var = |v: &[f64], m: f64| v.iter().map(|a| (a - m).powi(2)).sum::<f64>();
    let r = cov / (var(&lum, ml) * var(&lit, mt)).sqrt();
    assert!(r > 0.5, "correlation {r}");
    assert!(hillshade_png(&terrain, 64).unwrap().starts_with(b"\x89PNG"));
}

#[test]
fn terrain_config_errors_name_the_field() {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<Terrain>();
    let e = Terrain::new(&TerrainSection { rock_k: 2.0, ..TerrainSection::default() }).unwrap_err().to_string();
    assert!(e.contains("terrain.rock_k") && e.contains("found 2"), "{e}");
    let e = Terrain::new(&TerrainSection { rocky_fraction: f64::NAN, ..TerrainSection::default() }).unwrap_err();
    assert!(e.to_string().contains("terrain.rocky_fraction"), "{e}");
}
