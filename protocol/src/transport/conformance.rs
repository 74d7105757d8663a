//! One suite, generic over the transport trait, run against every backend.

use std::time::{Duration, Instant};

use super::{ChannelSpec, Inbox, Outbox, Transport};

const SPEC: ChannelSpec = ChannelSpec { max_message_bytes: 1024, max_senders: 4, queue_depth: 8 };

fn unique(topic: &str) -> String {
    crate::names::MissionNames::new(&crate::names::new_mission_id(0)).topic(topic)
}

/// Receives until `want` messages came or 5 s passed.
fn collect(inbox: &mut impl Inbox, want: usize) -> Vec<Vec<u8>> {
    let mut got = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(5);
    while got.len() < want && Instant::now() < deadline {
        inbox.recv(Duration::from_millis(50), &mut |m| got.push(m.to_vec())).unwrap();
    }
    got
}

/// Sends `msg` until the inbox sees one, as the lockstep handshake does.
fn handshake(outbox: &mut impl Outbox, inbox: &mut impl Inbox) {
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut seen = 0;
    while seen == 0 && Instant::now() < deadline {
        outbox.send(b"hello").unwrap();
        seen = inbox.recv(Duration::from_millis(50), &mut |_| {}).unwrap();
    }
    assert!(seen > 0, "no message crossed the channel in 10 s");
    // Drop late duplicates of the handshake.
    while inbox.recv(Duration::from_millis(100), &mut |_| {}).unwrap() > 0 {}
}

/// Messages of one sender arrive whole, in order, and several senders all arrive.
fn suite<T: Transport>(mut make: impl FnMut() -> T) {
    let a = make();
    let b = make();
    let topic = unique("conformance");
    let mut inbox = a.inbox(&topic, SPEC).unwrap();
    let mut out1 = b.outbox(&topic, SPEC).unwrap();
    let mut out2 = a.outbox(&topic, SPEC).unwrap();
    handshake(&mut out1, &mut inbox);
    handshake(&mut out2, &mut inbox);

    for i in 0..3u8 {
        out1.send(&[1, i]).unwrap();
        out2.send(&[2, i]).unwrap();
    }
    let got = collect(&mut inbox, 6);
    let from = |s: u8| got.iter().filter(|m| m[0] == s).map(|m| m[1]).collect::<Vec<_>>();
    assert_eq!(from(1), [0, 1, 2]);
    assert_eq!(from(2), [0, 1, 2]);

    // Larger than the first guess: backends grow, never truncate.
    let big: Vec<u8> = (0..200_000u32).map(|i| i as u8).collect();
    out1.send_with(big.len(), &mut |buf| buf.copy_from_slice(&big)).unwrap();
    let got = collect(&mut inbox, 1);
    assert_eq!(got, [big]);

    // An empty channel times out with nothing.
    assert_eq!(inbox.recv(Duration::from_millis(20), &mut |_| panic!("nothing was sent")).unwrap(), 0);
}

#[test]
fn memory_conforms() {
    let hub = super::memory::MemoryTransport::new();
    suite(|| hub.clone());
}

#[test]
fn iceoryx2_conforms() {
    suite(|| super::iceoryx::IceoryxTransport::new("conformance").unwrap());
}

#[test]
fn zenoh_conforms() {
    let listener = super::zenoh::open_session(&["tcp/127.0.0.1:0".to_owned()], &[]).unwrap();
    let locators = super::zenoh::locators(&listener);
    assert!(locators.iter().any(|l| l.starts_with("tcp/127.0.0.1:")), "{locators:?}");
    let listener = super::zenoh::ZenohTransport::new(listener);
    let mut first = Some(listener);
    suite(move || {
        first
            .take()
            .unwrap_or_else(|| super::zenoh::ZenohTransport::new(super::zenoh::open_session(&[], &locators).unwrap()))
    });
}
