//! `bismarc`: spawn a rover fleet on localhost, run its in-process twin, measure.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;

mod bench;
mod campaign;
mod cli;
mod codec_bench;
mod ffh_cmd;
mod fleet_config;
mod run;
mod summary;
mod sweep;
mod terrain_cmd;
mod train;
mod twin;
mod view_cmd;

use cli::{Cli, Command, RunArgs};

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Run(args) => run_command(&args),
        Command::Terrain(args) => terrain_cmd::run(&args),
        Command::View(args) => view_cmd::run(&args),
        Command::Ffh(args) => ffh_cmd::run(&args),
        Command::Campaign(args) => campaign::main(&args),
        Command::Bench(args) => match bench::run(&args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("bismarc bench: {e:#}");
                ExitCode::FAILURE
            }
        },
        Command::Train(args) => train::run(&args),
        Command::SweepVector(args) => sweep::run(&args),
        Command::CodecBench(args) => codec_bench::run(&args),
        Command::BenchEcho(args) => match bench::echo(&args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("bismarc bench-echo: {e:#}");
                ExitCode::FAILURE
            }
        },
    }
}

fn run_command(args: &RunArgs) -> ExitCode {
    let config = match fleet_config::load(args) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("bismarc: {e}");
            return ExitCode::from(2);
        }
    };
    // The model too: a truncated or foreign one is exit 2 naming the file, not five rovers that fail.
    if let Err(e) = rover::model_for(&config.brain) {
        eprintln!("bismarc: {e}");
        return ExitCode::from(2);
    }
    // A DEM is read here once, so a bad one is bad input named up front, not a world that fails to start.
    if config.terrain.dem.is_some() {
        if let Err(e) = world::terrain::Terrain::new(&config.terrain) {
            eprintln!("bismarc: {e}");
            return ExitCode::from(2);
        }
    }
    let participants = config.participants();
    for f in args.all_faults() {
        if f.resolve(&participants).is_none_or(|p| participants[usize::from(p)].role == protocol::names::Role::Lander) {
            let names: Vec<&str> = participants
                .iter()
                .filter(|p| p.role != protocol::names::Role::Lander)
                .map(|p| p.name.as_str())
                .collect();
            eprintln!("bismarc: fault `{f}`: no rover `{}` in this fleet (rovers: {})", f.target, names.join(", "));
            return ExitCode::from(2);
        }
    }
    let mission_id = protocol::names::new_mission_id(args.seed);
    let run_dir = args.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(&mission_id));
    let result = if args.in_process {
        twin::run_in_process(args.seed, args.pace, &args.all_faults(), &config, &mission_id, &run_dir).map(|r| {
            let interrupted = r.outcome == protocol::event::Outcome::Interrupted;
            run::Finished { report: r, interrupted }
        })
    } else {
        run::run_processes(args, &config, &mission_id, &run_dir)
    };
    match result {
        Ok(finished) => {
            print!("{}", summary::render(&finished.report, &run_dir));
            if finished.interrupted {
                ExitCode::from(130)
            } else {
                ExitCode::SUCCESS
            }
        }
        Err(e) => {
            eprintln!("bismarc: {e:#}");
            ExitCode::FAILURE
        }
    }
}
