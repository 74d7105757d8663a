//! Re-localization on a recognized landmark (the paper's "five steps past
//! the big oak tree"): the FSOFM response narrows the map to one index range,
//! the payload must look alike, and the landmark must lie within the distance
//! odometry could have drifted. Then the rover's position is taken to be the
//! landmark's, which removes the drift accumulated since the recorder was there.
//!
//! Which oak tree is the danger: when two different places match about
//! equally well, no correction is made rather than a wrong one.

use protocol::messages::Pose;

use super::{Landmark, LandmarkId, LandmarkKey, LandmarkMap, Obstacle, Payload, SWEEP_DISTANCE_MAX};

/// How strict a match must be.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelocalizeConfig {
    /// Farthest a matching landmark may be from the odometry position: the
    /// drift the rover can have built up.
    pub gate_m: f32,
    /// Least payload similarity (0–1) to accept.
    pub min_similarity: f32,
    /// A second distinct place scoring within this of the best makes the
    /// match ambiguous.
    pub ambiguity_margin: f32,
    /// Two matches closer than this are the same place (e.g. one rock
    /// recorded by two rovers), not an ambiguity.
    pub same_place_m: f32,
    /// Heading drift tolerated when comparing cache sweeps, in 22.5° sectors.
    pub max_shift_sectors: i32,
    /// Largest relative-height gap for an obstacle match, in 2 cm steps.
    pub height_tolerance_q: i8,
    /// Largest pitch or roll class gap for an obstacle match, in 3° steps.
    pub slope_tolerance_q: i8,
}

impl Default for RelocalizeConfig {
    fn default() -> Self {
        RelocalizeConfig {
            gate_m: 25.0,
            min_similarity: 0.8,
            ambiguity_margin: 0.05,
            same_place_m: 1.0,
            max_shift_sectors: 1,
            height_tolerance_q: 5,
            slope_tolerance_q: 1,
        }
    }
}

/// The correction to add to an odometry pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseCorrection {
    /// The landmark recognized.
    pub landmark: LandmarkId,
    pub dx_m: f32,
    pub dy_m: f32,
    /// Payload similarity of the match, 0–1.
    pub similarity: f32,
}

impl PoseCorrection {
    /// The corrected pose; the heading is kept (a 22.5° sweep sector is
    /// coarser than the heading drift it could correct).
    pub fn apply(&self, pose: Pose) -> Pose {
        Pose { x_m: pose.x_m + self.dx_m, y_m: pose.y_m + self.dy_m, heading_rad: pose.heading_rad }
    }
}

fn obstacle_similarity(seen: Obstacle, held: Obstacle, cfg: &RelocalizeConfig) -> Option<f32> {
    let dh = (i16::from(seen.height_q) - i16::from(held.height_q)).abs();
    let dp = (seen.pitch_q - held.pitch_q).abs();
    let dr = (seen.roll_q - held.roll_q).abs();
    let tol_h = i16::from(cfg.height_tolerance_q.max(0));
    let tol_s = cfg.slope_tolerance_q.max(0);
    if seen.before != held.before || seen.after != held.after || dh > tol_h || dp > tol_s || dr > tol_s {
        return None;
    }
    // Inside the tolerances, similarity falls linearly to 0.8 at the edge.
    let h = if tol_h == 0 { 0.0 } else { f32::from(dh) / f32::from(tol_h) };
    let s = if tol_s == 0 { 0.0 } else { f32::from(dp + dr) / f32::from(2 * tol_s) };
    Some(1.0 - 0.1 * h - 0.1 * s)
}

impl LandmarkMap {
    /// Looks for a landmark like `observation` near the odometry `pose`;
    /// returns the correction that puts the rover on it, or `None` when
    /// nothing matches or the match is ambiguous.
    pub fn relocalize(&self, observation: &Payload, pose: Pose) -> Option<PoseCorrection> {
        let cfg = &self.relocalize;
        let key = LandmarkKey::of(observation);
        let scored = || {
            self.lookup_response(key.kind, key.response).filter_map(move |lm| {
                let dist = (lm.x_m() - pose.x_m).hypot(lm.y_m() - pose.y_m);
                if dist.is_nan() || dist > cfg.gate_m {
                    return None;
                }
                let sim = self.similarity(observation, &lm.payload).filter(|&s| s >= cfg.min_similarity)?;
                // Prefer the nearer of equally similar landmarks, mildly.
                Some((sim - 0.2 * dist / cfg.gate_m.max(f32::MIN_POSITIVE), sim, lm))
            })
        };
        let (score, sim, lm) = scored().fold(None, |best: Option<(f32, f32, &Landmark)>, c| match best {
            Some(b) if b.0 >= c.0 => Some(b),
            _ => Some(c),
        })?;
        let rival =
            scored().filter(|(_, _, other)| !same_place(lm, other, cfg)).map(|(s, _, _)| s).fold(None, |m, s| {
                Some(match m {
                    Some(m) if m >= s => m,
                    _ => s,
                })
            });
        if rival.is_some_and(|r| r > score - cfg.ambiguity_margin) {
            return None;
        }
        Some(PoseCorrection { landmark: lm.id, dx_m: lm.x_m() - pose.x_m, dy_m: lm.y_m() - pose.y_m, similarity: sim })
    }

    /// Payload similarity 0–1, or `None` when the two cannot be the same landmark.
    fn similarity(&self, seen: &Payload, held: &Payload) -> Option<f32> {
        let cfg = &self.relocalize;
        match (seen, held) {
            (Payload::Obstacle(a), Payload::Obstacle(b)) => obstacle_similarity(*a, *b, cfg),
            (Payload::Cache(a), Payload::Cache(b)) => {
                let same_id = match (a.cache(), b.cache()) {
                    (Some(x), Some(y)) if x != y => return None,
                    (Some(_), Some(_)) => true,
                    _ => false,
                };
                let k = cfg.max_shift_sectors.clamp(0, 8);
                let d = (-k..=k).map(|s| a.distance(b, s)).min().unwrap_or(SWEEP_DISTANCE_MAX);
                let sim = 1.0 - d as f32 / SWEEP_DISTANCE_MAX as f32;
                // A beacon-identified cache is that cache even if the sweep
                // was taken from a slightly different spot.
                Some(if same_id { sim.max(cfg.min_similarity) } else { sim })
            }
            _ => None,
        }
    }
}

fn same_place(a: &Landmark, b: &Landmark, cfg: &RelocalizeConfig) -> bool {
    (a.x_m() - b.x_m()).hypot(a.y_m() - b.y_m()) < cfg.same_place_m
}
