//! How bytes move between processes. One trait, three backends:
//! [`iceoryx`] (shared memory, the local lockstep), [`zenoh`] (across hosts)
//! and [`memory`] (the in-process twin and tests).
//!
//! A channel is a named many-to-one mailbox: any number of outboxes, one
//! inbox. Like iceoryx2 and zenoh without history, a message sent before the
//! inbox exists is gone, so the lockstep handshakes before tick 0.

use std::time::Duration;

pub mod direct;
pub mod iceoryx;
pub mod memory;
pub mod zenoh;

#[cfg(test)]
mod conformance;

#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    #[error("cannot open channel `{topic}`: {reason}")]
    Open { topic: String, reason: String },
    #[error("cannot send on `{topic}`: {reason}")]
    Send { topic: String, reason: String },
    #[error("cannot receive on `{topic}`: {reason}")]
    Receive { topic: String, reason: String },
}

/// Which backend carries a mission's lockstep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TransportKind {
    Iceoryx2,
    Zenoh,
    Memory,
}

impl TransportKind {
    pub fn as_str(self) -> &'static str {
        match self {
            TransportKind::Iceoryx2 => "iceoryx2",
            TransportKind::Zenoh => "zenoh",
            TransportKind::Memory => "memory",
        }
    }
}

/// Sizes a channel. Every side of one channel must pass the same spec.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChannelSpec {
    /// A first guess of the largest message; backends that pre-allocate grow past it.
    pub max_message_bytes: usize,
    /// Most outboxes that may send into the channel at once.
    pub max_senders: usize,
    /// Messages each sender may have in flight before the oldest is dropped.
    /// Small queues keep a shared-memory pool small enough to stay in cache.
    pub queue_depth: usize,
}

/// The sending end of a channel.
pub trait Outbox {
    /// Sends one message of `len` bytes that `write` fills in place
    /// (in shared memory where the backend has it).
    fn send_with(&mut self, len: usize, write: &mut dyn FnMut(&mut [u8])) -> Result<(), TransportError>;

    /// Like [`Outbox::send_with`], but does not wake the receiver until
    /// [`Outbox::wake`]: a sender with many receivers writes every message
    /// first and then wakes them all, so no receiver preempts the writing.
    fn stage_with(&mut self, len: usize, write: &mut dyn FnMut(&mut [u8])) -> Result<(), TransportError> {
        self.send_with(len, write)
    }

    /// Wakes the receiver of messages sent with [`Outbox::stage_with`].
    fn wake(&mut self) -> Result<(), TransportError> {
        Ok(())
    }

    /// Sends a copy of `bytes`.
    fn send(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        self.send_with(bytes.len(), &mut |buf| buf.copy_from_slice(bytes))
    }
}

/// The receiving end of a channel.
pub trait Inbox {
    /// Waits up to `timeout` for messages and hands each one that has arrived
    /// to `on_message`, borrowed; returns how many.
    fn recv(&mut self, timeout: Duration, on_message: &mut dyn FnMut(&[u8])) -> Result<usize, TransportError>;
}

/// A backend that opens channels by topic name.
pub trait Transport {
    type Outbox: Outbox;
    type Inbox: Inbox;
    fn outbox(&self, topic: &str, spec: ChannelSpec) -> Result<Self::Outbox, TransportError>;
    fn inbox(&self, topic: &str, spec: ChannelSpec) -> Result<Self::Inbox, TransportError>;
}

pub(crate) fn open_error(topic: &str, reason: impl std::fmt::Display) -> TransportError {
    TransportError::Open { topic: topic.to_owned(), reason: reason.to_string() }
}
