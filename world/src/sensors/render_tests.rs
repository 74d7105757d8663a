//! Tests of the renderer against the camera model's geometry.

use super::*;
use crate::sensors::scene::{FlatScene, ObjectKind, SceneObject};

const X0: f64 = 500.0;
const Y0: f64 = 500.0;
/// Ground gray level of the test scenes; objects are much brighter.
const GROUND: u8 = 100;
const BRIGHT: u8 = 250;

fn cache_at(x_m: f64, y_m: f64) -> SceneObject {
    SceneObject { x_m, y_m, radius_m: 0.15, height_m: 0.2, shade: BRIGHT, kind: ObjectKind::Cache }
}

fn stereo(renderer: &mut Renderer, scene: &dyn Scene, heading_rad: f64) -> Vec<u8> {
    let mut out = vec![0; 2 * renderer.model().image_len()];
    renderer.render_stereo(scene, X0, Y0, heading_rad, &mut out);
    out
}

fn pixel(image: &[u8], model: &CameraModel, row: usize, column: usize) -> u8 {
    image[row * model.width + column]
}

/// First and last column of `row` brighter than `threshold`.
fn bright_span(image: &[u8], model: &CameraModel, row: usize, threshold: u8) -> Option<(usize, usize)> {
    let line = &image[row * model.width..(row + 1) * model.width];
    let first = line.iter().position(|&p| p > threshold)?;
    let last = line.iter().rposition(|&p| p > threshold)?;
    Some((first, last))
}

/// Pixel columns whose centres lie on a continuous span.
fn predicted_columns(lo: f64, hi: f64) -> (f64, f64) {
    ((lo - 0.5).ceil(), (hi - 0.5).floor())
}

/// Rolling ground, speckled albedo, some rocks and a cache: a scene with texture everywhere.
struct HillyScene {
    objects: Vec<SceneObject>,
}

impl HillyScene {
    fn new() -> Self {
        let mut objects = vec![cache_at(X0 + 1.0, Y0 + 4.0)];
        for i in 0..40 {
            let a = f64::from(i) * 2.4;
            let d = 1.0 + f64::from(i) * 0.6;
            objects.push(SceneObject {
                x_m: X0 + d * a.sin(),
                y_m: Y0 + d * a.cos(),
                radius_m: 0.05 + 0.02 * f64::from(i % 7),
                height_m: 0.04 + 0.015 * f64::from(i % 5),
                shade: 60 + (i * 37 % 80) as u8,
                kind: ObjectKind::Rock,
            });
        }
        Self { objects }
    }
}

impl Scene for HillyScene {
    fn ground_height_m(&self, x_m: f64, y_m: f64) -> f64 {
        0.15 * (x_m * 0.9).sin() * (y_m * 0.7).cos() + 3.0 * (x_m * 0.04 + y_m * 0.03).sin()
    }

    fn ground_shade(&self, x_m: f64, y_m: f64) -> u8 {
        let (i, j) = ((x_m / 0.05).floor() as i64, (y_m / 0.05).floor() as i64);
        let hash = (i.wrapping_mul(73_856_093) ^ j.wrapping_mul(19_349_663)).rem_euclid(40);
        (80.0 + 30.0 * (x_m * 0.3).sin() + hash as f64) as u8
    }

    fn objects_near(&self, x_m: f64, y_m: f64, radius_m: f64, out: &mut Vec<SceneObject>) {
        FlatScene { height_m: 0.0, shade: 0, objects: self.objects.clone() }.objects_near(x_m, y_m, radius_m, out);
    }
}

#[test]
fn a_box_ahead_shows_the_predicted_disparity_and_width() {
    let model = CameraModel::stereo();
    let f = model.focal_px();
    let half_b = model.baseline_m / 2.0;
    for face_depth in [0.5, 1.0, 2.0] {
        let scene = FlatScene::new(0.0, GROUND).with(cache_at(X0, Y0 + face_depth + 0.15));
        let out = stereo(&mut Renderer::new(model), &scene, 0.0);
        let (left, right) = out.split_at(model.image_len());
        // A row through the middle of the front face (from 0 to 0.2 m up, the camera at 0.3 m).
        let row = model.row_of(-0.2, face_depth, 0.0) as usize;
        let (ll, lr) = bright_span(left, &model, row, 180).expect("box in the left image");
        let (rl, rr) = bright_span(right, &model, row, 180).expect("box in the right image");
        for ((lo, hi), offset, name) in [((ll, lr), -half_b, "left"), ((rl, rr), half_b, "right")] {
            let (plo, phi) = predicted_columns(
                model.column_of(-0.15 - offset, face_depth),
                model.column_of(0.15 - offset, face_depth),
            );
            assert!((lo as f64 - plo).abs() <= 1.0 && (hi as f64 - phi).abs() <= 1.0, "{name} at {face_depth} m");
        }
        let disparity = (ll + lr) as f64 / 2.0 - (rl + rr) as f64 / 2.0;
        assert!((disparity - model.disparity_px(face_depth)).abs() <= 1.0, "disparity {disparity} at {face_depth} m");
        let width = (lr - ll + 1) as f64;
        assert!((width - 0.3 * f / face_depth).abs() <= 1.0, "width {width} at {face_depth} m");
    }
}

#[test]
fn the_horizon_and_a_ground_edge_sit_where_pitch_and_mount_height_put_them() {
    /// Light ground up to `edge_y_m`, dark beyond.
    struct Edge {
        edge_y_m: f64,
    }
    impl Scene for Edge {
        fn ground_height_m(&self, _: f64, _: f64) -> f64 {
            0.0
        }
        fn ground_shade(&self, _: f64, y_m: f64) -> u8 {
            if y_m < self.edge_y_m {
                200
            } else {
                GROUND
            }
        }
        fn objects_near(&self, _: f64, _: f64, _: f64, _: &mut Vec<SceneObject>) {}
    }
    for (mount_height_m, pitch_deg) in [(0.3, 10.0), (0.5, 4.0), (0.2, 15.0)] {
        let model = CameraModel { mount_height_m, pitch_rad: f64::to_radians(pitch_deg), ..CameraModel::stereo() };
        let horizon = model.horizon_row(0.0);
        for distance_m in [1.0, 3.0] {
            let scene = Edge { edge_y_m: Y0 + distance_m };
            let mut renderer = Renderer::new(model);
            let out = stereo(&mut renderer, &scene, 0.0);
            let edge_row = model.row_of(-mount_height_m, distance_m, 0.0);
            // The ground's shade is a straight line from ring to ring, so a sharp edge between two
            // rings shows as a ramp over their rows: it is found within half that gap (or a row).
            let beyond = renderer.rings.iter().position(|r| r.depth_m > distance_m).expect("a ring beyond");
            let ring_row = |k: usize| model.row_of(-mount_height_m, renderer.rings[k].depth_m, 0.0);
            let tolerance = (0.5 * (ring_row(beyond - 1) - ring_row(beyond)) + 0.5).max(1.0);
            // Top to bottom: sky (bright), dark far ground, then the light near ground.
            let first_ground = |column| (0..model.height).find(|&r| pixel(&out, &model, r, column) < 140);
            for column in [0, 10, 128, 200, 255] {
                let row = first_ground(column).expect("ground") as f64;
                assert!((row - horizon).abs() <= 1.0, "horizon {row} vs {horizon}");
            }
            let centre = model.width / 2;
            let first_light = (first_ground(centre).expect("ground")..model.height)
                .find(|&r| pixel(&out, &model, r, centre) > 150)
                .expect("near ground");
            assert!(
                (first_light as f64 - edge_row).abs() <= tolerance,
                "edge {first_light} vs {edge_row} (within {tolerance:.2} rows)"
            );
        }
    }
}

#[test]
fn rendering_is_deterministic_and_allocation_free_after_the_first_frame() {
    let scene = HillyScene::new();
    let mut renderer = Renderer::new(CameraModel::stereo());
    let first = stereo(&mut renderer, &scene, 0.4);
    let buffers = |r: &Renderer| (r.rows.as_ptr() as usize, r.hits.as_ptr() as usize, r.objects.buffers());
    let before = buffers(&renderer);
    let mut out = vec![0; first.len()];
    renderer.render_stereo(&scene, X0, Y0, 0.4, &mut out);
    assert_eq!(buffers(&renderer), before, "a buffer was reallocated");
    assert_eq!(out, first);
    assert_eq!(stereo(&mut Renderer::new(CameraModel::stereo()), &scene, 0.4), first);
    assert_ne!(stereo(&mut renderer, &scene, 0.5), first);
}

#[test]
fn a_textured_scene_has_many_gray_levels() {
    let model = CameraModel::stereo();
    let out = stereo(&mut Renderer::new(model), &HillyScene::new(), 1.0);
    for image in out.chunks(model.image_len()) {
        let mut seen = [false; 256];
        for &p in image {
            seen[usize::from(p)] = true;
        }
        let levels = seen.iter().filter(|&&s| s).count();
        assert!(levels >= 32, "{levels} gray levels");
    }
}

#[test]
fn the_goal_camera_sees_large_what_the_wide_view_shows_small() {
    let distance_m = 6.0;
    let scene = FlatScene::new(0.0, GROUND).with(cache_at(X0, Y0 + distance_m + 0.15));
    let goal = CameraModel::goal();
    let mut image = vec![0; goal.image_len()];
    Renderer::new(goal).render_mono(&scene, X0, Y0, 0.0, &mut image);
    let row = goal.row_of(-0.2, distance_m, 0.0) as usize;
    let (lo, hi) = bright_span(&image, &goal, row, 180).expect("cache in the goal view");
    let goal_width = (hi - lo + 1) as f64;
    assert!((goal_width - 0.3 * goal.focal_px() / distance_m).abs() <= 1.0, "goal width {goal_width}");

    let wide = CameraModel::stereo();
    let out = stereo(&mut Renderer::new(wide), &scene, 0.0);
    let row = wide.row_of(-0.2, distance_m, 0.0) as usize;
    let (lo, hi) = bright_span(&out[..wide.image_len()], &wide, row, 180).expect("cache in the wide view");
    let wide_width = (hi - lo + 1) as f64;
    assert!(wide_width <= 4.0 && goal_width >= 4.0 * wide_width, "goal {goal_width} px, wide {wide_width} px");
}

#[test]
fn a_rock_in_front_hides_a_cache_behind_it() {
    let rock = SceneObject { x_m: X0, y_m: Y0 + 1.0, radius_m: 0.3, height_m: 0.5, shade: 40, kind: ObjectKind::Rock };
    let scene = FlatScene::new(0.0, GROUND).with(cache_at(X0, Y0 + 3.0)).with(rock);
    let model = CameraModel::stereo();
    let out = stereo(&mut Renderer::new(model), &scene, 0.0);
    let row = model.row_of(-0.2, 2.85, 0.0) as usize;
    assert_eq!(bright_span(&out[..model.image_len()], &model, row, 180), None, "cache seen through the rock");
    let visible = FlatScene::new(0.0, GROUND).with(cache_at(X0, Y0 + 3.0));
    let out = stereo(&mut Renderer::new(model), &visible, 0.0);
    assert!(bright_span(&out[..model.image_len()], &model, row, 180).is_some());
}

#[test]
fn a_hill_hides_what_lies_behind_it() {
    struct Ridge;
    impl Scene for Ridge {
        fn ground_height_m(&self, _: f64, y_m: f64) -> f64 {
            // A 1 m ridge 3 m ahead.
            (1.0 - (y_m - Y0 - 3.0).abs()).max(0.0)
        }
        fn ground_shade(&self, _: f64, _: f64) -> u8 {
            GROUND
        }
        fn objects_near(&self, x_m: f64, y_m: f64, radius_m: f64, out: &mut Vec<SceneObject>) {
            FlatScene::new(0.0, 0).with(cache_at(X0, Y0 + 6.0)).objects_near(x_m, y_m, radius_m, out);
        }
    }
    let model = CameraModel::stereo();
    let out = stereo(&mut Renderer::new(model), &Ridge, 0.0);
    let left = &out[..model.image_len()];
    assert!((0..model.height).all(|r| bright_span(left, &model, r, 240).is_none()), "cache seen through the ridge");
}

#[test]
fn a_wall_ahead_fills_the_whole_view() {
    struct Wall;
    impl Scene for Wall {
        fn ground_height_m(&self, _: f64, y_m: f64) -> f64 {
            // Rising 20 m per metre from 1 m ahead.
            20.0 * (y_m - Y0 - 1.0).max(0.0)
        }
        fn ground_shade(&self, _: f64, _: f64) -> u8 {
            // Lit at most 1.5 times as it faces the camera: still darker than any sky.
            60
        }
        fn objects_near(&self, x_m: f64, y_m: f64, radius_m: f64, out: &mut Vec<SceneObject>) {
            FlatScene::new(0.0, 0).with(cache_at(X0, Y0 + 3.0)).objects_near(x_m, y_m, radius_m, out);
        }
    }
    for model in [CameraModel::stereo(), CameraModel::goal()] {
        let mut out = vec![0; model.image_len()];
        Renderer::new(model).render_mono(&Wall, X0, Y0, 0.0, &mut out);
        let centre = model.width / 2;
        assert!((0..model.height).all(|r| pixel(&out, &model, r, centre) < 140), "sky above a wall");
    }
}

#[test]
#[ignore = "timing: run with --ignored --nocapture in a release build"]
fn stereo_render_time() {
    let flat = FlatScene::new(0.0, GROUND).with(cache_at(X0, Y0 + 4.0));
    let hilly = HillyScene::new();
    for model in [CameraModel::stereo(), CameraModel::goal()] {
        let mut renderer = Renderer::new(model);
        let frame_len = if model.baseline_m > 0.0 { 2 * model.image_len() } else { model.image_len() };
        let mut out = vec![0; frame_len];
        for (name, scene) in [("flat", &flat as &dyn Scene), ("hilly", &hilly)] {
            // Best of 30 batches of 100 frames: the cores are shared, the minimum is the renderer's own cost.
            let mut best = f64::INFINITY;
            for batch in 0..30 {
                let start = std::time::Instant::now();
                for i in 0..100 {
                    let heading = f64::from(batch * 100 + i) * 0.003;
                    if model.baseline_m > 0.0 {
                        renderer.render_stereo(scene, X0, Y0, heading, &mut out);
                    } else {
                        renderer.render_mono(scene, X0, Y0, heading, &mut out);
                    }
                }
                best = best.min(start.elapsed().as_secs_f64() * 1e4);
            }
            println!(
                "{}×{} {:.0}° {name}: {best:.1} µs per frame (best batch), {} ground samples, {} rings",
                model.width,
                model.height,
                model.hfov_rad.to_degrees(),
                renderer.ground_samples_per_frame(),
                renderer.rings.len()
            );
        }
    }
}

#[test]
#[ignore = "writes the test scenes' images to $BISMARC_RENDER_DUMP for a look"]
fn dump_images() {
    let Some(dir) = std::env::var_os("BISMARC_RENDER_DUMP") else { return };
    let dir = std::path::PathBuf::from(dir);
    let model = CameraModel::stereo();
    let scenes: [(&str, &dyn Scene); 2] =
        [("flat", &FlatScene::new(0.0, GROUND).with(cache_at(X0, Y0 + 1.15))), ("hilly", &HillyScene::new())];
    for (name, scene) in scenes {
        let out = stereo(&mut Renderer::new(model), scene, 1.0);
        let file = std::fs::File::create(dir.join(format!("{name}.png"))).expect("create");
        let mut encoder = png::Encoder::new(file, model.width as u32, 2 * model.height as u32);
        encoder.set_color(png::ColorType::Grayscale);
        encoder.write_header().expect("header").write_image_data(&out).expect("write");
    }
}
