//! Writes a region of the terrain to a folder for other tools: `height.png`
//! (16-bit grayscale ground heights, row 0 the north edge), `height.json`
//! (how to turn counts into metres), `rocks.csv` and `craters.csv`. A
//! `height.png` of the whole zone loads back as `[terrain] dem`.

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{Terrain, TerrainError, MIN_ROCK_DIAMETER_M};

/// The contents of `height.json`: height = count·height_scale_m + height_offset_m.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HeightJson {
    pub cell_m: f64,
    /// Zone coordinates of the south-west (bottom-left) pixel.
    pub origin_m: [f64; 2],
    pub height_scale_m: f64,
    pub height_offset_m: f64,
    pub width_px: usize,
    pub height_px: usize,
}

/// What an export leaves out.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ExportOptions {
    /// Rocks smaller than this are not listed (None: half an export cell, at least 5 cm).
    pub min_rock_diameter_m: Option<f64>,
}

/// Exports `region` = (x0, y0, x1, y1) at `cell_m` with the default options.
pub fn export(terrain: &Terrain, dir: &Path, region: (f64, f64, f64, f64), cell_m: f64) -> Result<(), TerrainError> {
    export_with(terrain, dir, region, cell_m, &ExportOptions::default())
}

/// Exports `region` = (x0, y0, x1, y1) at `cell_m` into `dir` (created if missing).
pub fn export_with(
    terrain: &Terrain,
    dir: &Path,
    (x0, y0, x1, y1): (f64, f64, f64, f64),
    cell_m: f64,
    options: &ExportOptions,
) -> Result<(), TerrainError> {
    let fail = |file: &Path, message: String| TerrainError::Export { file: file.display().to_string(), message };
    if !(cell_m > 0.0 && x1 > x0 && y1 > y0) {
        return Err(fail(
            dir,
            format!("needs cell_m > 0 and a non-empty region, got {cell_m} m over ({x0}, {y0})–({x1}, {y1})"),
        ));
    }
    let (width, height) = (((x1 - x0) / cell_m + 1e-9) as usize + 1, ((y1 - y0) / cell_m + 1e-9) as usize + 1);
    if width.saturating_mul(height) > 1 << 28 {
        return Err(fail(dir, format!("{width}×{height} pixels is too large; use a coarser cell_m")));
    }
    std::fs::create_dir_all(dir).map_err(|e| fail(dir, e.to_string()))?;

    // Heights row 0 north, then the scale: the finest of 1, 2, 5 × 10^n mm that spans the range.
    let heights: Vec<f64> = (0..height)
        .flat_map(|row| (0..width).map(move |col| (col, row)))
        .map(|(col, row)| terrain.ground_height_m(x0 + col as f64 * cell_m, y0 + (height - 1 - row) as f64 * cell_m))
        .collect();
    let lo = heights.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = heights.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let offset = lo.floor();
    let scale = [1.0, 2.0, 5.0]
        .iter()
        .flat_map(|m| (-3..6).map(move |e| m * 10f64.powi(e)))
        .filter(|s| (hi - offset) / s <= 65535.0)
        .fold(f64::INFINITY, f64::min);
    let mut counts = Vec::with_capacity(2 * heights.len());
    for h in &heights {
        let count = ((h - offset) / scale).round().clamp(0.0, 65535.0) as u16;
        counts.extend_from_slice(&count.to_be_bytes());
    }
    let png_path = dir.join("height.png");
    let file = std::fs::File::create(&png_path).map_err(|e| fail(&png_path, e.to_string()))?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), width as u32, height as u32);
    encoder.set_color(png::ColorType::Grayscale);
    encoder.set_depth(png::BitDepth::Sixteen);
    encoder.write_header().and_then(|mut w| w.write_image_data(&counts)).map_err(|e| fail(&png_path, e.to_string()))?;

    let json = HeightJson {
        cell_m,
        origin_m: [x0, y0],
        height_scale_m: scale,
        height_offset_m: offset,
        width_px: width,
        height_px: height,
    };
    let json_path = dir.join("height.json");
    let text = serde_json::to_string_pretty(&json).map_err(|e| fail(&json_path, e.to_string()))?;
    std::fs::write(&json_path, text + "\n").map_err(|e| fail(&json_path, e.to_string()))?;

    let smallest = options.min_rock_diameter_m.unwrap_or((cell_m / 2.0).max(MIN_ROCK_DIAMETER_M));
    let mut rocks = Vec::new();
    terrain.rocks_in(x0, y0, x1, y1, &mut rocks);
    write_csv(
        &dir.join("rocks.csv"),
        "x_m,y_m,diameter_m,height_m",
        rocks.iter().filter(|r| r.diameter_m >= smallest).map(|r| [r.x_m, r.y_m, r.diameter_m, r.height_m]),
    )?;
    let inside = |x: f64, y: f64| x >= x0 && x < x1 && y >= y0 && y < y1;
    write_csv(
        &dir.join("craters.csv"),
        "x_m,y_m,diameter_m,depth_m",
        terrain.craters().iter().filter(|c| inside(c.x_m, c.y_m)).map(|c| [c.x_m, c.y_m, c.diameter_m, c.depth_m]),
    )
}

fn write_csv(path: &Path, header: &str, rows: impl Iterator<Item = [f64; 4]>) -> Result<(), TerrainError> {
    let fail = |e: std::io::Error| TerrainError::Export { file: path.display().to_string(), message: e.to_string() };
    let mut out = std::io::BufWriter::new(std::fs::File::create(path).map_err(fail)?);
    writeln!(out, "{header}").map_err(fail)?;
    for [a, b, c, d] in rows {
        writeln!(out, "{a:.3},{b:.3},{c:.3},{d:.3}").map_err(fail)?;
    }
    out.flush().map_err(fail)
}
