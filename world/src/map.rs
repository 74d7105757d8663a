//! `map.png`: a bird's-eye view of the zone with the lander, the caches, their
//! hint circles and every rover's path. North is up, x east.

use std::io::Write;

use protocol::names::Role;

use crate::world::World;
use crate::zone::CacheState;

const BACKGROUND: [u8; 3] = [222, 196, 160];
const GRID: [u8; 3] = [205, 178, 142];
const LANDER: [u8; 3] = [20, 20, 20];
const HINT: [u8; 3] = [120, 100, 80];
const CACHE_RETURNED: [u8; 3] = [30, 150, 60];
const CACHE_MISSED: [u8; 3] = [200, 30, 30];
/// Path colours by role and index: scouts blue, retrieval rovers orange/purple/teal.
const SCOUT: [[u8; 3]; 2] = [[20, 70, 200], [60, 140, 230]];
const RETRIEVAL: [[u8; 3]; 4] = [[230, 120, 0], [140, 40, 170], [0, 140, 140], [180, 140, 0]];

struct Canvas {
    size: usize,
    scale: f64,
    rgb: Vec<u8>,
}

impl Canvas {
    fn new(size: usize, zone_m: f64) -> Self {
        let mut rgb = Vec::with_capacity(size * size * 3);
        for _ in 0..size * size {
            rgb.extend_from_slice(&BACKGROUND);
        }
        Self { size, scale: size as f64 / zone_m, rgb }
    }

    fn px(&self, x_m: f64, y_m: f64) -> (f64, f64) {
        (x_m * self.scale, (self.size as f64) - y_m * self.scale)
    }

    fn dot(&mut self, x: f64, y: f64, color: [u8; 3]) {
        if x < 0.0 || y < 0.0 {
            return;
        }
        let (x, y) = (x as usize, y as usize);
        if x < self.size && y < self.size {
            let i = (y * self.size + x) * 3;
            self.rgb[i..i + 3].copy_from_slice(&color);
        }
    }

    fn disc(&mut self, x: f64, y: f64, r: f64, color: [u8; 3]) {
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

    fn line(&mut self, (x0, y0): (f64, f64), (x1, y1): (f64, f64), width: f64, color: [u8; 3]) {
        let steps = (x1 - x0).abs().max((y1 - y0).abs()).ceil().max(1.0) as usize;
        for s in 0..=steps {
            let t = s as f64 / steps as f64;
            self.disc(x0 + t * (x1 - x0), y0 + t * (y1 - y0), width / 2.0, color);
        }
    }

    fn ring(&mut self, x: f64, y: f64, r: f64, color: [u8; 3]) {
        let n = (r * 8.0).max(32.0) as usize;
        for k in 0..n {
            let a = k as f64 / n as f64 * std::f64::consts::TAU;
            self.dot(x + r * a.cos(), y + r * a.sin(), color);
        }
    }
}

/// Renders the map as PNG into `out`.
pub fn write_map_png(world: &World, size_px: u32, out: impl Write) -> Result<(), png::EncodingError> {
    let zone = world.zone();
    let size = size_px as usize;
    let mut c = Canvas::new(size, zone.size_m);
    // A grid line every 100 m (every 10 m on small zones).
    let step = if zone.size_m > 300.0 { 100.0 } else { 10.0 };
    let mut g = step;
    while g < zone.size_m {
        let (gx, _) = c.px(g, 0.0);
        let (_, gy) = c.px(0.0, g);
        c.line((gx, 0.0), (gx, size as f64), 1.0, GRID);
        c.line((0.0, gy), (size as f64, gy), 1.0, GRID);
        g += step;
    }
    for cache in &zone.caches {
        let (hx, hy) = c.px(cache.hint_x_m, cache.hint_y_m);
        c.ring(hx, hy, world_radius(world) * c.scale, HINT);
    }
    let (mut scouts, mut retrievals) = (0, 0);
    for (spec, body) in world.paths() {
        let color = if spec.role == Role::Scout {
            scouts += 1;
            SCOUT[(scouts - 1) % SCOUT.len()]
        } else {
            retrievals += 1;
            RETRIEVAL[(retrievals - 1) % RETRIEVAL.len()]
        };
        let mut points = body.path.iter().map(|&(x, y)| c.px(f64::from(x), f64::from(y))).collect::<Vec<_>>();
        points.push(c.px(body.x_m, body.y_m));
        for w in points.windows(2) {
            c.line(w[0], w[1], 2.0, color);
        }
        let (x, y) = c.px(body.x_m, body.y_m);
        c.disc(x, y, 3.0, color);
    }
    for cache in &zone.caches {
        let (x, y) = c.px(cache.x_m, cache.y_m);
        let color = if cache.state == CacheState::Returned { CACHE_RETURNED } else { CACHE_MISSED };
        c.disc(x, y, 4.0, color);
    }
    let (lx, ly) = c.px(zone.lander_x_m, zone.lander_y_m);
    for d in -6..=6 {
        let d = f64::from(d);
        c.disc(lx + d, ly + d, 1.0, LANDER);
        c.disc(lx + d, ly - d, 1.0, LANDER);
    }

    let mut encoder = png::Encoder::new(out, size_px, size_px);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(&c.rgb)?;
    writer.finish()
}

fn world_radius(world: &World) -> f64 {
    world.hint_radius_m()
}
