//! `bismarc-rover`: one rover process (scout or retrieval).

use std::process::ExitCode;
use std::time::Duration;

use anyhow::Context;
use clap::Parser;
use zenoh::Wait;

use protocol::config::OnRoverDeath;
use protocol::lockstep::{run_participant, Exit, Participant};
use protocol::names::Role;
use protocol::process::{shutdown_flag, CommonArgs, TransportArg};
use protocol::transport::iceoryx::IceoryxTransport;
use protocol::transport::zenoh::{self as zt, ZenohTransport};
use rover::checkpoint::{BrainSpec, CheckpointStore, Resumable};
use rover::{Controller, Noop};

/// A rover: runs its brain in the lockstep and talks to the others over the radio.
#[derive(Debug, Parser)]
#[command(name = "bismarc-rover", version)]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// Process name: scout, retrieval-1, …
    #[arg(long)]
    name: String,
    /// Lockstep index (the fleet's order: scouts, retrieval rovers, lander).
    #[arg(long)]
    index: u8,
    #[arg(long, value_parser = ["scout", "retrieval"])]
    role: String,
    /// Mission seed: the brain's own draws (explore legs) follow it.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// A restart of a rover whose process died: it carries on from its last
    /// checkpoint (`<run-dir>/checkpoints/`) when the world takes it back.
    #[arg(long)]
    resume: bool,
    /// Bench: answer every tick with an empty command.
    #[arg(long, hide = true)]
    noop: bool,
}

/// How long the world may say nothing before the rover gives up on it.
const WORLD_SILENCE: Duration = Duration::from_secs(60);

fn main() -> ExitCode {
    let args = Args::parse();
    let config = match args.common.start("bismarc-rover", &args.name) {
        Ok(c) => c,
        Err(code) => return code,
    };
    let model = match rover::model_for(&config.brain) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("bismarc-rover: {e}");
            return ExitCode::from(2);
        }
    };
    let span = tracing::info_span!("rover", mission = %args.common.mission_id, rover = %args.name, role = %args.role);
    let _enter = span.enter();
    let restart = config.fleet.on_rover_death == OnRoverDeath::Restart;
    if args.resume && !restart {
        eprintln!("bismarc-rover: --resume needs `fleet.on_rover_death = \"restart\"` in the mission's config");
        return ExitCode::from(2);
    }
    if args.resume {
        tracing::warn!("restarted: waiting for the world to take this rover back");
    }
    let controller = Controller::with_brain(args.index, role_of(&args.role), model.clone(), &config.brain, args.seed);
    let brain: Box<dyn Participant> = if args.noop {
        Box::new(Noop { index: args.index })
    } else if restart {
        let store = CheckpointStore::new(CheckpointStore::dir_in(&args.common.run_dir), &args.name);
        let spec = BrainSpec { model, brain: config.brain.clone(), seed: args.seed };
        let period = config.fleet.checkpoint_period_ticks();
        Box::new(Resumable::new(controller, args.index, spec, store, period, &args.name))
    } else {
        Box::new(controller)
    };
    match run(&args, brain) {
        Ok(exit) => {
            tracing::info!(?exit, "left the lockstep");
            ExitCode::SUCCESS
        }
        Err(e) => {
            tracing::error!(error = format!("{e:#}"), "rover failed");
            eprintln!("bismarc-rover {}: {e:#}", args.name);
            ExitCode::FAILURE
        }
    }
}

fn role_of(role: &str) -> Role {
    if role == "scout" {
        Role::Scout
    } else {
        Role::Retrieval
    }
}

fn run(args: &Args, mut brain: Box<dyn Participant>) -> anyhow::Result<Exit> {
    let shutdown = shutdown_flag()?;
    let names = args.common.names();
    let session = zt::open_session(&[], &args.common.zenoh_connect).context("cannot open the rover's zenoh session")?;
    let _token = session.liveliness().declare_token(names.alive_key(&args.name)).wait().ok();
    let brain = brain.as_mut();
    Ok(match args.common.transport {
        TransportArg::Iceoryx2 => {
            let t = IceoryxTransport::new(&args.name)?;
            run_participant(&t, &names, args.index, &args.name, brain, &shutdown, WORLD_SILENCE)?
        }
        TransportArg::Zenoh => {
            let t = ZenohTransport::new(session.clone());
            run_participant(&t, &names, args.index, &args.name, brain, &shutdown, WORLD_SILENCE)?
        }
    })
}
