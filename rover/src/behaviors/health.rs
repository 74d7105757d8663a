//! The internal stimuli that gate Find Cache (the paper's §4): *Night* from
//! the time of day and *Good Health* from battery and temperature.

/// Good Health's temperature triangle: 0 at −50 °C, 1 at 55 °C, 0 at 100 °C.
pub const HEALTH_COLD_C: f32 = -50.0;
pub const HEALTH_BEST_C: f32 = 55.0;
pub const HEALTH_HOT_C: f32 = 100.0;

/// The paper's *Night* stimulus: 1 at sunrise, falling linearly to 0 at
/// sunset, 0 while the sun is down. Times in simulated seconds.
pub fn night(now_s: f64, sunrise_s: f64, sunset_s: f64) -> f32 {
    let day = sunset_s - sunrise_s;
    let inside = day > 0.0 && (sunrise_s..=sunset_s).contains(&now_s);
    if !inside {
        return 0.0;
    }
    (1.0 - (now_s - sunrise_s) / day).clamp(0.0, 1.0) as f32
}

/// The paper's *Good Health*: battery level (0–1) times a triangle of the
/// internal temperature (0 at −50 °C, 1 at 55 °C, 0 at 100 °C). A reading
/// that is not a number counts as ill health.
pub fn good_health(battery: f32, internal_temp_c: f32) -> f32 {
    let t = internal_temp_c;
    let triangle = if t.is_nan() || t <= HEALTH_COLD_C || t >= HEALTH_HOT_C {
        0.0
    } else if t <= HEALTH_BEST_C {
        (t - HEALTH_COLD_C) / (HEALTH_BEST_C - HEALTH_COLD_C)
    } else {
        (HEALTH_HOT_C - t) / (HEALTH_HOT_C - HEALTH_BEST_C)
    };
    let battery = if battery.is_nan() { 0.0 } else { battery.clamp(0.0, 1.0) };
    battery * triangle
}

/// *Night* from what a rover actually senses: `SensorFrame.daylight` and its
/// own clock (tick × step). The rover has no almanac, so it learns the day
/// from the daylight bit: a false → true flip is sunrise, true → false is
/// sunset, and the last observed day length predicts today's sunset.
///
/// Until a whole day has been seen the day length is `prior_day_s` (half a
/// sol by default), and a rover that wakes into daylight without having seen
/// the sunrise takes its first reading as the sunrise (it believes a fresh day
/// is ahead; the first sunset corrects the following days).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DaylightClock {
    sunrise_s: Option<f64>,
    day_s: f64,
    was_daylight: Option<bool>,
    /// Today's sunrise was a seen flip, not the first reading.
    sunrise_seen: bool,
}

impl DaylightClock {
    pub fn new(prior_day_s: f64) -> Self {
        Self { sunrise_s: None, day_s: prior_day_s.max(1.0), was_daylight: None, sunrise_seen: false }
    }

    /// Feed this tick's reading; returns *Night*.
    pub fn observe(&mut self, now_s: f64, daylight: bool) -> f32 {
        match (self.was_daylight, daylight) {
            (Some(false), true) => {
                self.sunrise_s = Some(now_s);
                self.sunrise_seen = true;
            }
            (None, true) => {
                self.sunrise_s = Some(now_s);
                self.sunrise_seen = false;
            }
            (Some(true), false) => {
                // Only a sunrise that was seen gives a true day length.
                if let (Some(rise), true) = (self.sunrise_s, self.sunrise_seen) {
                    self.day_s = (now_s - rise).max(1.0);
                }
                self.sunrise_s = None;
            }
            _ => {}
        }
        self.was_daylight = Some(daylight);
        match self.sunrise_s {
            Some(rise) if daylight => night(now_s, rise, rise + self.day_s),
            _ => 0.0,
        }
    }

    /// The day length the clock currently predicts, s.
    pub fn day_length_s(&self) -> f64 {
        self.day_s
    }
}

impl Default for DaylightClock {
    fn default() -> Self {
        Self::new(protocol::clock::SOL_SECONDS / 2.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn good_health_at_the_named_temperatures() {
        assert_eq!(good_health(1.0, -50.0), 0.0);
        assert!((good_health(1.0, 55.0) - 1.0).abs() < 1e-6);
        assert_eq!(good_health(1.0, 100.0), 0.0);
        // Halfway up the cold side and down the hot side.
        assert!((good_health(1.0, 2.5) - 0.5).abs() < 1e-6);
        assert!((good_health(1.0, 77.5) - 0.5).abs() < 1e-6);
        // The battery scales it; out-of-range and NaN readings are safe.
        assert!((good_health(0.4, 55.0) - 0.4).abs() < 1e-6);
        assert_eq!(good_health(0.0, 55.0), 0.0);
        assert_eq!(good_health(1.0, -80.0), 0.0);
        assert_eq!(good_health(1.0, f32::NAN), 0.0);
        assert!((good_health(1.7, 55.0) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn night_is_one_at_sunrise_and_zero_at_sunset() {
        let (rise, set) = (1000.0, 45_000.0);
        assert!((night(rise, rise, set) - 1.0).abs() < 1e-6);
        assert!(night(set, rise, set).abs() < 1e-6);
        assert!((night(23_000.0, rise, set) - 0.5).abs() < 1e-6);
        assert_eq!(night(500.0, rise, set), 0.0);
        assert_eq!(night(50_000.0, rise, set), 0.0);
        assert_eq!(night(2000.0, set, rise), 0.0, "a backward day is no day");
    }

    #[test]
    fn daylight_clock_learns_the_day_from_the_daylight_bit() {
        let mut c = DaylightClock::new(40_000.0);
        // Wakes at night: nothing known, Night is 0.
        assert_eq!(c.observe(0.0, false), 0.0);
        // Sunrise seen at 1000 s: Night 1, falling over the prior day.
        assert!((c.observe(1000.0, true) - 1.0).abs() < 1e-6);
        assert!((c.observe(21_000.0, true) - 0.5).abs() < 1e-6);
        // Sunset at 45 000 s teaches a 44 000 s day.
        assert_eq!(c.observe(45_000.0, false), 0.0);
        assert!((c.day_length_s() - 44_000.0).abs() < 1e-9);
        let rise2 = 1000.0 + protocol::clock::SOL_SECONDS;
        assert!((c.observe(rise2, true) - 1.0).abs() < 1e-6);
        assert!(c.observe(rise2 + 44_000.0, true).abs() < 1e-6);
    }

    #[test]
    fn waking_into_daylight_takes_the_first_reading_as_sunrise() {
        let mut c = DaylightClock::new(40_000.0);
        assert!((c.observe(5000.0, true) - 1.0).abs() < 1e-6);
        // Its first sunset was of a day whose sunrise it never saw: keep the prior.
        c.observe(20_000.0, false);
        assert!((c.day_length_s() - 40_000.0).abs() < 1e-9);
    }
}
