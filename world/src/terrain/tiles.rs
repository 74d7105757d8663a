//! Rock tiles of 10 m: the rocks centred in the tile, and an index of every
//! dome reaching into the tile (its own rocks and its neighbours') by 0.5 m
//! bucket, built on demand and kept in a bounded cache. A tile's content is
//! a pure function of the seed and its position, so what the cache holds
//! never changes a result.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, PoisonError};

use super::patches::RockyMap;
use super::rocks::{Rock, RockModel, CELL_M};

/// Side of a tile.
pub(crate) const TILE_M: f64 = 10.0;
/// Generation cells per tile side.
const CELLS: i64 = (TILE_M / CELL_M) as i64;
/// Side of an index bucket, and buckets per tile side.
const BUCKET_M: f64 = 0.5;
const BUCKETS: usize = (TILE_M / BUCKET_M) as usize;
/// Tiles the cache holds (about 25 MB at most for the densest rock fields).
pub(crate) const CACHE_TILES: usize = 256;

/// Diameters of the size tiers a tile indexes (see [`RockTile::rocks_in`]).
const TIER_DIAMETERS_M: [f64; 3] = [0.15, 0.5, 1.25];

/// One size tier: cell c's rocks are `rocks[items[starts[c]..starts[c + 1]]]`.
#[derive(Debug, Default)]
struct Tier {
    items: Vec<u32>,
    starts: [u32; (CELLS * CELLS + 1) as usize],
}

/// What a camera can make out: a rock of diameter D at distance d from
/// `eye` is seen when D ≥ `per_m` · d.
#[derive(Clone, Copy, Debug)]
pub struct Sight {
    pub eye: (f64, f64),
    pub per_m: f64,
}

/// A dome relative to its tile's south-west corner, compact.
#[derive(Clone, Copy, Debug)]
struct Dome {
    x: f32,
    y: f32,
    radius: f32,
    height: f32,
}

/// The rocks of one tile and the domes over it.
#[derive(Debug)]
pub(crate) struct RockTile {
    origin_m: [f64; 2],
    /// Rocks centred in the tile, in generation order (cell by cell, rows
    /// south to north, cells west to east).
    pub rocks: Vec<Rock>,
    /// Generation cell c's rocks are `rocks[cell_starts[c]..cell_starts[c + 1]]`,
    /// c = row · CELLS + column: a query of a small box reads only its cells.
    cell_starts: [u32; (CELLS * CELLS + 1) as usize],
    /// The rocks of at least [`TIER_DIAMETERS_M`]`[t]`, by cell, as indices
    /// into `rocks` in generation order: a camera far from a cell reads only
    /// the rocks big enough to be seen from there.
    tiers: [Tier; TIER_DIAMETERS_M.len()],
    domes: Vec<Dome>,
    /// Bucket b's domes are `items[starts[b]..starts[b + 1]]`.
    starts: Vec<u32>,
    items: Vec<u32>,
}

impl RockTile {
    /// Rocks of the generation cells of tile (tx, ty), without the index.
    pub fn rocks_of(model: &RockModel, patches: &RockyMap, (tx, ty): (i64, i64), out: &mut Vec<Rock>) {
        for j in ty * CELLS..(ty + 1) * CELLS {
            for i in tx * CELLS..(tx + 1) * CELLS {
                model.cell_rocks((i, j), patches, out);
            }
        }
    }

    pub fn build(model: &RockModel, patches: &RockyMap, (tx, ty): (i64, i64)) -> Self {
        let origin_m = [tx as f64 * TILE_M, ty as f64 * TILE_M];
        let mut rocks = Vec::new();
        let mut cell_starts = [0u32; (CELLS * CELLS + 1) as usize];
        for (c, start) in cell_starts.iter_mut().enumerate().skip(1) {
            let (i, j) = ((c as i64 - 1) % CELLS, (c as i64 - 1) / CELLS);
            model.cell_rocks((tx * CELLS + i, ty * CELLS + j), patches, &mut rocks);
            *start = rocks.len() as u32;
        }
        // Rocks of the ring of generation cells around the tile that reach into it.
        let mut halo = Vec::new();
        let last = model.cells_per_side();
        for j in ty * CELLS - 1..=(ty + 1) * CELLS {
            for i in tx * CELLS - 1..=(tx + 1) * CELLS {
                let ring = i < tx * CELLS || i >= (tx + 1) * CELLS || j < ty * CELLS || j >= (ty + 1) * CELLS;
                if ring && (0..last).contains(&i) && (0..last).contains(&j) {
                    model.cell_rocks((i, j), patches, &mut halo);
                }
            }
        }
        let domes: Vec<Dome> = rocks
            .iter()
            .chain(&halo)
            .map(|r| Dome {
                x: (r.x_m - origin_m[0]) as f32,
                y: (r.y_m - origin_m[1]) as f32,
                radius: (r.diameter_m / 2.0) as f32,
                height: r.height_m as f32,
            })
            .filter(|d| d.x + d.radius > 0.0 && d.x - d.radius < TILE_M as f32)
            .filter(|d| d.y + d.radius > 0.0 && d.y - d.radius < TILE_M as f32)
            .collect();
        let span = |d: &Dome| {
            let b = |v: f32| ((v / BUCKET_M as f32).floor().max(0.0) as usize).min(BUCKETS - 1);
            (b(d.x - d.radius), b(d.x + d.radius), b(d.y - d.radius), b(d.y + d.radius))
        };
        let mut starts = vec![0u32; BUCKETS * BUCKETS + 1];
        for d in &domes {
            let (i0, i1, j0, j1) = span(d);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    starts[j * BUCKETS + i + 1] += 1;
                }
            }
        }
        for b in 1..starts.len() {
            starts[b] += starts[b - 1];
        }
        let mut fill = starts.clone();
        let mut items = vec![0u32; starts[BUCKETS * BUCKETS] as usize];
        for (k, d) in domes.iter().enumerate() {
            let (i0, i1, j0, j1) = span(d);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    items[fill[j * BUCKETS + i] as usize] = k as u32;
                    fill[j * BUCKETS + i] += 1;
                }
            }
        }
        let tiers = TIER_DIAMETERS_M.map(|min| {
            let mut tier = Tier::default();
            for c in 0..(CELLS * CELLS) as usize {
                let cell = cell_starts[c]..cell_starts[c + 1];
                tier.items.extend(cell.filter(|&k| rocks[k as usize].diameter_m >= min));
                tier.starts[c + 1] = tier.items.len() as u32;
            }
            tier
        });
        Self { origin_m, rocks, cell_starts, tiers, domes, starts, items }
    }

    /// Appends the rocks centred in `[x0, x1) × [y0, y1)` in generation
    /// order, reading only the generation cells the box touches (a rock's
    /// centre lies in its own cell, up to rounding: hence the margin). With
    /// `sight`, it may leave out rocks too small to be seen: a cell whose
    /// nearest point is d from the eye gives only its rocks of the largest
    /// tier below `per_m` · d, still in generation order.
    pub fn rocks_in(&self, [x0, y0, x1, y1]: [f64; 4], sight: Option<Sight>, out: &mut Vec<Rock>) {
        const MARGIN_M: f64 = 1e-6;
        let cell = |v: f64, origin: f64| (((v - origin) / CELL_M).floor() as i64).clamp(0, CELLS - 1) as usize;
        let (i0, i1) = (cell(x0 - MARGIN_M, self.origin_m[0]), cell(x1 + MARGIN_M, self.origin_m[0]));
        let (j0, j1) = (cell(y0 - MARGIN_M, self.origin_m[1]), cell(y1 + MARGIN_M, self.origin_m[1]));
        let inside = |r: &&Rock| r.x_m >= x0 && r.x_m < x1 && r.y_m >= y0 && r.y_m < y1;
        let row = CELLS as usize;
        let Some(Sight { eye, per_m }) = sight else {
            for j in j0..=j1 {
                let (a, b) = (self.cell_starts[j * row + i0] as usize, self.cell_starts[j * row + i1 + 1] as usize);
                out.extend(self.rocks[a..b].iter().filter(inside));
            }
            return;
        };
        for j in j0..=j1 {
            for i in i0..=i1 {
                let c = j * row + i;
                let (cx, cy) = (self.origin_m[0] + i as f64 * CELL_M, self.origin_m[1] + j as f64 * CELL_M);
                let gap = |e: f64, lo: f64| (lo - MARGIN_M - e).max(e - (lo + CELL_M + MARGIN_M)).max(0.0);
                let seen_m = per_m * gap(eye.0, cx).hypot(gap(eye.1, cy)) * (1.0 - 1e-9);
                match TIER_DIAMETERS_M.iter().rposition(|&d| d <= seen_m) {
                    None => {
                        let (a, b) = (self.cell_starts[c] as usize, self.cell_starts[c + 1] as usize);
                        out.extend(self.rocks[a..b].iter().filter(inside));
                    }
                    Some(t) => {
                        let tier = &self.tiers[t];
                        let items = &tier.items[tier.starts[c] as usize..tier.starts[c + 1] as usize];
                        out.extend(items.iter().map(|&k| &self.rocks[k as usize]).filter(inside));
                    }
                }
            }
        }
    }

    /// Height of the highest dome over a point of the tile.
    pub fn rock_height_m(&self, x_m: f64, y_m: f64) -> f64 {
        let (x, y) = ((x_m - self.origin_m[0]) as f32, (y_m - self.origin_m[1]) as f32);
        let b = |v: f32| ((v / BUCKET_M as f32).floor().max(0.0) as usize).min(BUCKETS - 1);
        let bucket = b(y) * BUCKETS + b(x);
        let mut top = 0.0f32;
        for &k in &self.items[self.starts[bucket] as usize..self.starts[bucket + 1] as usize] {
            let d = self.domes[k as usize];
            let q = ((x - d.x).powi(2) + (y - d.y).powi(2)) / (d.radius * d.radius);
            if q < 1.0 {
                top = top.max(d.height * (1.0 - q).sqrt());
            }
        }
        f64::from(top)
    }
}

/// The tile holding a point, if it lies in a zone with `tiles` tiles per side.
pub(crate) fn tile_of(x_m: f64, y_m: f64, tiles: i64) -> Option<(i64, i64)> {
    let (tx, ty) = ((x_m / TILE_M).floor(), (y_m / TILE_M).floor());
    (tx >= 0.0 && ty >= 0.0 && (tx as i64) < tiles && (ty as i64) < tiles).then_some((tx as i64, ty as i64))
}

/// A bounded cache of built tiles, least recently used evicted first.
#[derive(Debug, Default)]
pub(crate) struct TileCache {
    inner: Mutex<CacheInner>,
}

#[derive(Debug, Default)]
struct CacheInner {
    tiles: HashMap<(i64, i64), (Arc<RockTile>, u64)>,
    clock: u64,
}

impl TileCache {
    /// The tile at `key`, built with `build` (outside the lock) if the cache does not hold it.
    pub fn get(&self, key: (i64, i64), build: impl FnOnce() -> RockTile) -> Arc<RockTile> {
        {
            let mut inner = self.inner.lock().unwrap_or_else(PoisonError::into_inner);
            inner.clock += 1;
            let now = inner.clock;
            if let Some((tile, used)) = inner.tiles.get_mut(&key) {
                *used = now;
                return Arc::clone(tile);
            }
        }
        let tile = Arc::new(build());
        let mut inner = self.inner.lock().unwrap_or_else(PoisonError::into_inner);
        if inner.tiles.len() >= CACHE_TILES {
            let oldest = inner.tiles.iter().min_by_key(|(_, (_, used))| *used).map(|(k, _)| *k);
            if let Some(oldest) = oldest {
                inner.tiles.remove(&oldest);
            }
        }
        let now = inner.clock;
        inner.tiles.insert(key, (Arc::clone(&tile), now));
        tile
    }

    #[cfg(test)]
    pub fn len(&self) -> usize {
        self.inner.lock().unwrap_or_else(PoisonError::into_inner).tiles.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model_and_patches() -> (RockModel, RockyMap) {
        (RockModel::new(3, 100.0, 0.19, 0.15), RockyMap::generate(3, 100.0, 1.0, 0.15))
    }

    #[test]
    fn terrain_tile_index_agrees_with_a_brute_force_search() {
        let (model, patches) = model_and_patches();
        let tile = RockTile::build(&model, &patches, (4, 5));
        let mut all = Vec::new();
        for ty in 4..=6 {
            for tx in 3..=5 {
                RockTile::rocks_of(&model, &patches, (tx, ty), &mut all);
            }
        }
        assert!(!tile.rocks.is_empty());
        for n in 0..400 {
            let (x, y) = (40.0 + f64::from(n % 20) * 0.5 + 0.13, 50.0 + f64::from(n / 20) * 0.5 + 0.37);
            let brute = all.iter().map(|r| r.dome_m(x, y)).fold(0.0, f64::max);
            assert!((tile.rock_height_m(x, y) - brute).abs() < 1e-4, "{x} {y}");
        }
    }

    #[test]
    fn terrain_tile_cache_is_bounded() {
        let (model, patches) = model_and_patches();
        let cache = TileCache::default();
        for k in 0..(CACHE_TILES as i64 + 10) {
            cache.get((k % 10, k / 10), || RockTile::build(&model, &patches, (k % 10, k / 10)));
        }
        assert_eq!(cache.len(), CACHE_TILES);
        assert_eq!(tile_of(5.0, 99.0, 10), Some((0, 9)));
        assert_eq!(tile_of(-0.1, 5.0, 10), None);
    }
}
