//! The camera renderer: a heightfield column renderer ("voxel space") with
//! upright objects and a sky.
//!
//! Per frame the ground is sampled once into a cache shared by both cameras
//! of the pair: rings of growing forward depth Z (each a few pixels of
//! screen height apart), and on each ring one sample per image column of the
//! pair's centre (every few columns close by, where columns are millimetres
//! apart). A camera 2.5 cm to the side sees, in its column u at depth Z, the
//! point the centre sees at column u ∓ f·B/(2Z): the same ring, shifted by
//! half the disparity, so each camera reads the cache with one fractional
//! shift per ring and the stereo geometry stays exact.
//!
//! Each column is then marched front to back with a y-buffer (the highest
//! row filled so far; [`march`](super::march) advances all columns a ring at
//! a time, the ground a block of 16 columns at once, drawing row-major
//! straight into the delivered image): a ring fills the rows between its
//! projection and the y-buffer,
//! shading interpolated from the previous ring; objects cut by the column
//! are drawn when the march reaches their entry depth; the march stops once
//! no later ring or object can rise above the y-buffers; the rest down to
//! the horizon is haze, and above it is sky.
//!
//! A stereo pair marches its near rings per camera, then the far rings
//! (from 6 m, where the disparity is under half a pixel) once from the
//! pair's centre, wherever either camera's columns are still open, and each
//! camera copies that far field above its own y-buffers: the far march and
//! the far objects' cuts are done once instead of twice.
//!
//! Cost: the scene is asked for [`Renderer::ground_samples_per_frame`] ground
//! points per frame (about 3,900 for the stereo pair in 29 rings), one
//! [`Scene::ground_line`] call per ring. Rings are 17 % apart close by (12 px
//! of flat ground at the bottom row, 3 px at 1 m, 1 px from 3 m on), and
//! sparser where flat ground moves less than a row between rings or the
//! disparity is a fraction of a pixel; close rings sample a point every 6 cm
//! of ground, far rings every other column. The ground's relief and texture
//! come from the 1 m render grid: rings 12 % or 8 % apart drew the same
//! pictures (no visible difference at the `bismarc view` poses) for a fifth
//! and a half more time; what closer rings do draw better is a sharp shade
//! edge (a rocky patch's border), which rings blend over their gap.

use super::camera::{CameraModel, ViewPose};
use super::march::{
    copy_open, finish, finish_objects, first_row, march, march_rings, max, max_by_lanes, min, Columns, Ground, Image,
    Step,
};
use super::objects::ObjectIndex;
use super::scene::Scene;
use super::shapes::{Basis, Hit, Optics, Ray, Rays};

/// Ring spacing: each ring is (1 + this / f) times as far as the previous
/// one, within 2.5–17 % (17 % for the stereo pair, 2.75 % for the long goal
/// camera), so relief of slope s moves about s × this many rows from ring to
/// ring.
const RING_SPACING_PX: f64 = 10.0;
/// Ground detail worth sampling laterally, metres: closer rings sample every few columns.
/// The ground's shading varies over the 1 m render grid (its texture bands are tens of
/// centimetres wide), so 6 cm loses nothing a 2 cm spacing showed.
const GROUND_DETAIL_M: f64 = 0.06;
/// Where a column is this wide on the ground, metres, the rings grow three times
/// as fast: the stereo disparity is a fraction of a pixel there (0.5 px at 6 m
/// for the pair), and flat ground moves a fraction of a row from ring to ring.
const FAR_COLUMN_M: f64 = 0.1;
/// Where a column is this wide, metres, rings sample every other column (every
/// fourth where twice as wide): the render grid's 1 m cells vary little over two.
const FAR_STRIDE_COLUMN_M: f64 = 0.2;
/// Ground and objects this far away are drawn at half their brightness.
const HAZE_HALF_M: f32 = 40.0;
/// Brightening of ground rising away from the camera, per unit of slope.
const SLOPE_GAIN: f32 = 0.8;
/// Sky gray levels: at the horizon (dust glow) and high up.
const SKY_HORIZON: f32 = 225.0;
const SKY_HIGH: f32 = 150.0;
/// Angle above the horizon over which the glow fades, radians.
const SKY_GLOW_RAD: f32 = 0.35;

/// One depth the ground is sampled at.
#[derive(Clone, Copy, Debug)]
struct Ring {
    depth_m: f64,
    /// Focal length over depth: rows per metre of rise.
    rows_per_m: f32,
    haze: f32,
    /// Sample every `stride`-th cache column, interpolate between.
    stride: usize,
    /// Cache columns either camera of the pair reads at this depth.
    first_column: usize,
    last_column: usize,
}

/// Renders a camera model's images. It holds every buffer it needs, so a
/// frame allocates nothing once the object buffers have grown to the scene's.
#[derive(Debug)]
pub struct Renderer {
    model: CameraModel,
    focal_px: f64,
    /// Extra cache columns on each side, for the stereo shift.
    margin: usize,
    cache_columns: usize,
    rings: Vec<Ring>,
    /// Per image column: its ray, t = (u + 0.5 − W/2) / f lateral over depth.
    rays: Rays,
    /// Per ring and cache column: screen row of the ground, and its lit shade.
    rows: Vec<f32>,
    shades: Vec<f32>,
    /// One ring's ground heights relative to the optical centre, and the previous ring's (for slopes).
    ring_heights: Vec<f32>,
    behind_heights: Vec<f32>,
    /// One ring's samples as the scene returns them.
    line_heights: Vec<f64>,
    line_shades: Vec<u8>,
    /// `reach[k]`: the first pixel row any ring from k on can fill (`i32::MAX` past the end).
    reach: Vec<i32>,
    steps: Vec<Step>,
    /// A pair draws rings from this one on once, from its centre, for both cameras (`rings.len()` for
    /// a single camera): their disparity is under half a pixel (0.5 px at 6 m for the pair).
    far_ring: usize,
    /// The centre camera's steps over those rings, its march state and its far field's pixels
    /// (row-major); the right camera's march state (the left one's is `columns_state`).
    far_steps: Vec<Step>,
    far_state: Columns,
    far_pixels: Vec<u8>,
    right_state: Columns,
    objects: ObjectIndex,
    /// This frame's object hits, column by column, where each column's end, and the march state.
    hits: Vec<Hit>,
    hit_ends: Vec<usize>,
    columns_state: Columns,
    sky: Vec<u8>,
    /// The horizon row `sky` was painted for (NaN before the first frame): it changes with the pitch only.
    sky_horizon_row: f32,
}

/// What one frame shares between the cameras of the pair.
#[derive(Clone, Copy, Debug)]
struct Frame {
    basis: Basis,
    optics: Optics,
}

impl Renderer {
    pub fn new(model: CameraModel) -> Self {
        let focal_px = model.focal_px();
        let below_horizon = (model.height as f64 - model.horizon_row(0.0)).max(1.0);
        // 0.8 of the nearest flat ground the bottom row sees: some margin for ground rising ahead.
        let first_depth = (0.8 * model.mount_height_m * focal_px / below_horizon).max(0.05);
        let spacing = (RING_SPACING_PX / focal_px).clamp(0.025, 0.17);
        let margin = (0.5 * model.baseline_m * focal_px / first_depth).ceil() as usize + 2;
        let mut rings = Vec::new();
        let mut depth_m = first_depth;
        loop {
            let depth = depth_m.min(model.max_range_m);
            let per_column_m = depth / focal_px;
            let half_shift = 0.5 * model.baseline_m * focal_px / depth;
            let stride = if per_column_m >= 2.0 * FAR_STRIDE_COLUMN_M {
                4
            } else if per_column_m >= FAR_STRIDE_COLUMN_M {
                2
            } else {
                1 << ((GROUND_DETAIL_M / per_column_m) as usize).clamp(1, 8).ilog2()
            };
            let first_column = (margin as f64 - half_shift).floor().max(0.0) as usize;
            let last_needed = ((model.width + margin) as f64 + half_shift + 1.0).ceil() as usize;
            rings.push(Ring {
                depth_m: depth,
                rows_per_m: (focal_px / depth) as f32,
                haze: 1.0 / (1.0 + depth as f32 / HAZE_HALF_M),
                stride,
                first_column,
                last_column: first_column + (last_needed - first_column).div_ceil(stride) * stride,
            });
            if depth >= model.max_range_m {
                break;
            }
            // Rings closer than one row of flat ground apart only serve relief:
            // there the spacing grows to that row, up to twice the near one.
            let one_row = depth / (model.mount_height_m * focal_px);
            let spacing =
                if per_column_m >= FAR_COLUMN_M { 3.0 * spacing } else { one_row.clamp(spacing, 2.0 * spacing) };
            depth_m *= 1.0 + spacing;
        }
        let cache_columns = rings.iter().map(|r| r.last_column + 1).max().unwrap_or(0);
        let far_ring = if model.baseline_m > 0.0 {
            rings.iter().position(|r| r.depth_m / focal_px >= FAR_COLUMN_M).unwrap_or(rings.len()).max(1)
        } else {
            rings.len()
        };
        let half_width = model.width as f64 / 2.0;
        let rays: Vec<Ray> =
            (0..model.width).map(|u| Ray::new(((u as f64 + 0.5 - half_width) / focal_px) as f32)).collect();
        let n = rings.len();
        Self {
            model,
            focal_px,
            margin,
            cache_columns,
            rays: Rays::new(&rays),
            rows: vec![0.0; n * cache_columns],
            shades: vec![0.0; n * cache_columns],
            ring_heights: vec![0.0; cache_columns],
            behind_heights: vec![0.0; cache_columns],
            line_heights: vec![0.0; cache_columns],
            line_shades: vec![0; cache_columns],
            reach: vec![i32::MAX; n + 1],
            steps: vec![Step::default(); n],
            far_ring,
            far_steps: vec![Step::default(); n - far_ring.min(n)],
            far_state: Columns::new(model.width),
            far_pixels: vec![0; model.width * model.height],
            right_state: Columns::new(model.width),
            rings,
            objects: ObjectIndex::new(model.width),
            hits: Vec::new(),
            hit_ends: vec![0; model.width],
            columns_state: Columns::new(model.width),
            sky: vec![0; model.height],
            sky_horizon_row: f32::NAN,
        }
    }

    pub fn model(&self) -> &CameraModel {
        &self.model
    }

    /// Ground samples (scene calls) per frame, for budgeting the scene's cost.
    pub fn ground_samples_per_frame(&self) -> usize {
        self.rings.iter().map(|r| (r.last_column - r.first_column) / r.stride + 1).sum()
    }

    /// Renders left then right image into `out` (2 × width × height bytes), row-major, row 0 = top.
    /// Allocation-free after the first call.
    pub fn render_stereo(&mut self, scene: &dyn Scene, x_m: f64, y_m: f64, heading_rad: f64, out: &mut [u8]) {
        self.render_stereo_at(scene, &ViewPose::level(x_m, y_m, heading_rad), out);
    }

    /// Renders the single camera on the rover's centre line into `out` (width × height bytes).
    pub fn render_mono(&mut self, scene: &dyn Scene, x_m: f64, y_m: f64, heading_rad: f64, out: &mut [u8]) {
        self.render_mono_at(scene, &ViewPose::level(x_m, y_m, heading_rad), out);
    }

    /// [`Self::render_stereo`] with the body pitched on the terrain.
    pub fn render_stereo_at(&mut self, scene: &dyn Scene, pose: &ViewPose, out: &mut [u8]) {
        let len = self.model.image_len();
        assert_eq!(out.len(), 2 * len, "a stereo frame is two {}×{} images", self.model.width, self.model.height);
        let half_baseline = (0.5 * self.model.baseline_m) as f32;
        let frame = self.prepare(scene, pose);
        let (left, right) = out.split_at_mut(len);
        if self.far_ring < self.rings.len() {
            self.draw_pair(&frame, half_baseline, left, right);
        } else {
            self.draw(&frame, -half_baseline, left);
            self.draw(&frame, half_baseline, right);
        }
    }

    /// [`Self::render_mono`] with the body pitched on the terrain.
    pub fn render_mono_at(&mut self, scene: &dyn Scene, pose: &ViewPose, out: &mut [u8]) {
        assert_eq!(out.len(), self.model.image_len(), "a {}×{} image", self.model.width, self.model.height);
        let frame = self.prepare(scene, pose);
        self.draw(&frame, 0.0, out);
    }

    /// Samples the ground, places the objects and paints the sky for one pose.
    fn prepare(&mut self, scene: &dyn Scene, pose: &ViewPose) -> Frame {
        let camera_height_m = scene.ground_height_m(pose.x_m, pose.y_m) + self.model.mount_height_m;
        let basis = Basis::from_heading(pose.heading_rad);
        let optics = Optics {
            focal_px: self.focal_px as f32,
            horizon_row: self.model.horizon_row(pose.body_pitch_rad) as f32,
            haze_half_m: HAZE_HALF_M,
        };
        self.sample_ground(scene, pose, camera_height_m, optics.horizon_row);
        self.objects.rebuild(scene, pose, camera_height_m, &self.model);
        self.paint_sky(&optics);
        Frame { basis, optics }
    }

    /// Fills the ground cache: per ring, the centre camera's rays through each
    /// pixel centre (and the margins), every `stride`-th one sampled.
    fn sample_ground(&mut self, scene: &dyn Scene, pose: &ViewPose, camera_height_m: f64, horizon_row: f32) {
        let nc = self.cache_columns;
        let (sin, cos) = pose.heading_rad.sin_cos();
        let first_tangent = (0.5 - self.margin as f64 - self.model.width as f64 / 2.0) / self.focal_px;
        let mut previous_depth: Option<f64> = None;
        self.ring_heights.fill(0.0);
        for (k, ring) in self.rings.iter().enumerate() {
            let z = ring.depth_m;
            // Cache column j looks at origin + j·step (forward (sin, cos), right (cos, −sin)).
            let (ox, oy) = (pose.x_m + z * (sin + first_tangent * cos), pose.y_m + z * (cos - first_tangent * sin));
            let (sx, sy) = (z * cos / self.focal_px, -z * sin / self.focal_px);
            let (first, stride) = (ring.first_column, ring.stride);
            let count = (ring.last_column - first) / stride + 1;
            let (line_heights, line_shades) = (&mut self.line_heights[..count], &mut self.line_shades[..count]);
            let (x0, y0) = (ox + first as f64 * sx, oy + first as f64 * sy);
            scene.ground_line(x0, y0, stride as f64 * sx, stride as f64 * sy, line_heights, line_shades);

            let slope_scale = previous_depth.map_or(0.0, |p| 1.0 / (z - p) as f32);
            std::mem::swap(&mut self.ring_heights, &mut self.behind_heights);
            let (heights, behind) = (&mut self.ring_heights, &self.behind_heights);
            let rows = &mut self.rows[k * nc..(k + 1) * nc];
            let shades = &mut self.shades[k * nc..(k + 1) * nc];
            // Height relative to the optical centre, screen row, and shade lit by the slope along the ray.
            let sample = |ground_m: f64, shade: u8, behind_m: f32| {
                let h = (ground_m - camera_height_m) as f32;
                let slope = (h - behind_m) * slope_scale;
                let lit = f32::from(shade) * min(max(0.5, 1.0 + SLOPE_GAIN * slope), 1.5) * ring.haze;
                (h, horizon_row - h * ring.rows_per_m, min(lit, 255.0))
            };
            if stride == 1 {
                let span = first..first + count;
                let (heights, rows, shades) = (&mut heights[span.clone()], &mut rows[span.clone()], &mut shades[span]);
                let behind = &behind[first..first + count];
                for i in 0..count {
                    (heights[i], rows[i], shades[i]) = sample(line_heights[i], line_shades[i], behind[i]);
                }
            } else {
                for i in 0..count {
                    let j = first + i * stride;
                    (heights[j], rows[j], shades[j]) = sample(line_heights[i], line_shades[i], behind[j]);
                }
                let span = first..=ring.last_column;
                for values in [&mut heights[span.clone()], &mut rows[span.clone()], &mut shades[span.clone()]] {
                    match stride {
                        2 => interpolate::<2>(values),
                        4 => interpolate::<4>(values),
                        8 => interpolate::<8>(values),
                        _ => unreachable!("ring strides are 1, 2, 4 or 8"),
                    }
                }
            }
            let highest = max_by_lanes(&heights[first..=ring.last_column]);
            self.reach[k] = first_row(horizon_row - highest * ring.rows_per_m);
            previous_depth = Some(z);
        }
        for k in (0..self.rings.len()).rev() {
            self.reach[k] = self.reach[k].min(self.reach[k + 1]);
        }
    }

    fn paint_sky(&mut self, optics: &Optics) {
        if optics.horizon_row.to_bits() == self.sky_horizon_row.to_bits() {
            return;
        }
        self.sky_horizon_row = optics.horizon_row;
        for (i, px) in self.sky.iter_mut().enumerate() {
            let above_rad = ((optics.horizon_row - (i as f32 + 0.5)) / optics.focal_px).atan().max(0.0);
            let level = SKY_HIGH + (SKY_HORIZON - SKY_HIGH) * (-above_rad / SKY_GLOW_RAD).exp();
            *px = level as u8;
        }
    }

    /// This camera's steps over the rings from `first` on (`steps`, as many as there are).
    fn steps_for(&self, offset_m: f32, first: usize, steps: &mut [Step]) {
        let nc = self.cache_columns;
        for ((k, step), ring) in steps.iter_mut().enumerate().map(|(i, s)| (first + i, s)).zip(&self.rings[first..]) {
            // This camera's column u at this depth is the centre's column u + offset·f/Z:
            // `at` ≥ 0 (the margin covers the largest shift), so truncation is the floor.
            let at = self.margin as f32 + offset_m * ring.rows_per_m;
            *step = Step {
                index: k * nc + at as usize,
                blend: at - (at as usize) as f32,
                depth_m: ring.depth_m as f32,
                reach_after: self.reach[k + 1],
            };
        }
    }

    /// Draws the camera `offset_m` to the right of the pair's centre.
    fn draw(&mut self, frame: &Frame, offset_m: f32, image: &mut [u8]) {
        let mut steps = std::mem::take(&mut self.steps);
        self.steps_for(offset_m, 0, &mut steps);
        self.steps = steps;
        let height = self.model.height;
        let all = (f32::NEG_INFINITY, f32::INFINITY);
        self.objects.hits(&self.rays, offset_m, &frame.basis, &frame.optics, all, &mut self.hits, &mut self.hit_ends);
        self.columns_state.reset(height, &self.hits, &self.hit_ends);
        let ground = Ground {
            rows: &self.rows,
            shades: &self.shades,
            steps: &self.steps,
            horizon_row: frame.optics.horizon_row,
            sky: &self.sky,
        };
        march(&ground, &mut self.columns_state, &self.hits, &mut Image { pixels: image, width: self.model.width });
    }

    /// Draws the pair (cameras ∓`half_baseline_m` from the centre): each camera its near rings and
    /// the objects entered there, then the far field once from the centre, where any camera is open.
    fn draw_pair(&mut self, frame: &Frame, half_baseline_m: f32, left: &mut [u8], right: &mut [u8]) {
        let (width, height, far) = (self.model.width, self.model.height, self.far_ring);
        let split_m = self.rings[far - 1].depth_m as f32;
        let mut steps = std::mem::take(&mut self.steps);
        let mut far_steps = std::mem::take(&mut self.far_steps);
        for offset_m in [-half_baseline_m, half_baseline_m] {
            self.steps_for(offset_m, 0, &mut steps[..far]);
            let near = (f32::NEG_INFINITY, split_m);
            self.objects.hits(
                &self.rays,
                offset_m,
                &frame.basis,
                &frame.optics,
                near,
                &mut self.hits,
                &mut self.hit_ends,
            );
            let (state, image) = if offset_m < 0.0 {
                (&mut self.columns_state, Image { pixels: &mut *left, width })
            } else {
                (&mut self.right_state, Image { pixels: &mut *right, width })
            };
            let mut image = image;
            state.reset(height, &self.hits, &self.hit_ends);
            let ground = Ground {
                rows: &self.rows,
                shades: &self.shades,
                steps: &steps[..far],
                horizon_row: frame.optics.horizon_row,
                sky: &self.sky,
            };
            march_rings(&ground, state, &self.hits, &mut image);
            finish_objects(state, &self.hits, &mut image);
        }
        self.steps_for(0.0, far, &mut far_steps);
        let beyond = (split_m, f32::INFINITY);
        self.objects.hits(&self.rays, 0.0, &frame.basis, &frame.optics, beyond, &mut self.hits, &mut self.hit_ends);
        self.far_state.reset(height, &self.hits, &self.hit_ends);
        // Open wherever either camera is, with the centre's samples of the last near ring behind.
        let open = self.columns_state.ybufs().zip(self.right_state.ybufs()).map(|(l, r)| l.max(r));
        let behind = (far - 1) * self.cache_columns + self.margin;
        self.far_state.resume(open, &self.rows[behind..], &self.shades[behind..]);
        let ground = Ground {
            rows: &self.rows,
            shades: &self.shades,
            steps: &far_steps,
            horizon_row: frame.optics.horizon_row,
            sky: &self.sky,
        };
        let mut far_image = Image { pixels: &mut self.far_pixels, width };
        march_rings(&ground, &mut self.far_state, &self.hits, &mut far_image);
        finish(&ground, &mut self.far_state, &self.hits, &mut far_image);
        self.steps = steps;
        self.far_steps = far_steps;
        copy_open(&self.columns_state, &self.far_pixels, &mut Image { pixels: left, width });
        copy_open(&self.right_state, &self.far_pixels, &mut Image { pixels: right, width });
    }
}

/// Fills in `values` (every `S`-th one sampled, from the first to the last) by straight lines
/// between the samples. `S` a constant: each run is one short vector expression, where a run of
/// unknown length was a loop too short to vectorize.
fn interpolate<const S: usize>(values: &mut [f32]) {
    let fractions: [f32; S] = std::array::from_fn(|i| i as f32 / S as f32);
    for j in (0..values.len() - 1).step_by(S) {
        let (a, b) = (values[j], values[j + S]);
        let run: &mut [f32; S] = (&mut values[j..j + S]).try_into().expect("a run");
        for (v, &f) in run.iter_mut().zip(&fractions) {
            *v = a + (b - a) * f;
        }
    }
}

#[cfg(test)]
#[path = "render_tests.rs"]
mod tests;
