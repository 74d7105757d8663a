//! `map.png`: a bird's-eye view of the zone with the lander, the caches, their
//! hint circles and every rover's path. North is up, x east.

use std::io::Write;

use protocol::names::Role;

use crate::plot::Canvas;
use crate::world::World;
use crate::zone::CacheState;

const GRID: [u8; 3] = [150, 120, 90];
const LANDER: [u8; 3] = [20, 20, 20];
const HINT: [u8; 3] = [120, 100, 80];
const CACHE_RETURNED: [u8; 3] = [30, 150, 60];
const CACHE_MISSED: [u8; 3] = [200, 30, 30];
/// Path colours by role and index: scouts blue, retrieval rovers orange/purple/teal.
const SCOUT: [[u8; 3]; 2] = [[20, 70, 200], [60, 140, 230]];
const RETRIEVAL: [[u8; 3]; 4] = [[230, 120, 0], [140, 40, 170], [0, 140, 140], [180, 140, 0]];

/// Pixels per metre and the zone's size, north up.
struct Frame {
    size: usize,
    scale: f64,
}

impl Frame {
    fn px(&self, x_m: f64, y_m: f64) -> (f64, f64) {
        (x_m * self.scale, (self.size as f64) - y_m * self.scale)
    }
}

/// Renders the map as PNG into `out`.
pub fn write_map_png(world: &World, size_px: u32, out: impl Write) -> Result<(), png::EncodingError> {
    draw(world, size_px, &MapLayers { paths: true, crude: false }).write_png(out)
}

/// What `bismarc terrain` draws: the zone as the rovers land on it.
pub fn write_terrain_png(world: &World, size_px: u32, crude: bool, out: impl Write) -> Result<(), png::EncodingError> {
    draw(world, size_px, &MapLayers { paths: false, crude }).write_png(out)
}

struct MapLayers {
    paths: bool,
    /// Tint by the crude map's 4-bit labels (green smooth → red impassable).
    crude: bool,
}

fn draw(world: &World, size_px: u32, layers: &MapLayers) -> Canvas {
    let zone = world.zone();
    let size = size_px as usize;
    // The hillshaded terrain, tinted toward Mars' butterscotch.
    let shade = crate::terrain::hillshade_rgb(world.terrain(), size_px);
    let tinted = shade.pixels.chunks(3).flat_map(|p| tint(p[0])).collect();
    let mut c = Canvas::from_rgb(size, size, tinted);
    if layers.crude {
        overlay_crude(&mut c, world);
    }
    let f = Frame { size, scale: size as f64 / zone.size_m };
    // A faint grid line every 100 m (every 10 m on small zones).
    let step = if zone.size_m > 300.0 { 100.0 } else { 10.0 };
    let mut g = step;
    while g < zone.size_m {
        let (gx, _) = f.px(g, 0.0);
        let (_, gy) = f.px(0.0, g);
        c.line((gx, 0.0), (gx, size as f64), 1.0, GRID);
        c.line((0.0, gy), (size as f64, gy), 1.0, GRID);
        g += step;
    }
    for cache in &zone.caches {
        let (hx, hy) = f.px(cache.hint_x_m, cache.hint_y_m);
        c.ring(hx, hy, world_radius(world) * f.scale, HINT);
    }
    let (mut scouts, mut retrievals) = (0, 0);
    for (spec, body) in world.paths().filter(|_| layers.paths) {
        let color = if spec.role == Role::Scout {
            scouts += 1;
            SCOUT[(scouts - 1) % SCOUT.len()]
        } else {
            retrievals += 1;
            RETRIEVAL[(retrievals - 1) % RETRIEVAL.len()]
        };
        let mut points = body.path.iter().map(|&(x, y)| f.px(f64::from(x), f64::from(y))).collect::<Vec<_>>();
        points.push(f.px(body.x_m, body.y_m));
        for w in points.windows(2) {
            c.line(w[0], w[1], 2.0, color);
        }
        let (x, y) = f.px(body.x_m, body.y_m);
        c.disc(x, y, 3.0, color);
    }
    for cache in &zone.caches {
        let (x, y) = f.px(cache.x_m, cache.y_m);
        let color = if cache.state == CacheState::Returned { CACHE_RETURNED } else { CACHE_MISSED };
        c.disc(x, y, 4.0, color);
    }
    let (lx, ly) = f.px(zone.lander_x_m, zone.lander_y_m);
    for d in -6..=6 {
        let d = f64::from(d);
        c.disc(lx + d, ly + d, 1.0, LANDER);
        c.disc(lx + d, ly - d, 1.0, LANDER);
    }

    let legend = if layers.paths {
        "bismarc map: lander X, caches (green home, red not), hint circles, paths"
    } else {
        "bismarc terrain: lander X, caches (red), their hint circles"
    };
    c.text(8, 8, legend, [40, 30, 20]);
    c.text(8, 20, &format!("{} m zone, north up; scout blue, retrieval orange/purple", zone.size_m), [40, 30, 20]);
    c
}

/// Blends each pixel toward the colour of its crude-map cell's label.
fn overlay_crude(c: &mut Canvas, world: &World) {
    let crude = world.terrain().crude_map();
    let size_m = world.terrain().size_m();
    for y in 0..c.height {
        for x in 0..c.width {
            let (xm, ym) =
                ((x as f64 + 0.5) / c.width as f64 * size_m, size_m - (y as f64 + 0.5) / c.height as f64 * size_m);
            let label = f64::from(crude.label(xm, ym)) / 15.0;
            let hue = [(255.0 * label) as u8, (255.0 * (1.0 - label)) as u8, 40];
            c.blend(x, y, hue, 0.35);
        }
    }
}

fn world_radius(world: &World) -> f64 {
    world.hint_radius_m()
}

/// A gray level of the hillshade as a Mars-ish colour.
fn tint(gray: u8) -> [u8; 3] {
    let g = f64::from(gray) / 255.0;
    [(90.0 + 150.0 * g) as u8, (60.0 + 130.0 * g) as u8, (40.0 + 100.0 * g) as u8]
}

/// `paths.json`: every rover's recorded path, start first and its last
/// position last, for tools outside the world process (campaign pictures):
/// `{"rovers":[{"name":…,"role":…,"path":[[x,y],…]}]}`.
pub fn paths_json(world: &World) -> serde_json::Value {
    let rovers: Vec<serde_json::Value> = world
        .paths()
        .map(|(spec, body)| {
            let mut path: Vec<[f32; 2]> = body.path.iter().map(|&(x, y)| [x, y]).collect();
            path.push([body.x_m as f32, body.y_m as f32]);
            serde_json::json!({ "name": spec.name, "role": spec.role.as_str(), "path": path })
        })
        .collect();
    serde_json::json!({ "rovers": rovers })
}
