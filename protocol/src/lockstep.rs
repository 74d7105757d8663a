//! The participant's half of the lockstep, shared by rovers and the lander's
//! radio station: say hello until tick 0 comes, then answer every tick with
//! one command, until the world says the mission is over.
//!
//! The world's half lives in the world crate; both speak only
//! [`Downstream`]/[`Upstream`] over a [`Transport`].

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crate::event::Outcome;
use crate::names::MissionNames;
use crate::transport::{ChannelSpec, Inbox, Outbox, Transport, TransportError};
use crate::wire::{self, Command, Downstream, Tick, Upstream, WireError};

/// Channel sizes every side agrees on.
/// The world sends one tick at a time (tick 0 perhaps repeated, and an old repeat may go).
pub const TICK_CHANNEL: ChannelSpec = ChannelSpec { max_message_bytes: 128 * 1024, max_senders: 2, queue_depth: 2 };
/// A command per tick, and now and then a note from the lander.
pub const COMMAND_CHANNEL: ChannelSpec = ChannelSpec { max_message_bytes: 16 * 1024, max_senders: 16, queue_depth: 4 };

/// How often an unanswered hello is repeated.
pub const HELLO_PERIOD: Duration = Duration::from_millis(100);
/// How long one wait lasts before the shutdown flag is checked again.
pub const POLL: Duration = Duration::from_millis(100);

/// A lockstep member's pure core: one tick in, one command out.
pub trait Participant {
    /// Answers `tick`. The command may borrow from the participant (its radio buffers).
    fn step<'s>(&'s mut self, tick: &Tick<'_>) -> Command<'s>;
}

/// Why a participant left the lockstep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// The world ended the mission.
    Ended(Outcome),
    /// This process was asked to stop.
    Shutdown,
}

#[derive(Debug, thiserror::Error)]
pub enum LockstepError {
    #[error(transparent)]
    Transport(#[from] TransportError),
    #[error("cannot encode a command: {0}")]
    Encode(WireError),
    #[error("the world sent nothing for {0:?}: it is gone")]
    WorldSilent(Duration),
}

/// What a participant made of one message from the world.
#[derive(Debug)]
pub enum Answer {
    /// A new tick, answered with a command.
    Answered,
    /// A tick already answered (the world resends tick 0).
    Repeat,
    /// The world ended the mission.
    Ended(Outcome),
    /// Not a message from the world: counted and logged by the caller.
    Rejected(WireError),
}

/// Sends a message of the given length, written by the given writer ([`Outbox::send_with`]'s shape).
pub type SendWith<'a> = dyn FnMut(usize, &mut dyn FnMut(&mut [u8])) -> Result<(), TransportError> + 'a;

/// The participant's reply to one downstream message `bytes`: a tick from `next_tick` on is
/// stepped and its command handed to `send` (its length, and a writer for a buffer of that
/// length); `next_tick` then moves past it. The one place both transports' participants answer.
pub fn answer<P: Participant + ?Sized>(
    participant: &mut P,
    bytes: &[u8],
    next_tick: &mut u64,
    send: &mut SendWith<'_>,
) -> Result<Answer, LockstepError> {
    match wire::decode::<Downstream>(bytes) {
        Ok(Downstream::End { outcome, .. }) => Ok(Answer::Ended(outcome)),
        Ok(Downstream::Tick(tick)) if tick.tick < *next_tick => Ok(Answer::Repeat),
        Ok(Downstream::Tick(tick)) => {
            let command = Upstream::Command(participant.step(&tick));
            let len = wire::encoded_len(&command).map_err(LockstepError::Encode)?;
            send(len, &mut |buf| {
                // Sized by encoded_len just above, so this cannot fail.
                let _ = wire::encode_slice(&command, buf);
            })?;
            *next_tick = tick.tick + 1;
            Ok(Answer::Answered)
        }
        Err(e) => Ok(Answer::Rejected(e)),
    }
}

/// Runs one participant until the mission ends or `shutdown` is set.
pub fn run_participant<T: Transport, P: Participant + ?Sized>(
    transport: &T,
    names: &MissionNames,
    index: u8,
    name: &str,
    participant: &mut P,
    shutdown: &AtomicBool,
    world_silence: Duration,
) -> Result<Exit, LockstepError> {
    let mut ticks = transport.inbox(&names.tick_topic(name), TICK_CHANNEL)?;
    let mut commands = transport.outbox(&names.command_topic(), COMMAND_CHANNEL)?;
    let mut out = Vec::with_capacity(4096);
    let mut next_tick = 0u64;
    let mut last_heard = Instant::now();
    let mut last_hello: Option<Instant> = None;
    let mut rejected = 0u64;

    loop {
        if shutdown.load(Ordering::Relaxed) {
            return Ok(Exit::Shutdown);
        }
        if next_tick == 0 && last_hello.is_none_or(|t| t.elapsed() >= HELLO_PERIOD) {
            wire::encode_vec(&Upstream::Hello { participant: index }, &mut out).map_err(LockstepError::Encode)?;
            commands.send(&out)?;
            last_hello = Some(Instant::now());
        }
        let mut ended = None;
        let mut io_error = None;
        let received = ticks.recv(POLL, &mut |bytes| {
            if ended.is_some() || io_error.is_some() {
                return;
            }
            match answer(participant, bytes, &mut next_tick, &mut |len, write| commands.send_with(len, write)) {
                Ok(Answer::Ended(outcome)) => ended = Some(outcome),
                Ok(Answer::Answered | Answer::Repeat) => {}
                Ok(Answer::Rejected(e)) => {
                    rejected += 1;
                    tracing::warn!(target: "lockstep", rejected, error = %e, "rejected a malformed tick");
                }
                Err(e) => io_error = Some(e),
            }
        })?;
        if let Some(e) = io_error {
            return Err(e);
        }
        if let Some(outcome) = ended {
            return Ok(Exit::Ended(outcome));
        }
        if received > 0 {
            last_heard = Instant::now();
        } else if last_heard.elapsed() > world_silence {
            return Err(LockstepError::WorldSilent(world_silence));
        }
    }
}
