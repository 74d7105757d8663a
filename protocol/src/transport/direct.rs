//! The direct backend: one thread runs the world and every participant. A
//! tick the world sends a participant is answered inside the send, by the
//! participant's own lockstep code ([`answer`]), and the command waits in the
//! world's inbox until the world reads it.
//!
//! Why: campaign missions run in-process as many at a time as there are
//! cores, so a thread per participant adds no parallelism another mission
//! does not already use, only a wake-up per participant per tick and a
//! switch back: most of the threaded twin's lockstep cost
//! (`lockstep_tick_us_inprocess` in `bismarc bench`). The world's half of the
//! lockstep is the same code as over any other transport, and the events are
//! the same byte for byte (`tests/tests/campaign.rs`: a campaign mission
//! against the same mission run threaded, and against a real fleet).

use std::cell::RefCell;
use std::collections::{HashMap, VecDeque};
use std::rc::Rc;
use std::time::Duration;

use super::{ChannelSpec, Inbox, Outbox, Transport, TransportError};
use crate::lockstep::{answer, Answer, Participant};
use crate::wire::{self, Upstream};

/// The switchboard of one mission: the participants by their tick topics, and the world's inbox.
pub struct DirectTransport<'p> {
    hub: Rc<RefCell<Hub<'p>>>,
    command_topic: String,
}

struct Hub<'p> {
    members: HashMap<String, Member<'p>>,
    /// Upstream messages waiting for the world, oldest first, and spent buffers to reuse.
    queue: VecDeque<Vec<u8>>,
    spare: Vec<Vec<u8>>,
    /// Downstream messages a participant could not read.
    rejected: u64,
}

struct Member<'p> {
    participant: &'p mut dyn Participant,
    next_tick: u64,
}

impl<'p> DirectTransport<'p> {
    /// A switchboard for the world's commands on `command_topic` and, for each
    /// (index, tick topic, participant), its ticks; every participant has said hello.
    pub fn new(
        command_topic: &str,
        participants: impl IntoIterator<Item = (u8, String, &'p mut dyn Participant)>,
    ) -> Result<Self, TransportError> {
        let mut hub = Hub { members: HashMap::new(), queue: VecDeque::new(), spare: Vec::new(), rejected: 0 };
        for (index, topic, participant) in participants {
            let mut hello = Vec::new();
            wire::encode_vec(&Upstream::Hello { participant: index }, &mut hello)
                .map_err(|e| TransportError::Send { topic: command_topic.to_owned(), reason: e.to_string() })?;
            hub.queue.push_back(hello);
            hub.members.insert(topic, Member { participant, next_tick: 0 });
        }
        Ok(Self { hub: Rc::new(RefCell::new(hub)), command_topic: command_topic.to_owned() })
    }

    /// Downstream messages the participants could not read, so far.
    pub fn rejected(&self) -> u64 {
        self.hub.borrow().rejected
    }
}

/// Where the world sends one participant its ticks.
pub struct DirectOutbox<'p> {
    hub: Rc<RefCell<Hub<'p>>>,
    topic: String,
    buf: Vec<u8>,
}

impl Outbox for DirectOutbox<'_> {
    fn send_with(&mut self, len: usize, write: &mut dyn FnMut(&mut [u8])) -> Result<(), TransportError> {
        self.buf.clear();
        self.buf.resize(len, 0);
        write(&mut self.buf);
        let mut hub = self.hub.borrow_mut();
        let Hub { members, queue, spare, rejected } = &mut *hub;
        // A topic nobody listens on swallows what is sent, as a channel without a reader would.
        let Some(member) = members.get_mut(&self.topic) else { return Ok(()) };
        let mut push = |len: usize, write: &mut dyn FnMut(&mut [u8])| {
            let mut out = spare.pop().unwrap_or_default();
            out.clear();
            out.resize(len, 0);
            write(&mut out);
            queue.push_back(out);
            Ok(())
        };
        match answer(&mut *member.participant, &self.buf, &mut member.next_tick, &mut push) {
            Ok(Answer::Answered | Answer::Repeat) => {}
            // The world ends once: nothing is sent after, and the member stays for the record.
            Ok(Answer::Ended(_)) => {}
            Ok(Answer::Rejected(e)) => {
                *rejected += 1;
                tracing::warn!(target: "lockstep", rejected = *rejected, error = %e, "rejected a malformed tick");
            }
            Err(e) => return Err(TransportError::Send { topic: self.topic.clone(), reason: e.to_string() }),
        }
        Ok(())
    }
}

/// The world's inbox: what the participants answered.
pub struct DirectInbox<'p> {
    hub: Rc<RefCell<Hub<'p>>>,
}

impl Inbox for DirectInbox<'_> {
    /// Hands over everything waiting and returns at once: nobody else could send more while it waited.
    fn recv(&mut self, _timeout: Duration, on_message: &mut dyn FnMut(&[u8])) -> Result<usize, TransportError> {
        let mut n = 0;
        loop {
            let Some(message) = self.hub.borrow_mut().queue.pop_front() else { break };
            on_message(&message);
            self.hub.borrow_mut().spare.push(message);
            n += 1;
        }
        Ok(n)
    }
}

impl<'p> Transport for DirectTransport<'p> {
    type Outbox = DirectOutbox<'p>;
    type Inbox = DirectInbox<'p>;

    fn outbox(&self, topic: &str, _spec: ChannelSpec) -> Result<DirectOutbox<'p>, TransportError> {
        Ok(DirectOutbox { hub: Rc::clone(&self.hub), topic: topic.to_owned(), buf: Vec::new() })
    }

    fn inbox(&self, topic: &str, _spec: ChannelSpec) -> Result<DirectInbox<'p>, TransportError> {
        if topic != self.command_topic {
            return Err(super::open_error(topic, "the direct transport carries only the world's commands upstream"));
        }
        Ok(DirectInbox { hub: Rc::clone(&self.hub) })
    }
}
