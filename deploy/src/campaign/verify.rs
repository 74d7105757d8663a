//! `bismarc campaign verify`: whether this build gives a store's missions
//! their recorded events. A long campaign outlives builds (it is resumed
//! on another day, by another binary); its rows stand only if the build
//! that finishes it replays the same missions byte for byte. Reruns a
//! spread of the stored missions and compares event digests.

use std::process::ExitCode;
use std::sync::Arc;

use protocol::config::MissionConfig;

use super::{bad, runner, seeds, store, Failure, VerifyArgs};

pub fn run(a: &VerifyArgs) -> Result<ExitCode, Failure> {
    if !a.db.is_file() {
        return Err(bad(format!("{}: no such campaign store", a.db.display())));
    }
    let store = store::Store::open(&a.db).map_err(bad)?;
    let Some(recorded) = store.recorded().map_err(bad)? else {
        return Err(bad(format!("{}: records no campaign", a.db.display())));
    };
    let config: MissionConfig = serde_json::from_str(&recorded.config_json)
        .map_err(|e| bad(format!("{}: campaign.config_json is not a config this build reads: {e}", a.db.display())))?;
    let kills: Vec<seeds::KillSpec> = recorded
        .kills
        .split_whitespace()
        .map(str::parse)
        .collect::<Result<_, _>>()
        .map_err(|e| bad(format!("{}: campaign.kills `{}`: {e}", a.db.display(), recorded.kills)))?;
    let stored = store.digests().map_err(bad)?;
    let picked = spread(&stored, a.missions as usize);
    if picked.is_empty() {
        return Err(bad(format!("{}: no finished mission to replay", a.db.display())));
    }
    let max_sim_s = config.max_sim_time().seconds;
    let todo: Vec<runner::Mission> = picked
        .iter()
        .map(|&(index, _, _)| {
            let seed = seeds::mission_seed(recorded.seed, index);
            let faults = kills.iter().enumerate().map(|(n, k)| k.fault(seed, n, max_sim_s)).collect();
            runner::Mission { index, seed, faults }
        })
        .collect();
    let setup = runner::Setup {
        terrain: Arc::new(world::terrain::Terrain::new(&config.terrain).map_err(bad)?),
        config,
        rerun_prefix: "bismarc run".to_owned(),
        // In-process missions that keep no events write nothing here.
        out: std::env::temp_dir(),
        keep_events: false,
        multi_process: None,
    };
    let jobs = a.jobs.map_or_else(|| std::thread::available_parallelism().map_or(1, usize::from), |j| j as usize);
    eprintln!(
        "bismarc campaign verify: replaying {} of the {} missions in {} on {jobs} job(s)",
        todo.len(),
        stored.len(),
        a.db.display()
    );
    let shutdown = protocol::process::shutdown_flag().map_err(|e| Failure::Other(e.into()))?;
    let (mut same, mut differ, mut failed) = (0usize, 0usize, 0usize);
    runner::run_pool(&setup, &todo, jobs, &shutdown, |m, result| {
        let Some(&(_, stored_seed, ref recorded_fnv)) = picked.iter().find(|p| p.0 == m.index) else { return };
        match result {
            Ok(f) if f.interrupted() => {}
            Ok(f) => {
                let fnv = format!("{:016x}", f.digest.fnv);
                if fnv == *recorded_fnv && m.seed == stored_seed {
                    same += 1;
                    println!("mission {} (seed {}): same events ({fnv})", m.index, m.seed);
                } else {
                    differ += 1;
                    println!(
                        "mission {} (seed {}, stored {stored_seed}): DIFFERENT events: stored {recorded_fnv}, this build {fnv}",
                        m.index, m.seed
                    );
                }
            }
            Err(e) => {
                failed += 1;
                eprintln!("bismarc campaign verify: mission {} (seed {}): {e:#}", m.index, m.seed);
            }
        }
    });
    if shutdown.load(std::sync::atomic::Ordering::Relaxed) {
        eprintln!("bismarc campaign verify: interrupted after {} mission(s)", same + differ + failed);
        return Ok(ExitCode::from(130));
    }
    if differ + failed > 0 {
        println!("{differ} of {} missions replay differently ({failed} could not run): do not resume this store with this build", todo.len());
        return Ok(ExitCode::FAILURE);
    }
    println!("all {same} replayed missions give their stored events: this build may resume {}", a.db.display());
    Ok(ExitCode::SUCCESS)
}

/// `n` of `stored` spread evenly over it, first and last included.
fn spread<T: Clone>(stored: &[T], n: usize) -> Vec<T> {
    match (stored.len(), n) {
        (0, _) | (_, 0) => Vec::new(),
        (len, n) if n >= len => stored.to_vec(),
        (_, 1) => stored[..1].to_vec(),
        (len, n) => (0..n).map(|k| stored[k * (len - 1) / (n - 1)].clone()).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::spread;

    #[test]
    fn a_spread_takes_both_ends_and_no_mission_twice() {
        let v: Vec<u32> = (0..10).collect();
        assert_eq!(spread(&v, 3), vec![0, 4, 9]);
        assert_eq!(spread(&v, 1), vec![0]);
        assert_eq!(spread(&v, 20), v);
        assert!(spread(&v, 0).is_empty());
        assert!(spread::<u32>(&[], 3).is_empty());
    }
}
