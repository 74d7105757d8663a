//! The decoders under random input (a proptest stand-in for cargo-fuzz):
//! whatever bytes arrive, decoding returns a value or a typed error and the
//! receiver counts a rejection; it never panics. Encodings round-trip.
//! `SEEDS` is the checked-in corpus of inputs that once mattered by hand.

use proptest::prelude::*;

use bismarc_protocol::link::{frame_crc, Radio, MAX_FRAME_DATA};
use bismarc_protocol::messages::{DispatchOrder, MessageClass, Pose, RadioMessage, RoverActivity};
use bismarc_protocol::names::Role;
use bismarc_protocol::wire::{self, Downstream, RadioFrame, Upstream, WireError};
use bismarc_protocol::PROTOCOL_VERSION;

/// Hand-picked inputs: empty, version only, another version, a huge length
/// prefix, an unknown variant, a fragment of zero parts, a part past its count.
const SEEDS: &[&[u8]] = &[
    &[],
    &[1],
    &[1, 0],
    &[2, 0, 0],
    &[1, 0, 3, 0xff, 0xff, 0xff, 0xff, 0x0f],
    &[1, 0, 200],
    &[1, 0, 11, 1, 0, 0, 0, 0],
    &[1, 0, 11, 1, 0, 5, 2, 1, 9],
    &[1, 0, 12, 0, 0xff, 0xff, 0xff, 0xff, 0x7f],
    &[1, 0, 12, 3, 4, 1, 0, 1, 2],
];

fn pose() -> impl Strategy<Value = Pose> {
    (any::<f32>(), any::<f32>(), any::<f32>()).prop_map(|(x_m, y_m, heading_rad)| Pose { x_m, y_m, heading_rad })
}

fn message() -> impl Strategy<Value = RadioMessage> {
    let bytes = || proptest::collection::vec(any::<u8>(), 0..3000);
    prop_oneof![
        Just(RadioMessage::Heartbeat { role: Role::Scout, activity: RoverActivity::Carrying }),
        (pose(), any::<f32>()).prop_map(|(pose, battery)| RadioMessage::Beacon {
            role: Role::Retrieval,
            pose,
            activity: RoverActivity::Searching,
            battery
        }),
        (any::<u8>(), any::<f32>(), any::<f32>()).prop_map(|(cache, x_m, y_m)| RadioMessage::CacheFound {
            cache,
            x_m,
            y_m
        }),
        (any::<u64>(), bytes()).prop_map(|(first_tick, landmarks)| RadioMessage::Path { first_tick, landmarks }),
        (any::<u16>(), any::<u16>(), any::<u16>(), bytes())
            .prop_map(|(view, chunk, chunks, data)| RadioMessage::Image { view, chunk, chunks, data }),
        (any::<u8>(), pose()).prop_map(|(cache, pose)| RadioMessage::Acquisition { cache, pose }),
        any::<u8>().prop_map(|cache| RadioMessage::Return { cache }),
        any::<u8>().prop_map(|cache| RadioMessage::Unreachable { cache }),
        (any::<u8>(), any::<f32>()).prop_map(|(to, x_m)| RadioMessage::Dispatch {
            to,
            order: DispatchOrder::Retrieve { cache: to, x_m, y_m: -x_m }
        }),
        (any::<u16>(), bytes()).prop_map(|(id, data)| RadioMessage::Reliable { id, data }),
        (any::<u8>(), any::<u16>()).prop_map(|(to, id)| RadioMessage::Ack { to, id }),
    ]
}

/// Equality that treats NaN payloads as equal bit patterns.
fn same(a: &RadioMessage, b: &RadioMessage) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

/// Hands `payload` to a fresh radio as one frame; returns (message, rejections).
fn receive(payload: &[u8], good_crc: bool) -> (Option<RadioMessage>, u64) {
    let mut radio = Radio::new(3, Role::Lander);
    let crc = if good_crc { frame_crc(payload) } else { frame_crc(payload) ^ 1 };
    let frame = RadioFrame { sender: 1, seq: 7, class: MessageClass::Beacon, crc, payload };
    let m = radio.accept(&frame);
    (m, radio.rejected())
}

#[test]
fn the_seed_corpus_is_rejected_and_counted() {
    for seed in SEEDS {
        let (m, rejected) = receive(seed, true);
        assert_eq!((m.is_none(), rejected), (true, 1), "{seed:?}");
    }
    assert!(matches!(RadioMessage::decode(&[2, 0, 0]), Err(WireError::Version { found: 2 })));
}

#[test]
fn an_oversized_frame_is_a_counted_rejection() {
    let mut buf = Vec::new();
    RadioMessage::Image { view: 0, chunk: 0, chunks: 1, data: vec![1; MAX_FRAME_DATA] }.encode_into(&mut buf).unwrap();
    assert!(buf.len() > MAX_FRAME_DATA);
    assert_eq!(receive(&buf, true), (None, 1));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn random_bytes_never_panic_a_decoder(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let _ = wire::decode::<Upstream>(&bytes);
        let _ = wire::decode::<Downstream>(&bytes);
        let _ = RadioMessage::decode(&bytes);
        // With a valid version in front, the body decoders get to run.
        let mut versioned = PROTOCOL_VERSION.to_le_bytes().to_vec();
        versioned.extend_from_slice(&bytes);
        let _ = wire::decode::<Upstream>(&versioned);
        let _ = wire::decode::<Downstream>(&versioned);
        let (m, rejected) = receive(&versioned, true);
        let waits = matches!(RadioMessage::decode(&versioned), Ok(RadioMessage::Ack { .. } | RadioMessage::Fragment { .. }));
        prop_assert!(m.is_some() || rejected == 1 || waits, "a frame is a message, a part or an answer, or one rejection");
        prop_assert_eq!(receive(&versioned, false), (None, 1), "a bad CRC is rejected");
    }

    #[test]
    fn messages_round_trip_and_mutations_are_caught(m in message(), at in any::<prop::sample::Index>(), flip in 1u8..=255) {
        let mut buf = Vec::new();
        m.encode_into(&mut buf).unwrap();
        let back = RadioMessage::decode(&buf).unwrap();
        prop_assert!(same(&back, &m), "{back:?} != {m:?}");
        prop_assert!(RadioMessage::decode(&buf[..buf.len() - 1]).is_err(), "a truncated message");
        let mut longer = buf.clone();
        longer.push(0);
        prop_assert_eq!(RadioMessage::decode(&longer), Err(WireError::Trailing(1)));
        let mut mutated = buf.clone();
        mutated[at.index(buf.len())] ^= flip;
        let _ = RadioMessage::decode(&mutated);
        if buf.len() <= MAX_FRAME_DATA && !matches!(m, RadioMessage::Reliable { .. } | RadioMessage::Ack { .. }) {
            let (got, rejected) = receive(&buf, true);
            prop_assert_eq!(rejected, 0);
            prop_assert!(got.is_some_and(|g| same(&g, &m)));
        }
    }
}
