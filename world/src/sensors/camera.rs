//! The cameras' optics: where they sit on the rover and how a point in front
//! of them lands on the image. [`Renderer`](super::Renderer) draws with this
//! model, and the rover side can use the same numbers to read its images.
//!
//! Projection: a pinhole whose image plane stays vertical; the downward pitch
//! is a vertical shift of the principal point (a shift lens). Every image
//! column is then a vertical plane of rays, which is what a column renderer
//! draws exactly, and horizontal geometry is rectilinear: a point at lateral
//! offset X and forward depth Z lands at column W/2 + f·X/Z, so the stereo
//! disparity is f·B/Z and an object of width w spans w·f/Z pixels.
//!
//! Pixel coordinates are continuous: column u covers [u, u+1), its centre is
//! u + 0.5; row 0 is the top.

/// One camera (or a stereo pair of identical cameras) on the rover.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraModel {
    pub width: usize,
    pub height: usize,
    /// Horizontal field of view.
    pub hfov_rad: f64,
    /// Distance between the two cameras of a pair, centred on the rover's
    /// centre line and perpendicular to its heading; 0 for a single camera.
    pub baseline_m: f64,
    /// Height of the optical centre above the ground under the rover's centre.
    pub mount_height_m: f64,
    /// Downward tilt of the view, relative to the rover body.
    pub pitch_rad: f64,
    /// Ground and objects farther than this are not drawn (beyond it, haze).
    pub max_range_m: f64,
}

impl CameraModel {
    /// The navigation pair: 256 × 128, 130°, 5 cm baseline, 0.3 m high,
    /// looking 10° down so the ground from 0.25 m out fills the lower 58 %.
    pub fn stereo() -> Self {
        Self {
            width: 256,
            height: 128,
            hfov_rad: 130f64.to_radians(),
            baseline_m: 0.05,
            mount_height_m: 0.3,
            pitch_rad: 10f64.to_radians(),
            max_range_m: 80.0,
        }
    }

    /// The goal camera: 20°, on the centre line, looking 3° down. 128 × 64 is
    /// enough for it (f ≈ 363 px: a 0.3 m cache at 10 m is 11 px wide, six
    /// times what the stereo pair gives) and has a quarter of the pixels of a
    /// 256 × 128 image; its 10° vertical field covers the ground from 2 m out
    /// to the horizon, where a cache is sought (visual guidance works inside
    /// 10 m), so it draws out to 40 m and hazes beyond.
    pub fn goal() -> Self {
        Self {
            width: 128,
            height: 64,
            hfov_rad: 20f64.to_radians(),
            baseline_m: 0.0,
            mount_height_m: 0.3,
            pitch_rad: 3f64.to_radians(),
            max_range_m: 40.0,
        }
    }

    /// Focal length in pixels, (W/2)/tan(hfov/2); the same vertically (square pixels).
    pub fn focal_px(&self) -> f64 {
        (self.width as f64 / 2.0) / (self.hfov_rad / 2.0).tan()
    }

    /// Left-minus-right column shift of a point at forward depth `depth_m`.
    pub fn disparity_px(&self, depth_m: f64) -> f64 {
        self.focal_px() * self.baseline_m / depth_m
    }

    /// Bytes of one image.
    pub fn image_len(&self) -> usize {
        self.width * self.height
    }

    /// Row of the horizon (continuous), with the body pitched nose-up by `body_pitch_rad`.
    pub fn horizon_row(&self, body_pitch_rad: f64) -> f64 {
        self.height as f64 / 2.0 - self.focal_px() * (self.pitch_rad - body_pitch_rad).tan()
    }

    /// Column (continuous) of a point `lateral_m` to the right of a camera's
    /// optical centre and `depth_m` ahead of it.
    pub fn column_of(&self, lateral_m: f64, depth_m: f64) -> f64 {
        self.width as f64 / 2.0 + self.focal_px() * lateral_m / depth_m
    }

    /// Row (continuous) of a point `rise_m` above the optical centre and `depth_m` ahead.
    pub fn row_of(&self, rise_m: f64, depth_m: f64, body_pitch_rad: f64) -> f64 {
        self.horizon_row(body_pitch_rad) - self.focal_px() * rise_m / depth_m
    }
}

/// Where the rover stands when a picture is taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewPose {
    pub x_m: f64,
    pub y_m: f64,
    /// Clockwise from north.
    pub heading_rad: f64,
    /// Nose-up tilt of the body on the terrain (it shifts the view; roll is not drawn).
    pub body_pitch_rad: f64,
}

impl ViewPose {
    /// A pose with the body level.
    pub fn level(x_m: f64, y_m: f64, heading_rad: f64) -> Self {
        Self { x_m, y_m, heading_rad, body_pitch_rad: 0.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stereo_focal_length_is_rectilinear_for_130_degrees() {
        let m = CameraModel::stereo();
        assert!((m.focal_px() - 128.0 / 65f64.to_radians().tan()).abs() < 1e-9);
        assert!((m.disparity_px(2.0) - m.focal_px() * 0.025).abs() < 1e-9);
        assert!((m.column_of(m.max_range_m * 65f64.to_radians().tan(), m.max_range_m) - 256.0).abs() < 1e-9);
    }

    #[test]
    fn pitch_moves_the_horizon_up() {
        let m = CameraModel::stereo();
        assert!(m.horizon_row(0.0) < 64.0);
        assert!((m.horizon_row(m.pitch_rad) - 64.0).abs() < 1e-9);
        assert!((m.row_of(-0.3, 1.0, 0.0) - (m.horizon_row(0.0) + 0.3 * m.focal_px())).abs() < 1e-9);
    }
}
