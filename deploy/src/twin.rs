//! The in-process twin (`bismarc run --in-process`): the same world, rover
//! and lander crates, the same lockstep code, one thread each over the
//! in-memory transport. Same seed and config ⇒ the same `events.jsonl` as
//! the multi-process run, byte for byte.

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;

use lander::report::{ProcessEntry, Report};
use lander::station::{MissionRecord, Station};
use protocol::config::OnRoverDeath;
use protocol::config::{MissionConfig, ParticipantSpec};
use protocol::lockstep::{run_participant, Participant};
use protocol::names::{MissionNames, Role};
use protocol::transport::direct::DirectTransport;
use protocol::transport::memory::MemoryTransport;
use rover::checkpoint::{BrainSpec, CheckpointStore, Resumable};
use rover::Controller;
use world::shell::{run_world, RunStats, ShellOptions};
use world::{World, WorldOptions};

/// How long a participant thread waits on a silent world before giving up.
const WORLD_SILENCE: Duration = Duration::from_secs(60);

/// Runs a lockstep of `world` and `brains` in threads; returns the world
/// (for its summary) and the lockstep figures.
pub fn run_threads(
    names: &MissionNames,
    mut world: World,
    brains: Vec<(u8, String, Box<dyn Participant + Send>)>,
    shell: &ShellOptions,
    events: &mut (dyn std::io::Write + Send),
    shutdown: &Arc<AtomicBool>,
) -> anyhow::Result<(World, RunStats)> {
    let hub = MemoryTransport::new();
    std::thread::scope(|scope| {
        let mut handles = Vec::new();
        for (index, name, mut brain) in brains {
            let hub = hub.clone();
            let shutdown = Arc::clone(shutdown);
            handles.push(scope.spawn(move || {
                run_participant(&hub, names, index, &name, brain.as_mut(), &shutdown, WORLD_SILENCE)
                    .with_context(|| format!("participant {name}"))
            }));
        }
        let stats = run_world(&hub, names, &mut world, shell, events, None, shutdown)?;
        for h in handles {
            h.join().map_err(|_| anyhow::anyhow!("a participant thread panicked"))??;
        }
        Ok((world, stats))
    })
}

/// Runs a lockstep of `world` and `brains` on this thread alone (the direct
/// transport: each participant answers inside the world's send); returns the
/// world and the lockstep figures, the same events as [`run_threads`].
pub fn run_direct(
    names: &MissionNames,
    mut world: World,
    brains: &mut [Brain],
    shell: &ShellOptions,
    events: &mut dyn std::io::Write,
    shutdown: &Arc<AtomicBool>,
) -> anyhow::Result<(World, RunStats)> {
    let members = brains.iter_mut().map(|(index, name, brain)| {
        let participant: &mut dyn Participant = brain.as_mut();
        (*index, names.tick_topic(name), participant)
    });
    let hub = DirectTransport::new(&names.command_topic(), members)?;
    let stats = run_world(&hub, names, &mut world, shell, events, None, shutdown)?;
    Ok((world, stats))
}

/// One participant's index, name and brain.
pub type Brain = (u8, String, Box<dyn Participant + Send>);

/// The brain of each participant of the mission. Under the restart policy
/// each rover is a [`Resumable`] that checkpoints into `run_dir/checkpoints/`
/// and resumes from there when the world takes it back, as a restarted
/// `bismarc-rover` does: the same ticks, the same checkpoint, the same events.
///
/// One thing differs: a kill in the twin only retires the thread (there is
/// no process), so the twin restarts exactly on the world's schedule, while
/// the real fleet also depends on the new process starting within the
/// world's start-up limit (60 s wall). A death seen only by the lander
/// (an outside `kill -9`) falls on a tick the wall clock decides, in any case.
pub fn mission_brains(
    participants: &[ParticipantSpec],
    record: Option<Station>,
    config: &MissionConfig,
    seed: u64,
    run_dir: &Path,
) -> anyhow::Result<Vec<Brain>> {
    let restart = config.fleet.on_rover_death == OnRoverDeath::Restart;
    let mut station = record;
    let model = rover::model_for(&config.brain)?;
    Ok(participants
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let brain: Box<dyn Participant + Send> = match p.role {
                Role::Lander => {
                    Box::new(station.take().unwrap_or_else(|| Station::new(i as u8, participants.to_vec())))
                }
                role => {
                    let controller = Controller::with_brain(i as u8, role, model.clone(), &config.brain, seed);
                    if restart {
                        let store = CheckpointStore::new(CheckpointStore::dir_in(run_dir), &p.name);
                        let spec = BrainSpec { model: model.clone(), brain: config.brain.clone(), seed };
                        let period = config.fleet.checkpoint_period_ticks();
                        Box::new(Resumable::new(controller, i as u8, spec, store, period, &p.name))
                    } else {
                        Box::new(controller)
                    }
                }
            };
            (i as u8, p.name.clone(), brain)
        })
        .collect())
}

/// The lander's station of an in-process mission: it carries out the kill
/// faults and hands every update of its record to the returned receiver.
pub fn recording_station(
    participants: &[ParticipantSpec],
    faults: &[protocol::fault::Fault],
) -> (Station, std::sync::mpsc::Receiver<MissionRecord>) {
    let (record_tx, record_rx) = std::sync::mpsc::channel::<MissionRecord>();
    let station = Station::new((participants.len() - 1) as u8, participants.to_vec())
        .with_faults(faults)
        .with_record_sink(move |r| {
            let _ = record_tx.send(r.clone());
        });
    (station, record_rx)
}

pub fn run_in_process(
    seed: u64,
    pace: Option<f64>,
    faults: &[protocol::fault::Fault],
    config: &MissionConfig,
    mission_id: &str,
    run_dir: &Path,
) -> anyhow::Result<Report> {
    let started = Instant::now();
    let shutdown = protocol::process::shutdown_flag()?;
    crate::run::prepare_run_dir(run_dir, config)?;
    let names = MissionNames::new(mission_id);
    let participants = config.participants();
    let world = World::new(
        config,
        participants.clone(),
        WorldOptions { seed, faults: faults.to_vec(), ..WorldOptions::default() },
    )?;
    let shell = ShellOptions {
        pace,
        hang_timeout: Duration::from_secs_f64(config.supervision.hang_timeout_s),
        startup_timeout: Duration::from_secs(60),
    };
    let events_path = run_dir.join("events.jsonl");
    let mut events = std::io::BufWriter::new(
        std::fs::File::create(&events_path).with_context(|| format!("cannot create {}", events_path.display()))?,
    );
    if faults.iter().any(|f| f.kind == protocol::fault::FaultKind::Hang) {
        tracing::warn!("the in-process twin cannot hang a thread: hang faults are left out");
        eprintln!("bismarc: note: --in-process leaves out hang faults (there is no process to SIGSTOP)");
    }
    let (station, record_rx) = recording_station(&participants, faults);
    let brains = mission_brains(&participants, Some(station), config, seed, run_dir)?;
    let (world, stats) = run_threads(&names, world, brains, &shell, &mut events, &shutdown)?;
    let record = record_rx.try_iter().last().unwrap_or_default();
    let map = std::fs::File::create(run_dir.join("map.png"))?;
    world::map::write_map_png(&world, 768, std::io::BufWriter::new(map))?;
    let bandwidth = std::fs::File::create(run_dir.join("bandwidth.png"))?;
    world::bandwidth::write_bandwidth_png(&world, config.radio.bit_rate_bps, std::io::BufWriter::new(bandwidth))?;
    let pid = std::process::id() as i32;
    let processes = vec![ProcessEntry {
        role: "bismarc".into(),
        name: "bismarc".into(),
        pid,
        exit: None,
        peak_rss_bytes: lander::supervisor::peak_rss_bytes(pid).unwrap_or(0),
        restarts: 0,
    }];
    let interrupted = shutdown.load(std::sync::atomic::Ordering::Relaxed);
    let report = Report::new(
        mission_id,
        seed,
        "memory",
        config,
        Some(world.summary(stats.lockstep_wall.as_secs_f64())),
        record,
        processes,
        started.elapsed().as_secs_f64(),
        interrupted,
    );
    report.write(&run_dir.join("report.json"))?;
    Ok(report)
}
