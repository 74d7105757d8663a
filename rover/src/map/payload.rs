//! The two landmark payloads of the paper's §3, quantized to their fixed byte
//! budgets: 4 bytes for an obstacle, 12 bytes for a cache. The odometry link
//! that places a landmark travels beside the payload (see `segment.rs`), so
//! these budgets are exactly the paper's.
//!
//! Readings come in as floats from the sensors; everything stored, sent and
//! compared is the quantized form, so a rover compares what it sees now with
//! what another rover sent in the same units.

use std::f32::consts::TAU;

use super::MapError;

/// The six FSOFM actions (DESIGN §5), in the order their 3-bit codes use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Action {
    Forward = 0,
    TurnRight = 1,
    TurnLeft = 2,
    BackUp = 3,
    EitherDirection = 4,
    Goal = 5,
}

impl Action {
    pub const ALL: [Action; 6] =
        [Action::Forward, Action::TurnRight, Action::TurnLeft, Action::BackUp, Action::EitherDirection, Action::Goal];

    /// Decodes a 3-bit code; 6 and 7 are not actions.
    pub fn from_code(code: u8) -> Result<Self, MapError> {
        Action::ALL.get(code as usize).copied().ok_or(MapError::BadAction(code))
    }

    pub fn code(self) -> u8 {
        self as u8
    }
}

/// Speed of travel, in the four bands the paper's speeds fall into
/// (1 cm/s at the goal, 2 cm/s on rocks, 3 cm/s in turns, up to 30 cm/s clear).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SpeedClass {
    /// Below 0.5 cm/s.
    Stopped = 0,
    /// Goal approach and rocky ground: below 2.5 cm/s.
    Crawl = 1,
    /// Turns: below 10 cm/s.
    Slow = 2,
    /// Clear-terrain travel.
    Cruise = 3,
}

impl SpeedClass {
    pub fn from_speed(mps: f32) -> Self {
        let s = mps.abs();
        if s.is_nan() || s < 0.005 {
            SpeedClass::Stopped
        } else if s < 0.025 {
            SpeedClass::Crawl
        } else if s < 0.10 {
            SpeedClass::Slow
        } else {
            SpeedClass::Cruise
        }
    }

    fn from_code(code: u8) -> Self {
        match code & 3 {
            0 => SpeedClass::Stopped,
            1 => SpeedClass::Crawl,
            2 => SpeedClass::Slow,
            _ => SpeedClass::Cruise,
        }
    }
}

/// Relative height step: 2 cm, so an i8 spans −2.56 … +2.54 m (negative for
/// crevasses and drops), finer than the 5 cm local-map resolution.
pub const HEIGHT_STEP_M: f32 = 0.02;
/// Slope class step: 3°, a 4-bit signed class spans ±21°.
pub const SLOPE_STEP_RAD: f32 = 3.0 * std::f32::consts::PI / 180.0;
/// Travel heading resolution: 64ths of a turn (5.6°).
pub const HEADING_STEPS: u8 = 64;

/// What the rover sensed when it met an obstacle, before quantization.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleReading {
    /// Obstacle top relative to the ground under the rover (negative: a drop).
    pub relative_height_m: f32,
    /// The action the rover was executing just before meeting the obstacle.
    pub before: Action,
    /// The action the FSOFM chose on meeting it.
    pub after: Action,
    pub speed_before_mps: f32,
    pub speed_after_mps: f32,
    /// Direction of travel at the encounter, clockwise from north.
    pub heading_rad: f32,
    /// Accelerometer pitch and roll (surface slope), nose-up / right-down positive.
    pub pitch_rad: f32,
    pub roll_rad: f32,
}

/// An obstacle landmark: exactly [`Obstacle::BYTES`] on the wire.
///
/// Layout (bit 7 is the most significant):
/// - byte 0: relative height, i8 in 2 cm steps, saturating;
/// - byte 1: bits 7–5 action before, bits 4–2 action after, bits 1–0 speed class before;
/// - byte 2: bits 7–6 speed class after, bits 5–0 travel heading in 64ths of a turn;
/// - byte 3: bits 7–4 pitch class, bits 3–0 roll class, 4-bit two's complement
///   in 3° steps, −7 … +7 (−8 is rejected).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Obstacle {
    pub height_q: i8,
    pub before: Action,
    pub after: Action,
    pub speed_before: SpeedClass,
    pub speed_after: SpeedClass,
    /// 0 … 63.
    pub heading_q: u8,
    /// −7 … +7 each.
    pub pitch_q: i8,
    pub roll_q: i8,
}

fn slope_class(rad: f32) -> i8 {
    if rad.is_nan() {
        return 0;
    }
    (rad / SLOPE_STEP_RAD).round().clamp(-7.0, 7.0) as i8
}

fn nibble(v: i8) -> u8 {
    (v as u8) & 0x0F
}

fn signed_nibble(n: u8) -> Result<i8, MapError> {
    let v = ((n << 4) as i8) >> 4;
    if v == -8 {
        Err(MapError::BadSlope(n))
    } else {
        Ok(v)
    }
}

impl Obstacle {
    pub const BYTES: usize = 4;

    pub fn quantize(r: &ObstacleReading) -> Self {
        let h = if r.relative_height_m.is_nan() { 0.0 } else { r.relative_height_m };
        let turns = if r.heading_rad.is_finite() { (r.heading_rad / TAU).rem_euclid(1.0) } else { 0.0 };
        Obstacle {
            height_q: (h / HEIGHT_STEP_M).round().clamp(-128.0, 127.0) as i8,
            before: r.before,
            after: r.after,
            speed_before: SpeedClass::from_speed(r.speed_before_mps),
            speed_after: SpeedClass::from_speed(r.speed_after_mps),
            heading_q: ((turns * f32::from(HEADING_STEPS)).round() as u32 % u32::from(HEADING_STEPS)) as u8,
            pitch_q: slope_class(r.pitch_rad),
            roll_q: slope_class(r.roll_rad),
        }
    }

    pub fn relative_height_m(&self) -> f32 {
        f32::from(self.height_q) * HEIGHT_STEP_M
    }

    pub fn heading_rad(&self) -> f32 {
        f32::from(self.heading_q) * TAU / f32::from(HEADING_STEPS)
    }

    pub fn to_bytes(&self) -> [u8; 4] {
        [
            self.height_q as u8,
            (self.before.code() << 5) | (self.after.code() << 2) | self.speed_before as u8,
            ((self.speed_after as u8) << 6) | (self.heading_q & 0x3F),
            (nibble(self.pitch_q) << 4) | nibble(self.roll_q),
        ]
    }

    pub fn from_bytes(b: [u8; 4]) -> Result<Self, MapError> {
        Ok(Obstacle {
            height_q: b[0] as i8,
            before: Action::from_code(b[1] >> 5)?,
            after: Action::from_code((b[1] >> 2) & 7)?,
            speed_before: SpeedClass::from_code(b[1]),
            speed_after: SpeedClass::from_code(b[2] >> 6),
            heading_q: b[2] & 0x3F,
            pitch_q: signed_nibble(b[3] >> 4)?,
            roll_q: signed_nibble(b[3] & 0x0F)?,
        })
    }
}

/// Sectors of the range sweep (22.5° each, sector 0 centred on north, clockwise).
pub const RANGE_SECTORS: usize = 16;
/// Sectors of the FSOFM class sweep (45° each, same convention).
pub const CLASS_SECTORS: usize = 8;
/// Range class k (1 … 15) stands for 0.1·k² m: fine near the cache where the
/// arm and the last metres of the approach work, coarse far out.
pub const RANGE_UNIT_M: f32 = 0.1;
/// Beyond this nothing is recorded (range class 0, "clear").
pub const SWEEP_REACH_M: f32 = RANGE_UNIT_M * 15.5 * 15.5;
/// Cache id meaning "not known" (a sweep taken before the beacon was read).
pub const UNKNOWN_CACHE: u8 = 0xFF;

/// What the rover's 360° sweep at a cache saw, before quantization.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CacheReading {
    pub cache: Option<u8>,
    /// Nearest obstacle per 22.5° sector; infinite or NaN when none.
    pub range_m: [f32; RANGE_SECTORS],
    /// The FSOFM winner looking along each 45° sector.
    pub classes: [Action; CLASS_SECTORS],
}

/// A cache landmark: exactly [`CacheSweep::BYTES`] on the wire.
///
/// Layout:
/// - byte 0: cache id (0xFF unknown);
/// - bytes 1–8: the 16 range classes, two per byte, the even sector in the high nibble;
/// - bytes 9–11: the 8 FSOFM classes, 3 bits each, sector 0 in the top bits of byte 9.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct CacheSweep {
    pub cache: u8,
    /// 0 = clear; k = obstacle at about 0.1·k² m.
    pub range_q: [u8; RANGE_SECTORS],
    pub classes: [Action; CLASS_SECTORS],
}

/// Quantizes one sector range to its class.
pub fn range_class(r: f32) -> u8 {
    if !r.is_finite() || r >= SWEEP_REACH_M {
        return 0;
    }
    (r.max(0.0) / RANGE_UNIT_M).sqrt().round().clamp(1.0, 15.0) as u8
}

impl CacheSweep {
    pub const BYTES: usize = 12;

    pub fn quantize(r: &CacheReading) -> Self {
        let mut range_q = [0; RANGE_SECTORS];
        for (q, &m) in range_q.iter_mut().zip(&r.range_m) {
            *q = range_class(m);
        }
        CacheSweep { cache: r.cache.unwrap_or(UNKNOWN_CACHE), range_q, classes: r.classes }
    }

    pub fn cache(&self) -> Option<u8> {
        (self.cache != UNKNOWN_CACHE).then_some(self.cache)
    }

    /// The class most sectors show (ties to the lower action code): a summary
    /// that does not depend on which way the rover faced.
    pub fn dominant_class(&self) -> Action {
        let mut counts = [0u8; 6];
        for c in self.classes {
            counts[c as usize] += 1;
        }
        let mut best = 0;
        for (i, &n) in counts.iter().enumerate() {
            if n > counts[best] {
                best = i;
            }
        }
        Action::ALL[best]
    }

    pub fn to_bytes(&self) -> [u8; 12] {
        let mut b = [0u8; 12];
        b[0] = self.cache;
        for k in 0..RANGE_SECTORS / 2 {
            b[1 + k] = (self.range_q[2 * k] << 4) | (self.range_q[2 * k + 1] & 0x0F);
        }
        let mut bits = 0u32;
        for (j, c) in self.classes.iter().enumerate() {
            bits |= u32::from(c.code()) << (21 - 3 * j);
        }
        b[9..12].copy_from_slice(&bits.to_be_bytes()[1..4]);
        b
    }

    pub fn from_bytes(b: [u8; 12]) -> Result<Self, MapError> {
        let mut range_q = [0; RANGE_SECTORS];
        for k in 0..RANGE_SECTORS / 2 {
            range_q[2 * k] = b[1 + k] >> 4;
            range_q[2 * k + 1] = b[1 + k] & 0x0F;
        }
        let bits = u32::from_be_bytes([0, b[9], b[10], b[11]]);
        let mut classes = [Action::Forward; CLASS_SECTORS];
        for (j, c) in classes.iter_mut().enumerate() {
            *c = Action::from_code(((bits >> (21 - 3 * j)) & 7) as u8)?;
        }
        Ok(CacheSweep { cache: b[0], range_q, classes })
    }

    /// Dissimilarity of two sweeps when `other` is rotated by `shift` range
    /// sectors: the summed range-class gaps (clear counts as 16) plus 4 per
    /// differing FSOFM sector. 0 is identical; [`SWEEP_DISTANCE_MAX`] is the worst.
    pub fn distance(&self, other: &CacheSweep, shift: i32) -> u32 {
        let far = |q: u8| if q == 0 { 16 } else { i32::from(q) };
        let n = RANGE_SECTORS as i32;
        let mut d = 0u32;
        for i in 0..n {
            let j = (i + shift).rem_euclid(n) as usize;
            d += far(self.range_q[i as usize]).abs_diff(far(other.range_q[j]));
        }
        // Class sectors are two range sectors wide; an odd shift compares
        // with the nearer half, rounding toward no shift.
        let cs = (shift / 2).rem_euclid(CLASS_SECTORS as i32) as usize;
        for i in 0..CLASS_SECTORS {
            if self.classes[i] != other.classes[(i + cs) % CLASS_SECTORS] {
                d += 4;
            }
        }
        d
    }
}

/// The largest value [`CacheSweep::distance`] can return.
pub const SWEEP_DISTANCE_MAX: u32 = 15 * RANGE_SECTORS as u32 + 4 * CLASS_SECTORS as u32;

/// A landmark's payload: what is recognized, apart from where.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Payload {
    Obstacle(Obstacle),
    Cache(CacheSweep),
}
