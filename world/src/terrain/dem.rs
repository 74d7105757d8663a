//! Loading a real heightmap as the base heightfield: a 16-bit grayscale PNG
//! or binary PGM (P5, maxval > 255), `terrain.cell_size_m` per pixel,
//! height = count·`height_scale_m` + `height_offset_m`, row 0 the north
//! edge, the zone's south-west corner at the bottom-left pixel.

use std::path::Path;

use protocol::config::TerrainSection;

use super::heightfield::Grid;
use super::TerrainError;

/// Most grid nodes a DEM may put over the zone (a 4096 × 4096 grid, 64 MB).
const MAX_NODES: usize = 4096 * 4096;

/// A decoded heightmap: counts row-major, row 0 north.
#[derive(Debug, PartialEq, Eq)]
pub(crate) struct Counts {
    pub width: usize,
    pub height: usize,
    pub data: Vec<u16>,
}

/// The DEM of `cfg.dem` as a grid over the zone.
pub(crate) fn load(cfg: &TerrainSection, path: &Path) -> Result<Grid, TerrainError> {
    let fail = |problem: String| TerrainError::Dem { file: path.display().to_string(), problem };
    let bytes = std::fs::read(path).map_err(|e| fail(format!("cannot be read: {e}")))?;
    let counts = decode(&bytes).map_err(fail)?;
    let cell = cfg.cell_size_m;
    let nodes = (cfg.size_m / cell - 1e-9).ceil() as usize + 1;
    if counts.width < nodes || counts.height < nodes {
        let covered = |px: usize| px.saturating_sub(1) as f64 * cell;
        return Err(fail(format!(
            "is {}×{} pixels, covering {} m × {} m at terrain.cell_size_m = {cell} m, but the zone \
             (terrain.size_m = {} m) needs at least {nodes}×{nodes} pixels; use a larger DEM, a larger \
             terrain.cell_size_m or a smaller terrain.size_m",
            counts.width,
            counts.height,
            covered(counts.width),
            covered(counts.height),
            cfg.size_m
        )));
    }
    if nodes * nodes > MAX_NODES {
        return Err(fail(format!(
            "would put {nodes}×{nodes} nodes over the zone at terrain.cell_size_m = {cell} m, more than \
             4096×4096; use a coarser DEM"
        )));
    }
    let mut grid = Grid::flat(nodes, nodes, cell);
    for j in 0..nodes {
        let image_row = counts.height - 1 - j;
        let src = &counts.data[image_row * counts.width..image_row * counts.width + nodes];
        for (h, &c) in grid.data[j * nodes..(j + 1) * nodes].iter_mut().zip(src) {
            *h = (f64::from(c) * cfg.height_scale_m + cfg.height_offset_m) as f32;
        }
    }
    Ok(grid)
}

/// Decodes a 16-bit grayscale PNG or a binary PGM with maxval > 255.
pub(crate) fn decode(bytes: &[u8]) -> Result<Counts, String> {
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        decode_png(bytes)
    } else if bytes.starts_with(b"P5") {
        decode_pgm(bytes)
    } else if bytes.starts_with(b"P2") {
        Err("is an ASCII PGM (P2); save it as a binary PGM (P5) or a 16-bit grayscale PNG".into())
    } else {
        Err("is neither a PNG nor a binary PGM (P5) image; terrain.dem needs a 16-bit grayscale heightmap".into())
    }
}

fn decode_png(bytes: &[u8]) -> Result<Counts, String> {
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::IDENTITY);
    let mut reader = decoder.read_info().map_err(|e| format!("is not a readable PNG: {e}"))?;
    let (color, depth) = reader.output_color_type();
    if color != png::ColorType::Grayscale || depth != png::BitDepth::Sixteen {
        return Err(format!(
            "is a {}-bit {color:?} PNG; terrain.dem needs 16-bit grayscale (one channel of 16-bit counts)",
            depth as u8
        ));
    }
    let mut buf = vec![0; reader.output_buffer_size()];
    let frame = reader.next_frame(&mut buf).map_err(|e| format!("is a damaged PNG: {e}"))?;
    let (width, height) = (frame.width as usize, frame.height as usize);
    let data = buf[..frame.buffer_size()]
        .chunks_exact(frame.line_size)
        .flat_map(|line| line[..2 * width].chunks_exact(2).map(|b| u16::from_be_bytes([b[0], b[1]])))
        .collect();
    Ok(Counts { width, height, data })
}

fn decode_pgm(bytes: &[u8]) -> Result<Counts, String> {
    // Header: "P5", width, height, maxval, separated by whitespace and # comments, then one whitespace byte.
    let mut at = 2;
    let mut field = || -> Result<usize, String> {
        loop {
            match bytes.get(at) {
                Some(b'#') => {
                    while bytes.get(at).is_some_and(|&b| b != b'\n') {
                        at += 1;
                    }
                }
                Some(b) if b.is_ascii_whitespace() => at += 1,
                _ => break,
            }
        }
        let start = at;
        while bytes.get(at).is_some_and(u8::is_ascii_digit) {
            at += 1;
        }
        std::str::from_utf8(&bytes[start..at])
            .ok()
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| "is a PGM with a damaged header".to_owned())
    };
    let (width, height, maxval) = (field()?, field()?, field()?);
    if maxval <= 255 {
        return Err(format!("is an 8-bit PGM (maxval {maxval}); terrain.dem needs 16-bit counts (maxval > 255)"));
    }
    if maxval > 65535 || width == 0 || height == 0 {
        return Err(format!("is a PGM with an invalid header ({width}×{height}, maxval {maxval})"));
    }
    let data_start = at + 1;
    let need = width.checked_mul(height).and_then(|n| n.checked_mul(2)).ok_or("is a PGM too large to load")?;
    let pixels = bytes
        .get(data_start..data_start + need)
        .ok_or_else(|| format!("is a truncated PGM: {width}×{height} pixels need {need} bytes of data"))?;
    let data = pixels.chunks_exact(2).map(|b| u16::from_be_bytes([b[0], b[1]])).collect();
    Ok(Counts { width, height, data })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terrain_pgm_with_comments_decodes() {
        let mut bytes = b"P5\n# made by hand\n2 1\n65535\n".to_vec();
        bytes.extend_from_slice(&[0x01, 0x02, 0xff, 0xfe]);
        assert_eq!(decode(&bytes), Ok(Counts { width: 2, height: 1, data: vec![0x0102, 0xfffe] }));
    }

    #[test]
    fn terrain_bad_heightmaps_say_what_is_wrong() {
        assert!(decode(b"P5 2 1 255\n\x01\x02").unwrap_err().contains("8-bit"));
        assert!(decode(b"P5 2 2 65535\n\x01\x02").unwrap_err().contains("truncated"));
        assert!(decode(b"hello").unwrap_err().contains("neither a PNG nor"));
        assert!(decode(b"P2 1 1 65535 7").unwrap_err().contains("ASCII"));
        assert!(decode(b"\x89PNG\r\n\x1a\nrest").unwrap_err().contains("PNG"));
    }
}
