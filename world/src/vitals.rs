//! A rover body's energy and warmth: battery, solar panel, loads and the
//! electronics box, stepped with the sun every tick. The world decides from
//! them whether a rover may move (forced sleep at night, no charge) and when
//! it is lost (the battery's one-week lifetime).

use protocol::config::MissionConfig;

use crate::sol::{Activity, AirTemperature, Battery, BoxThermalParams, ElectronicsBox, Loads, SolarPanel, SunState};

#[derive(Debug, Clone)]
pub struct Vitals {
    battery: Battery,
    panel: SolarPanel,
    loads: Loads,
    ebox: ElectronicsBox,
}

/// What a tick did to a rover's vitals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VitalsStep {
    /// The battery's lifetime is over: the rover is lost.
    pub dead: bool,
    /// The load was not met this tick (no charge left): the rover cannot move.
    pub browned_out: bool,
}

impl Vitals {
    pub fn new(config: &MissionConfig, air_c: f64) -> Self {
        Self {
            battery: Battery::new(&config.power),
            panel: SolarPanel::new(&config.power, &config.site),
            loads: Loads::new(&config.power, config.rover.top_speed_mps),
            // The lander kept the box at its thermostat's upper setting until deployment.
            ebox: ElectronicsBox::new(BoxThermalParams::default(), air_c.max(BoxThermalParams::default().heater_off_c)),
        }
    }

    /// Steps `dt_s` seconds: asleep, standing, or driving at `speed_mps`.
    pub fn step(&mut self, dt_s: f64, sun: &SunState, air_c: f64, asleep: bool, speed_mps: f64) -> VitalsStep {
        let activity = if asleep {
            Activity::Sleep
        } else if speed_mps != 0.0 {
            Activity::Driving { speed_mps }
        } else {
            Activity::Awake
        };
        let electronics = self.loads.power_w(if asleep { Activity::Sleep } else { Activity::Awake });
        let heater_w = self.ebox.step(dt_s, air_c, electronics);
        let step = self.battery.step(dt_s, self.loads.power_w(activity) + heater_w, self.panel.power_w(sun));
        VitalsStep { dead: self.battery.is_dead(), browned_out: step.unmet_wh > 0.0 }
    }

    pub fn state_of_charge(&self) -> f64 {
        self.battery.state_of_charge()
    }

    /// Whether there is charge enough to move.
    pub fn has_charge(&self) -> bool {
        !self.battery.is_empty() && !self.battery.is_dead()
    }

    pub fn internal_temp_c(&self) -> f64 {
        self.ebox.temperature_c()
    }
}

/// The air temperature model every rover shares.
pub fn air() -> AirTemperature {
    AirTemperature::default()
}
