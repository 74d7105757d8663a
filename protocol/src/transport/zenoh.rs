//! The zenoh backend: the lockstep across hosts, and every process's zenoh
//! session for the radio mirror and liveliness.
//!
//! Sessions run in peer mode on explicit loopback endpoints with multicast
//! scouting and gossip off, so a mission needs no router and finds no other
//! mission by accident; ports are OS-chosen (`tcp/127.0.0.1:0`) and read back
//! from the session. Publishers block on congestion: the lockstep must not
//! lose a tick.

use std::time::Duration;

use zenoh::handlers::FifoChannelHandler;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::sample::Sample;
use zenoh::{Session, Wait};

use super::{open_error, ChannelSpec, Inbox, Outbox, Transport, TransportError};

/// Opens a peer session that listens on `listen` (e.g. `tcp/127.0.0.1:0`) and connects to `connect`.
pub fn open_session(listen: &[String], connect: &[String]) -> Result<Session, TransportError> {
    let err = |e: &dyn std::fmt::Display| open_error("zenoh session", e);
    let mut config = zenoh::Config::default();
    let json = |v: &[String]| serde_json::to_string(v).unwrap_or_else(|_| "[]".into());
    for (key, value) in [
        ("mode", "\"peer\"".to_owned()),
        ("scouting/multicast/enabled", "false".to_owned()),
        ("scouting/gossip/enabled", "false".to_owned()),
        ("listen/endpoints", json(listen)),
        ("connect/endpoints", json(connect)),
        // Keep retrying a connect while the peer's process is still starting.
        ("connect/timeout_ms", "10000".to_owned()),
        ("connect/exit_on_failure", "true".to_owned()),
    ] {
        config.insert_json5(key, &value).map_err(|e| err(&e))?;
    }
    zenoh::open(config).wait().map_err(|e| err(&e))
}

/// The TCP locators this session listens on.
pub fn locators(session: &Session) -> Vec<String> {
    session.info().locators().wait().into_iter().map(|l| l.to_string()).collect()
}

/// A lockstep backend on one zenoh session (cheap to clone).
#[derive(Clone)]
pub struct ZenohTransport {
    session: Session,
}

impl ZenohTransport {
    pub fn new(session: Session) -> Self {
        Self { session }
    }

    pub fn session(&self) -> &Session {
        &self.session
    }
}

pub struct ZenohOutbox {
    publisher: Publisher<'static>,
    topic: String,
}

pub struct ZenohInbox {
    subscriber: Subscriber<FifoChannelHandler<Sample>>,
    topic: String,
}

impl Outbox for ZenohOutbox {
    fn send_with(&mut self, len: usize, write: &mut dyn FnMut(&mut [u8])) -> Result<(), TransportError> {
        let mut buf = vec![0; len];
        write(&mut buf);
        self.publisher
            .put(buf)
            .wait()
            .map_err(|e| TransportError::Send { topic: self.topic.clone(), reason: e.to_string() })
    }
}

impl Inbox for ZenohInbox {
    fn recv(&mut self, timeout: Duration, on_message: &mut dyn FnMut(&[u8])) -> Result<usize, TransportError> {
        let err =
            |e: &dyn std::fmt::Display| TransportError::Receive { topic: self.topic.clone(), reason: e.to_string() };
        let Some(first) = self.subscriber.recv_timeout(timeout).map_err(|e| err(&e))? else {
            return Ok(0);
        };
        on_message(&first.payload().to_bytes());
        let mut n = 1;
        while let Some(s) = self.subscriber.try_recv().map_err(|e| err(&e))? {
            on_message(&s.payload().to_bytes());
            n += 1;
        }
        Ok(n)
    }
}

impl Transport for ZenohTransport {
    type Outbox = ZenohOutbox;
    type Inbox = ZenohInbox;

    fn outbox(&self, topic: &str, _spec: ChannelSpec) -> Result<ZenohOutbox, TransportError> {
        let publisher = self
            .session
            .declare_publisher(topic.to_owned())
            .congestion_control(CongestionControl::Block)
            .express(true)
            .wait()
            .map_err(|e| open_error(topic, e))?;
        Ok(ZenohOutbox { publisher, topic: topic.to_owned() })
    }

    fn inbox(&self, topic: &str, _spec: ChannelSpec) -> Result<ZenohInbox, TransportError> {
        let subscriber = self.session.declare_subscriber(topic.to_owned()).wait().map_err(|e| open_error(topic, e))?;
        Ok(ZenohInbox { subscriber, topic: topic.to_owned() })
    }
}
