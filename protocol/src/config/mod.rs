//! The mission configuration every process reads: a TOML file whose defaults
//! run the paper's mission (DESIGN §6). `deny_unknown_fields` everywhere, so a
//! typo is an error that names the file, the key and where it stands.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::clock::SimDuration;
use crate::names::{rover_name, Role};

mod brain;
mod fleet;
mod radio;

pub use brain::BrainSection;
pub use fleet::{FleetSection, OnRoverDeath};
pub use radio::RadioSection;

/// The whole configuration of one mission.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MissionConfig {
    pub mission: MissionSection,
    pub fleet: FleetSection,
    pub terrain: TerrainSection,
    pub radio: RadioSection,
    pub rover: RoverSection,
    pub supervision: SupervisionSection,
    pub site: SiteSection,
    pub power: PowerSection,
    pub brain: BrainSection,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MissionSection {
    /// Cache containers placed in the zone.
    pub caches: u32,
    /// Each cache is known to the rovers only as a circle of this radius.
    pub cache_hint_radius_m: f64,
    /// Caches lie at most this far from the landing site.
    pub cache_max_distance_m: f64,
    /// Caches lie at least this far from the landing site.
    pub cache_min_distance_m: f64,
    /// Simulated time after which the mission ends with outcome `timeout`.
    pub max_sim_time: String,
    /// When every rover sleeps through the night and the radio is quiet, the
    /// world steps the night without the participants (same outcome, fewer
    /// lockstep round trips). Off: every night tick goes round the lockstep.
    pub clock_jump: bool,
    /// Each cache container carries a homing beacon its finder hears within
    /// 200 m (DESIGN §5: beacon guidance for the last 200 m, then visual
    /// guidance inside 10 m). Off: the hint circle is all there is to go by.
    pub cache_beacons: bool,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TerrainSection {
    /// The study zone's own seed: one zone for every mission of a campaign, as in the paper.
    pub seed: u64,
    /// Side of the square zone.
    pub size_m: f64,
    /// Golombek–Rapp rock abundance k (cumulative area fraction of rocks): 0.19 Pathfinder, 0.07 Viking 1.
    pub rock_k: f64,
    /// A 16-bit grayscale PNG or PGM heightmap used instead of the generated base heightfield.
    pub dem: Option<std::path::PathBuf>,
    /// Metres per DEM pixel.
    pub cell_size_m: f64,
    /// Metres per 16-bit DEM count.
    pub height_scale_m: f64,
    /// Height of DEM count 0, metres.
    pub height_offset_m: f64,
    /// Craters of at least 2 m across per km² (cumulative N(>D) ∝ D⁻², up to 100 m; over a DEM only
    /// those too small for it to resolve).
    pub craters_per_km2: f64,
    /// Extra large craters of a generated zone, diameters in metres, at seeded sites (crater walls like
    /// the paper's Fig. 9 zone).
    pub large_crater_diameters_m: Vec<f64>,
    /// Fault scarps a few metres high crossing the generated zone.
    pub scarps: u32,
    /// Crevasses (narrow trenches a few metres deep) in the generated zone.
    pub crevasses: u32,
    /// Regional tilt of the generated zone, degrees.
    pub regional_slope_deg: f64,
    /// Fraction of the zone covered by rocky patches (denser rocks; rovers slip 5 % and crawl there).
    pub rocky_fraction: f64,
    /// Elevation change carried by a staircase of steep terrace scarps, metres (0: none; the paper
    /// zone: about 500).
    pub relief_m: f64,
    /// Number of terrace scarps sharing `relief_m`.
    pub relief_scarps: u32,
    /// Mean slope of a terrace scarp's face, degrees.
    pub relief_slope_deg: f64,
}

impl TerrainSection {
    /// Checks the ranges serde cannot; on failure returns the field (`terrain.…`) and what is wrong.
    /// Comparisons are written negated on purpose, so that NaN fails them.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        let range = |field: &'static str, value: f64, lo: f64, hi: f64, hint: &str| {
            if (lo..=hi).contains(&value) {
                Ok(())
            } else {
                Err((field, format!("must be in [{lo}, {hi}]{hint}, found {value}")))
            }
        };
        range("terrain.size_m", self.size_m, 20.0, 10_000.0, " m")?;
        range("terrain.rock_k", self.rock_k, 0.0, 0.5, " (Pathfinder 0.19, Viking 1 0.07)")?;
        if !(self.cell_size_m > 0.0 && self.cell_size_m.is_finite()) {
            return Err(("terrain.cell_size_m", format!("must be > 0, found {}", self.cell_size_m)));
        }
        if !(self.height_scale_m > 0.0 && self.height_scale_m.is_finite()) {
            return Err(("terrain.height_scale_m", format!("must be > 0, found {}", self.height_scale_m)));
        }
        if !self.height_offset_m.is_finite() {
            return Err(("terrain.height_offset_m", format!("must be finite, found {}", self.height_offset_m)));
        }
        range("terrain.craters_per_km2", self.craters_per_km2, 0.0, 5000.0, " (default 200)")?;
        for &d in &self.large_crater_diameters_m {
            range("terrain.large_crater_diameters_m", d, 2.0, self.size_m, " m (at most the zone's side)")?;
        }
        for (field, count) in [("terrain.scarps", self.scarps), ("terrain.crevasses", self.crevasses)] {
            if count > 50 {
                return Err((field, format!("must be at most 50, found {count}")));
            }
        }
        range("terrain.regional_slope_deg", self.regional_slope_deg, 0.0, 30.0, " degrees")?;
        range("terrain.rocky_fraction", self.rocky_fraction, 0.0, 0.9, "")?;
        range("terrain.relief_m", self.relief_m, 0.0, 5000.0, " m")?;
        if self.relief_m > 0.0 && !(1..=20).contains(&self.relief_scarps) {
            let found = self.relief_scarps;
            return Err(("terrain.relief_scarps", format!("must be 1..=20 when relief_m > 0, found {found}")));
        }
        range("terrain.relief_slope_deg", self.relief_slope_deg, 5.0, 85.0, " degrees")?;
        Ok(())
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RoverSection {
    pub top_speed_mps: f64,
    /// Range at which the goal camera sees a cache.
    pub goal_camera_range_m: f64,
    /// Seconds of simulated time between beacons.
    pub beacon_period_s: f64,
    /// Slope past which a rover tips over and is lost, degrees.
    pub tip_over_slope_deg: f64,
    /// Horizontal field of view of each stereo camera, degrees (< 180: a pinhole camera).
    pub camera_fov_deg: f64,
    /// Horizontal field of view of the goal camera, degrees.
    pub goal_camera_fov_deg: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SupervisionSection {
    /// Wall-clock seconds the world waits for a participant's command before it is `hung`.
    pub hang_timeout_s: f64,
}

impl Default for MissionSection {
    fn default() -> Self {
        Self {
            caches: 4,
            cache_hint_radius_m: 200.0,
            cache_max_distance_m: 450.0,
            cache_min_distance_m: 50.0,
            max_sim_time: "7sol".to_owned(),
            clock_jump: true,
            cache_beacons: true,
        }
    }
}

impl Default for TerrainSection {
    fn default() -> Self {
        Self {
            seed: 1,
            size_m: 1000.0,
            rock_k: 0.19,
            dem: None,
            cell_size_m: 1.0,
            height_scale_m: 0.01,
            height_offset_m: 0.0,
            craters_per_km2: 200.0,
            large_crater_diameters_m: Vec::new(),
            scarps: 2,
            crevasses: 2,
            regional_slope_deg: 0.5,
            rocky_fraction: 0.15,
            relief_m: 0.0,
            relief_scarps: 3,
            relief_slope_deg: 55.0,
        }
    }
}

impl Default for RoverSection {
    fn default() -> Self {
        Self {
            top_speed_mps: 0.30,
            goal_camera_range_m: 10.0,
            beacon_period_s: 10.0,
            tip_over_slope_deg: 35.0,
            camera_fov_deg: 130.0,
            goal_camera_fov_deg: 20.0,
        }
    }
}

impl Default for SupervisionSection {
    fn default() -> Self {
        Self { hang_timeout_s: 10.0 }
    }
}

/// Where and when on Mars the mission lands (the sun and the seasons follow).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SiteSection {
    /// Planetocentric latitude, degrees north (the sun model converts it to
    /// the planetographic latitude Mars24 works in).
    pub latitude_deg: f64,
    /// Longitude, degrees east (the Pathfinder site is 33.22° W = −33.22).
    pub longitude_deg: f64,
    /// UTC time of tick 0, RFC 3339 (default: Pathfinder's landing).
    pub start_utc: String,
    /// Visible dust optical depth τ of the atmosphere (Pathfinder saw about 0.5).
    pub dust_optical_depth: f64,
}

impl Default for SiteSection {
    fn default() -> Self {
        Self {
            latitude_deg: 19.13,
            longitude_deg: -33.22,
            start_utc: "1997-07-04T16:56:55Z".to_owned(),
            dust_optical_depth: 0.5,
        }
    }
}

/// The rover's energy budget.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PowerSection {
    /// Electrical power at full speed, W (the paper: 35 W, about 6 h from a full battery).
    pub drive_power_w: f64,
    /// Hours at full speed a full battery lasts.
    pub full_speed_hours: f64,
    /// Solar panel area, m².
    pub panel_area_m2: f64,
    /// Panel efficiency, 0–1.
    pub panel_efficiency: f64,
    /// Sols until the battery can no longer hold charge (the paper: one week).
    pub battery_lifetime_sol: f64,
    /// Electrical power while awake and standing still (computer, cameras, radio), W.
    pub idle_power_w: f64,
    /// Electrical power during the forced sleep at night, W.
    pub sleep_power_w: f64,
}

impl Default for PowerSection {
    fn default() -> Self {
        Self {
            drive_power_w: 35.0,
            full_speed_hours: 6.0,
            panel_area_m2: 0.25,
            panel_efficiency: 0.18,
            battery_lifetime_sol: 7.0,
            idle_power_w: 10.0,
            sleep_power_w: 1.0,
        }
    }
}

/// One member of the lockstep: a rover, or the lander's radio station.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ParticipantSpec {
    pub name: String,
    pub role: Role,
}

/// A configuration that could not be used, with the file, the key and the fix.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("{file}: cannot read: {source}")]
    Read { file: String, source: std::io::Error },
    #[error("{file}:{line}:{column}: {message}")]
    Parse { file: String, line: usize, column: usize, message: String },
    #[error("{file}: `{field}` {message}")]
    Invalid { file: String, field: String, message: String },
}

impl MissionConfig {
    /// Reads and validates a TOML file.
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read { file: file.clone(), source })?;
        Self::from_toml(&text, &file)
    }

    /// Parses and validates TOML text; `file` names it in errors.
    pub fn from_toml(text: &str, file: &str) -> Result<Self, ConfigError> {
        let config: MissionConfig = toml::from_str(text).map_err(|e| {
            let start = e.span().map_or(0, |span| span.start);
            let (line, column) = line_column(text, start);
            let mut message = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
            if let Some(key) = key_at(text, start) {
                if !message.contains(&key) {
                    message = format!("`{key}`: {message}");
                }
            }
            ConfigError::Parse { file: file.to_owned(), line, column, message }
        })?;
        config.validate(file)?;
        Ok(config)
    }

    /// Checks the values serde cannot: ranges and counts. Comparisons are
    /// written negated on purpose, so that NaN fails them.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn validate(&self, file: &str) -> Result<(), ConfigError> {
        let bad = |field: &str, message: String| ConfigError::Invalid {
            file: file.to_owned(),
            field: field.to_owned(),
            message,
        };
        if self.fleet.scouts + self.fleet.retrievals == 0 {
            return Err(bad(
                "fleet",
                "asks for 0 rovers: set fleet.scouts and/or fleet.retrievals to at least 1".into(),
            ));
        }
        if self.fleet.scouts + self.fleet.retrievals > 12 {
            return Err(bad("fleet", "asks for more than 12 rovers; at most 12 share one radio ether".into()));
        }
        if self.mission.caches == 0 || self.mission.caches > 64 {
            return Err(bad("mission.caches", format!("must be 1..=64, found {}", self.mission.caches)));
        }
        if let Err((field, message)) = self.terrain.check() {
            return Err(bad(field, message));
        }
        if !(self.mission.cache_min_distance_m >= 0.0
            && self.mission.cache_min_distance_m < self.mission.cache_max_distance_m
            && self.mission.cache_max_distance_m <= self.terrain.size_m / 2.0)
        {
            return Err(bad(
                "mission.cache_max_distance_m",
                format!(
                    "must exceed cache_min_distance_m ({}) and be at most half the zone ({} m), found {}",
                    self.mission.cache_min_distance_m,
                    self.terrain.size_m / 2.0,
                    self.mission.cache_max_distance_m
                ),
            ));
        }
        if !(self.mission.cache_hint_radius_m >= 0.0) {
            return Err(bad("mission.cache_hint_radius_m", "must be >= 0".into()));
        }
        if let Err(e) = self.mission.max_sim_time.parse::<SimDuration>() {
            return Err(bad("mission.max_sim_time", e.to_string()));
        }
        if let Err((field, message)) = self.radio.check() {
            return Err(bad(field, message));
        }
        if !(self.rover.top_speed_mps > 0.0 && self.rover.top_speed_mps <= 2.0) {
            return Err(bad("rover.top_speed_mps", format!("must be in (0, 2], found {}", self.rover.top_speed_mps)));
        }
        for (field, fov) in [
            ("rover.camera_fov_deg", self.rover.camera_fov_deg),
            ("rover.goal_camera_fov_deg", self.rover.goal_camera_fov_deg),
        ] {
            if !(fov > 1.0 && fov < 180.0) {
                return Err(bad(
                    field,
                    format!("must be in (1, 180) degrees (a pinhole camera sees less than a half-space), found {fov}"),
                ));
            }
        }
        if !(self.rover.tip_over_slope_deg > 0.0 && self.rover.tip_over_slope_deg < 90.0) {
            return Err(bad(
                "rover.tip_over_slope_deg",
                format!("must be in (0, 90), found {}", self.rover.tip_over_slope_deg),
            ));
        }
        if !(self.rover.beacon_period_s > 0.0) {
            return Err(bad("rover.beacon_period_s", "must be > 0".into()));
        }
        if !(self.site.latitude_deg.abs() <= 90.0) {
            return Err(bad("site.latitude_deg", format!("must be within ±90, found {}", self.site.latitude_deg)));
        }
        if !(self.site.longitude_deg.abs() <= 360.0) {
            return Err(bad(
                "site.longitude_deg",
                format!("must be within ±360 (degrees east), found {}", self.site.longitude_deg),
            ));
        }
        if !(self.site.dust_optical_depth >= 0.0 && self.site.dust_optical_depth <= 10.0) {
            return Err(bad(
                "site.dust_optical_depth",
                format!("must be in [0, 10] (Pathfinder about 0.5), found {}", self.site.dust_optical_depth),
            ));
        }
        if !(self.power.drive_power_w > 0.0
            && self.power.full_speed_hours > 0.0
            && self.power.battery_lifetime_sol > 0.0)
        {
            return Err(bad("power", "drive_power_w, full_speed_hours and battery_lifetime_sol must be > 0".into()));
        }
        if !(self.power.panel_area_m2 >= 0.0
            && self.power.panel_efficiency >= 0.0
            && self.power.panel_efficiency <= 1.0)
        {
            return Err(bad(
                "power.panel_efficiency",
                "panel_area_m2 must be >= 0 and panel_efficiency in [0, 1]".into(),
            ));
        }
        if !(self.power.sleep_power_w >= 0.0
            && self.power.sleep_power_w <= self.power.idle_power_w
            && self.power.idle_power_w <= self.power.drive_power_w)
        {
            return Err(bad(
                "power.idle_power_w",
                format!(
                    "must satisfy 0 <= sleep_power_w ({}) <= idle_power_w ({}) <= drive_power_w ({})",
                    self.power.sleep_power_w, self.power.idle_power_w, self.power.drive_power_w
                ),
            ));
        }
        if !(self.brain.perception_period_s > 0.0) {
            return Err(bad("brain.perception_period_s", "must be > 0".into()));
        }
        if !(self.brain.close_range_m >= 0.0) {
            return Err(bad("brain.close_range_m", "must be >= 0".into()));
        }
        if !(self.supervision.hang_timeout_s > 0.0) {
            return Err(bad("supervision.hang_timeout_s", "must be > 0".into()));
        }
        self.fleet.validate().map_err(|(field, message)| bad(field, message))?;
        Ok(())
    }

    /// The simulated time limit.
    pub fn max_sim_time(&self) -> SimDuration {
        self.mission.max_sim_time.parse().unwrap_or(SimDuration { seconds: 7.0 * crate::clock::SOL_SECONDS })
    }

    /// The lockstep's members in their fixed order: scouts, retrieval rovers,
    /// then the lander's radio station. Every process derives the same list.
    pub fn participants(&self) -> Vec<ParticipantSpec> {
        let scouts = self.fleet.scouts as usize;
        let retrievals = self.fleet.retrievals as usize;
        let mut out = Vec::with_capacity(scouts + retrievals + 1);
        for i in 0..scouts {
            out.push(ParticipantSpec { name: rover_name(Role::Scout, i, scouts), role: Role::Scout });
        }
        for i in 0..retrievals {
            out.push(ParticipantSpec { name: rover_name(Role::Retrieval, i, retrievals), role: Role::Retrieval });
        }
        out.push(ParticipantSpec { name: "lander".to_owned(), role: Role::Lander });
        out
    }
}

/// The dotted key (`table.key`) whose line holds `offset`, if that line is `key = value`.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let offset = offset.min(text.len());
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[offset..].find('\n').map_or(text.len(), |i| offset + i);
    let (key, _) = text[line_start..line_end].split_once('=')?;
    let table = text[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_owned());
    let key = key.trim();
    Some(match table {
        Some(t) if !t.is_empty() => format!("{t}.{key}"),
        _ => key.to_owned(),
    })
}

fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rfind('\n').map_or(before.len(), |nl| before.len() - nl - 1) + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_paper_fleet() {
        let c = MissionConfig::from_toml("", "x.toml").unwrap();
        let names: Vec<_> = c.participants().into_iter().map(|p| p.name).collect();
        assert_eq!(names, ["scout", "retrieval-1", "retrieval-2", "lander"]);
        assert_eq!(c.radio.bit_rate_bps, 1_000_000);
    }

    #[test]
    fn unknown_key_names_file_key_and_place() {
        let e = MissionConfig::from_toml("\n[fleet]\nscoots = 1\n", "f.toml").unwrap_err().to_string();
        assert!(e.starts_with("f.toml:3:1:"), "{e}");
        assert!(e.contains("scoots"), "{e}");
    }

    #[test]
    fn zero_rovers_are_rejected() {
        let e = MissionConfig::from_toml("[fleet]\nscouts = 0\nretrievals = 0\n", "f.toml").unwrap_err();
        assert!(e.to_string().contains("0 rovers"), "{e}");
    }

    #[test]
    fn radio_keys_are_checked_and_named() {
        let c = MissionConfig::from_toml("[radio]\nrange_m = 300.0\nloss_probability = 0.2\n", "f.toml").unwrap();
        assert_eq!((c.radio.range_m, c.radio.loss_probability, c.radio.max_retries), (Some(300.0), 0.2, 20));
        for (toml, key) in [
            ("range_m = -1.0", "radio.range_m"),
            ("loss_probability = 1.0", "radio.loss_probability"),
            ("ack_timeout_s = 0.0", "radio.ack_timeout_s"),
            ("max_retries = 5000", "radio.max_retries"),
            ("antenna_height_m = nan", "radio.antenna_height_m"),
        ] {
            let e = MissionConfig::from_toml(&format!("[radio]\n{toml}\n"), "f.toml").unwrap_err().to_string();
            assert!(e.contains(key), "{toml}: {e}");
        }
    }

    #[test]
    fn a_bad_duration_is_named() {
        let e = MissionConfig::from_toml("[mission]\nmax_sim_time = \"3 weeks\"\n", "f.toml").unwrap_err();
        assert!(e.to_string().contains("mission.max_sim_time"), "{e}");
    }
}
