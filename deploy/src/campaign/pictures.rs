//! The campaign's pictures: `paths.png` (like the paper's Fig. 10: four
//! missions' scout paths on the hillshade, caches as circles, filled when
//! missed, the start as a cross), `sols.png` (completion sols) and
//! `causes.png` (failure causes).

use std::path::Path;

use anyhow::Context;
use rusqlite::Connection;

use world::plot::{Canvas, Rgb};
use world::terrain::Terrain;

use super::store::{decode_points, CAMPAIGN};
use super::table::Table;

const PANEL: usize = 400;
const GAP: usize = 8;
const WHITE: Rgb = [255, 255, 255];
const INK: Rgb = [30, 30, 30];
const BAR: Rgb = [70, 110, 170];
const PAPER: Rgb = [250, 250, 246];

/// One panel of paths.png.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    pub idx: u32,
    pub path: Vec<(f32, f32)>,
    /// (x, y, returned)
    pub caches: Vec<(f64, f64, bool)>,
}

/// Up to four missions with a scout path: a total failure and a partial one
/// first if there are any (the interesting ones, like the paper's Mission
/// 329), then the lowest indices.
pub fn choose_panels(conn: &Connection, missions: u32) -> rusqlite::Result<Vec<Panel>> {
    let mut q = conn.prepare(
        "SELECT m.idx, m.caches_returned, m.caches_total FROM mission m
         WHERE m.campaign = ?1 AND m.idx < ?2 AND EXISTS (SELECT 1 FROM path p WHERE p.campaign = m.campaign AND p.idx = m.idx)
         ORDER BY m.idx",
    )?;
    let rows: Vec<(u32, u32, u32)> = q
        .query_map([CAMPAIGN, i64::from(missions)], |r| Ok((r.get::<_, i64>(0)? as u32, r.get(1)?, r.get(2)?)))?
        .collect::<Result<_, _>>()?;
    let mut picked: Vec<u32> = Vec::new();
    if let Some(r) = rows.iter().find(|r| r.1 == 0) {
        picked.push(r.0);
    }
    if let Some(r) = rows.iter().find(|r| r.1 > 0 && r.1 < r.2) {
        picked.push(r.0);
    }
    for r in &rows {
        if picked.len() >= 4 {
            break;
        }
        if !picked.contains(&r.0) {
            picked.push(r.0);
        }
    }
    picked.sort_unstable();
    picked
        .into_iter()
        .map(|idx| {
            let path: Vec<u8> = conn.query_row(
                "SELECT points FROM path WHERE campaign = ?1 AND idx = ?2 ORDER BY rover LIMIT 1",
                [CAMPAIGN, i64::from(idx)],
                |r| r.get(0),
            )?;
            let mut q =
                conn.prepare("SELECT x_m, y_m, returned FROM cache WHERE campaign = ?1 AND idx = ?2 ORDER BY cache")?;
            let caches = q
                .query_map([CAMPAIGN, i64::from(idx)], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)))?
                .collect::<Result<_, _>>()?;
            Ok(Panel { idx, path: decode_points(&path), caches })
        })
        .collect()
}

/// Fig. 10: a 2×2 grid of panels on the zone's hillshade.
pub fn paths_png(terrain: &Terrain, panels: &[Panel]) -> Canvas {
    let (side, height) = (2 * PANEL + 3 * GAP, 2 * PANEL + 3 * GAP + 16);
    let shade = world::terrain::hillshade_rgb(terrain, PANEL as u32);
    let origin = |slot: usize| (GAP + (slot % 2) * (PANEL + GAP), 16 + GAP + (slot / 2) * (PANEL + GAP));
    let mut rgb: Vec<u8> = std::iter::repeat_n(PAPER, side * height).flatten().collect();
    for slot in 0..4 {
        let (ox, oy) = origin(slot);
        for y in 0..PANEL {
            for x in 0..PANEL {
                // The hillshade in gray, as in the paper's figure.
                // Darkened, so the white paths and circles stand out.
                let g = (f64::from(shade.pixels.get((y * PANEL + x) * 3).copied().unwrap_or(0)) * 0.7) as u8;
                let k = ((oy + y) * side + ox + x) * 3;
                rgb[k..k + 3].copy_from_slice(&[g, g, g]);
            }
        }
    }
    let mut c = Canvas::from_rgb(side, height, rgb);
    let scale = PANEL as f64 / terrain.size_m();
    for slot in 0..4 {
        let (ox, oy) = origin(slot);
        let Some(p) = panels.get(slot) else {
            c.rect(ox, oy, ox + 100, oy + 20, INK);
            c.text(ox + 6, oy + 6, "no mission", WHITE);
            continue;
        };
        let px = |x: f64, y: f64| (ox as f64 + x * scale, oy as f64 + PANEL as f64 - y * scale);
        let points: Vec<(f64, f64)> = p.path.iter().map(|&(x, y)| px(f64::from(x), f64::from(y))).collect();
        for w in points.windows(2) {
            c.line(w[0], w[1], 1.5, WHITE);
        }
        for &(x, y, returned) in &p.caches {
            let (x, y) = px(x, y);
            if returned {
                c.ring(x, y, 6.0, WHITE);
            } else {
                c.disc(x, y, 6.0, WHITE);
            }
        }
        if let Some(&(sx, sy)) = points.first() {
            c.line((sx - 7.0, sy - 7.0), (sx + 7.0, sy + 7.0), 2.0, WHITE);
            c.line((sx - 7.0, sy + 7.0), (sx + 7.0, sy - 7.0), 2.0, WHITE);
        }
        let label = format!("Mission {}", p.idx);
        c.rect(ox, oy, ox + 12 + 8 * label.len(), oy + 20, INK);
        c.text(ox + 6, oy + 6, &label, WHITE);
    }
    c.text(GAP, 4, "scout paths; caches o (filled: missed); start x", INK);
    c
}

/// A bar chart of `bars` (label, value) with a title.
pub fn bar_chart(title: &str, bars: &[(String, u32)]) -> Canvas {
    let (w, h) = (640usize, 360usize);
    let mut c = Canvas::new(w, h, PAPER);
    c.text(12, 10, title, INK);
    let (left, bottom, top) = (40usize, h - 40, 40usize);
    let max = bars.iter().map(|b| b.1).max().unwrap_or(0).max(1);
    c.line((left as f64, top as f64), (left as f64, bottom as f64), 1.0, INK);
    c.line((left as f64, bottom as f64), ((w - 12) as f64, bottom as f64), 1.0, INK);
    c.text(4, top, &max.to_string(), INK);
    c.text(4, bottom - 8, "0", INK);
    if bars.is_empty() {
        c.text(left + 20, top + 40, "nothing to show", INK);
        return c;
    }
    let slot = (w - 12 - left) / bars.len();
    for (i, (label, v)) in bars.iter().enumerate() {
        let x0 = left + i * slot + slot / 6;
        let x1 = left + (i + 1) * slot - slot / 6;
        let bar_h = (bottom - top) * *v as usize / max as usize;
        if bar_h > 0 {
            c.rect(x0, bottom - bar_h, x1, bottom, BAR);
        }
        c.text(x0, bottom - bar_h - 10, &v.to_string(), INK);
        let label: String = label.chars().take(slot / 8).collect();
        c.text(x0, bottom + 8, &label, INK);
    }
    c
}

pub fn sols_png(table: &Table) -> Canvas {
    let bars: Vec<(String, u32)> =
        table.completion_histogram.iter().enumerate().map(|(sol, n)| (format!("{sol}-{}", sol + 1), *n)).collect();
    bar_chart("completion time of the successful missions, sols", &bars)
}

pub fn causes_png(table: &Table) -> Canvas {
    let mut bars: Vec<(String, u32)> = table.rover_deaths.iter().map(|(k, v)| (k.clone(), *v)).collect();
    bars.push(("limit".to_owned(), table.outcomes.get("timeout").copied().unwrap_or(0)));
    bar_chart("rover deaths by cause; limit: missions cut by the time limit", &bars)
}

pub fn write(c: &Canvas, path: &Path) -> anyhow::Result<()> {
    let file = std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    c.write_png(std::io::BufWriter::new(file)).with_context(|| format!("cannot write {}", path.display()))
}
