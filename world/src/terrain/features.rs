//! Linear landforms of the generated zone: fault scarps a few metres high,
//! crevasses, a regional tilt, and the staircase of steep terrace scarps
//! that carries the large elevation change of the paper's Fig. 9 zone.

use std::f64::consts::{PI, TAU};

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use protocol::config::TerrainSection;

use super::heightfield::Grid;
use super::noise::{smoothstep, stream_rng, Stream};

/// A gently wavy line segment with tapered ends, the skeleton of a landform.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Lineament {
    centre: [f64; 2],
    /// Unit vector along the strike.
    strike: [f64; 2],
    half_length_m: f64,
    /// Length over which the landform fades out at each end.
    taper_m: f64,
    wave_amplitude_m: f64,
    wave_rad_per_m: f64,
    wave_phase_rad: f64,
}

impl Lineament {
    /// A segment of `length_m` with ends tapering over `taper`·length, wandering
    /// `wave_m` either side with a wavelength of `wavelength_m`.
    fn new(
        centre: [f64; 2],
        angle_rad: f64,
        length_m: f64,
        taper: f64,
        (wave_m, wavelength_m, phase_rad): (f64, f64, f64),
    ) -> Self {
        Self {
            centre,
            strike: [angle_rad.cos(), angle_rad.sin()],
            half_length_m: length_m / 2.0,
            taper_m: taper * length_m,
            wave_amplitude_m: wave_m,
            wave_rad_per_m: TAU / wavelength_m,
            wave_phase_rad: phase_rad,
        }
    }

    /// Along-strike and across-strike coordinates of a point (across positive to the strike's left).
    fn frame(&self, x_m: f64, y_m: f64) -> (f64, f64) {
        let (dx, dy) = (x_m - self.centre[0], y_m - self.centre[1]);
        let along = dx * self.strike[0] + dy * self.strike[1];
        let across = dy * self.strike[0] - dx * self.strike[1];
        (along, across - self.wave_amplitude_m * (self.wave_rad_per_m * along + self.wave_phase_rad).sin())
    }

    /// 1 along the middle of the segment, fading to 0 over the taper at each end.
    fn strength(&self, along_m: f64) -> f64 {
        smoothstep((self.half_length_m - along_m.abs()) / self.taper_m)
    }

    /// Box holding every point within `margin_m` of the segment.
    fn bounds(&self, margin_m: f64) -> [f64; 4] {
        let reach_x = self.half_length_m * self.strike[0].abs() + margin_m + self.wave_amplitude_m;
        let reach_y = self.half_length_m * self.strike[1].abs() + margin_m + self.wave_amplitude_m;
        [self.centre[0] - reach_x, self.centre[1] - reach_y, self.centre[0] + reach_x, self.centre[1] + reach_y]
    }
}

/// A landform added to the base heightfield.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Landform {
    /// A step up of `height_m` to the strike's left, over a face `face_m` wide.
    Scarp { line: Lineament, height_m: f64, face_m: f64 },
    /// A trench of parabolic section.
    Crevasse { line: Lineament, width_m: f64, depth_m: f64 },
}

impl Landform {
    pub fn height_m(&self, x_m: f64, y_m: f64) -> f64 {
        match self {
            Landform::Scarp { line, height_m, face_m } => {
                let (along, across) = line.frame(x_m, y_m);
                height_m * smoothstep(across / face_m + 0.5) * line.strength(along)
            }
            Landform::Crevasse { line, width_m, depth_m } => {
                let (along, across) = line.frame(x_m, y_m);
                let q = 2.0 * across / width_m;
                if q.abs() < 1.0 {
                    -depth_m * (1.0 - q * q) * line.strength(along)
                } else {
                    0.0
                }
            }
        }
    }

    fn add_to(&self, grid: &mut Grid) {
        match self {
            Landform::Scarp { .. } => grid.add(|x, y| self.height_m(x, y)),
            Landform::Crevasse { line, width_m, .. } => grid.add_in(line.bounds(*width_m), |x, y| self.height_m(x, y)),
        }
    }
}

/// The landforms of one generated zone.
#[derive(Clone, Debug)]
pub(crate) struct Landforms {
    /// Regional tilt, m/m along x and y.
    pub tilt: [f64; 2],
    /// Scarps and crevasses of a few metres: part of the Pathfinder-like roughness budget.
    pub background: Vec<Landform>,
    /// Terrace scarps carrying `terrain.relief_m`: on top of the roughness budget.
    pub relief: Vec<Landform>,
}

impl Landforms {
    pub fn generate(cfg: &TerrainSection) -> Self {
        let size = cfg.size_m;
        let mut rng = stream_rng(cfg.seed, Stream::Features, 0, 0);
        let azimuth = rng.gen::<f64>() * TAU;
        let grade = cfg.regional_slope_deg.to_radians().tan();
        let tilt = [grade * azimuth.cos(), grade * azimuth.sin()];
        let mut background = Vec::new();
        for _ in 0..cfg.scarps {
            let centre = [rng.gen_range(0.1..0.9) * size, rng.gen_range(0.1..0.9) * size];
            let length = (rng.gen_range(0.15..0.4) * size).clamp(10.0, 400.0);
            let angle = rng.gen::<f64>() * TAU;
            let wave = (0.02 * length, length * rng.gen_range(0.8..2.0), rng.gen::<f64>() * TAU);
            let line = Lineament::new(centre, angle, length, 0.25, wave);
            // Short scarps (in small zones) are proportionally lower.
            let height_m = rng.gen_range(2.0..5.0) * (length / 150.0).min(1.0);
            let face_m = height_m / rng.gen_range(35.0f64..50.0).to_radians().tan();
            background.push(Landform::Scarp { line, height_m, face_m });
        }
        for _ in 0..cfg.crevasses {
            let centre = [rng.gen::<f64>() * size, rng.gen::<f64>() * size];
            let length = rng.gen_range(40.0..200.0f64).min(size / 2.0);
            let angle = rng.gen::<f64>() * PI;
            let wave = (0.03 * length, length * rng.gen_range(0.8..2.0), rng.gen::<f64>() * TAU);
            let line = Lineament::new(centre, angle, length, 0.2, wave);
            let scale = (length / 40.0).min(1.0);
            background.push(Landform::Crevasse {
                line,
                width_m: rng.gen_range(1.5..3.5) * scale,
                depth_m: rng.gen_range(1.0..3.0) * scale,
            });
        }
        let relief = if cfg.relief_m > 0.0 { terraces(cfg, &mut rng) } else { Vec::new() };
        Self { tilt, background, relief }
    }

    /// Adds the tilt and the background landforms to `grid`.
    pub fn add_background(&self, grid: &mut Grid, size_m: f64) {
        let [gx, gy] = self.tilt;
        let mid = size_m / 2.0;
        grid.add(|x, y| gx * (x - mid) + gy * (y - mid));
        for landform in &self.background {
            landform.add_to(grid);
        }
    }

    /// Height the relief terraces add at a point.
    pub fn relief_height_m(&self, x_m: f64, y_m: f64) -> f64 {
        self.relief.iter().map(|l| l.height_m(x_m, y_m)).sum()
    }

    /// Adds the relief terraces to `grid`.
    pub fn add_relief(&self, grid: &mut Grid) {
        for landform in &self.relief {
            landform.add_to(grid);
        }
    }
}

/// `relief_scarps` near-parallel scarps spread across the zone, all stepping
/// up the same way, whose heights sum to `relief_m`, long enough that their
/// ends lie outside the zone.
fn terraces(cfg: &TerrainSection, rng: &mut ChaCha8Rng) -> Vec<Landform> {
    let size = cfg.size_m;
    let n = cfg.relief_scarps.max(1) as usize;
    let strike = rng.gen::<f64>() * TAU;
    let up = [-strike.sin(), strike.cos()];
    // The zone's extent along the uphill direction, measured from its centre.
    let half_span = (up[0].abs() + up[1].abs()) * size / 2.0;
    let shares: Vec<f64> = (0..n).map(|_| rng.gen_range(0.7..1.3)).collect();
    let total: f64 = shares.iter().sum();
    (0..n)
        .map(|i| {
            let at = -half_span + 2.0 * half_span * (i as f64 + 0.5 + rng.gen_range(-0.2..0.2)) / n as f64;
            let centre = [size / 2.0 + at * up[0], size / 2.0 + at * up[1]];
            let angle = strike + rng.gen_range(-0.15..0.15);
            let wave = (0.03 * size, size * rng.gen_range(0.6..1.2), rng.gen::<f64>() * TAU);
            let line = Lineament::new(centre, angle, 4.0 * size, 0.1, wave);
            let height_m = cfg.relief_m * shares[i] / total;
            Landform::Scarp { line, height_m, face_m: height_m / cfg.relief_slope_deg.to_radians().tan() }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(length_m: f64) -> Lineament {
        Lineament {
            centre: [0.0, 0.0],
            strike: [1.0, 0.0],
            half_length_m: length_m / 2.0,
            taper_m: 10.0,
            wave_amplitude_m: 0.0,
            wave_rad_per_m: 0.0,
            wave_phase_rad: 0.0,
        }
    }

    #[test]
    fn terrain_scarp_steps_up_to_the_left_and_fades_at_its_ends() {
        let scarp = Landform::Scarp { line: line(100.0), height_m: 4.0, face_m: 4.0 };
        assert_eq!(scarp.height_m(0.0, -10.0), 0.0);
        assert_eq!(scarp.height_m(0.0, 10.0), 4.0);
        assert!((scarp.height_m(0.0, 0.0) - 2.0).abs() < 1e-12);
        assert_eq!(scarp.height_m(60.0, 10.0), 0.0);
    }

    #[test]
    fn terrain_crevasse_is_a_narrow_trench() {
        let crevasse = Landform::Crevasse { line: line(100.0), width_m: 2.0, depth_m: 3.0 };
        assert_eq!(crevasse.height_m(0.0, 0.0), -3.0);
        assert_eq!(crevasse.height_m(0.0, 1.5), 0.0);
        let mut grid = Grid::flat(101, 101, 1.0);
        Landform::Crevasse { line: Lineament { centre: [50.0, 50.0], ..line(60.0) }, width_m: 2.0, depth_m: 3.0 }
            .add_to(&mut grid);
        assert_eq!(grid.range_m().0, -3.0);
    }

    #[test]
    fn terrain_terraces_carry_the_configured_relief() {
        let cfg = TerrainSection { relief_m: 500.0, relief_scarps: 3, ..TerrainSection::default() };
        let forms = Landforms::generate(&cfg);
        let mut grid = Grid::flat(201, 201, 5.0);
        forms.add_relief(&mut grid);
        let (lo, hi) = grid.range_m();
        assert!(hi - lo > 0.9 * 500.0 && hi - lo <= 500.0 + 1e-3, "{lo} {hi}");
    }
}
