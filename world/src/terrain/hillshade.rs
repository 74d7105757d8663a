//! A hillshaded elevation picture of the zone like the paper's Fig. 9: a
//! Mars-ochre elevation tint lit by a sun from the north-west, north up.
//! The RGB buffer is returned so that the caller can draw overlays (caches,
//! hint circles, tracks) before encoding it as PNG.

use super::{Terrain, TerrainError};

/// How the picture is lit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hillshade {
    /// Direction the sun shines from, degrees clockwise from north (315 = north-west).
    pub sun_azimuth_deg: f64,
    /// Sun height above the horizon, degrees.
    pub sun_elevation_deg: f64,
    /// Heights are multiplied by this before shading.
    pub vertical_exaggeration: f64,
}

impl Default for Hillshade {
    fn default() -> Self {
        Self { sun_azimuth_deg: 315.0, sun_elevation_deg: 45.0, vertical_exaggeration: 3.0 }
    }
}

/// An 8-bit RGB picture, row 0 at the top (north).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RgbImage {
    pub width: u32,
    pub height: u32,
    /// Row-major RGB triples.
    pub pixels: Vec<u8>,
}

impl RgbImage {
    pub fn new(width: u32, height: u32) -> Self {
        Self { width, height, pixels: vec![0; 3 * width as usize * height as usize] }
    }

    pub fn get(&self, x: u32, y: u32) -> [u8; 3] {
        let i = 3 * (y as usize * self.width as usize + x as usize);
        [self.pixels[i], self.pixels[i + 1], self.pixels[i + 2]]
    }

    /// Sets a pixel; outside the picture, nothing.
    pub fn put(&mut self, x: i64, y: i64, rgb: [u8; 3]) {
        if (0..i64::from(self.width)).contains(&x) && (0..i64::from(self.height)).contains(&y) {
            let i = 3 * (y as usize * self.width as usize + x as usize);
            self.pixels[i..i + 3].copy_from_slice(&rgb);
        }
    }

    /// Pixel of a zone point in a picture of a `size_m` zone (fractional; north up).
    pub fn pixel_of(&self, size_m: f64, x_m: f64, y_m: f64) -> (f64, f64) {
        (x_m / size_m * f64::from(self.width), (1.0 - y_m / size_m) * f64::from(self.height))
    }

    /// A circle outline of radius `r_px` around pixel (cx, cy), `thickness_px` wide.
    pub fn circle(&mut self, (cx, cy): (f64, f64), r_px: f64, thickness_px: f64, rgb: [u8; 3]) {
        let reach = (r_px + thickness_px).ceil() as i64;
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                let (x, y) = (cx.floor() as i64 + dx, cy.floor() as i64 + dy);
                let d = (x as f64 + 0.5 - cx).hypot(y as f64 + 0.5 - cy);
                if (d - r_px).abs() <= thickness_px / 2.0 {
                    self.put(x, y, rgb);
                }
            }
        }
    }

    /// A filled disc of radius `r_px` around pixel (cx, cy).
    pub fn disc(&mut self, (cx, cy): (f64, f64), r_px: f64, rgb: [u8; 3]) {
        let reach = r_px.ceil() as i64;
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                let (x, y) = (cx.floor() as i64 + dx, cy.floor() as i64 + dy);
                if (x as f64 + 0.5 - cx).hypot(y as f64 + 0.5 - cy) <= r_px {
                    self.put(x, y, rgb);
                }
            }
        }
    }

    /// The picture as PNG bytes.
    pub fn encode_png(&self) -> Result<Vec<u8>, TerrainError> {
        let mut out = Vec::new();
        let mut encoder = png::Encoder::new(&mut out, self.width, self.height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder
            .write_header()
            .and_then(|mut w| w.write_image_data(&self.pixels))
            .map_err(|e| TerrainError::Export { file: "hillshade PNG".into(), message: e.to_string() })?;
        Ok(out)
    }
}

/// Elevation tint from low to high: dark rust, ochre, pale dust.
const TINT: [[f64; 3]; 3] = [[0.56, 0.30, 0.17], [0.76, 0.48, 0.30], [0.92, 0.76, 0.58]];

fn tint(t: f64) -> [f64; 3] {
    let t = t.clamp(0.0, 1.0) * 2.0;
    let (a, b, f) = if t < 1.0 { (TINT[0], TINT[1], t) } else { (TINT[1], TINT[2], t - 1.0) };
    [0, 1, 2].map(|c| a[c] + (b[c] - a[c]) * f)
}

/// The zone as a `size_px × size_px` hillshade with the default lighting.
pub fn hillshade_rgb(terrain: &Terrain, size_px: u32) -> RgbImage {
    hillshade_rgb_with(terrain, size_px, &Hillshade::default())
}

/// The zone as a `size_px × size_px` hillshade.
pub fn hillshade_rgb_with(terrain: &Terrain, size_px: u32, light: &Hillshade) -> RgbImage {
    let n = size_px.max(1) as usize;
    let step = terrain.size_m() / n as f64;
    // Heights at pixel centres with a one-pixel border, row 0 north.
    let side = n + 2;
    let at = |k: usize| (k as f64 - 0.5) * step;
    let mut h = vec![0.0; side * side];
    for r in 0..side {
        for c in 0..side {
            h[r * side + c] = terrain.ground_height_m(at(c), terrain.size_m() - at(r));
        }
    }
    let mut sorted: Vec<f64> = h.clone();
    sorted.sort_by(f64::total_cmp);
    let (lo, hi) = (sorted[sorted.len() / 100], sorted[sorted.len() * 99 / 100]);
    let (az, el) = (light.sun_azimuth_deg.to_radians(), light.sun_elevation_deg.to_radians());
    let sun = [az.sin() * el.cos(), az.cos() * el.cos(), el.sin()];
    let z = light.vertical_exaggeration;
    let mut image = RgbImage::new(n as u32, n as u32);
    for r in 0..n {
        for c in 0..n {
            let v = |dr: usize, dc: usize| h[(r + dr) * side + c + dc];
            let dzdx = z * (v(1, 2) - v(1, 0)) / (2.0 * step);
            // Rows run southward, so north is the row above.
            let dzdy = z * (v(0, 1) - v(2, 1)) / (2.0 * step);
            let norm = (dzdx * dzdx + dzdy * dzdy + 1.0).sqrt();
            let lambert = ((-dzdx * sun[0] - dzdy * sun[1] + sun[2]) / norm).max(0.0);
            let shade = 0.25 + 0.75 * lambert / sun[2].max(0.1);
            let colour = tint((v(1, 1) - lo) / (hi - lo).max(1e-9));
            image.put(c as i64, r as i64, colour.map(|k| (k * shade * 255.0).clamp(0.0, 255.0) as u8));
        }
    }
    image
}

/// The zone as a PNG hillshade of `size_px × size_px`.
pub fn hillshade_png(terrain: &Terrain, size_px: u32) -> Result<Vec<u8>, TerrainError> {
    hillshade_rgb(terrain, size_px).encode_png()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terrain_image_overlays_and_png_round_trip() {
        let mut image = RgbImage::new(20, 10);
        image.circle((10.5, 5.5), 4.0, 1.0, [255, 0, 0]);
        image.disc((2.0, 2.0), 1.0, [0, 255, 0]);
        image.put(-1, 3, [1, 1, 1]);
        assert_eq!(image.get(14, 5), [255, 0, 0]);
        assert_eq!(image.get(10, 5), [0, 0, 0]);
        assert_eq!(image.get(1, 1), [0, 255, 0]);
        assert_eq!(image.pixel_of(100.0, 50.0, 100.0), (10.0, 0.0));
        let png = image.encode_png().unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(png));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let frame = reader.next_frame(&mut buf).unwrap();
        assert_eq!((frame.width, frame.height), (20, 10));
        assert_eq!(&buf[..frame.buffer_size()], &image.pixels[..]);
    }
}
