//! Where a campaign's randomness comes from: one mission seed per (campaign
//! seed, mission index), and the sim time of each `--kill NAME@random`.
//!
//! A mission's seed is all `bismarc run --seed` needs to replay it, so the
//! derivation is a pure function and never depends on how many jobs ran or
//! in which order missions finished.

use std::fmt;
use std::str::FromStr;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use protocol::clock::SimDuration;
use protocol::fault::{Fault, FaultKind};

/// SplitMix64's finaliser: every input bit reaches every output bit, so
/// neighbouring indices give unrelated seeds.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The seed of mission `index` of the campaign seeded `campaign_seed`.
/// Kept below 2^63 so SQLite stores it as a plain (positive) integer.
pub fn mission_seed(campaign_seed: u64, index: u32) -> u64 {
    mix(mix(campaign_seed) ^ u64::from(index)) >> 1
}

/// When a `--kill` strikes.
#[derive(Debug, Clone, PartialEq)]
pub enum KillTime {
    /// The same sim time in every mission.
    At(f64),
    /// A whole second drawn uniformly from [lo, hi] per mission; `hi` of
    /// `None` means half the mission's time limit.
    Random { lo: f64, hi: Option<f64> },
}

/// `NAME@TIME`, `NAME@random` or `NAME@random:A..B`.
#[derive(Debug, Clone, PartialEq)]
pub struct KillSpec {
    pub target: String,
    pub when: KillTime,
}

impl FromStr for KillSpec {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let usage =
            "write NAME@TIME, NAME@random or NAME@random:A..B (e.g. scout@2h, scout@random, scout@random:1h..2sol)";
        let (target, when) = s.split_once('@').ok_or_else(|| format!("`{s}`: no `@`; {usage}"))?;
        if target.is_empty() {
            return Err(format!("`{s}`: no NAME; {usage}"));
        }
        let time = |t: &str| t.parse::<SimDuration>().map(|d| d.seconds).map_err(|e| format!("`{s}`: {e}; {usage}"));
        let when = match when.strip_prefix("random") {
            Some("") => KillTime::Random { lo: 0.0, hi: None },
            Some(window) => {
                let window = window.strip_prefix(':').ok_or_else(|| format!("`{s}`: {usage}"))?;
                let (a, b) = window.split_once("..").ok_or_else(|| format!("`{s}`: {usage}"))?;
                let (lo, hi) = (time(a)?, time(b)?);
                if hi <= lo {
                    return Err(format!("`{s}`: the window ends before it starts"));
                }
                KillTime::Random { lo, hi: Some(hi) }
            }
            None => KillTime::At(time(when)?),
        };
        Ok(Self { target: target.to_owned(), when })
    }
}

impl fmt::Display for KillSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.when {
            KillTime::At(t) => write!(f, "{}@{t}s", self.target),
            KillTime::Random { hi: None, .. } => write!(f, "{}@random", self.target),
            KillTime::Random { lo, hi: Some(hi) } => write!(f, "{}@random:{lo}s..{hi}s", self.target),
        }
    }
}

impl KillSpec {
    /// The fault this spec injects into the mission seeded `mission_seed`
    /// (spec number `n` of the command line draws from its own stream).
    /// Whole seconds, so `bismarc run --kill NAME@<t>s` replays it exactly.
    pub fn fault(&self, mission_seed: u64, n: usize, max_sim_s: f64) -> Fault {
        let start_s = match self.when {
            KillTime::At(t) => t,
            KillTime::Random { lo, hi } => {
                let hi = hi.unwrap_or(max_sim_s / 2.0).max(lo);
                let mut rng = ChaCha8Rng::seed_from_u64(mission_seed);
                rng.set_stream(1 + n as u64);
                rng.gen_range(lo.ceil()..=hi.floor().max(lo.ceil()))
            }
        };
        Fault { kind: FaultKind::Kill, target: self.target.clone(), start_s: start_s.round(), end_s: None }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_are_stable_distinct_and_positive() {
        let seeds: Vec<u64> = (0..1000).map(|i| mission_seed(4, i)).collect();
        let mut unique = seeds.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), seeds.len());
        assert!(seeds.iter().all(|&s| s < 1 << 63));
        assert_eq!(mission_seed(4, 7), seeds[7]);
        assert_ne!(mission_seed(5, 7), seeds[7]);
    }

    #[test]
    fn kill_specs_parse_and_print() {
        let k: KillSpec = "scout@random".parse().unwrap();
        assert_eq!(k.when, KillTime::Random { lo: 0.0, hi: None });
        let k: KillSpec = "scout@random:1h..2h".parse().unwrap();
        assert_eq!(k.when, KillTime::Random { lo: 3600.0, hi: Some(7200.0) });
        assert_eq!(k.to_string().parse::<KillSpec>().unwrap(), k);
        let k: KillSpec = "retrieval-1@90s".parse().unwrap();
        assert_eq!(k.when, KillTime::At(90.0));
        assert!("scout".parse::<KillSpec>().is_err());
        assert!("@1h".parse::<KillSpec>().is_err());
        assert!("scout@random:2h..1h".parse::<KillSpec>().is_err());
        assert!("scout@soon".parse::<KillSpec>().is_err());
    }

    #[test]
    fn random_kills_are_seeded_whole_seconds_in_the_window() {
        let k: KillSpec = "scout@random:100s..200s".parse().unwrap();
        let times: Vec<f64> = (0..200).map(|i| k.fault(mission_seed(1, i), 0, 7200.0).start_s).collect();
        assert!(times.iter().all(|&t| (100.0..=200.0).contains(&t) && t.fract() == 0.0));
        assert!(times.iter().any(|&t| t != times[0]), "every mission drew the same time");
        assert_eq!(k.fault(mission_seed(1, 3), 0, 7200.0), k.fault(mission_seed(1, 3), 0, 7200.0));
        let half: KillSpec = "scout@random".parse().unwrap();
        assert!((0..100).all(|i| half.fault(mission_seed(2, i), 0, 7200.0).start_s <= 3600.0));
        let f = half.fault(9, 0, 7200.0);
        assert_eq!(f.to_string().parse::<Fault>().unwrap(), f);
    }
}
