//! `bismarc bench`: what a tick costs. The raw iceoryx2 fan-out round trip is
//! the floor; the lockstep of a world and three no-op rover processes over
//! iceoryx2 should stay close to it; the in-process twin and zenoh are
//! measured beside them, all in the same run on the same machine.

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use iceoryx2::prelude::*;

use lander::fleet::{spawn_fleet, FleetSpawn, WORLD_SUMMARY_FILE};
use lander::supervisor::{stop_all, Supervised};
use protocol::config::MissionConfig;
use protocol::lockstep::Participant;
use protocol::names::{new_mission_id, MissionNames, Role};
use protocol::report::WorldSummary;
use protocol::transport::iceoryx;
use rover::Noop;
use world::shell::ShellOptions;
use world::{World, WorldOptions};

use crate::cli::{BenchArgs, BenchEchoArgs};

const REPLY_BYTES: usize = 64;
const ROVERS: usize = 3;

pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    iceoryx::cleanup_dead_nodes();
    let progress = |what: &str| {
        if !args.json {
            eprintln!("bench: {what}…");
        }
    };
    let frame = args.frame_bytes.max(2);
    if args.only.as_deref() == Some("render") {
        progress("stereo rendering and the goal camera on the default terrain");
        let (stereo_render_us, goal_render_us) = render_costs()?;
        if args.json {
            let out = serde_json::json!({
                "stereo_render_us": round2(stereo_render_us),
                "goal_render_us": round2(goal_render_us),
            });
            println!("{out}");
        } else {
            println!("stereo pair render (2 × 256 × 128), default terrain: {stereo_render_us:.1} µs (goal ≤ 200); goal camera {goal_render_us:.1} µs");
        }
        return Ok(());
    }
    if args.only.as_deref() == Some("perception") {
        progress("perception step (wavelet + FSOFM recall) and memcpy bandwidth");
        let perception = crate::train::perception_bench::measure(200)?;
        let mut out = serde_json::json!({});
        perception_figures(&mut out, &perception);
        if args.json {
            println!("{out}");
        } else {
            print_perception(&perception);
        }
        return Ok(());
    }
    // The CPU-bound figures first, while this process has no transport threads of its own (the
    // zenoh lockstep leaves a runtime behind that shares the cores with what is measured next).
    progress("stereo rendering and the world's step on the default terrain");
    let (stereo_render_us, goal_render_us) = render_costs()?;
    let world_step_us = world_step_cost()?;
    progress("perception step (wavelet + FSOFM recall) and memcpy bandwidth");
    let perception = crate::train::perception_bench::measure(200)?;
    // The host's noise is larger than the effect measured: alternate the two
    // measurements the ratio compares, and take the median of each.
    let (mut fanouts, mut fanout_medians, mut multis) = (Vec::new(), Vec::new(), Vec::new());
    for round in 1..=ROUNDS {
        progress(&format!("round {round}/{ROUNDS}: raw iceoryx2 fan-out, then the multi-process lockstep"));
        let (mean, median) = fanout(args.round_trips / ROUNDS, frame)?;
        fanouts.push(mean);
        fanout_medians.push(median);
        multis.push(lockstep_processes(args.ticks / ROUNDS, "iceoryx2", frame)?);
    }
    let (fanout_mean, fanout_median, multi) = (median(&mut fanouts), median(&mut fanout_medians), median(&mut multis));
    progress("lockstep, in-process");
    let inproc = lockstep_in_process(args.ticks, frame, false)?;
    let direct = lockstep_in_process(args.ticks, frame, true)?;
    progress("lockstep, multi-process, zenoh");
    let zenoh = lockstep_processes(args.ticks / 4, "zenoh", frame)?;
    iceoryx::cleanup_dead_nodes();
    iceoryx::release_domain_if_idle();

    let mut out = serde_json::json!({
        "stereo_render_us": round2(stereo_render_us),
        "goal_render_us": round2(goal_render_us),
        "world_step_us": round2(world_step_us),
        "ipc_fanout_roundtrip_us": round2(fanout_mean),
        "ipc_fanout_roundtrip_us_median": round2(fanout_median),
        "lockstep_tick_us_multiprocess": round2(multi),
        "lockstep_tick_us_inprocess": round2(inproc),
        "lockstep_tick_us_direct": round2(direct),
        "lockstep_tick_us_zenoh": round2(zenoh),
        "ratio_multiprocess_to_fanout": round2(multi / fanout_mean),
        "ratio_inprocess_to_multiprocess": round2(inproc / multi),
        "ratio_zenoh_to_multiprocess": round2(zenoh / multi),
        "frame_bytes": frame,
        "rovers": ROVERS,
        "ticks": args.ticks,
        "round_trips": args.round_trips,
    });
    perception_figures(&mut out, &perception);
    if args.json {
        println!("{out}");
    } else {
        println!("raw iceoryx2 fan-out (1 → {ROVERS} × {frame} B, {REPLY_BYTES} B back): {fanout_mean:.1} µs mean, {fanout_median:.1} µs median");
        println!(
            "lockstep tick, {ROVERS} rover processes, iceoryx2:   {multi:.1} µs  ({:.2} × fan-out; goal ≤ 1.5)",
            multi / fanout_mean
        );
        println!("lockstep tick, in-process twin:                  {inproc:.1} µs");
        println!("lockstep tick, in-process on one thread:         {direct:.1} µs  (campaign missions)");
        println!(
            "lockstep tick, {ROVERS} rover processes, zenoh:      {zenoh:.1} µs  ({:.1} × iceoryx2)",
            zenoh / multi
        );
        println!("stereo pair render (2 × 256 × 128), default terrain: {stereo_render_us:.1} µs (goal ≤ 200); goal camera {goal_render_us:.1} µs");
        println!("world step, {ROVERS} rovers, no rendering: {world_step_us:.2} µs");
        print_perception(&perception);
    }
    Ok(())
}

fn perception_figures(out: &mut serde_json::Value, perception: &crate::train::perception_bench::PerceptionCost) {
    out["perception_step_us"] = serde_json::json!(round2(perception.perception_step_us));
    out["wavelet_us"] = serde_json::json!(round2(perception.wavelet_us));
    out["fsofm_recall_us"] = serde_json::json!(round2(perception.recall_us));
    out["memory_floor_us"] = serde_json::json!(round2(perception.memory_floor_us));
    out["memcpy_gbps"] = serde_json::json!(round2(perception.memcpy_gbps));
    out["fsofm_weight_bytes"] = serde_json::json!(perception.weight_bytes);
}

fn print_perception(p: &crate::train::perception_bench::PerceptionCost) {
    println!(
        "perception step (wavelet + FSOFM recall): {:.1} µs (wavelet {:.1}, recall {:.1}); memory floor {:.1} µs ({} B of weights at {:.1} GB/s memcpy; goal step ≤ 2 × floor)",
        p.perception_step_us, p.wavelet_us, p.recall_us, p.memory_floor_us, p.weight_bytes, p.memcpy_gbps
    );
}

/// Alternating rounds of fan-out and lockstep.
const ROUNDS: u64 = 5;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// µs of a stereo pair and of a goal image, at 40 poses spread over the default zone: the
/// median over rounds of the mean per image. Timed in this thread's CPU time, so that other
/// processes on the machine (a build, another mission) do not count; each round renders all
/// 40 poses, so every frame reads terrain the previous one did not.
fn render_costs() -> anyhow::Result<(f64, f64)> {
    let config = MissionConfig::default();
    let terrain = world::terrain::Terrain::new(&config.terrain)?;
    let size = terrain.size_m();
    let poses: Vec<(f64, f64, f64)> = (0..40)
        .map(|k| {
            let f = f64::from(k);
            (size * (0.2 + 0.6 * (f * 0.37).fract()), size * (0.2 + 0.6 * (f * 0.61).fract()), f * 0.7)
        })
        .collect();
    let mut rocks = Vec::new();
    let scenes: Vec<_> =
        poses.iter().map(|&(x, y, h)| world::view::WorldScene::around(&terrain, x, y, h, &[], &mut rocks)).collect();
    let mut stereo_r = world::sensors::Renderer::new(world::sensors::CameraModel::stereo());
    let mut goal_r = world::sensors::Renderer::new(world::sensors::CameraModel::goal());
    let mut out = vec![0u8; 2 * world::sensors::CameraModel::stereo().image_len()];
    let mut gout = vec![0u8; world::sensors::CameraModel::goal().image_len()];
    let cpu = || crate::campaign::runner::thread_cpu_s().context("this thread's CPU clock");
    let (mut stereo, mut goal) = (Vec::new(), Vec::new());
    // Round 0 warms the rock tiles and the buffers (a mission renders where it already was).
    for round in 0..=15 {
        let t0 = cpu()?;
        for (scene, &(x, y, h)) in scenes.iter().zip(&poses) {
            stereo_r.render_stereo(scene, x, y, h, &mut out);
        }
        let t1 = cpu()?;
        for (scene, &(x, y, h)) in scenes.iter().zip(&poses) {
            goal_r.render_mono(scene, x, y, h, &mut gout);
        }
        let t2 = cpu()?;
        if round > 0 {
            stereo.push((t1 - t0) * 1e6 / poses.len() as f64);
            goal.push((t2 - t1) * 1e6 / poses.len() as f64);
        }
    }
    Ok((median(&mut stereo), median(&mut goal)))
}

/// Mean µs of one world step of three driving rovers (no cameras, no IPC).
fn world_step_cost() -> anyhow::Result<f64> {
    let config = bench_config();
    let participants = rover_participants(&config);
    let mut world = World::new(&config, participants, WorldOptions { seed: 1, ..WorldOptions::default() })?;
    let ticks = 20_000u64;
    let t0 = Instant::now();
    for _ in 0..ticks {
        for p in 0..ROVERS as u8 {
            let command = protocol::wire::Command {
                tick: world.tick(),
                participant: p,
                drive: protocol::wire::DriveCommand { speed_mps: 0.3, turn_rate_radps: 0.05 },
                ..protocol::wire::Command::default()
            };
            world.stage(p, &command);
        }
        world.advance();
        world.next_tick();
    }
    Ok(t0.elapsed().as_secs_f64() * 1e6 / ticks as f64)
}

fn round2(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

fn bench_config() -> MissionConfig {
    let mut c = MissionConfig::default();
    c.fleet.scouts = 1;
    c.fleet.retrievals = (ROVERS - 1) as u32;
    c
}

fn rover_participants(config: &MissionConfig) -> Vec<protocol::config::ParticipantSpec> {
    config.participants().into_iter().filter(|p| p.role != Role::Lander).collect()
}

/// A scratch run folder, removed on drop.
struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// World + rover processes with no-op brains; µs per tick.
fn lockstep_processes(ticks: u64, transport: &str, frame_bytes: usize) -> anyhow::Result<f64> {
    let config = bench_config();
    let mission_id = new_mission_id(0);
    let dir = Scratch(std::env::temp_dir().join(format!("bismarc-bench-{mission_id}")));
    crate::run::prepare_run_dir(&dir.0, &config)?;
    let common = vec![
        "--run-dir".to_owned(),
        dir.0.display().to_string(),
        "--mission-id".to_owned(),
        mission_id.clone(),
        "--transport".to_owned(),
        transport.to_owned(),
    ];
    let world_args = vec![
        "--bench-ticks".to_owned(),
        ticks.to_string(),
        "--bench-payload".to_owned(),
        frame_bytes.to_string(),
        "--no-station".to_owned(),
    ];
    let logs = dir.0.join("logs");
    let bin_dir = crate::run::bin_dir();
    let spawn = FleetSpawn {
        bin_dir: &bin_dir,
        common_args: &common,
        world_args: &world_args,
        rover_args: &["--noop".to_owned()],
        logs: &logs,
    };
    let mut children: Vec<Supervised> = Vec::new();
    let never = AtomicBool::new(false);
    let result = spawn_fleet(&spawn, &rover_participants(&config), &mut children, &never).and_then(|_| {
        let deadline = Instant::now() + Duration::from_secs(300);
        while children.first_mut().is_some_and(|w| {
            w.poll();
            w.alive()
        }) {
            if Instant::now() > deadline {
                bail!("the bench world did not finish in 300 s");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let text = std::fs::read_to_string(dir.0.join(WORLD_SUMMARY_FILE))
            .with_context(|| format!("the bench world wrote no summary; see {}", logs.display()))?;
        let summary: WorldSummary = serde_json::from_str(&text)?;
        Ok(summary.lockstep_wall_seconds * 1e6 / summary.ticks as f64)
    });
    stop_all(&mut children, Duration::from_secs(2));
    iceoryx::cleanup_dead_nodes();
    result
}

/// The same lockstep in one process, over the memory transport (a thread per participant) or,
/// `direct`, on one thread (as campaign missions run); µs per tick.
fn lockstep_in_process(ticks: u64, frame_bytes: usize, direct: bool) -> anyhow::Result<f64> {
    let config = bench_config();
    let participants = rover_participants(&config);
    let options = WorldOptions {
        seed: 0,
        mirror: false,
        bench_payload_bytes: frame_bytes,
        bench_ticks: Some(ticks),
        faults: Vec::new(),
    };
    let world = World::new(&config, participants.clone(), options)?;
    let mut brains: Vec<(u8, String, Box<dyn Participant + Send>)> = participants
        .iter()
        .enumerate()
        .map(|(i, p)| (i as u8, p.name.clone(), Box::new(Noop { index: i as u8 }) as Box<dyn Participant + Send>))
        .collect();
    let shell =
        ShellOptions { pace: None, hang_timeout: Duration::from_secs(10), startup_timeout: Duration::from_secs(10) };
    let names = MissionNames::new(&new_mission_id(0));
    let shutdown = Arc::new(AtomicBool::new(false));
    let (_, stats) = if direct {
        crate::twin::run_direct(&names, world, &mut brains, &shell, &mut std::io::sink(), &shutdown)?
    } else {
        crate::twin::run_threads(&names, world, brains, &shell, &mut std::io::sink(), &shutdown)?
    };
    Ok(stats.lockstep_wall.as_secs_f64() * 1e6 / stats.ticks as f64)
}

/// Raw iceoryx2: one publisher, one 64 KiB sample to three subscriber
/// processes, each answers 64 B on one reply service; event-driven waits.
/// Returns (mean, median) µs per round trip.
fn fanout(round_trips: u64, frame_bytes: usize) -> anyhow::Result<(f64, f64)> {
    let prefix = format!("bismarc/bench-{}", new_mission_id(0));
    let node = node()?;
    let (frame, frame_event, reply, reply_event) = fanout_services(&node, &prefix)?;
    let publisher = frame.publisher_builder().initial_max_slice_len(frame_bytes).create().map_err(dbg_err)?;
    let notifier = frame_event.notifier_builder().create().map_err(dbg_err)?;
    let subscriber = reply.subscriber_builder().create().map_err(dbg_err)?;
    let listener = reply_event.listener_builder().create().map_err(dbg_err)?;

    let exe = std::env::current_exe()?;
    let mut echoes: Vec<Child> = (0..ROVERS)
        .map(|_| Command::new(&exe).args(["bench-echo", "--service", &prefix]).stdin(Stdio::null()).spawn())
        .collect::<Result<_, _>>()?;
    let result = (|| {
        let deadline = Instant::now() + Duration::from_secs(20);
        while frame.dynamic_config().number_of_subscribers() < ROVERS
            || reply.dynamic_config().number_of_publishers() < ROVERS
        {
            if Instant::now() > deadline {
                bail!("the echo processes did not connect in 20 s");
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        std::thread::sleep(Duration::from_millis(200));
        let payload = vec![0xa5u8; frame_bytes];
        let warmup = (round_trips / 10).max(10);
        let mut samples = Vec::with_capacity(round_trips as usize);
        for i in 0..warmup + round_trips {
            let t0 = Instant::now();
            let sample = publisher.loan_slice_uninit(frame_bytes).map_err(dbg_err)?;
            sample.write_from_slice(&payload).send().map_err(dbg_err)?;
            notifier.notify().map_err(dbg_err)?;
            let mut got = 0;
            while got < ROVERS {
                while let Some(_s) = subscriber.receive().map_err(dbg_err)? {
                    got += 1;
                }
                if got < ROVERS {
                    // A wake-up may come without a sample (or early): only the clock decides.
                    listener.timed_wait(|_| {}, Duration::from_millis(100)).map_err(dbg_err)?;
                    if t0.elapsed() > Duration::from_secs(5) {
                        bail!("an echo process stopped answering (round trip {i}, {got} of {ROVERS} answers)");
                    }
                }
            }
            if i >= warmup {
                samples.push(t0.elapsed().as_secs_f64() * 1e6);
            }
        }
        // A one-byte frame tells the echoes to leave.
        let sample = publisher.loan_slice_uninit(1).map_err(dbg_err)?;
        sample.write_from_slice(&[0]).send().map_err(dbg_err)?;
        notifier.notify().map_err(dbg_err)?;
        let mean = samples.iter().sum::<f64>() / samples.len() as f64;
        samples.sort_by(f64::total_cmp);
        Ok((mean, samples[samples.len() / 2]))
    })();
    for e in &mut echoes {
        let deadline = Instant::now() + Duration::from_secs(3);
        while e.try_wait().ok().flatten().is_none() && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(10));
        }
        let _ = e.kill();
        let _ = e.wait();
    }
    result
}

type Services = (
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, [u8], ()>,
    iceoryx2::service::port_factory::event::PortFactory<ipc::Service>,
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, [u8], ()>,
    iceoryx2::service::port_factory::event::PortFactory<ipc::Service>,
);

fn dbg_err(e: impl std::fmt::Debug) -> anyhow::Error {
    anyhow::anyhow!("iceoryx2: {e:?}")
}

fn node() -> anyhow::Result<Node<ipc::Service>> {
    set_log_level_from_env_or(LogLevel::Error);
    NodeBuilder::new().signal_handling_mode(SignalHandlingMode::Disabled).create::<ipc::Service>().map_err(dbg_err)
}

fn fanout_services(node: &Node<ipc::Service>, prefix: &str) -> anyhow::Result<Services> {
    let name = |s: &str| ServiceName::new(&format!("{prefix}/{s}")).map_err(dbg_err);
    let frame = node
        .service_builder(&name("frame")?)
        .publish_subscribe::<[u8]>()
        .max_subscribers(ROVERS)
        .max_publishers(1)
        .subscriber_max_buffer_size(8)
        .open_or_create()
        .map_err(dbg_err)?;
    let frame_event = node
        .service_builder(&name("frame/event")?)
        .event()
        .max_listeners(ROVERS)
        .max_notifiers(1)
        .open_or_create()
        .map_err(dbg_err)?;
    let reply = node
        .service_builder(&name("reply")?)
        .publish_subscribe::<[u8]>()
        .max_subscribers(1)
        .max_publishers(ROVERS)
        .subscriber_max_buffer_size(8)
        .open_or_create()
        .map_err(dbg_err)?;
    let reply_event = node
        .service_builder(&name("reply/event")?)
        .event()
        .max_listeners(1)
        .max_notifiers(ROVERS)
        .open_or_create()
        .map_err(dbg_err)?;
    Ok((frame, frame_event, reply, reply_event))
}

/// One subscriber process of the fan-out bench.
pub fn echo(args: &BenchEchoArgs) -> anyhow::Result<()> {
    let node = node()?;
    let (frame, frame_event, reply, reply_event) = fanout_services(&node, &args.service)?;
    let subscriber = frame.subscriber_builder().create().map_err(dbg_err)?;
    let listener = frame_event.listener_builder().create().map_err(dbg_err)?;
    let publisher = reply.publisher_builder().initial_max_slice_len(REPLY_BYTES).create().map_err(dbg_err)?;
    let notifier = reply_event.notifier_builder().create().map_err(dbg_err)?;
    let answer = [0u8; REPLY_BYTES];
    let mut last_frame = Instant::now();
    loop {
        listener.timed_wait(|_| {}, Duration::from_millis(100)).map_err(dbg_err)?;
        if last_frame.elapsed() > Duration::from_secs(10) {
            return Ok(());
        }
        while let Some(sample) = subscriber.receive().map_err(dbg_err)? {
            last_frame = Instant::now();
            if sample.payload().len() == 1 {
                return Ok(());
            }
            let out = publisher.loan_slice_uninit(REPLY_BYTES).map_err(dbg_err)?;
            out.write_from_slice(&answer).send().map_err(dbg_err)?;
            notifier.notify().map_err(dbg_err)?;
        }
    }
}
