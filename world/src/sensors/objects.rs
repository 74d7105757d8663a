//! The objects of one frame: fetched from the scene once for both cameras,
//! placed in the frame of the pair's centre, kept only when in view, and
//! binned by image column so a column tests only the few that may cross it.

use super::camera::{CameraModel, ViewPose};
use super::scene::{Scene, SceneObject};
use super::shapes::{self, Basis, Hit, Optics, Placed, Shape, MIN_DEPTH_M};

/// Image columns sharing one bin.
const BIN_COLUMNS: usize = 8;

/// An object in view, with the centre-camera columns it may cover (widened by the stereo shift).
#[derive(Clone, Copy, Debug)]
struct InView {
    placed: Placed,
    first_column: usize,
    last_column: usize,
}

/// The per-frame object index; its buffers are reused from frame to frame.
#[derive(Debug)]
pub(super) struct ObjectIndex {
    fetched: Vec<SceneObject>,
    in_view: Vec<InView>,
    /// `bin_start[b]..bin_start[b + 1]` indexes `bin_items` for bin b.
    bin_start: Vec<usize>,
    bin_fill: Vec<usize>,
    bin_items: Vec<usize>,
}

impl ObjectIndex {
    pub(super) fn new(width: usize) -> Self {
        let bins = width.div_ceil(BIN_COLUMNS);
        Self {
            fetched: Vec::new(),
            in_view: Vec::new(),
            bin_start: vec![0; bins + 1],
            bin_fill: vec![0; bins],
            bin_items: Vec::new(),
        }
    }

    /// Fetches and places the objects in view of a camera pair at `pose`, nearest first.
    pub(super) fn rebuild(&mut self, scene: &dyn Scene, pose: &ViewPose, camera_height_m: f64, model: &CameraModel) {
        let (sin, cos) = pose.heading_rad.sin_cos();
        self.fetched.clear();
        scene.objects_near(pose.x_m, pose.y_m, model.max_range_m, &mut self.fetched);
        self.in_view.clear();
        for object in &self.fetched {
            let (dx, dy) = (object.x_m - pose.x_m, object.y_m - pose.y_m);
            let depth = dx * sin + dy * cos;
            let lateral = dx * cos - dy * sin;
            let reach = Shape::of(object.kind).bounding_radius(object.radius_m);
            if depth + reach <= f64::from(MIN_DEPTH_M) || lateral.hypot(depth) - reach > model.max_range_m {
                continue;
            }
            let Some((first_column, last_column)) = column_span(model, lateral, depth, reach) else { continue };
            let rise = camera_height_m - scene.ground_height_m(object.x_m, object.y_m);
            let placed = Placed::new(object, lateral, depth, rise);
            self.in_view.push(InView { placed, first_column, last_column });
        }
        self.in_view.sort_unstable_by(|a, b| {
            (a.placed.depth_m.total_cmp(&b.placed.depth_m)).then(a.placed.lateral_m.total_cmp(&b.placed.lateral_m))
        });
        self.bin();
    }

    fn bin(&mut self) {
        let bins = self.bin_fill.len();
        self.bin_start.fill(0);
        for o in &self.in_view {
            for b in o.first_column / BIN_COLUMNS..=o.last_column / BIN_COLUMNS {
                self.bin_start[b + 1] += 1;
            }
        }
        for b in 0..bins {
            self.bin_start[b + 1] += self.bin_start[b];
        }
        self.bin_items.clear();
        self.bin_items.resize(self.bin_start[bins], 0);
        self.bin_fill.copy_from_slice(&self.bin_start[..bins]);
        for (i, o) in self.in_view.iter().enumerate() {
            for b in o.first_column / BIN_COLUMNS..=o.last_column / BIN_COLUMNS {
                self.bin_items[self.bin_fill[b]] = i;
                self.bin_fill[b] += 1;
            }
        }
    }

    /// Appends to `hits` the objects image column `u` (tangent `t`) of the camera
    /// `offset_m` to the right of the pair's centre cuts, nearest entry first.
    pub(super) fn append_hits(
        &self,
        u: usize,
        t: f32,
        offset_m: f32,
        basis: &Basis,
        optics: &Optics,
        hits: &mut Vec<Hit>,
    ) {
        let start = hits.len();
        let bin = u / BIN_COLUMNS;
        for &i in &self.bin_items[self.bin_start[bin]..self.bin_start[bin + 1]] {
            let o = &self.in_view[i];
            if !(o.first_column..=o.last_column).contains(&u) {
                continue;
            }
            if let Some(hit) = shapes::hit(&o.placed, offset_m, t, basis, optics) {
                let at = start + hits[start..].partition_point(|h| h.depth_m <= hit.depth_m);
                hits.insert(at, hit);
            }
        }
    }

    /// Addresses of the buffers, to check that a frame does not reallocate them.
    #[cfg(test)]
    pub(super) fn buffers(&self) -> [usize; 3] {
        [self.fetched.as_ptr() as usize, self.in_view.as_ptr() as usize, self.bin_items.as_ptr() as usize]
    }
}

/// Centre-camera columns a footprint of bounding radius `reach` at (`lateral`,
/// `depth`) may cover, widened by the stereo shift; `None` when out of view.
fn column_span(model: &CameraModel, lateral: f64, depth: f64, reach: f64) -> Option<(usize, usize)> {
    let width = model.width;
    let near = depth - reach;
    if near <= 0.05 {
        return Some((0, width - 1));
    }
    let f = model.focal_px();
    let half = width as f64 / 2.0;
    let bearing = lateral.atan2(depth);
    let spread = (reach / lateral.hypot(depth)).min(1.0).asin();
    let stereo = 0.5 * model.baseline_m * f / near + 1.0;
    let edge = std::f64::consts::FRAC_PI_2 - 1e-3;
    let lo = if bearing - spread <= -edge { f64::NEG_INFINITY } else { half + f * (bearing - spread).tan() - stereo };
    let hi = if bearing + spread >= edge { f64::INFINITY } else { half + f * (bearing + spread).tan() + stereo };
    if hi < 0.0 || lo > width as f64 {
        return None;
    }
    let lo = (lo - 0.5).floor().max(0.0) as usize;
    let hi = ((hi - 0.5).ceil().max(0.0) as usize).min(width - 1);
    (lo <= hi).then_some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::scene::{FlatScene, ObjectKind};

    fn rock(x_m: f64, y_m: f64) -> SceneObject {
        SceneObject { x_m, y_m, radius_m: 0.2, height_m: 0.2, shade: 90, kind: ObjectKind::Rock }
    }

    #[test]
    fn only_objects_in_view_are_kept_nearest_first() {
        let model = CameraModel::stereo();
        // Heading east: ahead, ahead and farther, behind, beside beyond the field of view, out of range.
        let scene = FlatScene::new(0.0, 100)
            .with(rock(110.0, 100.0))
            .with(rock(105.0, 100.5))
            .with(rock(95.0, 100.0))
            .with(rock(100.5, 110.0))
            .with(rock(190.0, 100.0));
        let mut index = ObjectIndex::new(model.width);
        index.rebuild(&scene, &ViewPose::level(100.0, 100.0, std::f64::consts::FRAC_PI_2), 0.3, &model);
        let depths: Vec<f32> = index.in_view.iter().map(|o| o.placed.depth_m).collect();
        assert_eq!(depths, vec![5.0, 10.0]);
        let centre = index.in_view[1];
        assert!(centre.first_column < 128 && centre.last_column > 127);
    }

    #[test]
    fn a_column_gets_its_hits_nearest_first() {
        let model = CameraModel::stereo();
        let scene = FlatScene::new(0.0, 100).with(rock(100.0, 110.0)).with(rock(100.0, 104.0));
        let mut index = ObjectIndex::new(model.width);
        index.rebuild(&scene, &ViewPose::level(100.0, 100.0, 0.0), 0.3, &model);
        let optics = Optics { focal_px: model.focal_px() as f32, horizon_row: 50.0, haze_half_m: 40.0 };
        let mut hits = Vec::new();
        index.append_hits(127, -0.5 / optics.focal_px, 0.0, &Basis::from_heading(0.0), &optics, &mut hits);
        let depths: Vec<f32> = hits.iter().map(|h| h.depth_m).collect();
        assert_eq!(depths.len(), 2);
        assert!((depths[0] - 3.8).abs() < 0.03 && (depths[1] - 9.8).abs() < 0.03, "{depths:?}");
        hits.clear();
        index.append_hits(0, -2.0, 0.0, &Basis::from_heading(0.0), &optics, &mut hits);
        assert!(hits.is_empty());
    }
}
