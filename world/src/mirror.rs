//! The zenoh mirror of the ether: every frame the world carries is published
//! on `bismarc/<mission-id>/radio/<sender>` as one JSON stamp with the frame's
//! bytes as attachment, so outside tools see the traffic live. It drops
//! rather than slows the mission when nobody keeps up.
//!
//! The stamp: `{sender, seq, class, air_tick, delivery_tick, on_air_bytes,
//! lost, lost_to, bits_by_tick}`. `on_air_bytes` includes the 12 octets of
//! framing; lost frames are published too (they took their airtime), `lost`
//! when nobody received the frame, `lost_to` naming each participant who did
//! not; `bits_by_tick` is `[[tick, bits], ...]`, the frame's bits in each
//! tick it was on the air, so an observer recomputes the peak bits of any 10
//! ticks (1 s) exactly as the report does.

use std::collections::HashMap;

use zenoh::pubsub::Publisher;
use zenoh::qos::CongestionControl;
use zenoh::{Session, Wait};

use protocol::link::split_bits;
use protocol::names::MissionNames;

use crate::ether::AirFrame;
use crate::shell::FrameMirror;

pub struct ZenohMirror {
    publishers: HashMap<String, Publisher<'static>>,
    /// Participant names by lockstep index.
    names: Vec<String>,
    json: Vec<u8>,
}

impl ZenohMirror {
    /// `lossless`: block on congestion so observers miss nothing (else drop
    /// rather than slow the mission).
    pub fn new(
        session: &Session,
        names: &MissionNames,
        senders: &[String],
        lossless: bool,
    ) -> Result<Self, zenoh::Error> {
        let mut publishers = HashMap::new();
        let congestion = if lossless { CongestionControl::Block } else { CongestionControl::Drop };
        for s in senders {
            let p = session.declare_publisher(names.radio_key(s)).congestion_control(congestion).wait()?;
            publishers.insert(s.clone(), p);
        }
        Ok(Self { publishers, names: senders.to_vec(), json: Vec::with_capacity(256) })
    }
}

impl ZenohMirror {
    /// Whether every sender's key has a subscriber somewhere.
    pub fn all_matched(&self) -> bool {
        self.publishers.values().all(|p| p.matching_status().wait().is_ok_and(|m| m.matching()))
    }
}

/// Waits until `n` sessions from outside the fleet (`fleet_peers` of the
/// world's peers are the mission's own processes) are connected and every
/// radio key has a subscriber, or `stop` is set. Returns whether they came.
pub fn wait_for_observers(
    session: &Session,
    mirror: &ZenohMirror,
    n: usize,
    fleet_peers: usize,
    stop: &std::sync::atomic::AtomicBool,
) -> bool {
    let mut last_note: Option<std::time::Instant> = None;
    while !stop.load(std::sync::atomic::Ordering::Relaxed) {
        let peers = session.info().peers_zid().wait().count();
        let outside = peers.saturating_sub(fleet_peers);
        if outside >= n && mirror.all_matched() {
            tracing::info!(outside, "observers connected: starting");
            return true;
        }
        if last_note.is_none_or(|t| t.elapsed() > std::time::Duration::from_secs(5)) {
            tracing::info!(outside, wanted = n, "holding tick 0 until outside subscribers to the radio mirror connect");
            last_note = Some(std::time::Instant::now());
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    false
}

impl FrameMirror for ZenohMirror {
    fn publish(&mut self, sender: &str, frame: &AirFrame) {
        let Some(p) = self.publishers.get(sender) else {
            return;
        };
        self.json.clear();
        let lost_to: Vec<&str> = frame
            .missed_by(self.names.len())
            .filter_map(|r| self.names.get(usize::from(r)).map(String::as_str))
            .collect();
        let total_bits = frame.on_air_bytes as u64 * 8;
        let bits_by_tick: Vec<[u64; 2]> =
            split_bits(frame.air_tick, frame.first_tick_bits, total_bits, frame.bits_per_tick)
                .map(|(t, b)| [t, b])
                .collect();
        let stamp = serde_json::json!({
            "sender": sender,
            "seq": frame.seq,
            "class": frame.class.as_str(),
            "air_tick": frame.air_tick,
            "delivery_tick": frame.delivery_tick,
            "on_air_bytes": frame.on_air_bytes,
            "lost": frame.lost,
            "lost_to": lost_to,
            "bits_by_tick": bits_by_tick,
        });
        if serde_json::to_writer(&mut self.json, &stamp).is_ok() {
            if let Err(e) = p.put(self.json.clone()).attachment(frame.payload.clone()).wait() {
                tracing::debug!(error = %e, "mirror dropped a frame");
            }
        }
    }
}
