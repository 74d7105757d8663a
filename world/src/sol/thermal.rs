//! Temperatures: the air at 1 m over the day, after Mars Pathfinder's
//! meteorology mast (about −77 °C before dawn, −12 °C in mid-afternoon), and
//! the rover's electronics box, which lags the air and is warmed by its own
//! electronics and radioisotope heater units.

use super::sun::SunState;

/// The diurnal air temperature at 1 m as a smooth curve in local true solar time.
///
/// The minimum falls `dawn_lead_h` before sunrise, the maximum at `peak_ltst_h`.
/// Warming from the minimum to the peak is a half cosine; cooling from the peak
/// to the next minimum is a half cosine in the warped time 1 − (1 − s)², so the
/// air cools fast after sunset and slowly through the night (Pathfinder's
/// shape). The curve and its slope are continuous everywhere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AirTemperature {
    /// Pre-dawn minimum, °C (Pathfinder: −77).
    pub min_c: f64,
    /// Mid-afternoon maximum, °C (Pathfinder: −12).
    pub max_c: f64,
    /// LTST of the maximum, Mars hours (Pathfinder: 14–15).
    pub peak_ltst_h: f64,
    /// How long before sunrise the minimum falls, Mars hours.
    pub dawn_lead_h: f64,
}

impl Default for AirTemperature {
    fn default() -> Self {
        Self { min_c: -77.0, max_c: -12.0, peak_ltst_h: 14.5, dawn_lead_h: 0.3 }
    }
}

impl AirTemperature {
    /// Air temperature, °C, under this sun.
    pub fn celsius(&self, sun: &SunState) -> f64 {
        self.celsius_at(sun.local_true_solar_time_h, sun.sunrise_ltst_h)
    }

    /// Air temperature, °C, at a local true solar time for a day whose sun rises
    /// at `sunrise_ltst_h` (the minimum is kept between 2 h and 10 h LTST, so
    /// polar day and night still give a curve).
    pub fn celsius_at(&self, ltst_h: f64, sunrise_ltst_h: f64) -> f64 {
        let t_min = (sunrise_ltst_h - self.dawn_lead_h).clamp(2.0, 10.0);
        let t_max = self.peak_ltst_h.clamp(t_min + 1.0, t_min + 23.0);
        let span = self.max_c - self.min_c;
        let t = (ltst_h - t_min).rem_euclid(24.0) + t_min;
        let warmth = if t <= t_max {
            let s = (t - t_min) / (t_max - t_min);
            0.5 * (1.0 - (std::f64::consts::PI * s).cos())
        } else {
            let s = (t - t_max) / (t_min + 24.0 - t_max);
            let warped = 1.0 - (1.0 - s) * (1.0 - s);
            0.5 * (1.0 + (std::f64::consts::PI * warped).cos())
        };
        self.min_c + span * warmth
    }
}

/// Thermal parameters of the electronics box (a Sojourner-like warm
/// electronics box: a few kg of electronics inside aerogel insulation).
///
/// Model: C·dT/dt = G·(T_air − T) + P, with P the electrical power dissipated
/// inside the box + the RHUs + the heater when on. The time constant C/G is
/// about 14 h, so the box smooths the day: with the defaults, 10 W awake from
/// sunrise to 18 h and 1 W asleep, it settles between about −4 °C and +43 °C
/// while the air swings from −77 °C to −12 °C.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxThermalParams {
    /// Heat capacity C, J/K.
    pub heat_capacity_j_per_k: f64,
    /// Conductance to the outside air G, W/K.
    pub conductance_w_per_k: f64,
    /// Radioisotope heater units, always on, W (Sojourner carried three of about 1 W).
    pub rhu_w: f64,
    /// Electric heater power drawn from the battery when on, W (0: no heater).
    pub heater_w: f64,
    /// The thermostat switches the heater on below this temperature, °C.
    pub heater_on_c: f64,
    /// … and off above this one, °C.
    pub heater_off_c: f64,
}

impl Default for BoxThermalParams {
    fn default() -> Self {
        Self {
            heat_capacity_j_per_k: 6000.0,
            conductance_w_per_k: 0.12,
            rhu_w: 3.0,
            // A thermostat heater keeps the box above −20 °C at night (inside
            // Sojourner's −40 °C electronics limit); it draws on the battery, which is why nights
            // cost charge and a week of them ends the battery's life.
            heater_w: 5.0,
            heater_on_c: -20.0,
            heater_off_c: -10.0,
        }
    }
}

/// The temperature of the electronics box, stepped with the air temperature.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElectronicsBox {
    pub params: BoxThermalParams,
    temperature_c: f64,
    heater_on: bool,
}

impl ElectronicsBox {
    pub fn new(params: BoxThermalParams, temperature_c: f64) -> Self {
        Self { params, temperature_c, heater_on: false }
    }

    /// Internal temperature, °C (what the rover's thermometer reads).
    pub fn temperature_c(&self) -> f64 {
        self.temperature_c
    }

    /// Whether the thermostat has the heater on.
    pub fn heater_on(&self) -> bool {
        self.heater_on
    }

    /// Advances `dt_s` with the air at `air_c` and `electronics_w` dissipated
    /// inside the box (the awake or sleep load; drive motors sit outside).
    /// Returns the heater power drawn during the step, W, to add to the
    /// battery load. Integrated exactly for inputs constant over the step, so
    /// any `dt_s` is stable.
    pub fn step(&mut self, dt_s: f64, air_c: f64, electronics_w: f64) -> f64 {
        let p = self.params;
        if p.heater_w > 0.0 {
            if self.temperature_c < p.heater_on_c {
                self.heater_on = true;
            } else if self.temperature_c > p.heater_off_c {
                self.heater_on = false;
            }
        } else {
            self.heater_on = false;
        }
        let heater_w = if self.heater_on { p.heater_w } else { 0.0 };
        let heating_w = electronics_w + p.rhu_w + heater_w;
        let equilibrium_c = air_c + heating_w / p.conductance_w_per_k;
        let decay = (-dt_s * p.conductance_w_per_k / p.heat_capacity_j_per_k).exp();
        self.temperature_c = equilibrium_c + (self.temperature_c - equilibrium_c) * decay;
        heater_w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SUNRISE_H: f64 = 6.1;

    #[test]
    fn sol_thermal_air_spans_pathfinder_extremes() {
        let air = AirTemperature::default();
        let samples: Vec<(f64, f64)> =
            (0..2400).map(|k| f64::from(k) / 100.0).map(|h| (h, air.celsius_at(h, SUNRISE_H))).collect();
        let (t_cold, cold) = samples.iter().copied().fold((0.0, f64::MAX), |a, b| if b.1 < a.1 { b } else { a });
        let (t_warm, warm) = samples.iter().copied().fold((0.0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
        assert!((cold + 77.0).abs() < 0.01, "minimum {cold} °C");
        assert!((warm + 12.0).abs() < 0.01, "maximum {warm} °C");
        assert!(t_cold < SUNRISE_H && t_cold > SUNRISE_H - 1.0, "minimum at {t_cold} h, just before sunrise");
        assert!((14.0..=15.0).contains(&t_warm), "maximum at {t_warm} h");
        // Smooth: no jump anywhere, midnight included.
        for w in samples.windows(2) {
            assert!((w[1].1 - w[0].1).abs() < 0.5, "jump at {} h", w[0].0);
        }
        assert!((air.celsius_at(0.0, SUNRISE_H) - air.celsius_at(24.0, SUNRISE_H)).abs() < 1e-9);
        // Cold nights: still below −60 °C at local midnight.
        assert!(air.celsius_at(0.0, SUNRISE_H) < -60.0);
    }

    #[test]
    fn sol_thermal_box_lags_the_air() {
        let params = BoxThermalParams::default();
        let tau_s = params.heat_capacity_j_per_k / params.conductance_w_per_k;
        // A step in air temperature: after one time constant, 63 % of the way.
        let mut b = ElectronicsBox::new(BoxThermalParams { rhu_w: 0.0, heater_w: 0.0, ..params }, 0.0);
        for _ in 0..1000 {
            b.step(tau_s / 1000.0, -50.0, 0.0);
        }
        assert!((b.temperature_c() - (-50.0 * (1.0 - (-1.0_f64).exp()))).abs() < 1e-6, "{}", b.temperature_c());
        // One big step gives the same answer as many small ones.
        let mut c = ElectronicsBox::new(BoxThermalParams { rhu_w: 0.0, heater_w: 0.0, ..params }, 0.0);
        c.step(tau_s, -50.0, 0.0);
        assert!((c.temperature_c() - b.temperature_c()).abs() < 1e-9);
    }

    #[test]
    fn sol_thermal_box_over_a_sol_is_warmer_and_smoother_than_the_air() {
        let air = AirTemperature::default();
        let mut b = ElectronicsBox::new(BoxThermalParams::default(), 0.0);
        let sol_s = protocol::clock::SOL_SECONDS;
        let dt = 60.0;
        let (mut lo, mut hi, mut t_hi) = (f64::MAX, f64::MIN, 0.0);
        for day in 0..6 {
            for k in 0..(sol_s / dt) as u32 {
                let ltst = f64::from(k) * dt / sol_s * 24.0;
                let awake = (SUNRISE_H..18.0).contains(&ltst);
                b.step(dt, air.celsius_at(ltst, SUNRISE_H), if awake { 10.0 } else { 1.0 });
                if day == 5 {
                    lo = lo.min(b.temperature_c());
                    if b.temperature_c() > hi {
                        hi = b.temperature_c();
                        t_hi = ltst;
                    }
                }
            }
        }
        // Measured with the defaults: about −4 °C … +43 °C, peak at 18 h when the rover goes to sleep
        // (the thermostat holds the night above −20 °C).
        assert!(lo > -40.0 && hi < 50.0, "box {lo}…{hi} °C");
        assert!(hi - lo < 65.0, "box swing {} K, the air's is 65 K", hi - lo);
        assert!(t_hi > 14.5, "box peaks at {t_hi} h, after the air");
    }

    #[test]
    fn sol_thermal_heater_thermostat_has_hysteresis() {
        let params = BoxThermalParams {
            heater_w: 5.0,
            rhu_w: 0.0,
            heater_on_c: -40.0,
            heater_off_c: -30.0,
            ..BoxThermalParams::default()
        };
        let mut b = ElectronicsBox::new(params, -45.0);
        assert_eq!(b.step(1.0, -80.0, 0.0), 5.0, "on below −40 °C");
        b.temperature_c = -35.0;
        assert_eq!(b.step(1.0, -80.0, 0.0), 5.0, "stays on inside the band");
        b.temperature_c = -25.0;
        assert_eq!(b.step(1.0, -80.0, 0.0), 0.0, "off above −30 °C");
        assert!(!b.heater_on());
    }
}
