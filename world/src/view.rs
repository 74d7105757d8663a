//! What a rover's cameras see: the terrain and the world's objects as a
//! [`Scene`] for the renderer, and the cameras of one rover.

use crate::sensors::{CameraModel, ObjectKind, Renderer, Scene, SceneObject};
use crate::terrain::{Rock, Sight, Terrain};

/// Rocks farther than this are left out of a view.
const ROCK_RANGE_M: f64 = 25.0;
/// Rocks smaller than this are left out of a view.
const MIN_ROCK_DIAMETER_M: f64 = 0.15;
/// A rock is drawn when it spans at least this many radians: 3 pixels at the centre of the 130° camera
/// (f ≈ 60 px). Smaller ones are specks stereo cannot match, and each costs the renderer a cut per column.
const MIN_ROCK_ANGLE_RAD: f64 = 0.05;

/// The terrain plus the objects standing on it, seen from one place.
pub struct WorldScene<'a> {
    terrain: &'a Terrain,
    objects: Vec<SceneObject>,
}

impl<'a> WorldScene<'a> {
    /// The scene a camera at (x, y) looking along `heading_rad` sees: the
    /// rocks ahead of it, big enough to span three pixels, within
    /// [`ROCK_RANGE_M`], and `others`.
    pub fn around(
        terrain: &'a Terrain,
        x_m: f64,
        y_m: f64,
        heading_rad: f64,
        others: &[SceneObject],
        rocks: &mut Vec<Rock>,
    ) -> Self {
        rocks.clear();
        // Only the half-plane ahead (the camera sees 130°): fetch a box around it.
        let (sin, cos) = heading_rad.sin_cos();
        let (cx, cy) = (x_m + sin * ROCK_RANGE_M / 2.0, y_m + cos * ROCK_RANGE_M / 2.0);
        let half = ROCK_RANGE_M * 0.75;
        let sight = Sight { eye: (x_m, y_m), per_m: MIN_ROCK_ANGLE_RAD };
        terrain.rocks_seen(cx - half, cy - half, cx + half, cy + half, sight, rocks);
        let mut objects: Vec<SceneObject> = rocks
            .iter()
            .filter(|r| {
                let (dx, dy) = (r.x_m - x_m, r.y_m - y_m);
                let ahead = dx * sin + dy * cos;
                if r.diameter_m < MIN_ROCK_DIAMETER_M || ahead <= -r.diameter_m {
                    return false;
                }
                // Most rocks are too small for their distance: a squared test
                // with a margin rejects them before the exact `hypot` (which
                // decides, as it always has, for the rest).
                let reach = ROCK_RANGE_M.min(r.diameter_m / MIN_ROCK_ANGLE_RAD) * (1.0 + 1e-9);
                if dx * dx + dy * dy > reach * reach {
                    return false;
                }
                let d = dx.hypot(dy);
                d <= ROCK_RANGE_M && r.diameter_m >= MIN_ROCK_ANGLE_RAD * d
            })
            .map(|r| SceneObject {
                x_m: r.x_m,
                y_m: r.y_m,
                radius_m: r.diameter_m / 2.0,
                height_m: r.height_m,
                shade: 70 + ((r.x_m * 13.7 + r.y_m * 7.1).fract().abs() * 50.0) as u8,
                kind: ObjectKind::Rock,
            })
            .collect();
        objects.extend_from_slice(others);
        Self { terrain, objects }
    }
}

impl WorldScene<'_> {
    /// How many objects the view holds.
    pub fn object_count(&self) -> usize {
        self.objects.len()
    }
}

impl Scene for WorldScene<'_> {
    fn ground_height_m(&self, x_m: f64, y_m: f64) -> f64 {
        self.terrain.ground_height_m(x_m, y_m)
    }

    fn ground_shade(&self, x_m: f64, y_m: f64) -> u8 {
        shade(self.terrain.rocky(x_m, y_m), self.terrain.ground_height_m(x_m, y_m))
    }

    fn ground_line(&self, x_m: f64, y_m: f64, step_x_m: f64, step_y_m: f64, heights_m: &mut [f64], shades: &mut [u8]) {
        // The rocky flags land in `shades`, then become the shades.
        self.terrain.render_line(x_m, y_m, step_x_m, step_y_m, heights_m, shades);
        for (s, &h) in shades.iter_mut().zip(heights_m.iter()) {
            *s = shade(*s != 0, h);
        }
    }

    fn objects_near(&self, x_m: f64, y_m: f64, radius_m: f64, out: &mut Vec<SceneObject>) {
        let r2 = radius_m * radius_m;
        out.extend(self.objects.iter().filter(|o| (o.x_m - x_m).powi(2) + (o.y_m - y_m).powi(2) <= r2));
    }
}

/// Ground gray: sand lighter than rocky patches, both lighter than the
/// rocks (70–120), with a faint texture from the height.
///
/// Why this bright and this faint: the wavelet level sees edges, and the
/// edge that matters is a rock's outline against the ground. With sand at
/// 150 and a sawtooth of ±18 gray levels, the texture's contour bands were as
/// strong in the details as the rocks; sand at 200, rocky ground at 160 and
/// ±6 raised the FSOFM's held-out recall from 0.57 to 0.67 (`bismarc train
/// --pairs 500 --seed 11`, the same labels).
fn shade(rocky: bool, height_m: f64) -> u8 {
    let base = if rocky { 160.0 } else { 200.0 };
    // The fractional part, in [0, 1) below the datum too (`f64::fract` is a
    // libm call without SSE4.1, and keeps the sign: it made the ground below
    // the datum 36 levels darker than above).
    let scaled = height_m * 9.1;
    let mut t = scaled - scaled as i64 as f64;
    if t < 0.0 {
        t += 1.0;
    }
    let texture = (t - 0.5) * 12.0;
    (base + texture).clamp(0.0, 255.0) as u8
}

/// One rover's cameras with their image buffers, allocated once.
pub struct Cameras {
    stereo: Renderer,
    goal: Renderer,
    pub stereo_image: Vec<u8>,
    pub goal_image: Vec<u8>,
    pub stereo_model: CameraModel,
    pub goal_model: CameraModel,
    rocks: Vec<Rock>,
    /// What the images now show, for [`Self::render_if_changed`]: the pose,
    /// the objects besides the rocks within the cameras' reach, and whether
    /// the goal image is of it too.
    shown: Option<(f64, f64, f64, bool)>,
    shown_others: Vec<SceneObject>,
    within_reach: Vec<SceneObject>,
}

impl Default for Cameras {
    fn default() -> Self {
        Self::new(&protocol::config::RoverSection::default())
    }
}

impl Cameras {
    /// The cameras of a rover configured by `rover` (fields of view).
    pub fn new(rover: &protocol::config::RoverSection) -> Self {
        let stereo_model = CameraModel { hfov_rad: rover.camera_fov_deg.to_radians(), ..CameraModel::stereo() };
        let goal_model = CameraModel { hfov_rad: rover.goal_camera_fov_deg.to_radians(), ..CameraModel::goal() };
        Self {
            stereo: Renderer::new(stereo_model),
            goal: Renderer::new(goal_model),
            stereo_image: vec![0; 2 * stereo_model.width * stereo_model.height],
            goal_image: vec![0; goal_model.width * goal_model.height],
            stereo_model,
            goal_model,
            rocks: Vec::with_capacity(4096),
            shown: None,
            shown_others: Vec::new(),
            within_reach: Vec::new(),
        }
    }

    /// Renders the stereo pair, and the goal camera when `goal`, from a pose.
    pub fn render(
        &mut self,
        terrain: &Terrain,
        x_m: f64,
        y_m: f64,
        heading_rad: f64,
        others: &[SceneObject],
        goal: bool,
    ) {
        let scene = WorldScene::around(terrain, x_m, y_m, heading_rad, others, &mut self.rocks);
        self.stereo.render_stereo(&scene, x_m, y_m, heading_rad, &mut self.stereo_image);
        if goal {
            self.goal.render_mono(&scene, x_m, y_m, heading_rad, &mut self.goal_image);
        }
        self.shown = None;
    }

    /// [`Self::render`] on the one `terrain` these cameras always look at,
    /// skipped when the pose and the other objects within the cameras' reach
    /// are those of the images already held. Why: a rendering is a pure
    /// function of them (no noise, a fixed light, nothing drawn beyond
    /// `max_range_m`), and a rover held by a rock or turning on the spot asks
    /// for the same view again and again (about 40 % of a mission's looks)
    /// while its teammates drive about elsewhere.
    pub fn render_if_changed(
        &mut self,
        terrain: &Terrain,
        x_m: f64,
        y_m: f64,
        heading_rad: f64,
        others: &[SceneObject],
        goal: bool,
    ) {
        // The renderer fetches objects by the same test with the cameras' range; a
        // hair more here only ever renders again.
        let reach = self.stereo_model.max_range_m.max(self.goal_model.max_range_m) * 1.001;
        let near = |o: &&SceneObject| (o.x_m - x_m).powi(2) + (o.y_m - y_m).powi(2) <= reach * reach;
        self.within_reach.clear();
        self.within_reach.extend(others.iter().filter(near));
        let unchanged = self.shown.is_some_and(|(x, y, h, g)| {
            x == x_m && y == y_m && h == heading_rad && (g || !goal) && self.shown_others == self.within_reach
        });
        if unchanged {
            return;
        }
        self.render(terrain, x_m, y_m, heading_rad, others, goal);
        self.shown = Some((x_m, y_m, heading_rad, goal));
        std::mem::swap(&mut self.shown_others, &mut self.within_reach);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// This thread's CPU time, nanoseconds: the machine is shared, and wall time counts the others' turns.
    #[allow(unsafe_code)]
    fn thread_cpu_ns() -> u64 {
        let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
        // SAFETY: `ts` is a valid, writable timespec for the call's duration.
        let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &raw mut ts) };
        assert_eq!(rc, 0, "clock_gettime");
        ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
    }

    /// CPU µs per stereo pair and per goal image at the bench's poses (`bismarc bench --only render`), best
    /// of `BISMARC_ROUNDS` rounds (30). With `BISMARC_RENDER_REF=<file>` the stereo frames are written to the
    /// file if it does not exist, else compared with it (how many pixels differ, and by how much at most).
    #[test]
    #[ignore = "timing: run with --ignored --nocapture in a release build"]
    fn bench_poses_cpu_time() {
        let config = protocol::config::MissionConfig::default();
        let terrain = Terrain::new(&config.terrain).expect("default terrain");
        let size = terrain.size_m();
        let poses: Vec<(f64, f64, f64)> = (0..40)
            .map(|k| {
                let f = f64::from(k);
                (size * (0.2 + 0.6 * (f * 0.37).fract()), size * (0.2 + 0.6 * (f * 0.61).fract()), f * 0.7)
            })
            .collect();
        let mut rocks = Vec::new();
        let scenes: Vec<WorldScene<'_>> =
            poses.iter().map(|&(x, y, h)| WorldScene::around(&terrain, x, y, h, &[], &mut rocks)).collect();
        let objects: usize = scenes.iter().map(WorldScene::object_count).sum();
        let (stereo_model, goal_model) = (CameraModel::stereo(), CameraModel::goal());
        let mut stereo = Renderer::new(stereo_model);
        let mut goal = Renderer::new(goal_model);
        let mut frames = vec![0u8; poses.len() * 2 * stereo_model.image_len()];
        let mut goal_out = vec![0u8; goal_model.image_len()];
        let rounds: usize = std::env::var("BISMARC_ROUNDS").ok().and_then(|s| s.parse().ok()).unwrap_or(30);
        // BISMARC_STEREO_ONLY: leave the goal camera out (for a profile of the pair alone).
        let stereo_only = std::env::var_os("BISMARC_STEREO_ONLY").is_some();
        let (mut best_stereo, mut best_goal) = (f64::INFINITY, f64::INFINITY);
        let mut all = Vec::new();
        for _ in 0..=rounds {
            let t0 = thread_cpu_ns();
            for (frame, (scene, &(x, y, h))) in
                frames.chunks_exact_mut(2 * stereo_model.image_len()).zip(scenes.iter().zip(&poses))
            {
                stereo.render_stereo(scene, x, y, h, frame);
            }
            let t1 = thread_cpu_ns();
            for (scene, &(x, y, h)) in scenes.iter().zip(&poses).take(if stereo_only { 0 } else { poses.len() }) {
                goal.render_mono(scene, x, y, h, &mut goal_out);
            }
            let t2 = thread_cpu_ns();
            let per = |a: u64, b: u64| (b - a) as f64 / 1e3 / poses.len() as f64;
            all.push(per(t0, t1));
            best_stereo = best_stereo.min(per(t0, t1));
            best_goal = best_goal.min(per(t1, t2));
        }
        all.sort_by(f64::total_cmp);
        println!(
            "stereo pair: {best_stereo:.1} µs CPU (best of {rounds}), median {:.1}; goal camera {best_goal:.1} µs; \
             {:.0} objects per view",
            all[all.len() / 2],
            objects as f64 / poses.len() as f64
        );
        if let Some(path) = std::env::var_os("BISMARC_RENDER_REF") {
            if let Ok(reference) = std::fs::read(&path) {
                assert_eq!(reference.len(), frames.len(), "reference of another size");
                let diffs: Vec<u8> = reference.iter().zip(&frames).map(|(a, b)| a.abs_diff(*b)).collect();
                let changed = diffs.iter().filter(|&&d| d > 0).count();
                let large = diffs.iter().filter(|&&d| d > 8).count();
                let max = diffs.iter().copied().max().unwrap_or(0);
                println!(
                    "vs reference: {changed} of {} pixels differ ({:.3} %), {large} by more than 8, at most {max}",
                    frames.len(),
                    100.0 * changed as f64 / frames.len() as f64
                );
            } else {
                std::fs::write(&path, &frames).expect("write the reference");
            }
        }
    }

    #[test]
    fn a_render_skipped_as_unchanged_holds_what_a_fresh_render_draws() {
        let terrain = Terrain::new(&protocol::config::TerrainSection::default()).expect("default terrain");
        let cache =
            SceneObject { x_m: 503.0, y_m: 507.0, radius_m: 0.15, height_m: 0.3, shade: 235, kind: ObjectKind::Cache };
        let fresh = |x: f64, others: &[SceneObject], goal: bool| {
            let mut c = Cameras::default();
            c.render(&terrain, x, 500.0, 0.3, others, goal);
            (c.stereo_image, c.goal_image)
        };
        let mut cams = Cameras::default();
        let rover =
            |x_m, y_m| SceneObject { x_m, y_m, radius_m: 0.3, height_m: 0.35, shade: 200, kind: ObjectKind::Rover };
        // A teammate 150 m off (out of reach: nothing to draw again), then one 4 m ahead.
        let (far, ahead) =
            ([cache, rover(650.0, 500.0)], [cache, rover(500.5 + 4.0 * 0.3f64.sin(), 500.0 + 4.0 * 0.3f64.cos())]);
        // Pose, then objects, then the goal camera change; then nothing does.
        let steps: [(f64, &[SceneObject], bool); 7] = [
            (500.0, &[], false),
            (500.5, &[], false),
            (500.5, &[cache], false),
            (500.5, &[cache], true),
            (500.5, &[cache], false),
            (500.5, &far, false),
            (500.5, &ahead, false),
        ];
        for (k, &(x, others, goal)) in steps.iter().enumerate() {
            cams.render_if_changed(&terrain, x, 500.0, 0.3, others, goal);
            let (stereo, goal_image) = fresh(x, others, true);
            assert!(cams.stereo_image == stereo, "step {k}: the stereo pair is stale");
            // Steps 4 and 5 are skipped: the goal image of step 3 still holds.
            if goal || k == 4 || k == 5 {
                assert!(cams.goal_image == goal_image, "step {k}: the goal image is stale");
            }
        }
        let (a, _) = fresh(500.0, &[], false);
        assert!(a != cams.stereo_image, "the steps should change the view");
    }
}
