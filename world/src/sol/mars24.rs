//! The Mars24 sunclock of Allison & McEwen (2000), step by step as NASA GISS
//! documents it in "Mars24 Sunclock — Algorithm and Worked Examples" (the
//! step names B-1 … D-6 below are the page's): from ΔtJ2000, the days of
//! Terrestrial Time since J2000 (see [`super::utc`]), to the season, the
//! Martian clocks and the sun's place in a site's sky.
//!
//! Conventions. Mars24 works in **west** longitude (planetographic, 0–360 °W)
//! and **planetographic** latitude; the mission config gives planetocentric
//! latitude and **east** longitude. Convert with [`west_from_east_deg`] and
//! [`planetographic_from_planetocentric_deg`]. Angles are degrees unless a name
//! says `_rad`; Martian clock times are Mars hours (1/24 sol).

/// Mars' equatorial and polar radii, km (IAU 2000, used for planetographic latitude).
const EQUATORIAL_RADIUS_KM: f64 = 3396.19;
const POLAR_RADIUS_KM: f64 = 3376.20;

/// Earth days per mean solar day on Mars (Mars24 C-2).
pub const DAYS_PER_SOL: f64 = 1.027_491_251_7;

/// The planetary perturbation terms of B-3: amplitude A (°), period τ (Julian
/// years), phase φ (°).
const PERTURBERS: [(f64, f64, f64); 7] = [
    (0.0071, 2.2353, 49.409),
    (0.0057, 2.7543, 168.173),
    (0.0039, 1.1177, 191.837),
    (0.0037, 15.7866, 21.736),
    (0.0021, 2.1354, 15.704),
    (0.0020, 2.4694, 95.528),
    (0.0018, 32.8493, 49.095),
];

/// Mars' orbital and rotational state at one instant, every intermediate of
/// the Mars24 algorithm included.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarsTime {
    /// ΔtJ2000: days of Terrestrial Time since 2000-01-01T12:00 TT.
    pub j2000_tt_days: f64,
    /// Mars mean anomaly M, 0–360° (B-1).
    pub mean_anomaly_deg: f64,
    /// Angle of the fictitious mean sun αFMS, 0–360° (B-2).
    pub fms_angle_deg: f64,
    /// Perturbers PBS (B-3).
    pub perturbers_deg: f64,
    /// Equation of center ν − M (B-4).
    pub equation_of_center_deg: f64,
    /// Areocentric solar longitude Ls, 0–360° (B-5): 0 northern spring equinox, 90 northern summer solstice.
    pub ls_deg: f64,
    /// Equation of time EOT = true − mean solar time, degrees (C-1; 15° = 1 Mars hour).
    pub equation_of_time_deg: f64,
    /// Mars Sol Date MSD (C-2).
    pub mars_sol_date: f64,
    /// Coordinated Mars Time MTC, the mean solar time at the prime meridian, 0–24 Mars hours (C-3).
    pub mtc_h: f64,
    /// Subsolar longitude Λs, 0–360° **west** (C-6).
    pub subsolar_longitude_west_deg: f64,
    /// Planetographic solar declination δs (D-1).
    pub declination_deg: f64,
    /// Heliocentric distance of Mars, AU (D-2).
    pub distance_au: f64,
}

/// The sun as seen from a site: elevation above the horizon and azimuth
/// clockwise from north, both radians (Mars24 D-5, D-6; geometric centre of
/// the sun, no refraction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkyPosition {
    pub elevation_rad: f64,
    pub azimuth_rad: f64,
}

impl MarsTime {
    /// Runs the algorithm (B-1 … D-2) for ΔtJ2000 in days of TT.
    pub fn from_j2000_tt_days(dt: f64) -> Self {
        let mean_anomaly_deg = wrap_360(19.3871 + 0.524_020_73 * dt);
        let fms_angle_deg = wrap_360(270.3871 + 0.524_038_496 * dt);
        let perturbers_deg: f64 =
            PERTURBERS.iter().map(|&(a, tau, phi)| a * (0.985_626 * dt / tau + phi).to_radians().cos()).sum();
        let m = mean_anomaly_deg.to_radians();
        let equation_of_center_deg = (10.691 + 3.0e-7 * dt) * m.sin()
            + 0.623 * (2.0 * m).sin()
            + 0.050 * (3.0 * m).sin()
            + 0.005 * (4.0 * m).sin()
            + 0.0005 * (5.0 * m).sin()
            + perturbers_deg;
        let ls_deg = wrap_360(fms_angle_deg + equation_of_center_deg);
        let ls = ls_deg.to_radians();
        let equation_of_time_deg =
            2.861 * (2.0 * ls).sin() - 0.071 * (4.0 * ls).sin() + 0.002 * (6.0 * ls).sin() - equation_of_center_deg;
        let mars_sol_date = (dt - 4.5) / DAYS_PER_SOL + 44_796.0 - 0.000_962_6;
        let mtc_h = (24.0 * mars_sol_date).rem_euclid(24.0);
        let subsolar_longitude_west_deg = wrap_360(mtc_h * 15.0 + equation_of_time_deg + 180.0);
        let declination_deg = (0.42565 * ls.sin()).asin().to_degrees() + 0.25 * ls.sin();
        let distance_au = 1.523_679_34
            * (1.00436
                - 0.09309 * m.cos()
                - 0.004_336 * (2.0 * m).cos()
                - 0.000_31 * (3.0 * m).cos()
                - 0.000_03 * (4.0 * m).cos());
        Self {
            j2000_tt_days: dt,
            mean_anomaly_deg,
            fms_angle_deg,
            perturbers_deg,
            equation_of_center_deg,
            ls_deg,
            equation_of_time_deg,
            mars_sol_date,
            mtc_h,
            subsolar_longitude_west_deg,
            declination_deg,
            distance_au,
        }
    }

    /// The algorithm at a UTC instant in POSIX seconds (A-1 … A-6 first).
    pub fn from_unix_utc(unix_s: f64) -> Self {
        Self::from_j2000_tt_days(super::utc::j2000_tt_days(unix_s))
    }

    /// Local mean solar time at a west longitude, 0–24 Mars hours (C-4).
    pub fn local_mean_solar_time_h(&self, longitude_west_deg: f64) -> f64 {
        (self.mtc_h - longitude_west_deg / 15.0).rem_euclid(24.0)
    }

    /// Local true solar time at a west longitude, 0–24 Mars hours (C-5); 12 h is local noon.
    pub fn local_true_solar_time_h(&self, longitude_west_deg: f64) -> f64 {
        (self.mtc_h - longitude_west_deg / 15.0 + self.equation_of_time_deg / 15.0).rem_euclid(24.0)
    }

    /// Hour angle H = Λ − Λs in (−180°, 180°]: positive in the morning, 0 at local true noon.
    pub fn hour_angle_deg(&self, longitude_west_deg: f64) -> f64 {
        let h = wrap_360(longitude_west_deg - self.subsolar_longitude_west_deg);
        if h > 180.0 {
            h - 360.0
        } else {
            h
        }
    }

    /// The sun in the sky of a site (D-5 zenith angle, D-6 azimuth).
    pub fn sky_position(&self, latitude_planetographic_deg: f64, longitude_west_deg: f64) -> SkyPosition {
        let (sin_dec, cos_dec) = self.declination_deg.to_radians().sin_cos();
        let (sin_lat, cos_lat) = latitude_planetographic_deg.to_radians().sin_cos();
        let (sin_h, cos_h) = self.hour_angle_deg(longitude_west_deg).to_radians().sin_cos();
        let cos_zenith = sin_dec * sin_lat + cos_dec * cos_lat * cos_h;
        let elevation_rad = cos_zenith.clamp(-1.0, 1.0).asin();
        // atan2(sin H, cos φ tan δ − sin φ cos H), both terms multiplied by cos δ > 0.
        let azimuth_rad = (sin_h * cos_dec).atan2(cos_lat * sin_dec - sin_lat * cos_dec * cos_h);
        SkyPosition { elevation_rad, azimuth_rad: azimuth_rad.rem_euclid(std::f64::consts::TAU) }
    }
}

/// West longitude 0–360° from an east longitude (the config's −33.22 is 33.22 °W).
pub fn west_from_east_deg(longitude_east_deg: f64) -> f64 {
    wrap_360(-longitude_east_deg)
}

/// Planetographic latitude from planetocentric, on the IAU 2000 ellipsoid
/// (tan φg = tan φc · (Re/Rp)²; 19.13° becomes 19.35°).
pub fn planetographic_from_planetocentric_deg(latitude_deg: f64) -> f64 {
    let flattening = (EQUATORIAL_RADIUS_KM / POLAR_RADIUS_KM).powi(2);
    let phi = latitude_deg.to_radians();
    (phi.sin() * flattening).atan2(phi.cos()).to_degrees()
}

fn wrap_360(deg: f64) -> f64 {
    deg.rem_euclid(360.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn near(actual: f64, expected: f64, tolerance: f64, what: &str) {
        assert!((actual - expected).abs() <= tolerance, "{what}: {actual} vs {expected} ± {tolerance}");
    }

    /// GISS worked example A: 2000-01-06 00:00:00 UTC (millis 947 116 800 000)
    /// at the prime meridian. Expected values are the page's, printed to 5 or 6
    /// decimals; the tolerances are one or two units of the last printed digit.
    #[test]
    fn sol_mars24_reproduces_the_giss_worked_example() {
        let unix_s = 947_116_800.0;
        near(super::super::utc::julian_date_utc(unix_s), 2_451_549.5, 1e-9, "A-2 JD_UT");
        near(super::super::utc::tt_minus_utc_s(unix_s), 64.184, 1e-9, "A-4 TT-UTC");
        let t = MarsTime::from_unix_utc(unix_s);
        near(t.j2000_tt_days, 4.500_743, 1e-6, "A-6 ΔtJ2000");
        near(t.mean_anomaly_deg, 21.745_58, 2e-5, "B-1 M");
        near(t.fms_angle_deg, 272.745_66, 2e-5, "B-2 αFMS");
        near(t.perturbers_deg, 0.001_42, 1e-5, "B-3 PBS");
        near(t.equation_of_center_deg, 4.441_93, 2e-5, "B-4 ν−M");
        near(t.ls_deg, 277.187_58, 2e-5, "B-5 Ls");
        near(t.equation_of_time_deg, -5.187_74, 2e-5, "C-1 EOT");
        near(t.equation_of_time_deg / 15.0, -0.345_85, 1e-5, "C-1 EOT hours");
        near(t.mars_sol_date, 44_795.999_76, 1e-5, "C-2 MSD");
        near(t.mtc_h, 23.994_25, 1e-5, "C-3 MTC");
        near(t.local_mean_solar_time_h(0.0), 23.994_25, 1e-5, "C-4 LMST");
        near(t.local_true_solar_time_h(0.0), 23.648_40, 1e-5, "C-5 LTST");
        near(t.subsolar_longitude_west_deg, 174.726_0, 1e-3, "C-6 Λs");
        near(t.declination_deg, -25.228_2, 1e-3, "D-1 δs");
        near(t.distance_au, 1.393_58, 2e-5, "D-2 rH");
    }

    #[test]
    fn sol_mars24_longitudes_and_latitudes_convert() {
        near(west_from_east_deg(-33.22), 33.22, 1e-12, "Pathfinder");
        near(west_from_east_deg(137.4), 222.6, 1e-12, "Curiosity");
        near(west_from_east_deg(0.0), 0.0, 0.0, "prime meridian");
        near(planetographic_from_planetocentric_deg(0.0), 0.0, 1e-12, "equator");
        near(planetographic_from_planetocentric_deg(90.0), 90.0, 1e-9, "pole");
        near(planetographic_from_planetocentric_deg(19.13), 19.35, 0.01, "Pathfinder");
        near(planetographic_from_planetocentric_deg(-19.13), -19.35, 0.01, "south");
    }

    #[test]
    fn sol_mars24_local_times_follow_longitude() {
        let t = MarsTime::from_j2000_tt_days(1000.0);
        let one_hour_west = t.local_mean_solar_time_h(15.0);
        near((t.local_mean_solar_time_h(0.0) - one_hour_west).rem_euclid(24.0), 1.0, 1e-9, "15° W is 1 h earlier");
        let noon = t.local_true_solar_time_h(t.subsolar_longitude_west_deg);
        near(noon, 12.0, 1e-9, "noon at the subsolar longitude");
        near(t.hour_angle_deg(t.subsolar_longitude_west_deg), 0.0, 1e-9, "H at noon");
    }

    #[test]
    fn sol_mars24_sky_geometry_is_consistent() {
        let t = MarsTime::from_j2000_tt_days(4.500_743);
        let below = t.sky_position(0.0, 0.0);
        assert!(below.elevation_rad < 0.0, "local midnight is dark");
        // Under the subsolar point the sun is at the zenith.
        let sub = t.sky_position(t.declination_deg, t.subsolar_longitude_west_deg);
        near(sub.elevation_rad.to_degrees(), 90.0, 1e-6, "zenith");
        // On the equator in the morning (site west of the subsolar point, H > 0) it is in the east.
        let morning = t.sky_position(0.0, t.subsolar_longitude_west_deg + 60.0);
        let expected = (60.0_f64.to_radians().cos() * t.declination_deg.to_radians().cos()).asin().to_degrees();
        near(morning.elevation_rad.to_degrees(), expected, 1e-9, "morning elevation");
        assert!(morning.azimuth_rad > 0.0 && morning.azimuth_rad < std::f64::consts::PI, "east half");
        let evening = t.sky_position(0.0, t.subsolar_longitude_west_deg - 60.0);
        assert!(evening.azimuth_rad > std::f64::consts::PI, "west half");
        // δs < 0 here (southern summer): at noon on the equator the sun stands due south.
        let noon = t.sky_position(0.0, t.subsolar_longitude_west_deg);
        near(noon.azimuth_rad.to_degrees(), 180.0, 1e-9, "due south");
        near(noon.elevation_rad.to_degrees(), 90.0 + t.declination_deg, 1e-9, "noon elevation");
    }
}
