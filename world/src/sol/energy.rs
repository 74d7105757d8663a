//! Energy: sunlight through the dusty atmosphere onto the rover's horizontal
//! solar panel, the electrical loads, and a battery that fades to nothing over
//! its lifetime.

use protocol::clock::SOL_SECONDS;
use protocol::config::{PowerSection, SiteSection};

use super::sun::SunState;

/// Total solar irradiance at 1 AU, W/m² (494–718 W/m² at Mars from aphelion to perihelion).
pub const SOLAR_CONSTANT_W_M2: f64 = 1361.0;

/// Sunlight through the dust: the fraction of top-of-atmosphere light on a
/// horizontal surface reaching it directly or as forward-scattered diffuse light.
///
/// Plain Beer–Lambert, exp(−τ/sin e), counts scattered light as lost; Martian
/// dust scatters far more than it absorbs, mostly forward, so that
/// underestimates the panel's light (≈ 340 W/m² at Pathfinder's noon instead
/// of the 400–500 W/m² the literature gives for τ ≈ 0.5). We delta-scale the
/// optical depth, τ' = τ(1 − ω g²), counting the forward peak as direct, and
/// send half of the rest of the scattered light down as diffuse:
///
/// T(μ) = exp(−τ'/μ) + ½ ω' (1 − exp(−τ'/μ)), ω' = ω(1 − g²)/(1 − ω g²), μ = sin e.
///
/// ω = 0 gives back Beer–Lambert.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Atmosphere {
    /// Dust optical depth τ (visible).
    pub optical_depth: f64,
    /// Single-scattering albedo ω of the dust (broadband, ≈ 0.9).
    pub single_scattering_albedo: f64,
    /// Asymmetry parameter g of the dust's scattering (≈ 0.7: strongly forward).
    pub asymmetry: f64,
}

impl Atmosphere {
    /// Martian dust of optical depth τ.
    pub fn dusty(optical_depth: f64) -> Self {
        Self { optical_depth, single_scattering_albedo: 0.9, asymmetry: 0.7 }
    }

    /// Fraction of the top-of-atmosphere horizontal irradiance that reaches the
    /// ground at sun elevation `elevation_rad` (0 with the sun down).
    pub fn transmission(&self, elevation_rad: f64) -> f64 {
        let mu = elevation_rad.sin();
        if mu <= 0.0 {
            return 0.0;
        }
        let forward = self.single_scattering_albedo * self.asymmetry * self.asymmetry;
        let tau = self.optical_depth * (1.0 - forward);
        let albedo = if forward < 1.0 {
            self.single_scattering_albedo * (1.0 - self.asymmetry.powi(2)) / (1.0 - forward)
        } else {
            0.0
        };
        let direct = (-tau / mu).exp();
        direct + 0.5 * albedo * (1.0 - direct)
    }
}

/// Top-of-atmosphere irradiance at Mars' distance, W/m² (1361 / r²).
pub fn top_of_atmosphere_w_m2(distance_au: f64) -> f64 {
    SOLAR_CONSTANT_W_M2 / (distance_au * distance_au)
}

/// The rover's solar panel, lying horizontal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolarPanel {
    pub area_m2: f64,
    pub efficiency: f64,
    pub atmosphere: Atmosphere,
}

impl SolarPanel {
    pub fn new(power: &PowerSection, site: &SiteSection) -> Self {
        Self {
            area_m2: power.panel_area_m2,
            efficiency: power.panel_efficiency,
            atmosphere: Atmosphere::dusty(site.dust_optical_depth),
        }
    }

    /// Irradiance on a horizontal surface at the ground, W/m².
    pub fn irradiance_w_m2(&self, sun: &SunState) -> f64 {
        top_of_atmosphere_w_m2(sun.distance_au)
            * sun.elevation_rad.sin().max(0.0)
            * self.atmosphere.transmission(sun.elevation_rad)
    }

    /// Electrical power out of the panel, W.
    pub fn power_w(&self, sun: &SunState) -> f64 {
        self.irradiance_w_m2(sun) * self.area_m2 * self.efficiency
    }
}

/// What the rover is doing, for its electrical load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Activity {
    /// Forced sleep at night: clock and thermostat only.
    Sleep,
    /// Awake and standing still: computer, cameras, radio.
    Awake,
    /// Driving at this speed (either direction).
    Driving { speed_mps: f64 },
}

/// The rover's electrical loads.
///
/// Driving draws the awake load plus motor power proportional to speed, up to
/// `drive_power_w` in all at top speed (the paper: 35 W at 0.30 m/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Loads {
    pub drive_power_w: f64,
    pub idle_power_w: f64,
    pub sleep_power_w: f64,
    pub top_speed_mps: f64,
}

impl Loads {
    pub fn new(power: &PowerSection, top_speed_mps: f64) -> Self {
        Self {
            drive_power_w: power.drive_power_w,
            idle_power_w: power.idle_power_w,
            sleep_power_w: power.sleep_power_w,
            top_speed_mps,
        }
    }

    /// Electrical load, W.
    pub fn power_w(&self, activity: Activity) -> f64 {
        match activity {
            Activity::Sleep => self.sleep_power_w,
            Activity::Awake => self.idle_power_w,
            Activity::Driving { speed_mps } => {
                let fraction =
                    if self.top_speed_mps > 0.0 { (speed_mps.abs() / self.top_speed_mps).min(1.0) } else { 0.0 };
                self.idle_power_w + (self.drive_power_w - self.idle_power_w) * fraction
            }
        }
    }
}

/// What one battery step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerStep {
    /// Panel power minus load, W (positive: charging).
    pub net_w: f64,
    /// Energy the load asked for and did not get, Wh (> 0: brown-out this step).
    pub unmet_wh: f64,
}

/// The rover's battery.
///
/// Capacity when new: `drive_power_w × full_speed_hours` (35 W × 6 h = 210 Wh).
/// Fading: the usable capacity falls **linearly with age** (simulated time,
/// whatever the use) to 0 at `battery_lifetime_sol`:
/// C(t) = C₀ · max(0, 1 − t / lifetime). Stored energy is clipped to C(t).
/// Once C = 0 the battery is dead and powers nothing, sun or not.
///
/// The load is served from the panel first; a surplus charges the battery at
/// `charge_efficiency`, a deficit is drawn from it at 100 %.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Battery {
    capacity_new_wh: f64,
    lifetime_s: f64,
    /// Fraction of surplus panel energy stored.
    pub charge_efficiency: f64,
    energy_wh: f64,
    age_s: f64,
}

impl Battery {
    /// A new, fully charged battery.
    pub fn new(power: &PowerSection) -> Self {
        let capacity_new_wh = power.drive_power_w * power.full_speed_hours;
        Self {
            capacity_new_wh,
            lifetime_s: power.battery_lifetime_sol * SOL_SECONDS,
            charge_efficiency: 0.95,
            energy_wh: capacity_new_wh,
            age_s: 0.0,
        }
    }

    /// Capacity when new, Wh.
    pub fn capacity_new_wh(&self) -> f64 {
        self.capacity_new_wh
    }

    /// Usable capacity now, Wh.
    pub fn capacity_wh(&self) -> f64 {
        self.capacity_at_age_wh(self.age_s)
    }

    /// Stored energy, Wh.
    pub fn energy_wh(&self) -> f64 {
        self.energy_wh
    }

    /// State of charge, 0–1, of the present capacity (0 once dead).
    pub fn state_of_charge(&self) -> f64 {
        let capacity = self.capacity_wh();
        if capacity > 0.0 {
            (self.energy_wh / capacity).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    /// Sim seconds the battery has aged.
    pub fn age_s(&self) -> f64 {
        self.age_s
    }

    /// The capacity is gone: the battery can no longer run the rover.
    pub fn is_dead(&self) -> bool {
        self.capacity_wh() <= 0.0
    }

    /// No stored energy left (the rover runs only on surplus panel power, if any).
    pub fn is_empty(&self) -> bool {
        self.energy_wh <= 0.0
    }

    /// Advances `dt_s` with a load of `load_w` and `panel_w` from the panel.
    pub fn step(&mut self, dt_s: f64, load_w: f64, panel_w: f64) -> PowerStep {
        self.age_s += dt_s;
        let capacity = self.capacity_wh();
        let net_w = panel_w - load_w;
        if capacity <= 0.0 {
            self.energy_wh = 0.0;
            return PowerStep { net_w, unmet_wh: load_w * dt_s / 3600.0 };
        }
        let net_wh = net_w * dt_s / 3600.0;
        let mut unmet_wh = 0.0;
        if net_wh >= 0.0 {
            self.energy_wh += net_wh * self.charge_efficiency;
        } else {
            self.energy_wh += net_wh;
            if self.energy_wh < 0.0 {
                unmet_wh = -self.energy_wh;
                self.energy_wh = 0.0;
            }
        }
        self.energy_wh = self.energy_wh.min(capacity);
        PowerStep { net_w, unmet_wh }
    }

    fn capacity_at_age_wh(&self, age_s: f64) -> f64 {
        if self.lifetime_s > 0.0 {
            self.capacity_new_wh * (1.0 - age_s / self.lifetime_s).max(0.0)
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sol::Sun;

    fn config() -> (PowerSection, SiteSection) {
        (PowerSection::default(), SiteSection::default())
    }

    #[test]
    fn sol_energy_full_speed_from_full_battery_lasts_six_hours() {
        let (power, _) = config();
        let loads = Loads::new(&power, 0.30);
        assert!((loads.power_w(Activity::Driving { speed_mps: 0.30 }) - 35.0).abs() < 1e-12);
        let mut battery = Battery::new(&power);
        assert!((battery.capacity_wh() - 210.0).abs() < 1e-12);
        let mut t = 0.0_f64;
        while battery.step(1.0, loads.power_w(Activity::Driving { speed_mps: 0.30 }), 0.0).unmet_wh == 0.0 {
            t += 1.0;
        }
        let hours = t / 3600.0;
        assert!((hours - 6.0).abs() <= 0.3, "lasted {hours} h");
    }

    #[test]
    fn sol_energy_loads_scale_with_speed() {
        let (power, _) = config();
        let loads = Loads::new(&power, 0.30);
        let half = loads.power_w(Activity::Driving { speed_mps: -0.15 });
        assert!((half - f64::midpoint(power.idle_power_w, 35.0)).abs() < 1e-12);
        assert_eq!(loads.power_w(Activity::Driving { speed_mps: 1.0 }), 35.0);
        assert_eq!(loads.power_w(Activity::Driving { speed_mps: 0.0 }), power.idle_power_w);
        assert_eq!(loads.power_w(Activity::Sleep), power.sleep_power_w);
        assert!(loads.power_w(Activity::Sleep) < loads.power_w(Activity::Awake));
    }

    #[test]
    fn sol_energy_noon_irradiance_at_pathfinder() {
        let (power, site) = config();
        let sun = Sun::new(&site).unwrap();
        let panel = SolarPanel::new(&power, &site);
        let best = (0..(SOL_SECONDS / 60.0) as u32)
            .map(|k| sun.at(f64::from(k) * 60.0))
            .map(|s| panel.irradiance_w_m2(&s))
            .fold(0.0, f64::max);
        assert!((400.0..=500.0).contains(&best), "noon irradiance {best} W/m²");
        let toa = top_of_atmosphere_w_m2(sun.at(0.0).distance_au);
        assert!((494.0..=718.0).contains(&toa), "top of atmosphere {toa}");
        // At night, nothing.
        assert_eq!(panel.power_w(&sun.at(0.0)), 0.0);
        // Beer–Lambert alone is the ω = 0 case and gives less.
        let clear_dust = Atmosphere { single_scattering_albedo: 0.0, ..Atmosphere::dusty(0.5) };
        assert!((clear_dust.transmission(1.0) - (-0.5 / 1.0_f64.sin()).exp()).abs() < 1e-12);
        assert!(clear_dust.transmission(1.0) < Atmosphere::dusty(0.5).transmission(1.0));
        assert!(Atmosphere::dusty(2.0).transmission(1.0) < Atmosphere::dusty(0.5).transmission(1.0));
        assert_eq!(Atmosphere::dusty(0.0).transmission(1.0), 1.0);
    }

    #[test]
    fn sol_energy_top_of_atmosphere_spans_aphelion_to_perihelion() {
        assert!((top_of_atmosphere_w_m2(1.666) - 490.0).abs() < 5.0);
        assert!((top_of_atmosphere_w_m2(1.381) - 714.0).abs() < 5.0);
    }

    #[test]
    fn sol_energy_battery_is_dead_after_its_lifetime() {
        let (power, site) = config();
        let sun = Sun::new(&site).unwrap();
        let panel = SolarPanel::new(&power, &site);
        let mut battery = Battery::new(&power);
        let dt = 60.0;
        let steps = (power.battery_lifetime_sol * SOL_SECONDS / dt).ceil() as u32;
        let mut half_life_capacity = 0.0;
        for k in 0..steps {
            let t = f64::from(k) * dt;
            battery.step(dt, power.sleep_power_w, panel.power_w(&sun.at(t)));
            if k == steps / 2 {
                half_life_capacity = battery.capacity_wh();
            }
        }
        assert!((half_life_capacity / 210.0 - 0.5).abs() < 0.01, "linear fade: {half_life_capacity} Wh at half life");
        assert_eq!(battery.capacity_wh(), 0.0);
        assert!(battery.is_dead());
        assert_eq!(battery.state_of_charge(), 0.0);
        // Dead is dead: the noon sun does not bring it back.
        let step = battery.step(dt, power.idle_power_w, 20.0);
        assert!(step.unmet_wh > 0.0 && battery.is_dead());
    }

    #[test]
    fn sol_energy_battery_charges_and_clips_at_capacity() {
        let (power, _) = config();
        let mut battery = Battery::new(&power);
        battery.step(3600.0, 110.0, 0.0);
        assert!((battery.energy_wh() - 100.0).abs() < 1e-9);
        battery.step(3600.0, 0.0, 20.0);
        assert!((battery.energy_wh() - 119.0).abs() < 1e-9, "{}", battery.energy_wh());
        battery.step(36_000.0, 0.0, 20.0);
        assert!((battery.energy_wh() - battery.capacity_wh()).abs() < 1e-9);
        assert!((battery.state_of_charge() - 1.0).abs() < 1e-12);
    }
}
