//! The world's half of the lockstep: wait until every participant said hello,
//! then per tick send each its [`Tick`](protocol::wire::Tick), wait for every
//! command (or a death notice, or the hang limit), advance, log, repeat.
//!
//! The same function runs in the `bismarc-world` process (iceoryx2 or zenoh)
//! and in the in-process twin (memory), which is why their event logs match.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use protocol::event::{DeathCause, Outcome};
use protocol::lockstep::{COMMAND_CHANNEL, POLL, TICK_CHANNEL};
use protocol::names::MissionNames;
use protocol::transport::{Inbox, Outbox, Transport, TransportError};
use protocol::wire::{self, Downstream, Upstream, WireError};

use crate::ether::AirFrame;
use crate::world::World;

/// Where the frames the world carries are mirrored (zenoh in the process shell).
pub trait FrameMirror {
    fn publish(&mut self, sender: &str, frame: &AirFrame);
}

#[derive(Debug, Clone)]
pub struct ShellOptions {
    /// Simulated seconds per wall second; `None` runs as fast as the CPUs allow.
    pub pace: Option<f64>,
    /// No command within this wall time ⇒ the participant is `hung`.
    pub hang_timeout: Duration,
    /// Every participant must say hello within this wall time.
    pub startup_timeout: Duration,
}

#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    #[error(transparent)]
    Transport(#[from] TransportError),
    #[error("cannot encode a tick: {0}")]
    Encode(WireError),
    #[error("cannot write the event log: {0}")]
    Events(#[from] std::io::Error),
    #[error("participants {missing:?} did not say hello within {timeout:?}")]
    Startup { missing: Vec<String>, timeout: Duration },
}

/// Figures of one run of the lockstep.
#[derive(Debug, Clone, Copy, Default)]
pub struct RunStats {
    pub ticks: u64,
    pub lockstep_wall: Duration,
    pub rejected: u64,
    /// Night ticks the world stepped without the participants (the clock jump).
    pub night_ticks_skipped: u64,
}

/// Runs the lockstep until the mission ends, the lander says stop, or `shutdown` is set.
pub fn run_world<T: Transport>(
    transport: &T,
    names: &MissionNames,
    world: &mut World,
    options: &ShellOptions,
    events_out: &mut dyn Write,
    mut mirror: Option<&mut dyn FrameMirror>,
    shutdown: &AtomicBool,
) -> Result<RunStats, WorldError> {
    let n = world.participants().len();
    let mut inbox = transport.inbox(&names.command_topic(), COMMAND_CHANNEL)?;
    let mut outboxes = world
        .participants()
        .iter()
        .map(|p| transport.outbox(&names.tick_topic(&p.name), TICK_CHANNEL))
        .collect::<Result<Vec<_>, _>>()?;
    let mut stats = RunStats::default();

    handshake(&mut inbox, world, options.startup_timeout, shutdown, &mut stats)?;
    tracing::info!(participants = n, "every participant is connected; tick 0");

    let started = Instant::now();
    let mut awaiting = vec![false; n];
    let mut gone: Vec<(u8, DeathCause)> = Vec::new();
    loop {
        let t = world.tick();
        let stop = if options.pace.is_none() && world.may_skip_tick() {
            // Night, quiet radio, everyone asleep: step without the round trip.
            world.stage_asleep();
            stats.night_ticks_skipped += 1;
            shutdown.load(Ordering::Relaxed)
        } else {
            exchange(&mut inbox, &mut outboxes, world, options, shutdown, &mut awaiting, &mut gone, &mut stats)?
        };
        if stop {
            world.stop(Outcome::Interrupted);
        }
        for event in world.advance() {
            serde_json::to_writer(&mut *events_out, event).map_err(std::io::Error::from)?;
            events_out.write_all(b"\n")?;
        }
        if let Some(m) = mirror.as_deref_mut() {
            for frame in world.sent_this_tick() {
                let sender = &world.participants()[usize::from(frame.sender)].name;
                m.publish(sender, frame);
            }
        }
        stats.ticks = t + 1;
        if let Some(outcome) = world.ended() {
            tracing::info!(tick = t, outcome = outcome.as_str(), "mission ended");
            break;
        }
        if let Some(pace) = options.pace {
            pace_to(started, t + 1, pace, shutdown);
        }
        world.next_tick();
    }
    stats.lockstep_wall = started.elapsed();
    let end = Downstream::End { tick: world.tick(), outcome: world.ended().unwrap_or(Outcome::Interrupted) };
    let mut buf = Vec::new();
    wire::encode_vec(&end, &mut buf).map_err(WorldError::Encode)?;
    for out in &mut outboxes {
        // Also to participants out of the lockstep: a retired thread of the
        // in-process twin leaves on it; a dead process never reads it.
        let _ = out.send(&buf);
    }
    events_out.flush()?;
    Ok(stats)
}

/// Sends tick `world.tick()` to every participant in the lockstep and stages
/// their commands (or their deaths, or the hang limit). True: stop now.
#[allow(clippy::too_many_arguments)]
fn exchange(
    inbox: &mut impl Inbox,
    outboxes: &mut [impl Outbox],
    world: &mut World,
    options: &ShellOptions,
    shutdown: &AtomicBool,
    awaiting: &mut [bool],
    gone: &mut Vec<(u8, DeathCause)>,
    stats: &mut RunStats,
) -> Result<bool, WorldError> {
    let n = awaiting.len();
    let t = world.tick();
    // Wake each rover as soon as its tick is written: it works while the next one is.
    for p in 0..n as u8 {
        awaiting[usize::from(p)] = world.in_lockstep(p);
        if world.in_lockstep(p) {
            send_tick(&mut outboxes[usize::from(p)], world, p)?;
            outboxes[usize::from(p)].wake()?;
        }
    }
    let wait_start = Instant::now();
    let mut last_resend = wait_start;
    let mut stop = false;
    while awaiting.iter().any(|a| *a) {
        if shutdown.load(Ordering::Relaxed) {
            stop = true;
            break;
        }
        inbox.recv(POLL, &mut |bytes| match wire::decode::<Upstream>(bytes) {
            Ok(Upstream::Command(c)) => {
                let p = usize::from(c.participant);
                if c.tick == t && awaiting.get(p).copied().unwrap_or(false) {
                    world.stage(c.participant, &c);
                    awaiting[p] = false;
                }
            }
            Ok(Upstream::Gone { participant, cause }) => gone.push((participant, cause)),
            Ok(Upstream::Stop) => stop = true,
            Ok(Upstream::Hello { .. }) => {}
            Err(e) => {
                stats.rejected += 1;
                tracing::warn!(tick = t, rejected = stats.rejected, error = %e, "rejected a malformed upstream message");
            }
        })?;
        for (p, cause) in gone.drain(..) {
            if usize::from(p) < n {
                tracing::warn!(tick = t, participant = %world.participants()[usize::from(p)].name, cause = cause.as_str(), "participant gone");
                world.mark_gone(p, cause);
                awaiting[usize::from(p)] = false;
            }
        }
        if stop {
            break;
        }
        // Tick 0 may have been sent before a subscriber was fully connected,
        // and a restarted rover's new process may still be starting: repeat it.
        if last_resend.elapsed() > Duration::from_millis(200) {
            for p in 0..n as u8 {
                if awaiting[usize::from(p)] && (t == 0 || world.rejoining(p)) {
                    send_tick(&mut outboxes[usize::from(p)], world, p)?;
                    outboxes[usize::from(p)].wake()?;
                }
            }
            last_resend = Instant::now();
        }
        if wait_start.elapsed() > options.hang_timeout {
            for (p, waiting) in awaiting.iter_mut().enumerate() {
                // A process starting anew has the start-up limit.
                let starting = world.rejoining(p as u8) && wait_start.elapsed() < options.startup_timeout;
                if *waiting && !starting {
                    tracing::error!(tick = t, participant = %world.participants()[p].name, "no command within the hang limit");
                    world.mark_gone(p as u8, DeathCause::Hung);
                    *waiting = false;
                }
            }
        }
    }
    Ok(stop)
}

fn send_tick(out: &mut impl Outbox, world: &World, p: u8) -> Result<(), WorldError> {
    let down = Downstream::Tick(world.tick_for(p));
    let len = wire::encoded_len(&down).map_err(WorldError::Encode)?;
    out.stage_with(len, &mut |buf| {
        // Sized by encoded_len just above, so this cannot fail.
        let _ = wire::encode_slice(&down, buf);
    })?;
    Ok(())
}

/// Waits for every participant's hello.
fn handshake(
    inbox: &mut impl Inbox,
    world: &mut World,
    timeout: Duration,
    shutdown: &AtomicBool,
    stats: &mut RunStats,
) -> Result<(), WorldError> {
    let n = world.participants().len();
    let mut hello = vec![false; n];
    let start = Instant::now();
    let mut gone = Vec::new();
    while hello.iter().any(|h| !h) {
        if shutdown.load(Ordering::Relaxed) {
            world.stop(Outcome::Interrupted);
            return Ok(());
        }
        if start.elapsed() > timeout {
            let missing =
                world.participants().iter().zip(&hello).filter(|(_, h)| !**h).map(|(p, _)| p.name.clone()).collect();
            return Err(WorldError::Startup { missing, timeout });
        }
        inbox.recv(POLL, &mut |bytes| match wire::decode::<Upstream>(bytes) {
            Ok(Upstream::Hello { participant }) => {
                if let Some(h) = hello.get_mut(usize::from(participant)) {
                    *h = true;
                }
            }
            Ok(Upstream::Gone { participant, cause }) => gone.push((participant, cause)),
            Ok(_) => {}
            Err(_) => stats.rejected += 1,
        })?;
        for (p, cause) in gone.drain(..) {
            if usize::from(p) < n {
                world.mark_gone(p, cause);
                hello[usize::from(p)] = true;
            }
        }
    }
    Ok(())
}

/// Sleeps until `ticks` of simulated time have passed at `pace` × wall time.
fn pace_to(started: Instant, ticks: u64, pace: f64, shutdown: &AtomicBool) {
    let due = started + Duration::from_secs_f64(protocol::clock::tick_to_seconds(ticks) / pace.max(1e-6));
    while !shutdown.load(Ordering::Relaxed) {
        let now = Instant::now();
        if now >= due {
            break;
        }
        std::thread::sleep((due - now).min(POLL));
    }
}
