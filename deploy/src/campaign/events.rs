//! What a campaign keeps of a mission's event log without storing it: a
//! fingerprint (FNV-1a of the exact bytes, so a rerun with `bismarc run
//! --seed` can be checked against the campaign), the cache sites, takeovers
//! (impatience at work) and when the last cache came home.

use std::io::Write;

/// One cache as the world placed it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CacheSite {
    pub cache: u8,
    pub x_m: f64,
    pub y_m: f64,
}

#[derive(Debug, Clone, Default, PartialEq)]
pub struct EventDigest {
    pub fnv: u64,
    pub lines: u64,
    pub takeovers: u32,
    pub last_return_s: Option<f64>,
    pub caches: Vec<CacheSite>,
}

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

impl EventDigest {
    /// The digest of a whole log already on disk (the multi-process runs).
    pub fn of_bytes(bytes: &[u8]) -> Self {
        let mut tap = EventTap::new(None);
        let _ = tap.write_all(bytes);
        tap.finish()
    }

    fn line(&mut self, line: &[u8]) {
        self.lines += 1;
        // Only the rare kinds are parsed; the common ones are just hashed.
        let text = String::from_utf8_lossy(line);
        let kind = if text.contains("\"event\":\"takeover\"") {
            "takeover"
        } else if text.contains("\"event\":\"cache_returned\"") {
            "cache_returned"
        } else if text.contains("\"event\":\"cache_placed\"") {
            "cache_placed"
        } else {
            return;
        };
        let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) else {
            return;
        };
        match kind {
            "takeover" => self.takeovers += 1,
            "cache_returned" => self.last_return_s = v["t_s"].as_f64().or(self.last_return_s),
            _ => {
                if let (Some(cache), Some(x_m), Some(y_m)) = (v["cache"].as_u64(), v["x_m"].as_f64(), v["y_m"].as_f64())
                {
                    self.caches.push(CacheSite { cache: cache as u8, x_m, y_m });
                }
            }
        }
    }
}

/// A writer the world writes `events.jsonl` into: hashes and digests every
/// line, and copies it to a file when one is given.
pub struct EventTap {
    digest: EventDigest,
    partial: Vec<u8>,
    copy: Option<std::io::BufWriter<std::fs::File>>,
}

impl EventTap {
    pub fn new(copy: Option<std::fs::File>) -> Self {
        Self {
            digest: EventDigest { fnv: FNV_OFFSET, ..EventDigest::default() },
            partial: Vec::new(),
            copy: copy.map(std::io::BufWriter::new),
        }
    }

    pub fn finish(mut self) -> EventDigest {
        if !self.partial.is_empty() {
            let line = std::mem::take(&mut self.partial);
            self.digest.line(&line);
        }
        if let Some(c) = &mut self.copy {
            let _ = c.flush();
        }
        self.digest
    }
}

impl Write for EventTap {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        for &b in buf {
            self.digest.fnv = (self.digest.fnv ^ u64::from(b)).wrapping_mul(FNV_PRIME);
        }
        let mut rest = buf;
        while let Some(n) = rest.iter().position(|&b| b == b'\n') {
            self.partial.extend_from_slice(&rest[..n]);
            let line = std::mem::take(&mut self.partial);
            self.digest.line(&line);
            self.partial = line;
            self.partial.clear();
            rest = &rest[n + 1..];
        }
        self.partial.extend_from_slice(rest);
        if let Some(c) = &mut self.copy {
            c.write_all(buf)?;
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.copy.as_mut().map_or(Ok(()), Write::flush)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LOG: &str = concat!(
        "{\"tick\":0,\"t_s\":0.0,\"source\":\"world\",\"seq\":1,\"event\":\"cache_placed\",\"cache\":0,\"x_m\":12.5,\"y_m\":40.0}\n",
        "{\"tick\":9,\"t_s\":0.9,\"source\":\"retrieval-1\",\"seq\":0,\"event\":\"takeover\",\"task\":\"search\"}\n",
        "{\"tick\":99,\"t_s\":9.9,\"source\":\"world\",\"seq\":2,\"event\":\"cache_returned\",\"cache\":0}\n",
    );

    #[test]
    fn digest_does_not_depend_on_how_the_log_was_written() {
        let whole = EventDigest::of_bytes(LOG.as_bytes());
        let mut tap = EventTap::new(None);
        for chunk in LOG.as_bytes().chunks(7) {
            tap.write_all(chunk).unwrap();
        }
        assert_eq!(tap.finish(), whole);
        assert_eq!(whole.lines, 3);
        assert_eq!(whole.takeovers, 1);
        assert_eq!(whole.last_return_s, Some(9.9));
        assert_eq!(whole.caches, vec![CacheSite { cache: 0, x_m: 12.5, y_m: 40.0 }]);
        assert_ne!(EventDigest::of_bytes(&LOG.as_bytes()[1..]).fnv, whole.fnv);
    }
}
