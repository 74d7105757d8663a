//! The in-memory backend: channels inside one process, for the in-process
//! twin (`bismarc run --in-process`) and tests.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use crossbeam_channel::{Receiver, RecvTimeoutError, Sender};

use super::{ChannelSpec, Inbox, Outbox, Transport, TransportError};

type Channel = (Sender<Vec<u8>>, Receiver<Vec<u8>>);

/// The shared switchboard; clone it into every thread of the twin.
#[derive(Debug, Clone, Default)]
pub struct MemoryTransport {
    channels: Arc<Mutex<HashMap<String, Channel>>>,
}

impl MemoryTransport {
    pub fn new() -> Self {
        Self::default()
    }

    fn channel(&self, topic: &str) -> Channel {
        let mut map = self.channels.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        map.entry(topic.to_owned()).or_insert_with(crossbeam_channel::unbounded).clone()
    }
}

pub struct MemoryOutbox {
    tx: Sender<Vec<u8>>,
    topic: String,
}

pub struct MemoryInbox {
    rx: Receiver<Vec<u8>>,
    topic: String,
}

impl Outbox for MemoryOutbox {
    fn send_with(&mut self, len: usize, write: &mut dyn FnMut(&mut [u8])) -> Result<(), TransportError> {
        let mut buf = vec![0; len];
        write(&mut buf);
        self.tx.send(buf).map_err(|e| TransportError::Send { topic: self.topic.clone(), reason: e.to_string() })
    }
}

impl Inbox for MemoryInbox {
    fn recv(&mut self, timeout: Duration, on_message: &mut dyn FnMut(&[u8])) -> Result<usize, TransportError> {
        let first = match self.rx.recv_timeout(timeout) {
            Ok(m) => m,
            Err(RecvTimeoutError::Timeout) => return Ok(0),
            Err(RecvTimeoutError::Disconnected) => {
                return Err(TransportError::Receive { topic: self.topic.clone(), reason: "disconnected".into() })
            }
        };
        on_message(&first);
        let mut n = 1;
        while let Ok(m) = self.rx.try_recv() {
            on_message(&m);
            n += 1;
        }
        Ok(n)
    }
}

impl Transport for MemoryTransport {
    type Outbox = MemoryOutbox;
    type Inbox = MemoryInbox;

    fn outbox(&self, topic: &str, _spec: ChannelSpec) -> Result<MemoryOutbox, TransportError> {
        Ok(MemoryOutbox { tx: self.channel(topic).0, topic: topic.to_owned() })
    }

    fn inbox(&self, topic: &str, _spec: ChannelSpec) -> Result<MemoryInbox, TransportError> {
        Ok(MemoryInbox { rx: self.channel(topic).1, topic: topic.to_owned() })
    }
}
