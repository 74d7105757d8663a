//! The objects of one frame: fetched from the scene once for both cameras,
//! placed in the frame of the pair's centre, kept only when in view with the
//! image columns they may cover; each camera then cuts every object by the
//! columns it covers only (work in proportion to the columns covered) and
//! sorts the hits by column, then by entry depth within a column.

use super::camera::{CameraModel, ViewPose};
use super::scene::{Scene, SceneObject};
use super::shapes::{self, Basis, Hit, Optics, Placed, Rays, Shape, LANES, MIN_DEPTH_M};

/// An object in view, with the centre-camera columns it may cover (widened by the stereo shift).
#[derive(Clone, Copy, Debug)]
struct InView {
    placed: Placed,
    first_column: usize,
    last_column: usize,
    /// The centre camera's continuous column bounds (with a column to spare), and how far they
    /// move per metre of camera offset (f / nearest depth): each camera cuts only its own columns.
    lo: f32,
    hi: f32,
    shift_per_m: f32,
    /// Forward depths the footprint spans.
    near_m: f32,
    far_m: f32,
}

/// The per-frame object index; its buffers are reused from frame to frame.
#[derive(Debug)]
pub(super) struct ObjectIndex {
    fetched: Vec<SceneObject>,
    in_view: Vec<InView>,
    /// One camera's hits in object order, with their columns, before sorting.
    unsorted: Vec<(usize, Hit)>,
    /// Per column: where its hits go while sorting.
    fill: Vec<usize>,
}

impl ObjectIndex {
    pub(super) fn new(width: usize) -> Self {
        Self { fetched: Vec::new(), in_view: Vec::new(), unsorted: Vec::new(), fill: vec![0; width] }
    }

    /// Fetches and places the objects in view of a camera pair at `pose`, nearest first.
    pub(super) fn rebuild(&mut self, scene: &dyn Scene, pose: &ViewPose, camera_height_m: f64, model: &CameraModel) {
        let (sin, cos) = pose.heading_rad.sin_cos();
        let focal_px = model.focal_px();
        self.fetched.clear();
        scene.objects_near(pose.x_m, pose.y_m, model.max_range_m, &mut self.fetched);
        self.in_view.clear();
        for object in &self.fetched {
            let (dx, dy) = (object.x_m - pose.x_m, object.y_m - pose.y_m);
            let depth = dx * sin + dy * cos;
            let lateral = dx * cos - dy * sin;
            let reach = Shape::of(object.kind).bounding_radius(object.radius_m);
            if depth + reach <= f64::from(MIN_DEPTH_M)
                || (lateral * lateral + depth * depth).sqrt() - reach > model.max_range_m
            {
                continue;
            }
            let Some(span) = column_span(model, focal_px, lateral, depth, reach) else {
                continue;
            };
            // The base on the ground as drawn (the scene's line sampling, as for the
            // rings), which is also far cheaper than the exact height (craters summed).
            let (mut base_m, mut shade) = ([0.0], [0]);
            scene.ground_line(object.x_m, object.y_m, 0.0, 0.0, &mut base_m, &mut shade);
            let rise = camera_height_m - base_m[0];
            let placed = Placed::new(object, lateral, depth, rise);
            self.in_view.push(InView {
                placed,
                first_column: span.first,
                last_column: span.last,
                lo: span.lo as f32,
                hi: span.hi as f32,
                shift_per_m: span.shift_per_m as f32,
                near_m: (depth - reach) as f32,
                far_m: (depth + reach) as f32,
            });
        }
        self.in_view.sort_unstable_by(|a, b| {
            (a.placed.depth_m.total_cmp(&b.placed.depth_m)).then(a.placed.lateral_m.total_cmp(&b.placed.lateral_m))
        });
    }

    /// Fills `hits` with the objects the columns (rays `rays`) of the
    /// camera `offset_m` to the right of the pair's centre cut, column by
    /// column, nearest entry first within a column; `hit_ends[u]` is where
    /// column u's hits end (they start at the previous column's end). Only
    /// hits entered at depths within `after_m < Z ≤ up_to_m` are kept.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn hits(
        &mut self,
        rays: &Rays,
        offset_m: f32,
        basis: &Basis,
        optics: &Optics,
        (after_m, up_to_m): (f32, f32),
        hits: &mut Vec<Hit>,
        hit_ends: &mut [usize],
    ) {
        self.unsorted.clear();
        hit_ends.fill(0);
        for o in &self.in_view {
            if o.far_m <= after_m || o.near_m > up_to_m {
                continue;
            }
            // This camera sees the object moved by −offset·f/Z ≤ that of its nearest point.
            let shift = -offset_m * o.shift_per_m;
            let (lo, hi) = (o.lo + shift.min(0.0) - 0.5, o.hi + shift.max(0.0) - 0.5);
            // ⌊lo⌋ and ⌈hi⌉ within the union span of the pair (without libm's floor and ceil).
            let first = if lo > 0.0 { (lo as usize).max(o.first_column) } else { o.first_column };
            let last = if hi > 0.0 { hi as usize + usize::from(((hi as usize) as f32) < hi) } else { 0 };
            let last = last.min(o.last_column);
            let mut keep = |u: usize, hit: Option<Hit>| {
                if let Some(hit) = hit.filter(|h| h.depth_m > after_m && h.depth_m <= up_to_m) {
                    self.unsorted.push((u, hit));
                    hit_ends[u] += 1;
                }
            };
            if o.placed.shape == Shape::Dome {
                for u0 in (first..=last).step_by(LANES) {
                    let lanes = shapes::dome_lanes(&o.placed, offset_m, &rays.lanes(u0), optics);
                    for i in 0..LANES.min(last + 1 - u0) {
                        keep(u0 + i, lanes.hit(i));
                    }
                }
            } else {
                for u in first..=last {
                    keep(u, shapes::hit_ray(&o.placed, offset_m, &rays.ray(u), basis, optics));
                }
            }
        }
        // Counting sort by column (stable: object order within a column), then by depth.
        let mut end = 0;
        for (fill, count) in self.fill.iter_mut().zip(hit_ends.iter_mut()) {
            *fill = end;
            end += *count;
            *count = end;
        }
        hits.clear();
        hits.resize(end, Hit::default());
        for &(u, hit) in &self.unsorted {
            hits[self.fill[u]] = hit;
            self.fill[u] += 1;
        }
        let mut start = 0;
        for &end in hit_ends.iter() {
            insertion_sort_by_depth(&mut hits[start..end]);
            start = end;
        }
    }

    /// Addresses of the buffers, to check that a frame does not reallocate them.
    #[cfg(test)]
    pub(super) fn buffers(&self) -> [usize; 3] {
        [self.fetched.as_ptr() as usize, self.in_view.as_ptr() as usize, self.unsorted.as_ptr() as usize]
    }
}

/// Sorts a column's few hits by entry depth, stably (equal depths keep their order).
fn insertion_sort_by_depth(hits: &mut [Hit]) {
    for i in 1..hits.len() {
        let mut j = i;
        while j > 0 && hits[j - 1].depth_m > hits[j].depth_m {
            hits.swap(j - 1, j);
            j -= 1;
        }
    }
}

/// Where an object may show in the image columns: the union over the pair
/// (`first..=last`, clamped), and the centre camera's continuous bounds with
/// how they move with the camera's offset.
struct Span {
    first: usize,
    last: usize,
    lo: f64,
    hi: f64,
    shift_per_m: f64,
}

/// Centre-camera columns (focal length `f` pixels) a footprint of bounding radius `reach` at (`lateral`,
/// `depth`) may cover, widened by the stereo shift; `None` when out of view.
fn column_span(model: &CameraModel, f: f64, lateral: f64, depth: f64, reach: f64) -> Option<Span> {
    let width = model.width;
    let near = depth - reach;
    if near <= 0.05 {
        return Some(Span { first: 0, last: width - 1, lo: -1e9, hi: 1e9, shift_per_m: 0.0 });
    }
    let half = width as f64 / 2.0;
    // The tangents from the optical centre to the circle, as lateral over depth
    // (depth exceeds the radius here, so both lie ahead): (XZ ∓ r√(d² − r²)) / (Z² − r²).
    let (d2, r2) = (lateral * lateral + depth * depth, reach * reach);
    let (centre, spread) = (lateral * depth, reach * (d2 - r2).max(0.0).sqrt());
    let stereo = 0.5 * model.baseline_m * f / near;
    let lo_centre = half + f * (centre - spread) / (depth * depth - r2) - 1.0;
    let hi_centre = half + f * (centre + spread) / (depth * depth - r2) + 1.0;
    let (lo, hi) = (lo_centre - stereo, hi_centre + stereo);
    if hi < 0.0 || lo > width as f64 {
        return None;
    }
    // ⌊lo − ½⌋ and ⌈hi − ½⌉ clamped to the image (without libm's floor and ceil).
    let first = (lo - 0.5).max(0.0) as usize;
    let hi_row = (hi - 0.5).max(0.0);
    let last = (hi_row as usize + usize::from((hi_row as usize as f64) < hi_row)).min(width - 1);
    (first <= last).then_some(Span { first, last, lo: lo_centre, hi: hi_centre, shift_per_m: f / near })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::scene::{FlatScene, ObjectKind};
    use crate::sensors::shapes::Ray;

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
        let (mut hits, mut ends) = (Vec::new(), vec![0; model.width]);
        let rays: Vec<Ray> = (0..model.width).map(|u| Ray::new((u as f32 + 0.5 - 128.0) / optics.focal_px)).collect();
        let rays = Rays::new(&rays);
        let all = (f32::NEG_INFINITY, f32::INFINITY);
        index.hits(&rays, 0.0, &Basis::from_heading(0.0), &optics, all, &mut hits, &mut ends);
        assert_eq!(ends[0], 0, "nothing in the first column");
        let depths: Vec<f32> = hits[ends[126]..ends[127]].iter().map(|h| h.depth_m).collect();
        assert_eq!(depths.len(), 2);
        assert!((depths[0] - 3.8).abs() < 0.03 && (depths[1] - 9.8).abs() < 0.03, "{depths:?}");
    }
}
