//! The zenoh mirror of the ether: every frame the world carries is published
//! on `bismarc/<mission-id>/radio/<sender>` as one JSON stamp with the frame's
//! bytes as attachment, so outside tools see the traffic live. It drops
//! rather than slows the mission when nobody keeps up.

use std::collections::HashMap;

use zenoh::pubsub::Publisher;
use zenoh::qos::CongestionControl;
use zenoh::{Session, Wait};

use protocol::names::MissionNames;

use crate::ether::AirFrame;
use crate::shell::FrameMirror;

pub struct ZenohMirror {
    publishers: HashMap<String, Publisher<'static>>,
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
        Ok(Self { publishers, json: Vec::with_capacity(256) })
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
        let stamp = serde_json::json!({
            "sender": sender,
            "seq": frame.seq,
            "class": frame.class.as_str(),
            "air_tick": frame.air_tick,
            "delivery_tick": frame.delivery_tick,
            "on_air_bytes": frame.on_air_bytes,
            "lost": frame.lost,
        });
        if serde_json::to_writer(&mut self.json, &stamp).is_ok() {
            if let Err(e) = p.put(self.json.clone()).attachment(frame.payload.clone()).wait() {
                tracing::debug!(error = %e, "mirror dropped a frame");
            }
        }
    }
}
