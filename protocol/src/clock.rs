//! The simulation clock: the world is the time master and advances it one
//! tick of 0.1 s at a time. Everything that happens is stamped with a tick.

use std::fmt;
use std::str::FromStr;

/// Simulated seconds per lockstep tick (the paper's 0.1 s step).
pub const TICK_SECONDS: f64 = 0.1;
/// Ticks per simulated second.
pub const TICKS_PER_SECOND: u64 = 10;
/// A Mars solar day in seconds (24 h 39 m 35.244 s).
pub const SOL_SECONDS: f64 = 88_775.244;

/// Seconds of simulated time at the start of `tick`.
pub fn tick_to_seconds(tick: u64) -> f64 {
    tick as f64 * TICK_SECONDS
}

/// The first tick at or after `seconds`.
pub fn seconds_to_ticks(seconds: f64) -> u64 {
    (seconds / TICK_SECONDS).ceil().max(0.0) as u64
}

/// A span of simulated time as the user writes it: `90s`, `10min`, `2h`, `3sol`, `1.5sol`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimDuration {
    pub seconds: f64,
}

impl SimDuration {
    pub fn ticks(self) -> u64 {
        seconds_to_ticks(self.seconds)
    }
}

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{input}` is not a duration: write a number with a unit s, min, h or sol (e.g. 90s, 10min, 2h, 1.5sol)")]
pub struct DurationParseError {
    input: String,
}

impl FromStr for SimDuration {
    type Err = DurationParseError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let err = || DurationParseError { input: s.to_owned() };
        let t = s.trim();
        let split = t.find(|c: char| c.is_ascii_alphabetic()).ok_or_else(err)?;
        let (num, unit) = t.split_at(split);
        let value: f64 = num.trim().parse().map_err(|_| err())?;
        if !value.is_finite() || value < 0.0 {
            return Err(err());
        }
        let scale = match unit.trim() {
            "s" => 1.0,
            "min" => 60.0,
            "h" => 3600.0,
            "sol" | "sols" => SOL_SECONDS,
            _ => return Err(err()),
        };
        Ok(SimDuration { seconds: value * scale })
    }
}

impl fmt::Display for SimDuration {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}s", self.seconds)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_parse_with_every_unit() {
        let s = |x: &str| x.parse::<SimDuration>().map(|d| d.seconds);
        assert_eq!(s("90s"), Ok(90.0));
        assert_eq!(s("10min"), Ok(600.0));
        assert_eq!(s("2h"), Ok(7200.0));
        assert_eq!(s("3sol"), Ok(3.0 * SOL_SECONDS));
        assert_eq!(s("1.5sol"), Ok(1.5 * SOL_SECONDS));
        assert!(s("10").is_err());
        assert!(s("10 parsecs").is_err());
        assert!(s("-1h").is_err());
    }

    #[test]
    fn ticks_round_up() {
        assert_eq!("1s".parse::<SimDuration>().unwrap().ticks(), 10);
        assert_eq!(seconds_to_ticks(0.05), 1);
    }
}
