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
    pub fn new(session: &Session, names: &MissionNames, senders: &[String]) -> Result<Self, zenoh::Error> {
        let mut publishers = HashMap::new();
        for s in senders {
            let p = session.declare_publisher(names.radio_key(s)).congestion_control(CongestionControl::Drop).wait()?;
            publishers.insert(s.clone(), p);
        }
        Ok(Self { publishers, json: Vec::with_capacity(256) })
    }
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
