//! Runs one campaign mission, in-process (the twin's code, on the campaign's
//! shared study zone) or as a real fleet (`bismarc run` as a child process),
//! and a pool of jobs that runs many.

use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::Context;

use lander::report::{ProcessEntry, Report};
use protocol::config::MissionConfig;
use protocol::fault::Fault;
use protocol::lockstep::Participant;
use protocol::names::{MissionNames, Role};
use protocol::wire::{Command as WireCommand, Tick};
use world::shell::ShellOptions;
use world::terrain::Terrain;
use world::{World, WorldOptions};

use super::events::{EventDigest, EventTap};

/// Most points of a stored path: enough for a 400 px panel, small in SQLite.
const MAX_PATH_POINTS: usize = 2000;

/// One mission of a campaign.
#[derive(Debug, Clone)]
pub struct Mission {
    pub index: u32,
    pub seed: u64,
    pub faults: Vec<Fault>,
}

/// A mission that ran to its end (or was interrupted: see [`Finished::interrupted`]).
#[derive(Debug)]
pub struct Finished {
    pub mission: Mission,
    /// `in-process` or `multi-process`.
    pub mode: &'static str,
    pub report: Report,
    pub digest: EventDigest,
    /// Each scout's path, start first.
    pub paths: Vec<(String, Vec<(f32, f32)>)>,
    pub wall_s: f64,
    /// CPU seconds of the world thread and of the participant threads
    /// (in-process only): where a mission's time goes, world or brains.
    pub world_cpu_s: Option<f64>,
    pub rovers_cpu_s: Option<f64>,
    /// The `bismarc run` command that replays this mission alone.
    pub rerun: String,
}

impl Finished {
    pub fn interrupted(&self) -> bool {
        self.report.outcome == protocol::event::Outcome::Interrupted
    }

    /// Sols until every cache was home (the last return, not the mission's
    /// end: a mission whose caches were all home by sol 2 could run on to
    /// the week while its scout searched); `None` unless the mission succeeded.
    pub fn completion_sol(&self) -> Option<f64> {
        let last = self.digest.last_return_s.unwrap_or(self.report.sim_seconds);
        (self.report.outcome == protocol::event::Outcome::Success).then_some(last / protocol::clock::SOL_SECONDS)
    }

    pub fn path_m(&self, role: Role) -> f64 {
        self.report.rovers.iter().filter(|r| r.role == role).map(|r| r.distance_m).sum()
    }

    pub fn radio_bytes(&self) -> u64 {
        self.report.radio.values().map(|l| l.payload_bytes + l.overhead_bytes).sum()
    }
}

/// What every mission of a campaign shares.
pub struct Setup {
    pub config: MissionConfig,
    /// Built once: every mission runs on the same study zone.
    pub terrain: Arc<Terrain>,
    /// The prefix of every rerun command (`bismarc run --config ... `).
    pub rerun_prefix: String,
    /// Where multi-process runs and kept event logs go.
    pub out: PathBuf,
    pub keep_events: bool,
    pub multi_process: Option<MultiProcess>,
}

pub struct MultiProcess {
    pub exe: PathBuf,
    /// The effective config, written as TOML for the child runs.
    pub config_file: PathBuf,
}

impl Setup {
    pub fn rerun(&self, m: &Mission) -> String {
        let mut s = format!("{} --seed {}", self.rerun_prefix, m.seed);
        for f in &m.faults {
            let _ = write!(s, " --fault {f}");
        }
        s
    }

    pub fn mission_dir(&self, index: u32) -> PathBuf {
        self.out.join("missions").join(format!("{index:05}"))
    }

    pub fn run(&self, m: &Mission, shutdown: &Arc<AtomicBool>) -> anyhow::Result<Finished> {
        match &self.multi_process {
            None => self.run_in_process(m, shutdown),
            Some(mp) => self.run_fleet(mp, m, shutdown),
        }
    }

    /// The twin's mission (same world, brains, station and lockstep), on the shared terrain.
    fn run_in_process(&self, m: &Mission, shutdown: &Arc<AtomicBool>) -> anyhow::Result<Finished> {
        let started = Instant::now();
        let config = &self.config;
        let mission_id = format!("{}-m{}", protocol::names::new_mission_id(m.seed), m.index);
        let participants = config.participants();
        let options = WorldOptions { seed: m.seed, faults: m.faults.clone(), ..WorldOptions::default() };
        let world = World::on_terrain(config, Arc::clone(&self.terrain), participants.clone(), options)?;
        let shell = ShellOptions {
            pace: None,
            hang_timeout: Duration::from_secs_f64(config.supervision.hang_timeout_s),
            startup_timeout: Duration::from_secs(60),
        };
        let copy = if self.keep_events {
            let dir = self.mission_dir(m.index);
            std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
            Some(std::fs::File::create(dir.join("events.jsonl"))?)
        } else {
            None
        };
        let mut tap = EventTap::new(copy);
        let (station, record_rx) = crate::twin::recording_station(&participants, &m.faults);
        // Under the restart policy the rovers checkpoint into the mission's folder.
        let checkpoints = self.mission_dir(m.index);
        let rovers_cpu = Arc::new(Mutex::new(0.0));
        let mut brains: Vec<crate::twin::Brain> =
            crate::twin::mission_brains(&participants, Some(station), config, m.seed, &checkpoints)?
                .into_iter()
                .map(|(i, name, inner)| {
                    let meter = CpuMeter { inner, steps: 0, sampled_s: 0.0, total: Arc::clone(&rovers_cpu) };
                    (i, name, Box::new(meter) as Box<dyn Participant + Send>)
                })
                .collect();
        let cpu0 = thread_cpu_s();
        let names = MissionNames::new(&mission_id);
        // One thread a mission (the direct transport): the jobs are the parallelism.
        let (world, stats) = crate::twin::run_direct(&names, world, &mut brains, &shell, &mut tap, shutdown)?;
        drop(brains);
        let rovers_cpu_s = *rovers_cpu.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        let world_cpu_s = thread_cpu_s().zip(cpu0).map(|(b, a)| b - a - rovers_cpu_s);
        let record = record_rx.try_iter().last().unwrap_or_default();
        let paths = world
            .paths()
            .filter(|(spec, _)| spec.role == Role::Scout)
            .map(|(spec, body)| {
                let mut points = body.path.clone();
                points.push((body.x_m as f32, body.y_m as f32));
                (spec.name.clone(), thin(points))
            })
            .collect();
        let pid = std::process::id() as i32;
        let processes = vec![ProcessEntry {
            role: "bismarc".into(),
            name: "bismarc".into(),
            pid,
            exit: None,
            peak_rss_bytes: 0,
            restarts: 0,
        }];
        let interrupted = shutdown.load(Ordering::Relaxed);
        let wall_s = started.elapsed().as_secs_f64();
        let summary = world.summary(stats.lockstep_wall.as_secs_f64());
        let report =
            Report::new(&mission_id, m.seed, "memory", config, Some(summary), record, processes, wall_s, interrupted);
        let rovers_cpu_s = world_cpu_s.map(|_| rovers_cpu_s);
        Ok(Finished {
            mission: m.clone(),
            mode: "in-process",
            report,
            digest: tap.finish(),
            paths,
            wall_s,
            world_cpu_s,
            rovers_cpu_s,
            rerun: self.rerun(m),
        })
    }

    /// `bismarc run` as a child: a lander, a world and a process per rover.
    fn run_fleet(&self, mp: &MultiProcess, m: &Mission, shutdown: &Arc<AtomicBool>) -> anyhow::Result<Finished> {
        let started = Instant::now();
        let dir = self.mission_dir(m.index);
        // A half-finished earlier attempt leaves nothing that could be mistaken for this one's.
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let mut cmd = Command::new(&mp.exe);
        cmd.arg("run")
            .arg("--seed")
            .arg(m.seed.to_string())
            .arg("--config")
            .arg(&mp.config_file)
            .arg("--out")
            .arg(&dir);
        for f in &m.faults {
            cmd.arg("--fault").arg(f.to_string());
        }
        let mut child = cmd
            .stdin(Stdio::null())
            .stdout(std::fs::File::create(dir.join("run.stdout"))?)
            .stderr(std::fs::File::create(dir.join("run.stderr"))?)
            .spawn()
            .with_context(|| format!("cannot start {}", mp.exe.display()))?;
        let mut forwarded = false;
        let status = loop {
            if let Some(status) = child.try_wait()? {
                break status;
            }
            if shutdown.load(Ordering::Relaxed) && !forwarded {
                // A Ctrl-C reaches the child through the terminal; a SIGTERM to us alone must be passed on.
                let _ =
                    nix::sys::signal::kill(nix::unistd::Pid::from_raw(child.id() as i32), nix::sys::signal::SIGTERM);
                forwarded = true;
            }
            std::thread::sleep(Duration::from_millis(50));
        };
        let report_path = dir.join("report.json");
        let text = std::fs::read_to_string(&report_path).with_context(|| {
            format!(
                "{} (bismarc run exited with {status}; see {})",
                report_path.display(),
                dir.join("run.stderr").display()
            )
        })?;
        let mut report: Report = serde_json::from_str(&text).with_context(|| format!("{}", report_path.display()))?;
        if !status.success() || shutdown.load(Ordering::Relaxed) {
            report.outcome = protocol::event::Outcome::Interrupted;
        }
        let events = std::fs::read(dir.join("events.jsonl"))
            .with_context(|| format!("{}", dir.join("events.jsonl").display()))?;
        let paths = read_paths_json(&dir.join("paths.json"));
        Ok(Finished {
            mission: m.clone(),
            mode: "multi-process",
            report,
            digest: EventDigest::of_bytes(&events),
            paths,
            wall_s: started.elapsed().as_secs_f64(),
            world_cpu_s: None,
            rovers_cpu_s: None,
            rerun: self.rerun(m),
        })
    }
}

/// Scout paths from the world's `paths.json` (empty if the world wrote none).
fn read_paths_json(path: &Path) -> Vec<(String, Vec<(f32, f32)>)> {
    let Some(v) = std::fs::read_to_string(path).ok().and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
    else {
        return Vec::new();
    };
    v["rovers"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|r| r["role"] == "scout")
        .map(|r| {
            let points = r["path"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|p| Some((p[0].as_f64()? as f32, p[1].as_f64()? as f32)))
                .collect();
            (r["name"].as_str().unwrap_or("scout").to_owned(), thin(points))
        })
        .collect()
}

/// Every k-th point (and the last), at most [`MAX_PATH_POINTS`].
fn thin(points: Vec<(f32, f32)>) -> Vec<(f32, f32)> {
    if points.len() <= MAX_PATH_POINTS {
        return points;
    }
    let step = points.len().div_ceil(MAX_PATH_POINTS - 1);
    let mut out: Vec<(f32, f32)> = points.iter().step_by(step).copied().collect();
    if let Some(&last) = points.last() {
        out.push(last);
    }
    out
}

/// CPU seconds this thread has used.
pub(crate) fn thread_cpu_s() -> Option<f64> {
    nix::time::clock_gettime(nix::time::ClockId::CLOCK_THREAD_CPUTIME_ID)
        .ok()
        .map(|t| t.tv_sec() as f64 + t.tv_nsec() as f64 * 1e-9)
}

/// A participant that measures its own CPU time, adding it to `total` when dropped. Every
/// participant runs on the mission's one thread, so it times its steps: one in
/// [`CPU_SAMPLE_STEPS`] (a CPU clock read is a system call, two a step would cost more than most
/// steps), scaled up. An estimate: over a mission's millions of ticks, within a few per cent.
struct CpuMeter {
    inner: Box<dyn Participant + Send>,
    steps: u64,
    sampled_s: f64,
    total: Arc<Mutex<f64>>,
}

/// One step in this many is timed: coprime to the 50-tick perception period, so the sampled
/// steps fall on every phase of it.
const CPU_SAMPLE_STEPS: u64 = 63;

impl Participant for CpuMeter {
    fn step<'s>(&'s mut self, tick: &Tick<'_>) -> WireCommand<'s> {
        self.steps += 1;
        if !self.steps.is_multiple_of(CPU_SAMPLE_STEPS) {
            return self.inner.step(tick);
        }
        let before = thread_cpu_s();
        let command = self.inner.step(tick);
        if let Some((b, a)) = thread_cpu_s().zip(before) {
            self.sampled_s += b - a;
        }
        command
    }
}

impl Drop for CpuMeter {
    fn drop(&mut self) {
        *self.total.lock().unwrap_or_else(std::sync::PoisonError::into_inner) +=
            self.sampled_s * CPU_SAMPLE_STEPS as f64;
    }
}

/// Runs `missions` on `jobs` threads; `done` sees each result on the
/// calling thread, in the order they finish. No new mission starts once
/// `shutdown` is set.
pub fn run_pool(
    setup: &Setup,
    missions: &[Mission],
    jobs: usize,
    shutdown: &Arc<AtomicBool>,
    mut done: impl FnMut(&Mission, anyhow::Result<Finished>),
) {
    let next = AtomicUsize::new(0);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1).min(missions.len().max(1)) {
            let tx = tx.clone();
            let next = &next;
            scope.spawn(move || loop {
                if shutdown.load(Ordering::Relaxed) {
                    break;
                }
                let Some(m) = missions.get(next.fetch_add(1, Ordering::Relaxed)) else {
                    break;
                };
                let result = setup.run(m, shutdown);
                if tx.send((m, result)).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        for (m, result) in rx {
            done(m, result);
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_the_ends_and_the_bound() {
        let points: Vec<(f32, f32)> = (0..10_000).map(|i| (i as f32, 0.0)).collect();
        let t = thin(points.clone());
        assert!(t.len() <= MAX_PATH_POINTS);
        assert_eq!(t.first(), points.first());
        assert_eq!(t.last(), points.last());
        assert_eq!(thin(points[..5].to_vec()), points[..5].to_vec());
    }
}
