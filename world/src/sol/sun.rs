//! The sun over the mission site: where it stands at a simulated time, when it
//! rises and sets, how long the day is. A thin layer over [`super::mars24`]
//! that fixes the site and the start time.
//!
//! Sunrise and sunset are the geometric centre of the sun crossing the
//! horizontal plane (elevation 0, no refraction, flat horizon).

use protocol::clock::SOL_SECONDS;
use protocol::config::SiteSection;

use super::mars24::{planetographic_from_planetocentric_deg, west_from_east_deg, MarsTime};
use super::utc::{self, DAY_S};
use super::SolError;

/// Sampling step of the sunrise/sunset search, s (far shorter than any day).
const SEARCH_STEP_S: f64 = 300.0;
/// How far ahead sunrise/sunset are searched.
const SEARCH_HORIZON_S: f64 = 2.0 * SOL_SECONDS;

/// The sun for one site and one start time.
#[derive(Debug, Clone, PartialEq)]
pub struct Sun {
    start_unix_s: f64,
    start_j2000_tt_days: f64,
    latitude_planetographic_deg: f64,
    longitude_west_deg: f64,
}

/// The sun at one instant, as the site sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SunState {
    /// Elevation of the sun's centre above the horizontal, rad (negative at night).
    pub elevation_rad: f64,
    /// Azimuth clockwise from north, 0–2π rad.
    pub azimuth_rad: f64,
    /// Areocentric solar longitude (the season), degrees.
    pub ls_deg: f64,
    /// Local true solar time at the site, 0–24 Mars hours (12 at noon).
    pub local_true_solar_time_h: f64,
    /// Sun–Mars distance, AU.
    pub distance_au: f64,
    /// Local true solar time of today's sunrise, Mars hours (0 in polar day, 12 in polar night).
    pub sunrise_ltst_h: f64,
}

impl SunState {
    /// Unit vector towards the sun in the site's east-north-up frame.
    pub fn direction_enu(&self) -> [f64; 3] {
        let (sin_e, cos_e) = self.elevation_rad.sin_cos();
        let (sin_a, cos_a) = self.azimuth_rad.sin_cos();
        [cos_e * sin_a, cos_e * cos_a, sin_e]
    }
}

impl Sun {
    /// The sun over `site` (planetocentric latitude, east longitude) from `site.start_utc`.
    pub fn new(site: &SiteSection) -> Result<Self, SolError> {
        let start_unix_s = utc::parse_rfc3339(&site.start_utc)
            .map_err(|reason| SolError::StartUtc { found: site.start_utc.clone(), reason })?;
        if !(-90.0..=90.0).contains(&site.latitude_deg) {
            return Err(SolError::Site {
                field: "site.latitude_deg",
                message: format!("must be within ±90, found {}", site.latitude_deg),
            });
        }
        if !site.longitude_deg.is_finite() {
            return Err(SolError::Site {
                field: "site.longitude_deg",
                message: format!("must be a finite number of degrees east, found {}", site.longitude_deg),
            });
        }
        Ok(Self {
            start_unix_s,
            start_j2000_tt_days: utc::j2000_tt_days(start_unix_s),
            latitude_planetographic_deg: planetographic_from_planetocentric_deg(site.latitude_deg),
            longitude_west_deg: west_from_east_deg(site.longitude_deg),
        })
    }

    /// POSIX UTC seconds of simulated time 0.
    pub fn start_unix_s(&self) -> f64 {
        self.start_unix_s
    }

    /// The full Mars24 state at a simulated time (SI seconds since the start, at TT's rate).
    pub fn mars_time(&self, sim_seconds: f64) -> MarsTime {
        MarsTime::from_j2000_tt_days(self.start_j2000_tt_days + sim_seconds / DAY_S)
    }

    /// The sun at a simulated time.
    pub fn at(&self, sim_seconds: f64) -> SunState {
        let t = self.mars_time(sim_seconds);
        let sky = t.sky_position(self.latitude_planetographic_deg, self.longitude_west_deg);
        SunState {
            elevation_rad: sky.elevation_rad,
            azimuth_rad: sky.azimuth_rad,
            ls_deg: t.ls_deg,
            local_true_solar_time_h: t.local_true_solar_time_h(self.longitude_west_deg),
            distance_au: t.distance_au,
            sunrise_ltst_h: 12.0 - self.half_day_deg(t.declination_deg) / 15.0,
        }
    }

    /// Whether the sun is above the horizon.
    pub fn daylight(&self, sim_seconds: f64) -> bool {
        self.elevation_rad(sim_seconds) > 0.0
    }

    /// The first instant after `after_s` at which the sun is up again, within
    /// two sols (`None` in polar night). `daylight` holds at the returned time.
    pub fn next_sunrise(&self, after_s: f64) -> Option<f64> {
        self.next_crossing(after_s, true)
    }

    /// The first instant after `after_s` at which the sun is down, within two
    /// sols (`None` in polar day). `daylight` is false at the returned time.
    pub fn next_sunset(&self, after_s: f64) -> Option<f64> {
        self.next_crossing(after_s, false)
    }

    /// Length of daylight, seconds, for the declination at `sim_seconds`:
    /// 0 in polar night, one sol in polar day.
    pub fn day_length_s(&self, sim_seconds: f64) -> f64 {
        let t = self.mars_time(sim_seconds);
        self.half_day_deg(t.declination_deg) / 180.0 * SOL_SECONDS
    }

    fn elevation_rad(&self, sim_seconds: f64) -> f64 {
        self.mars_time(sim_seconds)
            .sky_position(self.latitude_planetographic_deg, self.longitude_west_deg)
            .elevation_rad
    }

    /// Hour angle of sunset, 0–180°: cos H0 = −tan φ tan δ.
    fn half_day_deg(&self, declination_deg: f64) -> f64 {
        let cos_h0 = -self.latitude_planetographic_deg.to_radians().tan() * declination_deg.to_radians().tan();
        cos_h0.clamp(-1.0, 1.0).acos().to_degrees()
    }

    /// Scans forward for the horizon crossing, then bisects it to a millisecond.
    fn next_crossing(&self, after_s: f64, rising: bool) -> Option<f64> {
        let is_target = |t: f64| (self.elevation_rad(t) > 0.0) == rising;
        let mut t0 = after_s;
        let mut target0 = is_target(t0);
        while t0 < after_s + SEARCH_HORIZON_S {
            let t1 = t0 + SEARCH_STEP_S;
            let target1 = is_target(t1);
            if !target0 && target1 {
                let (mut lo, mut hi) = (t0, t1);
                while hi - lo > 1e-3 {
                    let mid = 0.5 * (lo + hi);
                    if is_target(mid) {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                return Some(hi);
            }
            t0 = t1;
            target0 = target1;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn site(latitude_deg: f64, start_utc: &str) -> SiteSection {
        SiteSection { latitude_deg, start_utc: start_utc.to_owned(), ..SiteSection::default() }
    }

    /// Sunrise, sunset and the noon elevation of the first full day after `from_s`.
    fn first_day(sun: &Sun, from_s: f64) -> (f64, f64, f64) {
        let rise = sun.next_sunrise(from_s).expect("the sun rises");
        let set = sun.next_sunset(rise).expect("the sun sets");
        let noon = local_noon(sun, rise);
        (rise, set, sun.at(noon).elevation_rad.to_degrees())
    }

    /// The first local true noon after `after_s` (LTST crosses 12 h).
    fn local_noon(sun: &Sun, after_s: f64) -> f64 {
        let before_noon = |t: f64| sun.at(t).local_true_solar_time_h < 12.0;
        let mut t = after_s;
        while !before_noon(t) || before_noon(t + 60.0) {
            t += 60.0;
        }
        let (mut lo, mut hi) = (t, t + 60.0);
        while hi - lo > 1e-3 {
            let mid = 0.5 * (lo + hi);
            if before_noon(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hi
    }

    /// Mars24 for the Pathfinder site on 1997-07-04: a 13.05 h day (±0.1 h)
    /// and the sun 85.7° (±0.3°) high at noon.
    #[test]
    fn sol_sun_pathfinder_landing_day() {
        let sun = Sun::new(&SiteSection::default()).unwrap();
        let start = sun.at(0.0);
        assert!(!sun.daylight(0.0), "Pathfinder landed before dawn");
        assert!((start.ls_deg - 142.7).abs() < 0.3, "Ls at landing {}", start.ls_deg);
        let (rise, set, noon_elevation_deg) = first_day(&sun, 0.0);
        let day_h = (set - rise) / 3600.0;
        assert!((day_h - 13.05).abs() <= 0.1, "day lasts {day_h} h");
        assert!((noon_elevation_deg - 85.7).abs() <= 0.3, "noon elevation {noon_elevation_deg}°");
        assert!((sun.day_length_s(rise) - (set - rise)).abs() < 60.0, "analytic day length");
        assert!(sun.daylight(rise) && !sun.daylight(rise - 0.01));
        assert!(!sun.daylight(set) && sun.daylight(set - 0.01));
        let state = sun.at(rise);
        assert!((state.local_true_solar_time_h - state.sunrise_ltst_h).abs() < 0.01, "sunrise LTST");
        assert!(state.azimuth_rad.to_degrees() > 45.0 && state.azimuth_rad.to_degrees() < 90.0, "rises north of east");
        assert!(
            (sun.at(local_noon(&sun, rise)).azimuth_rad.to_degrees() % 360.0 - 180.0).abs() < 1.0,
            "noon sun due south"
        );
        assert!((1.5..1.6).contains(&start.distance_au), "distance {}", start.distance_au);
    }

    /// The sol is 88,775.244 s: LMST repeats exactly; LTST noons come back
    /// within a minute (the equation of time drifts a little each sol).
    #[test]
    fn sol_sun_the_sol_is_the_solar_time_cycle() {
        let sun = Sun::new(&SiteSection::default()).unwrap();
        let west = 33.22;
        for k in 0..7 {
            let t = f64::from(k) * 10_000.0;
            let a = sun.mars_time(t).local_mean_solar_time_h(west);
            let b = sun.mars_time(t + SOL_SECONDS).local_mean_solar_time_h(west);
            assert!((a - b).abs() < 1e-6, "LMST {a} vs {b}");
        }
        let mut noon = local_noon(&sun, 0.0);
        for _ in 0..7 {
            let next = local_noon(&sun, noon + 1.0);
            assert!((next - noon - SOL_SECONDS).abs() < 60.0, "noon to noon {} s", next - noon);
            noon = next;
        }
    }

    #[test]
    fn sol_sun_day_length_and_noon_elevation_follow_latitude_and_season() {
        let landing = "1997-07-04T16:56:55Z";
        let (rise, set, pathfinder_noon) = first_day(&Sun::new(&site(19.13, landing)).unwrap(), 0.0);
        let pathfinder_day = set - rise;

        // Northern summer further north: longer day, lower noon sun (90 − |φg − δ| ≈ 45°).
        let north = Sun::new(&site(60.0, landing)).unwrap();
        let (rise, set, north_noon) = first_day(&north, 0.0);
        assert!(set - rise > pathfinder_day + 2.0 * 3600.0, "60° N day {} h", (set - rise) / 3600.0);
        assert!((north_noon - 45.1).abs() < 1.0, "60° N noon {north_noon}°");
        assert!((north.day_length_s(rise) - (set - rise)).abs() < 120.0);

        // The same site in southern summer (Ls ≈ 277°, δ ≈ −25°): shorter day, noon ≈ 45.4°.
        let winter = Sun::new(&site(19.13, "2000-01-06T00:00:00Z")).unwrap();
        assert!((winter.at(0.0).ls_deg - 277.19).abs() < 0.1);
        let (rise, set, winter_noon) = first_day(&winter, 0.0);
        assert!(set - rise < pathfinder_day - 1.0 * 3600.0, "winter day {} h", (set - rise) / 3600.0);
        assert!((winter_noon - 45.4).abs() < 1.0, "winter noon {winter_noon}°");
        assert!(pathfinder_noon > 85.0);

        // Polar night: no sunrise within two sols, zero day length.
        let polar = Sun::new(&site(-85.0, landing)).unwrap();
        assert_eq!(polar.next_sunrise(0.0), None);
        assert_eq!(polar.day_length_s(0.0), 0.0);
        assert!(polar.next_sunset(0.0).is_none() || !polar.daylight(0.0));
    }

    #[test]
    fn sol_sun_bad_start_names_the_field() {
        let e = Sun::new(&site(19.13, "1997-07-04 16:56")).unwrap_err();
        assert!(e.to_string().contains("site.start_utc"), "{e}");
        let e = Sun::new(&site(91.0, "1997-07-04T16:56:55Z")).unwrap_err();
        assert!(e.to_string().contains("site.latitude_deg"), "{e}");
    }

    #[test]
    fn sol_sun_direction_is_a_unit_vector() {
        let sun = Sun::new(&SiteSection::default()).unwrap();
        for k in 0..24 {
            let d = sun.at(f64::from(k) * 3700.0).direction_enu();
            assert!((d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - 1.0).abs() < 1e-12);
        }
    }
}
