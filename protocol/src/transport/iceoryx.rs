//! The iceoryx2 backend: zero-copy shared memory between processes of one
//! host, with event-driven waits (no busy spinning: 2 cores are shared by
//! the world, three rovers and the lander).
//!
//! Each channel is a publish-subscribe service of `[u8]` plus a companion
//! event service, because only a `Listener` can be waited on. Silent-loss
//! defaults of iceoryx2 are set on purpose here: every publisher has its own
//! queue to the one subscriber, sized well above the lockstep's at most two
//! messages in flight per sender, and the payload grows by powers of two
//! instead of failing past the first guess.

use std::time::Duration;

use iceoryx2::node::NodeState;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::event::PortFactory as EventFactory;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;

use super::{open_error, ChannelSpec, Inbox, Outbox, Transport, TransportError};

/// Most subscribers (and listeners) of one channel: its one owner.
const MAX_RECEIVERS: usize = 1;

/// A channel's data service and its companion event service.
type Services = (PubSubFactory<ipc::Service, [u8], ()>, EventFactory<ipc::Service>);

/// One iceoryx2 node of this process.
pub struct IceoryxTransport {
    node: Node<ipc::Service>,
}

impl IceoryxTransport {
    /// Creates this process's node; `name` shows in iceoryx2's tools.
    pub fn new(name: &str) -> Result<Self, TransportError> {
        quiet_logs();
        let node_name = NodeName::new(name).map_err(|e| open_error(name, format!("{e:?}")))?;
        let node = NodeBuilder::new()
            .name(&node_name)
            // bismarc's processes handle SIGINT/SIGTERM themselves.
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| open_error(name, format!("{e:?}")))?;
        Ok(Self { node })
    }

    fn services(&self, topic: &str, spec: ChannelSpec) -> Result<Services, TransportError> {
        let data_name = ServiceName::new(topic).map_err(|e| open_error(topic, format!("{e:?}")))?;
        let event_topic = format!("{topic}/event");
        let event_name = ServiceName::new(&event_topic).map_err(|e| open_error(topic, format!("{e:?}")))?;
        let data = self
            .node
            .service_builder(&data_name)
            .publish_subscribe::<[u8]>()
            .max_publishers(spec.max_senders)
            .max_subscribers(MAX_RECEIVERS)
            .subscriber_max_buffer_size(spec.queue_depth)
            .subscriber_max_borrowed_samples(1)
            .history_size(0)
            .max_nodes(spec.max_senders + MAX_RECEIVERS + 1)
            .open_or_create()
            .map_err(|e| open_error(topic, format!("{e:?}")))?;
        let event = self
            .node
            .service_builder(&event_name)
            .event()
            .max_notifiers(spec.max_senders)
            .max_listeners(MAX_RECEIVERS)
            .max_nodes(spec.max_senders + MAX_RECEIVERS + 1)
            .open_or_create()
            .map_err(|e| open_error(topic, format!("{e:?}")))?;
        Ok((data, event))
    }
}

/// Silences iceoryx2's own stderr logging ("No config file was loaded") below errors.
fn quiet_logs() {
    set_log_level_from_env_or(LogLevel::Error);
}

/// Removes what processes that died without cleaning up (kill -9) left in
/// /dev/shm and iceoryx2's folder. Returns how many dead nodes were cleaned.
pub fn cleanup_dead_nodes() -> usize {
    quiet_logs();
    let mut cleaned = 0;
    let config = iceoryx2::config::Config::global_config();
    let _ = Node::<ipc::Service>::list(config, |state| {
        if let NodeState::Dead(view) = state {
            if view.try_remove_stale_resources().is_ok() {
                cleaned += 1;
            }
        }
        CallbackProgression::Continue
    });
    cleaned
}

/// Removes iceoryx2's machine-wide node-counter segment from /dev/shm when
/// no iceoryx2 node is left on this machine, so that a finished mission
/// leaves nothing behind. The counter only seeds node ids that also carry
/// the pid and the creation time, so a later node that makes it anew cannot
/// collide with an older one.
pub fn release_domain_if_idle() -> bool {
    quiet_logs();
    let config = iceoryx2::config::Config::global_config();
    let mut others = 0;
    let _ = Node::<ipc::Service>::list(config, |state| {
        if !matches!(state, NodeState::Dead(_)) {
            others += 1;
        }
        CallbackProgression::Continue
    });
    if others > 0 {
        return false;
    }
    let prefix = config.global.prefix.to_string();
    let Ok(entries) = std::fs::read_dir("/dev/shm") else {
        return false;
    };
    let mut removed = false;
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with(&prefix) && name.contains("_node.") && name.ends_with(".global_mgmt") {
            removed |= std::fs::remove_file(entry.path()).is_ok();
        }
    }
    removed
}

pub struct IceoryxOutbox {
    publisher: Publisher<ipc::Service, [u8], ()>,
    notifier: Notifier<ipc::Service>,
    topic: String,
    _services: Services,
}

pub struct IceoryxInbox {
    subscriber: Subscriber<ipc::Service, [u8], ()>,
    listener: Listener<ipc::Service>,
    topic: String,
    _services: Services,
}

impl Outbox for IceoryxOutbox {
    fn send_with(&mut self, len: usize, write: &mut dyn FnMut(&mut [u8])) -> Result<(), TransportError> {
        self.stage_with(len, write)?;
        self.wake()
    }

    fn wake(&mut self) -> Result<(), TransportError> {
        self.notifier
            .notify()
            .map(|_| ())
            .map_err(|e| TransportError::Send { topic: self.topic.clone(), reason: format!("{e:?}") })
    }

    fn stage_with(&mut self, len: usize, write: &mut dyn FnMut(&mut [u8])) -> Result<(), TransportError> {
        let err = |reason: String| TransportError::Send { topic: self.topic.clone(), reason };
        let sample = self.publisher.loan_slice_uninit(len).map_err(|e| err(format!("{e:?}")))?;
        // SAFETY: a loaned slot lies in a data segment that iceoryx2 creates
        // zero-filled, so each of its bytes is an initialised u8 (zero, or
        // left by an earlier sample); `write` overwrites all of them. This
        // skips a memset of up to 128 KiB per tick, a third of the tick.
        #[allow(unsafe_code)]
        let mut sample = unsafe { sample.assume_init() };
        write(sample.payload_mut());
        sample.send().map_err(|e| err(format!("{e:?}")))?;
        Ok(())
    }
}

impl IceoryxInbox {
    fn drain(&mut self, on_message: &mut dyn FnMut(&[u8])) -> Result<usize, TransportError> {
        let mut n = 0;
        loop {
            match self.subscriber.receive() {
                Ok(Some(sample)) => {
                    on_message(sample.payload());
                    n += 1;
                }
                Ok(None) => return Ok(n),
                Err(e) => return Err(TransportError::Receive { topic: self.topic.clone(), reason: format!("{e:?}") }),
            }
        }
    }
}

impl Inbox for IceoryxInbox {
    fn recv(&mut self, timeout: Duration, on_message: &mut dyn FnMut(&[u8])) -> Result<usize, TransportError> {
        let n = self.drain(on_message)?;
        if n > 0 {
            // Consume the wake-ups of what was just read.
            let _ = self.listener.try_wait(|_| {});
            return Ok(n);
        }
        // A signal interrupting the wait is not an error: the caller checks its shutdown flag.
        let _ = self.listener.timed_wait(|_| {}, timeout);
        self.drain(on_message)
    }
}

impl Transport for IceoryxTransport {
    type Outbox = IceoryxOutbox;
    type Inbox = IceoryxInbox;

    fn outbox(&self, topic: &str, spec: ChannelSpec) -> Result<IceoryxOutbox, TransportError> {
        let (data, event) = self.services(topic, spec)?;
        let publisher = data
            .publisher_builder()
            .initial_max_slice_len(spec.max_message_bytes)
            .max_loaned_samples(1)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| open_error(topic, format!("{e:?}")))?;
        let notifier = event.notifier_builder().create().map_err(|e| open_error(topic, format!("{e:?}")))?;
        Ok(IceoryxOutbox { publisher, notifier, topic: topic.to_owned(), _services: (data, event) })
    }

    fn inbox(&self, topic: &str, spec: ChannelSpec) -> Result<IceoryxInbox, TransportError> {
        let (data, event) = self.services(topic, spec)?;
        let subscriber = data.subscriber_builder().create().map_err(|e| open_error(topic, format!("{e:?}")))?;
        let listener = event.listener_builder().create().map_err(|e| open_error(topic, format!("{e:?}")))?;
        Ok(IceoryxInbox { subscriber, listener, topic: topic.to_owned(), _services: (data, event) })
    }
}
