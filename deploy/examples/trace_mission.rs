//! Diagnostic: one mission stepped synchronously in one thread (no transport),
//! printing every rover's position, speed and blocked state every so often.
//!
//! cargo run --release -p bismarc-deploy --example trace_mission -- SEED MAX_SIM FAULT... [--every S]

use std::fmt::Write as _;

use lander::station::Station;
use protocol::config::MissionConfig;
use protocol::lockstep::Participant;
use protocol::names::Role;
use rover::Controller;
use world::{World, WorldOptions};

fn main() -> anyhow::Result<()> {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let seed: u64 = args.first().map_or(Ok(21), |s| s.parse())?;
    let max = args.get(1).cloned().unwrap_or_else(|| "8h".to_owned());
    let mut every_s = 600.0;
    let mut faults = Vec::new();
    let mut config_file: Option<String> = None;
    let mut i = 2;
    while i < args.len() {
        match args[i].as_str() {
            "--every" => {
                every_s = args[i + 1].parse()?;
                i += 1;
            }
            "--config" => {
                config_file = Some(args[i + 1].clone());
                i += 1;
            }
            f => faults.push(f.parse::<protocol::fault::Fault>().map_err(|e| anyhow::anyhow!("{e}"))?),
        }
        i += 1;
    }
    let mut config = match config_file {
        Some(f) => MissionConfig::from_toml(&std::fs::read_to_string(&f)?, &f)?,
        None => MissionConfig::from_toml(include_str!("../fleets/paper.toml"), "paper.toml")?,
    };
    config.mission.max_sim_time = max;
    if let Ok(p) = std::env::var("PERIOD") {
        config.brain.perception_period_s = p.parse()?;
    }
    if std::env::var("VISION").is_ok() {
        config.brain.vision_steering = true;
    }
    let participants = config.participants();
    let mut world = World::new(
        &config,
        participants.clone(),
        WorldOptions { seed, faults: faults.clone(), ..WorldOptions::default() },
    )?;
    let model = rover::model_for(&config.brain)?;
    let mut brains: Vec<Box<dyn Participant>> = participants
        .iter()
        .enumerate()
        .map(|(i, p)| -> Box<dyn Participant> {
            match p.role {
                Role::Lander => Box::new(Station::new(i as u8, participants.clone()).with_faults(&faults)),
                role => Box::new(Controller::with_brain(i as u8, role, model.clone(), &config.brain, seed)),
            }
        })
        .collect();
    let every = (every_s * 10.0) as u64;
    // Per rover: ticks fast, rocky crawl, turning crawl, blocked, still.
    let mut classes = vec![[0u64; 5]; participants.len()];
    let t0 = std::time::Instant::now();
    let mut day = false;
    loop {
        let t = world.tick();
        if world.may_skip_tick() {
            world.stage_asleep();
        } else {
            for p in 0..brains.len() as u8 {
                if !world.in_lockstep(p) {
                    continue;
                }
                let command = {
                    let tick = world.tick_for(p);
                    brains[usize::from(p)].step(&tick)
                };
                if t % every == 0 {
                    println!("cmd p{p} {:?} want {}", command.drive, command.want_images);
                }
                world.stage(p, &command);
            }
        }
        for e in world.advance() {
            let line = serde_json::to_string(e)?;
            day = (day || line.contains("\"sunrise\"")) && !line.contains("\"sunset\"");
            if !line.contains("cache_placed") {
                println!("{line}");
            }
        }
        if day {
            for (k, (_, body)) in world.paths().enumerate() {
                let v = body.speed_mps;
                let c = if body.blocked_ticks > 0 {
                    3
                } else if v > 0.1 {
                    0
                } else if v > 0.015 && v < 0.025 {
                    1
                } else if v > 0.0 {
                    2
                } else {
                    4
                };
                classes[k][c] += 1;
            }
        }
        if t % every == 0 {
            let mut s = format!("t={:.2}h", t as f64 / 36000.0);
            for p in 0..3u8 {
                let f = world.tick_for(p).sensors;
                let _ = write!(s, " bat{:.2}/{:.0}C", f.battery, f.internal_temp_c);
            }
            for (spec, body) in world.paths() {
                let _ = write!(
                    s,
                    " | {} ({:.1},{:.1}) h{:.0} v{:.2} d{:.0} b{}",
                    spec.name,
                    body.x_m,
                    body.y_m,
                    body.heading_rad.to_degrees(),
                    body.speed_mps,
                    body.distance_m,
                    body.blocked_ticks
                );
            }
            println!("{s}");
        }
        if world.ended().is_some() {
            break;
        }
        world.next_tick();
    }
    eprintln!("wall {:.1} s", t0.elapsed().as_secs_f64());
    for (k, (spec, _)) in world.paths().enumerate() {
        eprintln!("{}: fast/rocky/slow/blocked/still ticks {:?}", spec.name, classes[k]);
    }
    Ok(())
}
