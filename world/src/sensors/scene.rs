//! What the cameras look at, seen through a trait so the renderer does not
//! depend on how the terrain is built: ground height and shade at a point,
//! and the upright objects (rocks, caches, beacons, rovers, the lander) near
//! a point. The world implements [`Scene`] for its terrain plus its objects;
//! tests use [`FlatScene`].
//!
//! Frame: the zone frame, origin at the SW corner, x east, y north, metres.

/// The world as the cameras see it.
pub trait Scene {
    /// Ground height (no objects) at a point, metres; zone frame: origin SW corner, x east, y north.
    fn ground_height_m(&self, x_m: f64, y_m: f64) -> f64;

    /// Gray level 0–255 of the ground surface at a point (albedo/shading; rocky patches darker etc.).
    fn ground_shade(&self, x_m: f64, y_m: f64) -> u8;

    /// Objects (rocks, caches, beacons, rovers, the lander) whose centre is within `radius_m` of (x, y), appended to `out`.
    fn objects_near(&self, x_m: f64, y_m: f64, radius_m: f64, out: &mut Vec<SceneObject>);

    /// Height and shade at once; override it when the two share work (one tile lookup).
    fn ground_sample(&self, x_m: f64, y_m: f64) -> (f64, u8) {
        (self.ground_height_m(x_m, y_m), self.ground_shade(x_m, y_m))
    }

    /// Height and shade at the evenly spaced points (x + i·step_x, y + i·step_y)
    /// of a line, i = 0..heights_m.len(), into `heights_m` and `shades` (of the
    /// same length). The renderer samples the ground only through this, one
    /// line per depth ring, a few hundred points each (some 20,000 points per
    /// stereo pair): override it when walking along a line is cheaper than
    /// independent lookups (incremental grid cells, one tile fetch per run).
    fn ground_line(&self, x_m: f64, y_m: f64, step_x_m: f64, step_y_m: f64, heights_m: &mut [f64], shades: &mut [u8]) {
        for (i, (height, shade)) in heights_m.iter_mut().zip(shades.iter_mut()).enumerate() {
            (*height, *shade) = self.ground_sample(x_m + i as f64 * step_x_m, y_m + i as f64 * step_y_m);
        }
    }
}

/// One upright object standing on the ground.
///
/// Shapes by kind: a rock is a half-ellipsoid (horizontal radius `radius_m`,
/// height `height_m`); a cache and a rover are boxes whose square footprint
/// (half-side `radius_m`) is aligned with the zone axes; a beacon and the
/// lander are flat-topped upright cylinders. The base sits at the ground
/// height under the centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneObject {
    pub x_m: f64,
    pub y_m: f64,
    pub radius_m: f64,
    pub height_m: f64,
    /// Gray level 0–255 of the object's surface, before lighting.
    pub shade: u8,
    pub kind: ObjectKind,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObjectKind {
    Rock,
    Cache,
    Beacon,
    Rover,
    Lander,
}

/// Level ground of one height and one shade, plus a list of objects: the
/// scene of the sensor tests, and a stand-in until the terrain exists.
#[derive(Clone, Debug, PartialEq)]
pub struct FlatScene {
    pub height_m: f64,
    pub shade: u8,
    pub objects: Vec<SceneObject>,
}

impl FlatScene {
    pub fn new(height_m: f64, shade: u8) -> Self {
        Self { height_m, shade, objects: Vec::new() }
    }

    /// Adds an object, builder style.
    pub fn with(mut self, object: SceneObject) -> Self {
        self.objects.push(object);
        self
    }
}

impl Scene for FlatScene {
    fn ground_height_m(&self, _x_m: f64, _y_m: f64) -> f64 {
        self.height_m
    }

    fn ground_shade(&self, _x_m: f64, _y_m: f64) -> u8 {
        self.shade
    }

    fn ground_line(&self, _: f64, _: f64, _: f64, _: f64, heights_m: &mut [f64], shades: &mut [u8]) {
        heights_m.fill(self.height_m);
        shades.fill(self.shade);
    }

    fn objects_near(&self, x_m: f64, y_m: f64, radius_m: f64, out: &mut Vec<SceneObject>) {
        let r2 = radius_m * radius_m;
        out.extend(self.objects.iter().filter(|o| (o.x_m - x_m).powi(2) + (o.y_m - y_m).powi(2) <= r2));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rock(x_m: f64, y_m: f64) -> SceneObject {
        SceneObject { x_m, y_m, radius_m: 0.2, height_m: 0.2, shade: 90, kind: ObjectKind::Rock }
    }

    #[test]
    fn flat_scene_reports_objects_within_the_radius_only() {
        let scene = FlatScene::new(1.5, 120).with(rock(10.0, 10.0)).with(rock(20.0, 10.0));
        let mut near = Vec::new();
        scene.objects_near(12.0, 10.0, 5.0, &mut near);
        assert_eq!(near, vec![rock(10.0, 10.0)]);
        assert_eq!(scene.ground_sample(3.0, 4.0), (1.5, 120));
    }

    #[test]
    fn ground_line_samples_evenly_spaced_points() {
        struct Ramp;
        impl Scene for Ramp {
            fn ground_height_m(&self, x_m: f64, y_m: f64) -> f64 {
                x_m + 10.0 * y_m
            }
            fn ground_shade(&self, x_m: f64, _: f64) -> u8 {
                x_m as u8
            }
            fn objects_near(&self, _: f64, _: f64, _: f64, _: &mut Vec<SceneObject>) {}
        }
        let (mut heights, mut shades) = ([0.0; 3], [0; 3]);
        Ramp.ground_line(1.0, 2.0, 2.0, 0.5, &mut heights, &mut shades);
        assert_eq!(heights, [21.0, 28.0, 35.0]);
        assert_eq!(shades, [1, 3, 5]);
    }
}
