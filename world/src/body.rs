//! A rover's body in the world: unicycle kinematics on the terrain, slip on
//! rocks, rocks driven over or blocking, tip-over and falls (DESIGN §4).

use protocol::event::DeathCause;
use protocol::wire::DriveCommand;

use crate::terrain::{Rock, Terrain};

/// Largest turn rate a rover can do, rad/s.
const MAX_TURN_RATE_RADPS: f64 = 0.6;
/// Ticks between two points of the recorded path.
const PATH_SAMPLE_TICKS: u64 = 50;
/// Half the rover's track width and length: what it can touch.
const HALF_SIZE_M: f64 = 0.3;
/// Rocks smaller than this are driven over (SRR-like 200 mm ground clearance).
pub const GROUND_CLEARANCE_M: f64 = 0.20;
/// Half-side of the box of rocks a bump test looks at, around the next position.
const BUMP_BOX_M: f64 = HALF_SIZE_M + 1.5;
/// How far the next position may wander from where the rocks near the body
/// were fetched before they are fetched again.
const NEAR_MOVE_M: f64 = 0.5;
/// Traction lost on rocks and rocky terrain (the paper's 5 %).
const ROCKY_SLIP: f64 = 0.05;
/// A drop steeper than this between two wheel positions is a fall.
const FALL_SLOPE: f64 = 1.5;
/// And a drop of at least this many metres per metre driven (guards flat noise).
const FALL_DROP_M: f64 = 0.3;

/// How the terrain treats rovers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mobility {
    pub top_speed_mps: f64,
    /// Slope past which a rover tips over, radians.
    pub tip_over_rad: f64,
}

#[derive(Debug, Clone)]
pub struct Body {
    pub x_m: f64,
    pub y_m: f64,
    /// Clockwise from north.
    pub heading_rad: f64,
    /// Ground speed actually made good.
    pub speed_mps: f64,
    /// Fraction of the wheel travel lost this tick.
    pub slip: f64,
    pub carrying: Option<u8>,
    pub death: Option<(u64, DeathCause)>,
    pub distance_m: f64,
    /// Structural stress from rocks driven over: sum of their heights, metres.
    pub damage: f64,
    /// Ticks in a row the rover wanted to move and a rock stopped it.
    pub blocked_ticks: u64,
    /// Sampled positions, for map.png and the report.
    pub path: Vec<(f32, f32)>,
    /// The rocks any bump test with its next position within
    /// [`NEAR_MOVE_M`] of `near_at` can touch, in the order of
    /// `Terrain::rocks_in` (fetched again when the body moves on).
    near: Vec<Rock>,
    near_at: Option<(f64, f64)>,
}

impl Body {
    pub fn new(x_m: f64, y_m: f64, heading_rad: f64) -> Self {
        Self {
            x_m,
            y_m,
            heading_rad,
            speed_mps: 0.0,
            slip: 0.0,
            carrying: None,
            death: None,
            distance_m: 0.0,
            damage: 0.0,
            blocked_ticks: 0,
            path: vec![(x_m as f32, y_m as f32)],
            near: Vec::with_capacity(64),
            near_at: None,
        }
    }

    pub fn alive(&self) -> bool {
        self.death.is_none()
    }

    /// Moves for one tick; returns the cause if this move killed the rover.
    pub fn drive(
        &mut self,
        tick: u64,
        drive: DriveCommand,
        terrain: &Terrain,
        mobility: Mobility,
        dt_s: f64,
    ) -> Option<DeathCause> {
        if !self.alive() {
            self.speed_mps = 0.0;
            return None;
        }
        let top = mobility.top_speed_mps;
        let speed = f64::from(drive.speed_mps).clamp(-top, top);
        let turn = f64::from(drive.turn_rate_radps).clamp(-MAX_TURN_RATE_RADPS, MAX_TURN_RATE_RADPS);
        self.heading_rad = (self.heading_rad + turn * dt_s).rem_euclid(std::f64::consts::TAU);
        let (sin, cos) = self.heading_rad.sin_cos();
        self.slip = if terrain.rocky(self.x_m, self.y_m) { ROCKY_SLIP } else { 0.0 };
        let step = speed * dt_s * (1.0 - self.slip);
        let size = terrain.size_m();
        let nx = (self.x_m + step * sin).clamp(0.0, size);
        let ny = (self.y_m + step * cos).clamp(0.0, size);
        if step != 0.0 {
            match self.rock_ahead(terrain, nx, ny) {
                RockAhead::Blocks => {
                    self.speed_mps = 0.0;
                    self.blocked_ticks += 1;
                    return None;
                }
                RockAhead::DrivenOver(h) => {
                    self.damage += h;
                    self.slip = ROCKY_SLIP;
                }
                RockAhead::Clear => {}
            }
        }
        self.blocked_ticks = 0;
        let (h0, h1) = (terrain.ground_height_m(self.x_m, self.y_m), terrain.ground_height_m(nx, ny));
        let moved = (nx - self.x_m).hypot(ny - self.y_m);
        self.distance_m += moved;
        self.x_m = nx;
        self.y_m = ny;
        self.speed_mps = moved / dt_s;
        if tick.is_multiple_of(PATH_SAMPLE_TICKS) && moved > 0.0 {
            self.path.push((nx as f32, ny as f32));
        }
        // Going down something steeper than FALL_SLOPE is a fall, not a drive.
        if moved > 0.0 && (h0 - h1) / moved > FALL_SLOPE && h0 - h1 > FALL_DROP_M * moved {
            return Some(DeathCause::Fell);
        }
        if terrain.slope_rad(nx, ny) > mobility.tip_over_rad {
            return Some(DeathCause::Tipped);
        }
        None
    }

    /// What the move to (nx, ny) runs into: the rocks centred within
    /// [`BUMP_BOX_M`] of it (each axis) that the body's footprint reaches there
    /// and gets closer to.
    fn rock_ahead(&mut self, terrain: &Terrain, nx: f64, ny: f64) -> RockAhead {
        let moved_on =
            self.near_at.is_none_or(|(cx, cy)| (nx - cx).abs() > NEAR_MOVE_M || (ny - cy).abs() > NEAR_MOVE_M);
        if moved_on {
            self.fetch_near(terrain, nx, ny);
        }
        // The box as it has always been computed (the same roundings).
        let (x0, y0) = (nx - HALF_SIZE_M - 1.5, ny - HALF_SIZE_M - 1.5);
        let (x1, y1) = (nx + HALF_SIZE_M + 1.5, ny + HALF_SIZE_M + 1.5);
        let mut over: f64 = 0.0;
        for r in self.near.iter().filter(|r| r.x_m >= x0 && r.x_m < x1 && r.y_m >= y0 && r.y_m < y1) {
            let reach = HALF_SIZE_M + r.diameter_m / 2.0;
            // Most rocks of the box are out of reach: a squared test with a
            // margin passes them by before the exact `hypot`s decide.
            let (dx, dy) = (r.x_m - nx, r.y_m - ny);
            if dx * dx + dy * dy > reach * reach * (1.0 + 1e-9) {
                continue;
            }
            let now = (r.x_m - self.x_m).hypot(r.y_m - self.y_m);
            let next = (r.x_m - nx).hypot(r.y_m - ny);
            // Only rocks the move runs into count, not ones it leaves behind.
            if next > reach || next >= now {
                continue;
            }
            if r.height_m > GROUND_CLEARANCE_M {
                return RockAhead::Blocks;
            }
            over = over.max(r.height_m);
        }
        if over > 0.0 {
            RockAhead::DrivenOver(over)
        } else {
            RockAhead::Clear
        }
    }

    /// Fetches the rocks of every bump box around a point within
    /// [`NEAR_MOVE_M`] of (cx, cy), less those no such point's footprint can
    /// reach. Why: the bump test runs every tick, and a rover moves 3 cm a
    /// tick at most; a fresh query each tick read some 600 rocks (several
    /// generation cells, up to four tiles) to find the few within reach.
    fn fetch_near(&mut self, terrain: &Terrain, cx: f64, cy: f64) {
        const ROUNDING_M: f64 = 1e-6;
        let half = BUMP_BOX_M + NEAR_MOVE_M + ROUNDING_M;
        self.near.clear();
        terrain.rocks_in(cx - half, cy - half, cx + half, cy + half, &mut self.near);
        // Farthest a point within NEAR_MOVE_M (each axis) lies from the centre.
        let wander = NEAR_MOVE_M * std::f64::consts::SQRT_2 + ROUNDING_M;
        self.near.retain(|r| {
            let reach = HALF_SIZE_M + r.diameter_m / 2.0 + wander;
            (r.x_m - cx).powi(2) + (r.y_m - cy).powi(2) <= reach * reach * (1.0 + 1e-9)
        });
        self.near_at = Some((cx, cy));
    }

    pub fn distance_to(&self, x_m: f64, y_m: f64) -> f64 {
        (self.x_m - x_m).hypot(self.y_m - y_m)
    }

    /// Bearing to a point relative to the heading, clockwise positive, in (−π, π].
    pub fn bearing_to(&self, x_m: f64, y_m: f64) -> f64 {
        let absolute = (x_m - self.x_m).atan2(y_m - self.y_m);
        let mut rel = absolute - self.heading_rad;
        while rel > std::f64::consts::PI {
            rel -= std::f64::consts::TAU;
        }
        while rel <= -std::f64::consts::PI {
            rel += std::f64::consts::TAU;
        }
        rel
    }
}

#[derive(Debug, PartialEq)]
enum RockAhead {
    Clear,
    DrivenOver(f64),
    Blocks,
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::config::TerrainSection;

    fn flat() -> Terrain {
        let cfg = TerrainSection {
            size_m: 200.0,
            rock_k: 0.0,
            craters_per_km2: 0.0,
            scarps: 0,
            crevasses: 0,
            rocky_fraction: 0.0,
            regional_slope_deg: 0.0,
            ..TerrainSection::default()
        };
        Terrain::new(&cfg).expect("a terrain")
    }

    #[test]
    fn full_speed_makes_thirty_centimetres_a_second_on_clear_ground() {
        let t = flat();
        let mut b = Body::new(100.0, 100.0, 0.0);
        let m = Mobility { top_speed_mps: 0.3, tip_over_rad: 1.0 };
        let drive = DriveCommand { speed_mps: 1.0, turn_rate_radps: 0.0 };
        for tick in 0..100 {
            assert_eq!(b.drive(tick, drive, &t, m, 0.1), None);
        }
        assert!((b.distance_m - 3.0).abs() < 1e-6, "{}", b.distance_m);
        assert!((b.y_m - 103.0).abs() < 1e-6);
    }

    #[test]
    fn a_slope_past_the_limit_tips_the_rover_over() {
        let t = flat();
        let mut b = Body::new(100.0, 100.0, 0.0);
        // Any real slope exceeds a zero limit.
        let m = Mobility { top_speed_mps: 0.3, tip_over_rad: -1.0 };
        let cause = b.drive(0, DriveCommand { speed_mps: 0.3, turn_rate_radps: 0.0 }, &t, m, 0.1);
        assert_eq!(cause, Some(DeathCause::Tipped));
    }

    /// The bump test as a fresh query each time (what the body's near rocks must reproduce).
    fn rock_ahead_fresh(b: &Body, t: &Terrain, nx: f64, ny: f64) -> RockAhead {
        let mut rocks = Vec::new();
        t.rocks_in(
            nx - HALF_SIZE_M - 1.5,
            ny - HALF_SIZE_M - 1.5,
            nx + HALF_SIZE_M + 1.5,
            ny + HALF_SIZE_M + 1.5,
            &mut rocks,
        );
        let mut over: f64 = 0.0;
        for r in &rocks {
            let reach = HALF_SIZE_M + r.diameter_m / 2.0;
            let (now, next) = ((r.x_m - b.x_m).hypot(r.y_m - b.y_m), (r.x_m - nx).hypot(r.y_m - ny));
            if next > reach || next >= now {
                continue;
            }
            if r.height_m > GROUND_CLEARANCE_M {
                return RockAhead::Blocks;
            }
            over = over.max(r.height_m);
        }
        if over > 0.0 {
            RockAhead::DrivenOver(over)
        } else {
            RockAhead::Clear
        }
    }

    #[test]
    fn the_near_rocks_bump_as_a_fresh_query_does() {
        let t = Terrain::new(&TerrainSection::default()).expect("the default terrain");
        let mut b = Body::new(500.0, 500.0, 0.0);
        let (mut bumps, mut blocks) = (0, 0);
        for k in 0..30_000u64 {
            // Wander: a new heading every 200 ticks, steps of 0 to 5 cm.
            if k % 200 == 0 {
                b.heading_rad = (k as f64 * 2.399).rem_euclid(std::f64::consts::TAU);
            }
            let step = 0.05 * ((k % 7) as f64 / 6.0);
            let (nx, ny) = (b.x_m + step * b.heading_rad.sin(), b.y_m + step * b.heading_rad.cos());
            let want = rock_ahead_fresh(&b, &t, nx, ny);
            let got = b.rock_ahead(&t, nx, ny);
            assert_eq!(got, want, "tick {k} at ({nx}, {ny})");
            match got {
                RockAhead::Blocks => blocks += 1,
                RockAhead::DrivenOver(_) => bumps += 1,
                RockAhead::Clear => {}
            }
            if got == RockAhead::Blocks {
                b.heading_rad += 2.0;
            } else {
                (b.x_m, b.y_m) = (nx, ny);
            }
        }
        assert!(bumps > 100 && blocks > 10, "the walk should meet rocks: {bumps} driven over, {blocks} blocked");
    }
}
