//! The sun, the seasons, temperatures and energy: Mars24 sun position,
//! air and internal temperature, solar recharge and the battery.
//!
//! Everything here is pure and deterministic: values in, values out, no I/O
//! and no allocation per step. The world builds one [`Sun`] for the site, one
//! [`SolarPanel`], [`Battery`], [`Loads`] and [`ElectronicsBox`] per rover, and
//! steps them with the tick's simulated time.
//!
//! - [`utc`]: RFC 3339 parsing, leap seconds, Julian dates (the Earth side).
//! - [`mars24`]: the Mars24 algorithm (Allison & McEwen 2000, NASA GISS).
//! - [`sun`]: the sun in the site's sky at a simulated time; sunrise, sunset.
//! - [`thermal`]: Pathfinder-like air temperature and the electronics box.
//! - [`energy`]: irradiance through the dust, the panel, the loads, the battery.
//!
//! Simulated time is SI seconds since `site.start_utc`; it runs at the rate of
//! Terrestrial Time (no leap seconds are inserted during a mission).

pub mod energy;
pub mod mars24;
pub mod sun;
pub mod thermal;
pub mod utc;

pub use energy::{Activity, Atmosphere, Battery, Loads, PowerStep, SolarPanel};
pub use mars24::MarsTime;
pub use sun::{Sun, SunState};
pub use thermal::{AirTemperature, BoxThermalParams, ElectronicsBox};

/// A site that cannot be simulated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolError {
    /// `site.start_utc` is not an RFC 3339 UTC time.
    #[error("`site.start_utc`: expected an RFC 3339 time like 1997-07-04T16:56:55Z, found `{found}`: {reason}")]
    StartUtc { found: String, reason: &'static str },
    /// A site value outside the range the sun model handles.
    #[error("`{field}` {message}")]
    Site { field: &'static str, message: String },
}
