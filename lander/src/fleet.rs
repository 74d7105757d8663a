//! The lander process's job: deploy the fleet (spawn the world and one
//! process per rover), run the radio station in the lockstep, watch every
//! child (waitpid and zenoh liveliness), tell the world who is gone, stop
//! everyone on request, and write `report.json`.

use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use nix::sys::signal::Signal;
use zenoh::Wait;

use protocol::config::MissionConfig;
use protocol::event::DeathCause;
use protocol::lockstep::{self, COMMAND_CHANNEL};
use protocol::names::{MissionNames, Role};
use protocol::process::{CommonArgs, TransportArg};
use protocol::report::WorldSummary;
use protocol::transport::iceoryx::{self, IceoryxTransport};
use protocol::transport::zenoh::{self as zt, ZenohTransport};
use protocol::transport::{Outbox, Transport};
use protocol::wire::{self, Upstream};

use crate::report::{write_json_atomic, ProcessEntry, Report};
use crate::station::{MissionRecord, Station, SupervisorOrder};
use crate::supervisor::{stop_all, Supervised};

/// How long the world may take to come up and print its locators.
const WORLD_STARTUP: Duration = Duration::from_secs(30);
/// How long a stopping world may take before everyone is signalled.
const STOP_GRACE: Duration = Duration::from_millis(2500);

pub struct LanderOptions {
    pub common: CommonArgs,
    pub seed: u64,
    pub pace: Option<f64>,
    /// Where `bismarc-world` and `bismarc-rover` are.
    pub bin_dir: PathBuf,
    /// Injected faults (`kill`/`hang` done here, `cut`/`flood` by the world).
    pub faults: Vec<protocol::fault::Fault>,
    /// Outside subscribers to the radio mirror the world waits for before tick 0.
    pub wait_subscribers: usize,
}

/// The world's summary file in the run folder.
pub const WORLD_SUMMARY_FILE: &str = "world.json";
/// The durable mission record.
pub const RECORD_FILE: &str = "record.json";

/// Runs the whole mission; returns once every child is gone and the report is written.
pub fn run_lander(
    options: &LanderOptions,
    config: &MissionConfig,
    shutdown: &Arc<AtomicBool>,
) -> anyhow::Result<Report> {
    let started = Instant::now();
    let common = &options.common;
    let names = common.names();
    let run_dir = &common.run_dir;
    let logs = run_dir.join("logs");
    std::fs::create_dir_all(&logs).with_context(|| format!("cannot create {}", logs.display()))?;
    let cleaned = iceoryx::cleanup_dead_nodes();
    if cleaned > 0 {
        tracing::warn!(cleaned, "removed what earlier, killed processes left in shared memory");
    }

    let session =
        zt::open_session(&["tcp/127.0.0.1:0".to_owned()], &[]).context("cannot open the lander's zenoh session")?;
    let lander_locators = zt::locators(&session);
    let _token = session.liveliness().declare_token(names.alive_key("lander")).wait().ok();
    let (gone_tx, gone_rx) = mpsc::channel::<String>();
    let _liveliness = session
        .liveliness()
        .declare_subscriber(names.alive_all())
        .history(true)
        .callback(move |sample| {
            if sample.kind() == zenoh::sample::SampleKind::Delete {
                let _ = gone_tx.send(sample.key_expr().as_str().rsplit('/').next().unwrap_or("").to_owned());
            }
        })
        .wait()
        .ok();

    let participants = config.participants();
    let mut common_args = vec![
        "--run-dir".to_owned(),
        run_dir.display().to_string(),
        "--mission-id".to_owned(),
        names.mission_id().to_owned(),
        "--transport".to_owned(),
        match common.transport {
            TransportArg::Iceoryx2 => "iceoryx2",
            TransportArg::Zenoh => "zenoh",
        }
        .to_owned(),
    ];
    for l in &lander_locators {
        common_args.extend(["--zenoh-connect".to_owned(), l.clone()]);
    }

    let mut children: Vec<Supervised> = Vec::new();
    let result = deploy(options, &participants, &common_args, &logs, &mut children, shutdown);
    let world_locators = match result {
        Ok(l) => l,
        Err(e) => {
            stop_all(&mut children, Duration::from_secs(1));
            return Err(e);
        }
    };
    write_json_atomic(
        &run_dir.join("zenoh.json"),
        &serde_json::json!({
            "mission_id": names.mission_id(),
            "locators": lander_locators.iter().chain(&world_locators).collect::<Vec<_>>(),
        }),
    )?;
    write_pids(run_dir, &names, &children)?;
    tracing::info!(processes = children.len() + 1, "fleet deployed");

    // The radio station joins the lockstep from its own thread.
    let station_index = (participants.len() - 1) as u8;
    let (order_tx, order_rx) = mpsc::channel::<SupervisorOrder>();
    let faults = options.faults.clone();
    let station_stop = Arc::new(AtomicBool::new(false));
    let record_path = run_dir.join(RECORD_FILE);
    let station_thread = {
        let names = names.clone();
        let participants = participants.clone();
        let stop = Arc::clone(&station_stop);
        let kind = common.transport;
        let session = session.clone();
        std::thread::Builder::new().name("station".into()).spawn(move || -> anyhow::Result<MissionRecord> {
            let mut station = Station::new(station_index, participants)
                .with_orders(order_tx)
                .with_faults(&faults)
                .with_record_sink(move |r| {
                    if let Err(e) = write_json_atomic(&record_path, r) {
                        tracing::error!(error = %e, "cannot write the mission record");
                    }
                });
            let silence = Duration::from_secs(60);
            let exit = match kind {
                TransportArg::Iceoryx2 => {
                    let t = IceoryxTransport::new("lander-station")?;
                    lockstep::run_participant(&t, &names, station_index, "lander", &mut station, &stop, silence)
                }
                TransportArg::Zenoh => {
                    let t = ZenohTransport::new(session);
                    lockstep::run_participant(&t, &names, station_index, "lander", &mut station, &stop, silence)
                }
            };
            tracing::info!(?exit, "station left the lockstep");
            Ok(station.record().clone())
        })?
    };

    // Supervise until the world is gone.
    let mut control = Control::open(common.transport, &session, &names)?;
    let mut stopping: Option<Instant> = None;
    let mut world_gone_at: Option<Instant> = None;
    let restart_policy = config.fleet.on_rover_death == protocol::config::OnRoverDeath::Restart;
    let mut restarts_due = std::collections::BTreeSet::<u8>::new();
    loop {
        if shutdown.load(Ordering::Relaxed) && stopping.is_none() {
            tracing::info!("asked to stop: telling the world");
            control.send(&Upstream::Stop);
            stopping = Some(Instant::now());
        }
        for c in &mut children {
            if !c.poll() {
                continue;
            }
            tracing::info!(process = %c.name, exit = ?c.exit, "child ended");
            if c.role == "world" {
                world_gone_at.get_or_insert_with(Instant::now);
            } else if let Some(p) = c.participant {
                // Under the restart policy a death the lander itself caused is the
                // world's already; a late `Gone` could hit the rover's next process.
                let known = restart_policy && c.killed_as.is_some();
                if stopping.is_none()
                    && world_gone_at.is_none()
                    && !known
                    && !matches!(c.exit, Some(crate::report::ExitEntry::Code(0)))
                {
                    let cause = c.killed_as.unwrap_or(DeathCause::Killed);
                    tracing::warn!(process = %c.name, cause = cause.as_str(), "rover process died");
                    control.send(&Upstream::Gone { participant: p, cause });
                }
            }
        }
        while let Ok(order) = order_rx.try_recv() {
            let (p, signal, cause) = match order {
                SupervisorOrder::Restart(p) => {
                    restarts_due.insert(p);
                    continue;
                }
                SupervisorOrder::Kill(p) => (p, Signal::SIGKILL, Some(DeathCause::Killed)),
                SupervisorOrder::Stop(p) => (p, Signal::SIGSTOP, None),
                SupervisorOrder::Hung(p) => (p, Signal::SIGKILL, Some(DeathCause::Hung)),
            };
            if let Some(c) = children.iter_mut().find(|c| c.participant == Some(p)) {
                tracing::warn!(process = %c.name, ?order, "signalling a rover");
                c.killed_as = cause.or(c.killed_as);
                c.signal(signal);
            }
        }
        if stopping.is_none() && world_gone_at.is_none() {
            restart_rovers(&mut restarts_due, &mut children, &logs, run_dir, &names)?;
        }
        while let Ok(name) = gone_rx.try_recv() {
            tracing::warn!(process = %name, "liveliness token gone");
        }
        if let Some(t) = world_gone_at {
            // Rovers leave on the world's End; give them a moment.
            if children.iter().all(|c| !c.alive()) || t.elapsed() > Duration::from_secs(2) {
                break;
            }
        }
        if stopping.is_some_and(|t| t.elapsed() > STOP_GRACE) {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    station_stop.store(true, Ordering::Relaxed);
    stop_all(&mut children, Duration::from_millis(1500));
    let record = match station_thread.join() {
        Ok(Ok(r)) => r,
        Ok(Err(e)) => {
            tracing::error!(error = %e, "the station failed");
            MissionRecord::default()
        }
        Err(_) => MissionRecord::default(),
    };
    drop(control);
    iceoryx::cleanup_dead_nodes();

    let world: Option<WorldSummary> =
        std::fs::read_to_string(run_dir.join(WORLD_SUMMARY_FILE)).ok().and_then(|t| serde_json::from_str(&t).ok());
    let mut processes = vec![ProcessEntry {
        role: "lander".into(),
        name: "lander".into(),
        pid: std::process::id() as i32,
        exit: None,
        peak_rss_bytes: crate::supervisor::peak_rss_bytes(std::process::id() as i32).unwrap_or(0),
        restarts: 0,
    }];
    processes.extend(children.iter().map(Supervised::entry));
    let interrupted = shutdown.load(Ordering::Relaxed);
    let report = Report::new(
        names.mission_id(),
        options.seed,
        common.transport_name(),
        config,
        world,
        record,
        processes,
        started.elapsed().as_secs_f64(),
        interrupted,
    );
    report.write(&run_dir.join("report.json"))?;
    Ok(report)
}

fn deploy(
    options: &LanderOptions,
    participants: &[protocol::config::ParticipantSpec],
    common_args: &[String],
    logs: &Path,
    children: &mut Vec<Supervised>,
    shutdown: &AtomicBool,
) -> anyhow::Result<Vec<String>> {
    let mut world_args = vec!["--seed".to_owned(), options.seed.to_string()];
    for f in &options.faults {
        world_args.extend(["--fault".to_owned(), f.to_string()]);
    }
    if options.wait_subscribers > 0 {
        world_args.extend(["--wait-subscribers".to_owned(), options.wait_subscribers.to_string()]);
    }
    if let Some(p) = options.pace {
        world_args.extend(["--pace".to_owned(), p.to_string()]);
    }
    let rover_args = ["--seed".to_owned(), options.seed.to_string()];
    let spawn =
        FleetSpawn { bin_dir: &options.bin_dir, common_args, world_args: &world_args, rover_args: &rover_args, logs };
    spawn_fleet(&spawn, participants, children, shutdown)
}

/// What [`spawn_fleet`] starts and with which flags.
pub struct FleetSpawn<'a> {
    pub bin_dir: &'a Path,
    /// Flags every process gets (run dir, mission id, transport, zenoh locators).
    pub common_args: &'a [String],
    pub world_args: &'a [String],
    pub rover_args: &'a [String],
    pub logs: &'a Path,
}

/// Spawns the world, waits for its locators, then spawns every rover of
/// `participants` (the lander entry is skipped). Children are pushed as they
/// start, so the caller can stop them on error.
pub fn spawn_fleet(
    spawn: &FleetSpawn<'_>,
    participants: &[protocol::config::ParticipantSpec],
    children: &mut Vec<Supervised>,
    shutdown: &AtomicBool,
) -> anyhow::Result<Vec<String>> {
    let (common_args, logs) = (spawn.common_args, spawn.logs);
    let mut world_args = common_args.to_vec();
    world_args.extend(spawn.world_args.iter().cloned());
    let world_bin = spawn.bin_dir.join("bismarc-world");
    let mut world = Supervised::spawn(&world_bin, &world_args, "world", "world", None, logs, true)?;
    let stdout = world.child.stdout.take().context("world has no stdout")?;
    children.push(world);
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in std::io::BufReader::new(stdout).lines().map_while(Result::ok) {
            if let Some(rest) = line.strip_prefix("READY ") {
                let _ = tx.send(rest.to_owned());
            }
        }
    });
    let deadline = Instant::now() + WORLD_STARTUP;
    let world_locators: Vec<String> = loop {
        if let Ok(line) = rx.recv_timeout(Duration::from_millis(50)) {
            break serde_json::from_str(&line).context("world printed malformed locators")?;
        }
        if children.first_mut().is_some_and(Supervised::poll) {
            bail!("the world exited during start-up; see {}", logs.join("world.stderr").display());
        }
        if Instant::now() > deadline || shutdown.load(Ordering::Relaxed) {
            bail!("the world did not come up within {WORLD_STARTUP:?}");
        }
    };
    let rover_bin = spawn.bin_dir.join("bismarc-rover");
    for (i, p) in participants.iter().enumerate().filter(|(_, p)| p.role != Role::Lander) {
        let mut args = common_args.to_vec();
        for l in &world_locators {
            args.extend(["--zenoh-connect".to_owned(), l.clone()]);
        }
        args.extend([
            "--name".to_owned(),
            p.name.clone(),
            "--index".to_owned(),
            i.to_string(),
            "--role".to_owned(),
            p.role.as_str().to_owned(),
        ]);
        args.extend(spawn.rover_args.iter().cloned());
        children.push(Supervised::spawn(&rover_bin, &args, &p.name, p.role.as_str(), Some(i as u8), logs, false)?);
    }
    Ok(world_locators)
}

/// Starts a new process for every rover the world takes back whose old
/// process has ended (one still running is killed first), with `--resume`.
fn restart_rovers(
    due: &mut std::collections::BTreeSet<u8>,
    children: &mut [Supervised],
    logs: &Path,
    run_dir: &Path,
    names: &MissionNames,
) -> anyhow::Result<()> {
    let mut started = false;
    for &p in due.iter() {
        if let Some(c) = children.iter_mut().find(|c| c.participant == Some(p) && c.alive()) {
            c.killed_as = c.killed_as.or(Some(DeathCause::Killed));
            c.signal(Signal::SIGKILL);
        }
    }
    let mut left = std::collections::BTreeSet::new();
    for &p in due.iter() {
        let Some(c) = children.iter_mut().find(|c| c.participant == Some(p)) else { continue };
        if c.alive() {
            left.insert(p);
            continue;
        }
        if !started {
            // What the dead process left in shared memory goes first.
            iceoryx::cleanup_dead_nodes();
        }
        c.respawn(logs, "--resume").with_context(|| format!("cannot restart {}", c.name))?;
        tracing::warn!(process = %c.name, pid = c.pid(), restarts = c.restarts, "rover process restarted");
        started = true;
    }
    *due = left;
    if started {
        write_pids(run_dir, names, children)?;
    }
    Ok(())
}

fn write_pids(run_dir: &Path, names: &MissionNames, children: &[Supervised]) -> std::io::Result<()> {
    let mut processes = vec![serde_json::json!({"name": "lander", "role": "lander", "pid": std::process::id()})];
    processes.extend(children.iter().map(|c| serde_json::json!({"name": c.name, "role": c.role, "pid": c.pid()})));
    write_json_atomic(
        &run_dir.join("pids.json"),
        &serde_json::json!({"mission_id": names.mission_id(), "processes": processes}),
    )
}

/// The lander's own line to the world: death notices and stop requests.
enum Control {
    Iceoryx(Box<(<IceoryxTransport as Transport>::Outbox, IceoryxTransport)>),
    Zenoh(<ZenohTransport as Transport>::Outbox),
}

impl Control {
    fn open(kind: TransportArg, session: &zenoh::Session, names: &MissionNames) -> anyhow::Result<Self> {
        Ok(match kind {
            TransportArg::Iceoryx2 => {
                let t = IceoryxTransport::new("lander")?;
                Control::Iceoryx(Box::new((t.outbox(&names.command_topic(), COMMAND_CHANNEL)?, t)))
            }
            TransportArg::Zenoh => {
                Control::Zenoh(ZenohTransport::new(session.clone()).outbox(&names.command_topic(), COMMAND_CHANNEL)?)
            }
        })
    }

    fn send(&mut self, message: &Upstream<'_>) {
        let mut buf = Vec::new();
        if wire::encode_vec(message, &mut buf).is_err() {
            return;
        }
        let sent = match self {
            Control::Iceoryx(b) => b.0.send(&buf),
            Control::Zenoh(out) => out.send(&buf),
        };
        if let Err(e) = sent {
            tracing::error!(error = %e, "cannot reach the world");
        }
    }
}
