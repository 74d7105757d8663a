//! Upright objects cut by one image column: where the column's vertical
//! plane of rays enters each shape, and which rows the shape covers there.
//! Everything is in a camera's horizontal frame: lateral X to the right,
//! forward depth Z, heights relative to the optical centre; a column is the
//! ray X = t·Z.

use super::march::{max, min};
use super::scene::{ObjectKind, SceneObject};

/// Nearest depth an object can be drawn at; a camera inside a footprint sees nothing of it.
pub(super) const MIN_DEPTH_M: f32 = 0.02;

/// The three shapes objects are drawn as.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Shape {
    /// Half-ellipsoid on the ground (rocks).
    Dome,
    /// Flat-topped upright cylinder (beacons, the lander).
    Column,
    /// Box with a square footprint aligned with the zone axes (caches, rovers).
    Block,
}

impl Shape {
    pub(super) fn of(kind: ObjectKind) -> Self {
        match kind {
            ObjectKind::Rock => Self::Dome,
            ObjectKind::Beacon | ObjectKind::Lander => Self::Column,
            ObjectKind::Cache | ObjectKind::Rover => Self::Block,
        }
    }

    /// Radius of the circle around the footprint.
    pub(super) fn bounding_radius(self, radius_m: f64) -> f64 {
        match self {
            Self::Block => radius_m * std::f64::consts::SQRT_2,
            Self::Dome | Self::Column => radius_m,
        }
    }
}

/// The rover's heading as unit vectors in the zone frame (x east, y north).
#[derive(Clone, Copy, Debug)]
pub(super) struct Basis {
    pub forward: (f32, f32),
    pub right: (f32, f32),
}

impl Basis {
    /// Heading clockwise from north.
    pub(super) fn from_heading(heading_rad: f64) -> Self {
        let (sin, cos) = heading_rad.sin_cos();
        Self { forward: (sin as f32, cos as f32), right: (cos as f32, -sin as f32) }
    }
}

/// An object placed in the frame of the centre of the camera pair.
#[derive(Clone, Copy, Debug)]
pub(super) struct Placed {
    pub lateral_m: f32,
    pub depth_m: f32,
    pub radius_m: f32,
    pub inv_radius: f32,
    pub height_m: f32,
    /// Optical centre above the object's base.
    pub rise_m: f32,
    pub shade: f32,
    pub shape: Shape,
}

impl Placed {
    pub(super) fn new(object: &SceneObject, lateral_m: f64, depth_m: f64, rise_m: f64) -> Self {
        Self {
            lateral_m: lateral_m as f32,
            depth_m: depth_m as f32,
            radius_m: object.radius_m as f32,
            inv_radius: (1.0 / object.radius_m) as f32,
            height_m: object.height_m as f32,
            rise_m: rise_m as f32,
            shade: f32::from(object.shade),
            shape: Shape::of(object.kind),
        }
    }
}

/// How rows are found and darkened, for one frame.
#[derive(Clone, Copy, Debug)]
pub(super) struct Optics {
    pub focal_px: f32,
    pub horizon_row: f32,
    pub haze_half_m: f32,
}

impl Optics {
    pub(super) fn row(&self, rise_m: f32, depth_m: f32) -> f32 {
        self.horizon_row - self.focal_px * rise_m / depth_m
    }

    pub(super) fn haze(&self, depth_m: f32) -> f32 {
        1.0 / (1.0 + depth_m / self.haze_half_m)
    }
}

/// One object as one column sees it. Rows are continuous; the shape covers
/// rows from `top_row` down to the ground; above `face_row` it shows its top
/// face, below it its side, shaded from `side_shade` to `base_shade` at `base_row`.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Hit {
    pub depth_m: f32,
    pub top_row: f32,
    pub face_row: f32,
    pub base_row: f32,
    pub top_shade: f32,
    pub side_shade: f32,
    pub base_shade: f32,
}

/// One image column's ray X = t·Z, with the factors every object cut by it
/// needs (computed once per camera, not per object and frame).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Ray {
    pub t: f32,
    /// 1 / (1 + t²) and 1 / √(1 + t²).
    pub inv_a2: f32,
    pub inv_len: f32,
}

impl Ray {
    pub(super) fn new(t: f32) -> Self {
        let a2 = 1.0 + t * t;
        Self { t, inv_a2: 1.0 / a2, inv_len: 1.0 / a2.sqrt() }
    }
}

/// Rays cut together as one vector: eight floats, an AVX register.
pub(super) const LANES: usize = 8;

/// Every image column's [`Ray`], as one array per factor, padded with [`LANES`] copies of the
/// last ray so that [`LANES`] columns from any column on can be read at once.
#[derive(Debug)]
pub(super) struct Rays {
    t: Vec<f32>,
    inv_a2: Vec<f32>,
    inv_len: Vec<f32>,
}

impl Rays {
    pub(super) fn new(rays: &[Ray]) -> Self {
        let last = rays.last().copied().unwrap_or_default();
        let padded = || rays.iter().copied().chain(std::iter::repeat_n(last, LANES));
        Self {
            t: padded().map(|r| r.t).collect(),
            inv_a2: padded().map(|r| r.inv_a2).collect(),
            inv_len: padded().map(|r| r.inv_len).collect(),
        }
    }

    pub(super) fn ray(&self, u: usize) -> Ray {
        Ray { t: self.t[u], inv_a2: self.inv_a2[u], inv_len: self.inv_len[u] }
    }

    /// The rays of columns `u0..u0 + LANES`.
    pub(super) fn lanes(&self, u0: usize) -> RayLanes<'_, LANES> {
        fn at(v: &[f32], u0: usize) -> &[f32; LANES] {
            v[u0..u0 + LANES].try_into().expect("padded rays")
        }
        RayLanes { t: at(&self.t, u0), inv_a2: at(&self.inv_a2, u0), inv_len: at(&self.inv_len, u0) }
    }
}

/// `N` rays' factors, lane by lane.
pub(super) struct RayLanes<'a, const N: usize> {
    t: &'a [f32; N],
    inv_a2: &'a [f32; N],
    inv_len: &'a [f32; N],
}

/// Where the column X = t·Z of a camera `offset_m` to the right of the pair's
/// centre meets `object`, if it does.
#[cfg(test)]
pub(super) fn hit(object: &Placed, offset_m: f32, t: f32, basis: &Basis, optics: &Optics) -> Option<Hit> {
    hit_ray(object, offset_m, &Ray::new(t), basis, optics)
}

/// [`hit`] for a prepared ray.
pub(super) fn hit_ray(object: &Placed, offset_m: f32, ray: &Ray, basis: &Basis, optics: &Optics) -> Option<Hit> {
    let lanes = RayLanes { t: &[ray.t], inv_a2: &[ray.inv_a2], inv_len: &[ray.inv_len] };
    let x = object.lateral_m - offset_m;
    // Entry and exit depths, and how squarely the surface faces the column (0–1).
    let (z_in, z_out, facing) = match object.shape {
        Shape::Dome => return dome_lanes(object, offset_m, &lanes, optics).hit(0),
        Shape::Column => {
            let entry = circle_entry(object, x, &lanes);
            if !entry.valid[0] {
                return None;
            }
            (entry.z_in[0], entry.z_out[0], entry.facing[0])
        }
        Shape::Block => block_entry(x, object.depth_m, object.radius_m, ray.t, basis)?,
    };
    if z_in <= MIN_DEPTH_M {
        return None;
    }
    let e = object.rise_m;
    let inv_z = 1.0 / z_in;
    let haze = optics.haze(z_in);
    let light = object.shade * haze * (0.55 + 0.45 * facing);
    let base_row = optics.horizon_row + optics.focal_px * e * inv_z;
    let top_rise = object.height_m - e;
    let top_row = optics.row(top_rise, if top_rise < 0.0 { z_out } else { z_in });
    Some(Hit {
        depth_m: z_in,
        top_row,
        face_row: optics.horizon_row - optics.focal_px * top_rise * inv_z,
        base_row,
        top_shade: (object.shade * haze * 1.15).min(255.0),
        side_shade: light,
        base_shade: light * 0.85,
    })
}

/// Where `N` columns enter and leave an upright circle (dome or column), lane by lane.
struct CircleEntry<const N: usize> {
    /// The column cuts the circle, entering beyond [`MIN_DEPTH_M`].
    valid: [bool; N],
    z_in: [f32; N],
    z_out: [f32; N],
    /// How squarely the surface faces the column at the entry (0–1).
    facing: [f32; N],
}

/// The columns' entries into the circle of `object` at lateral `x` (from the camera).
#[allow(clippy::needless_bitwise_bool, reason = "a lane mask is a vector and, not a branch per lane")]
fn circle_entry<const N: usize>(object: &Placed, x: f32, rays: &RayLanes<'_, N>) -> CircleEntry<N> {
    let (z, r) = (object.depth_m, object.radius_m);
    let mut entry = CircleEntry { valid: [false; N], z_in: [0.0; N], z_out: [0.0; N], facing: [0.0; N] };
    for i in 0..N {
        let t = rays.t[i];
        let b = t * x + z;
        let disc = b * b - (1.0 + t * t) * (x * x + z * z - r * r);
        // NaN where the column misses: those lanes are not valid.
        let sq = disc.sqrt();
        entry.z_in[i] = (b - sq) * rays.inv_a2[i];
        entry.z_out[i] = (b + sq) * rays.inv_a2[i];
        entry.facing[i] = min(sq * rays.inv_len[i] * object.inv_radius, 1.0);
        entry.valid[i] = (disc > 0.0) & (entry.z_in[i] > MIN_DEPTH_M);
    }
    entry
}

/// `N` columns' cuts of one dome, lane by lane: where valid, the hit is (depth, top row, base row,
/// light) and the dome shows its side from its top row down.
pub(super) struct DomeLanes<const N: usize> {
    valid: [bool; N],
    depth_m: [f32; N],
    top_row: [f32; N],
    base_row: [f32; N],
    light: [f32; N],
}

impl<const N: usize> DomeLanes<N> {
    pub(super) fn hit(&self, i: usize) -> Option<Hit> {
        self.valid[i].then(|| Hit {
            depth_m: self.depth_m[i],
            top_row: self.top_row[i],
            face_row: self.top_row[i],
            base_row: self.base_row[i],
            top_shade: self.light[i],
            side_shade: self.light[i] * 1.1,
            base_shade: self.light[i] * 0.7,
        })
    }
}

/// Where `N` neighbouring columns of a camera `offset_m` to the right of the pair's centre meet a
/// dome (rocks: most objects), all lanes at once. `N` a constant and no branch: the lanes are one
/// vector's, square roots and divisions included, where a column at a time was scalar.
pub(super) fn dome_lanes<const N: usize>(
    object: &Placed,
    offset_m: f32,
    rays: &RayLanes<'_, N>,
    optics: &Optics,
) -> DomeLanes<N> {
    let entry = circle_entry(object, object.lateral_m - offset_m, rays);
    let e = object.rise_m;
    let mut lanes =
        DomeLanes { valid: entry.valid, depth_m: entry.z_in, top_row: [0.0; N], base_row: [0.0; N], light: [0.0; N] };
    for i in 0..N {
        let (z_in, z_out, facing) = (entry.z_in[i], entry.z_out[i], entry.facing[i]);
        lanes.light[i] = object.shade * optics.haze(z_in) * (0.55 + 0.45 * facing);
        lanes.base_row[i] = optics.horizon_row + optics.focal_px * e * (1.0 / z_in);
        // The column's slice of the dome is half an ellipse in (Z, height):
        // centre zc, semi-axes a (along Z) and b (up). The top of its image
        // is the tangent from the optical centre, slope m = rise / depth.
        let zc = 0.5 * (z_in + z_out);
        let a = 0.5 * (z_out - z_in);
        let b = object.height_m * facing;
        let d = max(a * a * e * e + b * b * zc * zc - a * a * b * b, 0.0);
        let m = (-zc * e + d.sqrt()) / (zc * zc - a * a);
        lanes.top_row[i] = optics.horizon_row - optics.focal_px * m;
    }
    lanes
}

/// Slab test of the column against a box aligned with the zone axes: entry
/// and exit depths, and the cosine between the entry face and the column.
fn block_entry(x: f32, z: f32, half_side_m: f32, t: f32, basis: &Basis) -> Option<(f32, f32, f32)> {
    let (fx, fy) = basis.forward;
    let (rx, ry) = basis.right;
    // The optical centre relative to the box centre, and the column's direction, in the zone frame.
    let origin = [-(x * rx + z * fx), -(x * ry + z * fy)];
    let dir = [fx + t * rx, fy + t * ry];
    let (mut z_in, mut z_out, mut entry_axis) = (f32::NEG_INFINITY, f32::INFINITY, 0);
    for axis in 0..2 {
        if dir[axis].abs() < 1e-9 {
            if origin[axis].abs() > half_side_m {
                return None;
            }
            continue;
        }
        let t1 = (-half_side_m - origin[axis]) / dir[axis];
        let t2 = (half_side_m - origin[axis]) / dir[axis];
        let (lo, hi) = if t1 < t2 { (t1, t2) } else { (t2, t1) };
        if lo > z_in {
            z_in = lo;
            entry_axis = axis;
        }
        z_out = z_out.min(hi);
    }
    if z_in >= z_out {
        return None;
    }
    let facing = dir[entry_axis].abs() / (1.0 + t * t).sqrt();
    Some((z_in, z_out, facing))
}

#[cfg(test)]
mod tests {
    use super::*;

    const OPTICS: Optics = Optics { focal_px: 100.0, horizon_row: 50.0, haze_half_m: 1e9 };

    fn placed(shape: Shape, depth_m: f32) -> Placed {
        Placed {
            lateral_m: 0.0,
            depth_m,
            radius_m: 0.5,
            inv_radius: 2.0,
            height_m: 0.5,
            rise_m: 0.0,
            shade: 100.0,
            shape,
        }
    }

    #[test]
    fn a_dome_seen_from_its_base_height_tops_out_at_the_tangent() {
        let basis = Basis::from_heading(0.0);
        let hit = hit(&placed(Shape::Dome, 5.0), 0.0, 0.0, &basis, &OPTICS).expect("straight ahead");
        assert!((hit.depth_m - 4.5).abs() < 1e-5);
        // A sphere of radius R at distance D subtends R / sqrt(D² − R²) upward.
        let expected = 50.0 - 100.0 * 0.5 / (25.0f32 - 0.25).sqrt();
        assert!((hit.top_row - expected).abs() < 1e-3, "{} vs {expected}", hit.top_row);
    }

    #[test]
    fn a_block_is_entered_at_its_front_face_whatever_the_heading() {
        for heading in [0.0, 0.7, 2.0, 4.0] {
            let basis = Basis::from_heading(heading);
            let hit = hit(&placed(Shape::Block, 5.0), 0.0, 0.0, &basis, &OPTICS).expect("straight ahead");
            // From the centre, the boundary along the heading is R / max(|sin|, |cos|) away.
            let (sin, cos) = (heading as f32).sin_cos();
            let half_chord = 0.5 / sin.abs().max(cos.abs());
            assert!((hit.depth_m - (5.0 - half_chord)).abs() < 1e-3, "heading {heading}");
        }
    }

    #[test]
    fn columns_beside_an_object_miss_it() {
        let basis = Basis::from_heading(1.0);
        for shape in [Shape::Dome, Shape::Column, Shape::Block] {
            assert!(hit(&placed(shape, 5.0), 0.0, 0.3, &basis, &OPTICS).is_none());
            assert!(hit(&placed(shape, 5.0), 0.0, -0.3, &basis, &OPTICS).is_none());
            assert!(hit(&placed(shape, 0.3), 0.0, 0.0, &basis, &OPTICS).is_none(), "camera inside {shape:?}");
        }
    }
}
