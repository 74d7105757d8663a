//! A small RGB canvas for the pictures the world writes (map.png,
//! bandwidth.png): dots, discs, lines, rings, rectangles, 8×8 text, PNG out.

use std::io::Write;

use font8x8::{UnicodeFonts, BASIC_FONTS};

pub type Rgb = [u8; 3];

pub struct Canvas {
    pub width: usize,
    pub height: usize,
    rgb: Vec<u8>,
}

impl Canvas {
    pub fn new(width: usize, height: usize, background: Rgb) -> Self {
        let mut rgb = Vec::with_capacity(width * height * 3);
        for _ in 0..width * height {
            rgb.extend_from_slice(&background);
        }
        Self { width, height, rgb }
    }

    pub fn dot(&mut self, x: f64, y: f64, color: Rgb) {
        if x < 0.0 || y < 0.0 {
            return;
        }
        let (x, y) = (x as usize, y as usize);
        if x < self.width && y < self.height {
            let i = (y * self.width + x) * 3;
            self.rgb[i..i + 3].copy_from_slice(&color);
        }
    }

    pub fn disc(&mut self, x: f64, y: f64, r: f64, color: Rgb) {
        let r2 = r * r;
        let ri = r.ceil() as i64;
        for dy in -ri..=ri {
            for dx in -ri..=ri {
                if (dx * dx + dy * dy) as f64 <= r2 {
                    self.dot(x + dx as f64, y + dy as f64, color);
                }
            }
        }
    }

    pub fn line(&mut self, (x0, y0): (f64, f64), (x1, y1): (f64, f64), width: f64, color: Rgb) {
        let steps = (x1 - x0).abs().max((y1 - y0).abs()).ceil().max(1.0) as usize;
        for s in 0..=steps {
            let t = s as f64 / steps as f64;
            self.disc(x0 + t * (x1 - x0), y0 + t * (y1 - y0), width / 2.0, color);
        }
    }

    pub fn ring(&mut self, x: f64, y: f64, r: f64, color: Rgb) {
        let n = (r * 8.0).max(32.0) as usize;
        for k in 0..n {
            let a = k as f64 / n as f64 * std::f64::consts::TAU;
            self.dot(x + r * a.cos(), y + r * a.sin(), color);
        }
    }

    /// Mixes `color` into one pixel with weight `alpha` (0–1).
    pub fn blend(&mut self, x: usize, y: usize, color: Rgb, alpha: f64) {
        if x < self.width && y < self.height {
            let i = (y * self.width + x) * 3;
            for (px, c) in self.rgb[i..i + 3].iter_mut().zip(color) {
                let old = f64::from(*px);
                *px = (old + (f64::from(c) - old) * alpha) as u8;
            }
        }
    }

    /// Fills the rectangle [x0, x1) × [y0, y1) in pixels.
    pub fn rect(&mut self, x0: usize, y0: usize, x1: usize, y1: usize, color: Rgb) {
        for y in y0..y1.min(self.height) {
            for x in x0..x1.min(self.width) {
                let i = (y * self.width + x) * 3;
                self.rgb[i..i + 3].copy_from_slice(&color);
            }
        }
    }

    /// A canvas over an existing RGB8 picture (row-major, `width × height × 3` bytes).
    pub fn from_rgb(width: usize, height: usize, rgb: Vec<u8>) -> Self {
        assert_eq!(rgb.len(), width * height * 3, "an RGB8 buffer of the stated size");
        Self { width, height, rgb }
    }

    /// Writes `text` in the 8×8 font with its top-left corner at (x, y).
    pub fn text(&mut self, x: usize, y: usize, text: &str, color: Rgb) {
        for (k, ch) in text.chars().enumerate() {
            let Some(glyph) = BASIC_FONTS.get(ch) else { continue };
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..8 {
                    if bits & (1 << col) != 0 {
                        self.dot((x + k * 8 + col) as f64, (y + row) as f64, color);
                    }
                }
            }
        }
    }

    /// Encodes the canvas as an RGB PNG into `out`.
    pub fn write_png(&self, out: impl Write) -> Result<(), png::EncodingError> {
        let mut encoder = png::Encoder::new(out, self.width as u32, self.height as u32);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(&self.rgb)?;
        writer.finish()
    }
}
