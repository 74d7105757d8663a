//! The study zone's ground: base heightfield, craters, rocks, rocky patches,
//! a loaded DEM, and the crude map handed to the rovers at landing (DESIGN §4).
//!
//! Pure and deterministic: everything follows from `[terrain]` (its seed
//! above all), whatever the order of the queries. The base heightfield is a
//! grid of 1 m nodes (coarser past a 2 km zone); craters are added
//! analytically; rocks, the 5 cm detail, are drawn per 10 m tile on demand
//! and kept in a bounded cache. Coordinates are metres in the zone frame:
//! origin at the south-west corner, x east, y north.

mod craters;
mod crude;
mod dem;
mod export;
mod features;
mod fractal;
mod heightfield;
mod hillshade;
mod noise;
mod patches;
mod render_grid;
mod rocks;
pub mod roughness;
mod tiles;

use std::path::PathBuf;
use std::sync::Arc;

use protocol::config::TerrainSection;

pub use craters::{Crater, DEPTH_PER_DIAMETER, MAX_CRATER_DIAMETER_M, MIN_CRATER_DIAMETER_M};
pub use crude::{CrudeMap, CRUDE_CELL_M, IMPASSABLE, IMPASSABLE_SLOPE_DEG};
pub use export::{export, export_with, ExportOptions, HeightJson};
pub use hillshade::{hillshade_png, hillshade_rgb, hillshade_rgb_with, Hillshade, RgbImage};
pub use rocks::{
    cumulative_area_fraction, golombek_rapp_q, number_density, Rock, MAX_ROCK_DIAMETER_M, MIN_ROCK_DIAMETER_M,
};
pub use roughness::Roughness;

use craters::CraterField;
use features::Landforms;
use heightfield::Grid;
use noise::{stream_rng, Stream};
use patches::RockyMap;
use render_grid::RenderGrid;
use rocks::RockModel;
pub use tiles::Sight;
use tiles::{tile_of, RockTile, TileCache, CACHE_TILES, TILE_M};

/// Largest grid the generated base heightfield uses per side.
const MAX_GRID_NODES: f64 = 2048.0;
/// Over a DEM, craters up to this many DEM cells across are added (larger ones it shows itself).
const DEM_CRATER_CELLS: f64 = 8.0;
/// Half the footprint over which slopes are measured (the rover's scale).
const SLOPE_STEP_M: f64 = 0.5;
/// Random height differences per axis and baseline measured for `roughness()`.
const ROUGHNESS_PAIRS: usize = 20_000;

/// A terrain that could not be built.
#[derive(Debug, thiserror::Error)]
pub enum TerrainError {
    #[error("`{field}` {message}")]
    Config { field: &'static str, message: String },
    #[error("{file}: `terrain.dem` {problem}")]
    Dem { file: String, problem: String },
    #[error("{file}: cannot write the terrain export: {message}")]
    Export { file: String, message: String },
}

/// The zone's ground. Send + Sync; queries take `&self`.
pub struct Terrain {
    size_m: f64,
    base: Grid,
    craters: CraterField,
    /// The base grid with the craters baked into its nodes, coarser levels
    /// of it, and the rocky patches: what cameras see (one bilinear lookup a
    /// sample, at the level whose cells match the spacing of the samples, so
    /// distant rings read small, cache-friendly grids; the physics uses the
    /// exact sum).
    render: RenderGrid,
    patches: RockyMap,
    rocks: RockModel,
    tiles: TileCache,
    tiles_per_side: i64,
    roughness: Roughness,
    dem: Option<PathBuf>,
    /// Built on first use and kept: every mission of a campaign hands it out.
    crude: std::sync::OnceLock<CrudeMap>,
}

impl std::fmt::Debug for Terrain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Terrain")
            .field("size_m", &self.size_m)
            .field("grid", &(self.base.cols, self.base.rows, self.base.cell_m))
            .field("craters", &self.craters().len())
            .field("rock_k", &self.rocks.k)
            .field("roughness", &self.roughness)
            .field("dem", &self.dem)
            .finish_non_exhaustive()
    }
}

impl Terrain {
    /// Builds the zone of `cfg`: generated, or from `cfg.dem`.
    pub fn new(cfg: &TerrainSection) -> Result<Self, TerrainError> {
        cfg.check().map_err(|(field, message)| TerrainError::Config { field, message })?;
        let size = cfg.size_m;
        let (base, craters) = match &cfg.dem {
            Some(path) => {
                let base = dem::load(cfg, path)?;
                let largest = (DEM_CRATER_CELLS * cfg.cell_size_m).min(MAX_CRATER_DIAMETER_M);
                (base, craters::population(cfg.seed, size, cfg.craters_per_km2, largest))
            }
            None => generate(cfg),
        };
        let cell = base.cell_m.max(1.0);
        let craters = CraterField::new(craters, size);
        let mut fine = base.clone();
        fine.add(|x, y| craters.height_m(x, y));
        let patches = RockyMap::generate(cfg.seed, size, cell, cfg.rocky_fraction);
        let render = RenderGrid::new(fine, size, cell, |x, y| patches.rocky(x, y));
        let mut terrain = Self {
            size_m: size,
            craters,
            render,
            base,
            patches,
            rocks: RockModel::new(cfg.seed, size, cfg.rock_k, cfg.rocky_fraction),
            tiles: TileCache::default(),
            tiles_per_side: (size / TILE_M).ceil() as i64,
            roughness: Roughness { baselines_m: roughness::BASELINES_M, rms_slope_deg: [f64::NAN; 3], hurst: f64::NAN },
            dem: cfg.dem.clone(),
            crude: std::sync::OnceLock::new(),
        };
        let mut rng = stream_rng(cfg.seed, Stream::Sampling, 2, 0);
        terrain.roughness = roughness::measure(&|x, y| terrain.ground_height_m(x, y), size, ROUGHNESS_PAIRS, &mut rng);
        Ok(terrain)
    }

    /// Side of the square zone.
    pub fn size_m(&self) -> f64 {
        self.size_m
    }

    /// The DEM the base heightfield came from, if any.
    pub fn dem(&self) -> Option<&std::path::Path> {
        self.dem.as_deref()
    }

    /// Ground height including craters (not rocks), bilinear between the base grid's nodes.
    pub fn ground_height_m(&self, x_m: f64, y_m: f64) -> f64 {
        self.base.sample(x_m, y_m) + self.craters.height_m(x_m, y_m)
    }

    /// Ground heights (craters in, rocks out) and rocky flags (1 where
    /// [`Self::rocky`], else 0) at the evenly spaced points (x + i·step_x,
    /// y + i·step_y) of a line, i = 0..heights_m.len(), from the render grid:
    /// a few nanoseconds a point, for the cameras' inner loop.
    pub fn render_line(
        &self,
        x_m: f64,
        y_m: f64,
        step_x_m: f64,
        step_y_m: f64,
        heights_m: &mut [f64],
        rocky: &mut [u8],
    ) {
        self.render.line(x_m, y_m, step_x_m, step_y_m, heights_m, rocky);
    }

    /// Ground height including any rock standing there (full 5 cm detail).
    pub fn height_m(&self, x_m: f64, y_m: f64) -> f64 {
        let rock = match tile_of(x_m, y_m, self.tiles_per_side) {
            Some(key) => self.tile(key).rock_height_m(x_m, y_m),
            None => 0.0,
        };
        self.ground_height_m(x_m, y_m) + rock
    }

    /// Rocks centred in `[x0, x1) × [y0, y1)`, appended to `out` tile by tile
    /// (south to north, west to east) in generation order.
    pub fn rocks_in(&self, x0: f64, y0: f64, x1: f64, y1: f64, out: &mut Vec<Rock>) {
        self.rocks_in_sight(x0, y0, x1, y1, None, out);
    }

    /// [`Self::rocks_in`], less (at will) the rocks too small for `sight`
    /// to make out: it keeps every rock of the box with D ≥ `per_m` · d, in
    /// the same order. For cameras, whose view box holds mostly rocks too
    /// small to see at their distance.
    pub fn rocks_seen(&self, x0: f64, y0: f64, x1: f64, y1: f64, sight: Sight, out: &mut Vec<Rock>) {
        self.rocks_in_sight(x0, y0, x1, y1, Some(sight), out);
    }

    fn rocks_in_sight(&self, x0: f64, y0: f64, x1: f64, y1: f64, sight: Option<Sight>, out: &mut Vec<Rock>) {
        let last = self.tiles_per_side - 1;
        let span = |a: f64, b: f64| (((a / TILE_M).floor() as i64).max(0), ((b / TILE_M).floor() as i64).min(last));
        let ((tx0, tx1), (ty0, ty1)) = (span(x0, x1), span(y0, y1));
        let inside = |r: &Rock| r.x_m >= x0 && r.x_m < x1 && r.y_m >= y0 && r.y_m < y1;
        // A large region would only flush the cache: draw its rocks directly.
        let direct = (tx1 - tx0 + 1) * (ty1 - ty0 + 1) > (CACHE_TILES / 2) as i64;
        let mut scratch = Vec::new();
        for ty in ty0..=ty1 {
            for tx in tx0..=tx1 {
                if direct {
                    scratch.clear();
                    RockTile::rocks_of(&self.rocks, &self.patches, (tx, ty), &mut scratch);
                    out.extend(scratch.iter().filter(|r| inside(r)));
                } else {
                    self.tile((tx, ty)).rocks_in([x0, y0, x1, y1], sight, out);
                }
            }
        }
    }

    /// A view of the ground over a box whose rocks are fetched once: its
    /// `height_m` takes no lock (for the sensors' inner loops).
    pub fn surface(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> SurfacePatch<'_> {
        let last = self.tiles_per_side - 1;
        let span = |a: f64, b: f64| {
            let lo = ((a / TILE_M).floor() as i64).clamp(0, last);
            (lo, ((b / TILE_M).floor() as i64).clamp(lo, last))
        };
        let ((tx0, tx1), (ty0, ty1)) = (span(x0, x1), span(y0, y1));
        let tiles = (ty0..=ty1).flat_map(|ty| (tx0..=tx1).map(move |tx| (tx, ty))).map(|k| self.tile(k)).collect();
        SurfacePatch { terrain: self, origin: (tx0, ty0), cols: tx1 - tx0 + 1, rows: ty1 - ty0 + 1, tiles }
    }

    fn tile(&self, key: (i64, i64)) -> Arc<RockTile> {
        self.tiles.get(key, || RockTile::build(&self.rocks, &self.patches, key))
    }

    /// All craters, the D⁻² population then the configured large ones.
    pub fn craters(&self) -> &[Crater] {
        self.craters.craters()
    }

    /// True on rocky-terrain patches (where rovers slip 5 % and drive at 2 cm/s).
    pub fn rocky(&self, x_m: f64, y_m: f64) -> bool {
        self.patches.rocky(x_m, y_m)
    }

    /// Golombek–Rapp rock abundance k of the ground at a point (rocky patches are denser).
    pub fn rock_k(&self, x_m: f64, y_m: f64) -> f64 {
        if self.rocky(x_m, y_m) {
            self.rocks.k.1
        } else {
            self.rocks.k.0
        }
    }

    /// Ground gradient (∂h/∂x, ∂h/∂y), m/m, by central differences over 1 m.
    pub fn gradient(&self, x_m: f64, y_m: f64) -> [f64; 2] {
        let d = SLOPE_STEP_M;
        let h = |dx: f64, dy: f64| self.ground_height_m(x_m + dx, y_m + dy);
        [(h(d, 0.0) - h(-d, 0.0)) / (2.0 * d), (h(0.0, d) - h(0.0, -d)) / (2.0 * d)]
    }

    /// Surface slope at a point, radians.
    pub fn slope_rad(&self, x_m: f64, y_m: f64) -> f64 {
        let [gx, gy] = self.gradient(x_m, y_m);
        gx.hypot(gy).atan()
    }

    /// Direction of steepest descent, radians counter-clockwise from east (x); 0 on flat ground.
    pub fn downhill_rad(&self, x_m: f64, y_m: f64) -> f64 {
        let [gx, gy] = self.gradient(x_m, y_m);
        if gx == 0.0 && gy == 0.0 {
            0.0
        } else {
            (-gy).atan2(-gx)
        }
    }

    /// The 5 m crude map of terrain labels handed to the rovers at landing.
    pub fn crude_map(&self) -> &CrudeMap {
        self.crude.get_or_init(|| CrudeMap::of(self))
    }

    /// RMS slopes at 1, 10 and 100 m and the fitted Hurst exponent, measured when built.
    pub fn roughness(&self) -> &Roughness {
        &self.roughness
    }

    /// Hurst exponent fitted to the RMS height differences at 1, 10 and 100 m.
    pub fn fitted_hurst(&self) -> f64 {
        self.roughness.hurst
    }

    /// Lowest and highest node of the base heightfield (craters excluded), metres.
    pub fn base_range_m(&self) -> (f64, f64) {
        self.base.range_m()
    }
}

/// The generated base heightfield and the craters on it.
fn generate(cfg: &TerrainSection) -> (Grid, Vec<Crater>) {
    let size = cfg.size_m;
    let cell = (size / MAX_GRID_NODES).max(1.0);
    let nodes = (size / cell - 1e-9).ceil() as usize + 1;
    let mut ground = Grid::flat(nodes, nodes, cell);
    let landforms = Landforms::generate(cfg);
    landforms.add_background(&mut ground, size);
    let mut craters = craters::population(cfg.seed, size, cfg.craters_per_km2, MAX_CRATER_DIAMETER_M);
    let population = CraterField::new(craters.clone(), size);
    fractal::add_roughness(&mut ground, cfg.seed, &|x, y| population.height_m(x, y));
    landforms.add_relief(&mut ground);
    // Large craters sit on one terrace rather than astride a scarp where they can.
    let unevenness = |c: &Crater| {
        let heights = (0..32).map(|k| {
            let (r, a) = (c.diameter_m * f64::from(k / 8 + 1) / 8.0, f64::from(k) * std::f64::consts::TAU / 8.0);
            landforms.relief_height_m(c.x_m + r * a.cos(), c.y_m + r * a.sin())
        });
        let (lo, hi) = heights.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), h| (lo.min(h), hi.max(h)));
        hi - lo
    };
    craters.extend(craters::large(cfg.seed, size, &cfg.large_crater_diameters_m, unevenness));
    (ground, craters)
}

/// The ground over a box with its rock tiles in hand; see [`Terrain::surface`].
pub struct SurfacePatch<'a> {
    terrain: &'a Terrain,
    origin: (i64, i64),
    cols: i64,
    rows: i64,
    tiles: Vec<Arc<RockTile>>,
}

impl SurfacePatch<'_> {
    /// As [`Terrain::height_m`], without a lock inside the patch.
    pub fn height_m(&self, x_m: f64, y_m: f64) -> f64 {
        let (tx, ty) = ((x_m / TILE_M).floor() as i64 - self.origin.0, (y_m / TILE_M).floor() as i64 - self.origin.1);
        if (0..self.cols).contains(&tx) && (0..self.rows).contains(&ty) && x_m >= 0.0 && y_m >= 0.0 {
            let tile = &self.tiles[(ty * self.cols + tx) as usize];
            self.terrain.ground_height_m(x_m, y_m) + tile.rock_height_m(x_m, y_m)
        } else {
            self.terrain.height_m(x_m, y_m)
        }
    }
}

#[cfg(test)]
mod tests;
