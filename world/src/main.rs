//! `bismarc-world`: the world process, time master of the lockstep.

use std::io::Write;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context;
use clap::Parser;
use zenoh::Wait;

use protocol::config::MissionConfig;
use protocol::process::{shutdown_flag, CommonArgs, TransportArg};
use protocol::transport::iceoryx::IceoryxTransport;
use protocol::transport::zenoh::{self as zt, ZenohTransport};
use world::mirror::ZenohMirror;
use world::shell::{run_world, FrameMirror, ShellOptions};
use world::{World, WorldOptions};

/// The world: terrain, sensors, physics, clock and radio ether of one mission.
#[derive(Debug, Parser)]
#[command(name = "bismarc-world", version)]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// Mission seed: starts, cache sites, sensor noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Simulated seconds per wall second (default: as fast as possible).
    #[arg(long)]
    pace: Option<f64>,
    /// Bench: end after this many ticks.
    #[arg(long, hide = true)]
    bench_ticks: Option<u64>,
    /// Bench: attach this many bytes of stereo payload to every tick.
    #[arg(long, hide = true, default_value_t = 0)]
    bench_payload: usize,
    /// Bench: no lander station in the lockstep.
    #[arg(long, hide = true)]
    no_station: bool,
    /// Hold tick 0 until this many outside zenoh sessions subscribe to the radio mirror; then mirror losslessly.
    #[arg(long, default_value_t = 0)]
    wait_subscribers: usize,
    /// Injected fault KIND:NAME@TIME[..TIME] (repeatable); the world does `cut` and `flood`.
    #[arg(long = "fault")]
    faults: Vec<protocol::fault::Fault>,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let config = match args.common.start("bismarc-world", "world") {
        Ok(c) => c,
        Err(code) => return code,
    };
    let span = tracing::info_span!("world", mission = %args.common.mission_id, rover = "world", role = "world");
    let _enter = span.enter();
    match shutdown_flag().map_err(anyhow::Error::from).and_then(|s| run(&args, &config, &s)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!(error = format!("{e:#}"), "world failed");
            eprintln!("bismarc-world: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args, config: &MissionConfig, shutdown: &Arc<AtomicBool>) -> anyhow::Result<()> {
    let names = args.common.names();
    let run_dir = &args.common.run_dir;
    let session = zt::open_session(&["tcp/127.0.0.1:0".to_owned()], &args.common.zenoh_connect)
        .context("cannot open the world's zenoh session")?;
    let _token = session.liveliness().declare_token(names.alive_key("world")).wait().ok();
    // The lander waits for this line before it starts the rovers.
    println!("READY {}", serde_json::to_string(&zt::locators(&session))?);
    std::io::stdout().flush()?;

    let mut participants = config.participants();
    if args.no_station {
        participants.retain(|p| p.role != protocol::names::Role::Lander);
    }
    let senders: Vec<String> = participants.iter().map(|p| p.name.clone()).collect();
    let options = WorldOptions {
        seed: args.seed,
        mirror: args.bench_ticks.is_none(),
        bench_payload_bytes: args.bench_payload,
        bench_ticks: args.bench_ticks,
        faults: args.faults.clone(),
    };
    let mut world = World::new(config, participants, options)?;
    let mut mirror =
        ZenohMirror::new(&session, &names, &senders, args.wait_subscribers > 0).map_err(|e| anyhow::anyhow!("{e}"))?;
    if args.wait_subscribers > 0 {
        // The fleet's own sessions: the lander and every rover connect to the world.
        let fleet = senders.len();
        let deadline_note = "see zenoh.json in the run folder for where to connect";
        tracing::info!(wanted = args.wait_subscribers, "{deadline_note}");
        if !world::mirror::wait_for_observers(&session, &mirror, args.wait_subscribers, fleet, shutdown) {
            tracing::warn!("stopped while waiting for observers");
        }
    }
    let events_path = run_dir.join("events.jsonl");
    let mut events = std::io::BufWriter::new(
        std::fs::File::create(&events_path).with_context(|| format!("cannot create {}", events_path.display()))?,
    );
    let shell = ShellOptions {
        pace: args.pace,
        hang_timeout: Duration::from_secs_f64(config.supervision.hang_timeout_s),
        startup_timeout: Duration::from_secs(60),
    };
    let mirror_ref: Option<&mut dyn FrameMirror> = if args.bench_ticks.is_none() { Some(&mut mirror) } else { None };
    let stats = match args.common.transport {
        TransportArg::Iceoryx2 => {
            let t = IceoryxTransport::new("world")?;
            run_world(&t, &names, &mut world, &shell, &mut events, mirror_ref, shutdown)?
        }
        TransportArg::Zenoh => {
            let t = ZenohTransport::new(session.clone());
            run_world(&t, &names, &mut world, &shell, &mut events, mirror_ref, shutdown)?
        }
    };
    let summary = world.summary(stats.lockstep_wall.as_secs_f64());
    let text = serde_json::to_vec_pretty(&summary)?;
    std::fs::write(run_dir.join("world.json.tmp"), text)?;
    std::fs::rename(run_dir.join("world.json.tmp"), run_dir.join("world.json"))?;
    if args.bench_ticks.is_none() {
        let file = std::fs::File::create(run_dir.join("map.png"))?;
        world::map::write_map_png(&world, 768, std::io::BufWriter::new(file))?;
        std::fs::write(run_dir.join("paths.json"), world::map::paths_json(&world).to_string())?;
        let file = std::fs::File::create(run_dir.join("bandwidth.png"))?;
        world::bandwidth::write_bandwidth_png(&world, config.radio.bit_rate_bps, std::io::BufWriter::new(file))?;
    }
    tracing::info!(
        ticks = stats.ticks,
        wall_s = stats.lockstep_wall.as_secs_f64(),
        rejected = stats.rejected,
        "world done"
    );
    Ok(())
}
