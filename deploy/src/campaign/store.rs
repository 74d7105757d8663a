//! The results store: one SQLite file per campaign. A mission's rows are
//! written in one transaction once it has finished, so an interrupted
//! campaign leaves only whole missions behind and a re-run picks up the
//! missing indices; the primary key (campaign, idx) makes a duplicate
//! impossible rather than merely unlikely.
//!
//! The file is marked with an application id, so a foreign SQLite file is
//! refused before anything is written to it.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use rusqlite::{params, Connection, OpenFlags};

use super::runner::Finished;

/// `PRAGMA application_id` of a bismarc campaign store: "BSMC".
const APPLICATION_ID: i64 = 0x4253_4d43;
const SCHEMA_VERSION: i64 = 1;
/// The one campaign a file holds.
pub const CAMPAIGN: i64 = 1;

const SCHEMA: &str = "
CREATE TABLE campaign (
    id INTEGER PRIMARY KEY,
    seed INTEGER NOT NULL,
    kills TEXT NOT NULL,
    config_json TEXT NOT NULL,
    config_source TEXT NOT NULL,
    created_unix REAL NOT NULL,
    bismarc_version TEXT NOT NULL
);
CREATE TABLE mission (
    campaign INTEGER NOT NULL REFERENCES campaign(id),
    idx INTEGER NOT NULL,
    seed INTEGER NOT NULL,
    mode TEXT NOT NULL,
    faults TEXT NOT NULL,
    outcome TEXT NOT NULL,
    caches_total INTEGER NOT NULL,
    caches_returned INTEGER NOT NULL,
    sim_seconds REAL NOT NULL,
    completion_sol REAL,
    last_return_s REAL,
    ticks INTEGER NOT NULL,
    scout_path_m REAL NOT NULL,
    retrieval_path_m REAL NOT NULL,
    radio_bytes INTEGER NOT NULL,
    takeovers INTEGER NOT NULL,
    events_fnv TEXT NOT NULL,
    events_lines INTEGER NOT NULL,
    wall_seconds REAL NOT NULL,
    world_cpu_s REAL,
    rovers_cpu_s REAL,
    rerun TEXT NOT NULL,
    finished_unix REAL NOT NULL,
    PRIMARY KEY (campaign, idx)
);
CREATE TABLE rover (
    campaign INTEGER NOT NULL, idx INTEGER NOT NULL, name TEXT NOT NULL, role TEXT NOT NULL,
    fate TEXT NOT NULL, cause TEXT, died_at_s REAL, distance_m REAL NOT NULL,
    PRIMARY KEY (campaign, idx, name)
);
CREATE TABLE radio (
    campaign INTEGER NOT NULL, idx INTEGER NOT NULL, sender TEXT NOT NULL, class TEXT NOT NULL,
    frames INTEGER NOT NULL, payload_bytes INTEGER NOT NULL, overhead_bytes INTEGER NOT NULL, dropped INTEGER NOT NULL,
    PRIMARY KEY (campaign, idx, sender, class)
);
CREATE TABLE cache (
    campaign INTEGER NOT NULL, idx INTEGER NOT NULL, cache INTEGER NOT NULL,
    x_m REAL NOT NULL, y_m REAL NOT NULL, returned INTEGER NOT NULL,
    PRIMARY KEY (campaign, idx, cache)
);
-- points: little-endian f32 pairs (x, y) in metres, the first is the start.
CREATE TABLE path (
    campaign INTEGER NOT NULL, idx INTEGER NOT NULL, rover TEXT NOT NULL, points BLOB NOT NULL,
    PRIMARY KEY (campaign, idx, rover)
);
";

#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("{0}: not a SQLite database (damaged, or some other kind of file); give another --db")]
    NotSqlite(PathBuf),
    #[error("{0}: a SQLite database, but not a bismarc campaign store ({1}); give another --db")]
    Foreign(PathBuf, String),
    #[error("{0}: damaged campaign store: {1}")]
    Damaged(PathBuf, String),
    #[error("{path}: this store holds another campaign: {key} is {db} there but {given} in this command (use another --db, or the same settings)")]
    Mismatch { path: PathBuf, key: String, db: String, given: String },
    #[error("{0}: {1}")]
    Sql(PathBuf, rusqlite::Error),
}

/// What makes two runs the same campaign.
#[derive(Debug, Clone)]
pub struct Identity {
    pub seed: u64,
    pub kills: String,
    /// The effective mission config (file + overrides) as JSON.
    pub config: serde_json::Value,
    pub config_source: String,
}

/// The campaign row as written: its seed, `--kill` flags and config as JSON.
pub struct Recorded {
    pub seed: u64,
    pub kills: String,
    pub config_json: String,
}

pub struct Store {
    path: PathBuf,
    conn: Connection,
}

impl Store {
    /// Opens (or creates) the store at `path`; refuses anything that is not
    /// an empty file, a new file or a bismarc store, before writing.
    pub fn open(path: &Path) -> Result<Self, StoreError> {
        let p = path.to_path_buf();
        if let Ok(bytes) = std::fs::read(path).map(|b| b.into_iter().take(16).collect::<Vec<u8>>()) {
            if !bytes.is_empty() && bytes != b"SQLite format 3\0" {
                return Err(StoreError::NotSqlite(p));
            }
        }
        let conn = Connection::open_with_flags(path, OpenFlags::SQLITE_OPEN_READ_WRITE | OpenFlags::SQLITE_OPEN_CREATE)
            .map_err(|e| StoreError::Sql(p.clone(), e))?;
        let damaged = |e: rusqlite::Error| StoreError::Damaged(p.clone(), e.to_string());
        let app: i64 = conn.pragma_query_value(None, "application_id", |r| r.get(0)).map_err(damaged)?;
        let tables: i64 = conn.query_row("SELECT count(*) FROM sqlite_master", [], |r| r.get(0)).map_err(damaged)?;
        if app == 0 && tables == 0 {
            conn.execute_batch(&format!(
                "BEGIN; {SCHEMA} PRAGMA application_id = {APPLICATION_ID}; PRAGMA user_version = {SCHEMA_VERSION}; COMMIT;"
            ))
            .map_err(|e| StoreError::Sql(p.clone(), e))?;
        } else if app != APPLICATION_ID {
            return Err(StoreError::Foreign(p, format!("application_id {app:#x}, {tables} table(s)")));
        } else {
            let version: i64 = conn.pragma_query_value(None, "user_version", |r| r.get(0)).map_err(damaged)?;
            if version != SCHEMA_VERSION {
                return Err(StoreError::Damaged(
                    p,
                    format!("schema version {version}, this bismarc reads {SCHEMA_VERSION}"),
                ));
            }
            let check: String = conn.query_row("PRAGMA quick_check", [], |r| r.get(0)).map_err(damaged)?;
            if check != "ok" {
                return Err(StoreError::Damaged(p, check));
            }
        }
        Ok(Self { path: p, conn })
    }

    fn sql(&self) -> impl Fn(rusqlite::Error) -> StoreError + '_ {
        |e| StoreError::Sql(self.path.clone(), e)
    }

    /// Records the campaign, or checks that this command is the campaign
    /// already recorded (naming the first setting that differs).
    pub fn ensure_campaign(&self, id: &Identity) -> Result<(), StoreError> {
        let Some(Recorded { seed, kills, config_json }) = self.recorded()? else {
            let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap_or_default();
            self.conn
                .execute(
                    "INSERT INTO campaign (id, seed, kills, config_json, config_source, created_unix, bismarc_version)
                     VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
                    params![
                        CAMPAIGN,
                        id.seed as i64,
                        id.kills,
                        id.config.to_string(),
                        id.config_source,
                        now.as_secs_f64(),
                        env!("CARGO_PKG_VERSION")
                    ],
                )
                .map_err(self.sql())?;
            return Ok(());
        };
        let mismatch = |key: &str, db: String, given: String| {
            Err(StoreError::Mismatch { path: self.path.clone(), key: key.to_owned(), db, given })
        };
        if seed != id.seed {
            return mismatch("--seed", seed.to_string(), id.seed.to_string());
        }
        if kills != id.kills {
            return mismatch("--kill", quoted(&kills), quoted(&id.kills));
        }
        let recorded: serde_json::Value = serde_json::from_str(&config_json)
            .map_err(|e| StoreError::Damaged(self.path.clone(), format!("campaign.config_json: {e}")))?;
        if let Some((key, db, given)) = first_difference("", &recorded, &id.config) {
            return mismatch(&format!("config key `{key}`"), db, given);
        }
        Ok(())
    }

    /// The campaign this store records, if any.
    pub fn recorded(&self) -> Result<Option<Recorded>, StoreError> {
        self.conn
            .query_row("SELECT seed, kills, config_json FROM campaign WHERE id = ?1", [CAMPAIGN], |r| {
                Ok(Recorded { seed: r.get::<_, i64>(0)? as u64, kills: r.get(1)?, config_json: r.get(2)? })
            })
            .map(Some)
            .or_else(|e| if e == rusqlite::Error::QueryReturnedNoRows { Ok(None) } else { Err(e) })
            .map_err(self.sql())
    }

    /// Every finished mission's (index, seed, events digest), by index.
    pub fn digests(&self) -> Result<Vec<(u32, u64, String)>, StoreError> {
        let mut q = self
            .conn
            .prepare("SELECT idx, seed, events_fnv FROM mission WHERE campaign = ?1 ORDER BY idx")
            .map_err(self.sql())?;
        let rows = q
            .query_map([CAMPAIGN], |r| Ok((r.get::<_, i64>(0)? as u32, r.get::<_, i64>(1)? as u64, r.get(2)?)))
            .map_err(self.sql())?;
        rows.collect::<Result<_, _>>().map_err(self.sql())
    }

    /// Indices of the missions already finished.
    pub fn done(&self) -> Result<BTreeSet<u32>, StoreError> {
        let mut q = self.conn.prepare("SELECT idx FROM mission WHERE campaign = ?1").map_err(self.sql())?;
        let rows = q.query_map([CAMPAIGN], |r| r.get::<_, i64>(0)).map_err(self.sql())?;
        rows.map(|r| r.map(|i| i as u32)).collect::<Result<_, _>>().map_err(self.sql())
    }

    /// Writes a finished mission, all its rows or none.
    pub fn insert(&mut self, f: &Finished) -> Result<(), StoreError> {
        let path = self.path.clone();
        let sql = |e| StoreError::Sql(path.clone(), e);
        let tx = self.conn.transaction().map_err(sql)?;
        let r = &f.report;
        let (m, i) = (CAMPAIGN, i64::from(f.mission.index));
        let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap_or_default();
        tx.execute(
            "INSERT INTO mission VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, ?20, ?21, ?22, ?23)",
            params![
                m,
                i,
                f.mission.seed as i64,
                f.mode,
                f.mission.faults.iter().map(ToString::to_string).collect::<Vec<_>>().join(" "),
                r.outcome.as_str(),
                r.caches_total,
                r.caches_returned,
                r.sim_seconds,
                f.completion_sol(),
                f.digest.last_return_s,
                r.ticks as i64,
                f.path_m(protocol::names::Role::Scout),
                f.path_m(protocol::names::Role::Retrieval),
                f.radio_bytes() as i64,
                f.digest.takeovers,
                format!("{:016x}", f.digest.fnv),
                f.digest.lines as i64,
                f.wall_s,
                f.world_cpu_s,
                f.rovers_cpu_s,
                f.rerun,
                now.as_secs_f64(),
            ],
        )
        .map_err(sql)?;
        for rv in &r.rovers {
            tx.execute(
                "INSERT INTO rover VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
                params![
                    m,
                    i,
                    rv.name,
                    rv.role.as_str(),
                    rv.fate,
                    rv.cause.map(protocol::event::DeathCause::as_str),
                    rv.died_at_s,
                    rv.distance_m
                ],
            )
            .map_err(sql)?;
        }
        for (sender, link) in &r.radio {
            for (class, c) in &link.by_class {
                tx.execute(
                    "INSERT INTO radio VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
                    params![
                        m,
                        i,
                        sender,
                        class,
                        c.frames as i64,
                        c.payload_bytes as i64,
                        c.overhead_bytes as i64,
                        c.dropped as i64
                    ],
                )
                .map_err(sql)?;
            }
        }
        for c in &f.digest.caches {
            let returned = r.record.returned.contains(&c.cache);
            tx.execute(
                "INSERT INTO cache VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
                params![m, i, c.cache, c.x_m, c.y_m, returned],
            )
            .map_err(sql)?;
        }
        for (rover, points) in &f.paths {
            let blob: Vec<u8> =
                points.iter().flat_map(|&(x, y)| [x.to_le_bytes(), y.to_le_bytes()]).flatten().collect();
            tx.execute("INSERT INTO path VALUES (?1, ?2, ?3, ?4)", params![m, i, rover, blob]).map_err(sql)?;
        }
        tx.commit().map_err(sql)
    }

    pub fn conn(&self) -> &Connection {
        &self.conn
    }
}

fn quoted(s: &str) -> String {
    if s.is_empty() {
        "(none)".to_owned()
    } else {
        format!("`{s}`")
    }
}

/// The first key (dotted path) where two JSON values differ.
fn first_difference(prefix: &str, a: &serde_json::Value, b: &serde_json::Value) -> Option<(String, String, String)> {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let keys: BTreeSet<&String> = x.keys().chain(y.keys()).collect();
            keys.into_iter().find_map(|k| {
                let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                match (x.get(k), y.get(k)) {
                    (Some(p), Some(q)) => first_difference(&key, p, q),
                    (p, q) => Some((key, show(p), show(q))),
                }
            })
        }
        _ if a == b => None,
        _ => Some((prefix.to_owned(), a.to_string(), b.to_string())),
    }
}

fn show(v: Option<&serde_json::Value>) -> String {
    v.map_or_else(|| "(absent)".to_owned(), ToString::to_string)
}

/// A scout path as stored.
pub fn decode_points(blob: &[u8]) -> Vec<(f32, f32)> {
    blob.chunks_exact(8)
        .map(|c| (f32::from_le_bytes([c[0], c[1], c[2], c[3]]), f32::from_le_bytes([c[4], c[5], c[6], c[7]])))
        .collect()
}

/// Radio bytes (payload + overhead) per class, per mission, from the store.
pub fn radio_by_class(conn: &Connection) -> rusqlite::Result<BTreeMap<u32, BTreeMap<String, i64>>> {
    let mut q = conn.prepare(
        "SELECT idx, class, sum(payload_bytes + overhead_bytes) FROM radio WHERE campaign = ?1 GROUP BY idx, class",
    )?;
    let mut out: BTreeMap<u32, BTreeMap<String, i64>> = BTreeMap::new();
    let rows = q.query_map([CAMPAIGN], |r| Ok((r.get::<_, i64>(0)?, r.get::<_, String>(1)?, r.get::<_, i64>(2)?)))?;
    for row in rows {
        let (idx, class, bytes) = row?;
        out.entry(idx as u32).or_default().insert(class, bytes);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_differing_key_is_named() {
        let a = serde_json::json!({"mission": {"caches": 4, "max_sim_time": "7sol"}, "fleet": {"scouts": 1}});
        let b = serde_json::json!({"mission": {"caches": 4, "max_sim_time": "2h"}, "fleet": {"scouts": 1}});
        let (key, db, given) = first_difference("", &a, &b).unwrap();
        assert_eq!(key, "mission.max_sim_time");
        assert_eq!((db.as_str(), given.as_str()), ("\"7sol\"", "\"2h\""));
        assert!(first_difference("", &a, &a).is_none());
    }

    #[test]
    fn foreign_and_damaged_files_are_refused_untouched() {
        let dir = std::env::temp_dir().join(format!("bismarc-store-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let text = dir.join("notes.sqlite");
        std::fs::write(&text, b"just some text, not a database").unwrap();
        assert!(matches!(Store::open(&text), Err(StoreError::NotSqlite(_))));
        assert_eq!(std::fs::read(&text).unwrap(), b"just some text, not a database");
        let foreign = dir.join("foreign.sqlite");
        let _ = std::fs::remove_file(&foreign);
        Connection::open(&foreign)
            .unwrap()
            .execute_batch("CREATE TABLE t (x INTEGER); INSERT INTO t VALUES (1);")
            .unwrap();
        let before = std::fs::read(&foreign).unwrap();
        assert!(matches!(Store::open(&foreign), Err(StoreError::Foreign(..))));
        assert_eq!(std::fs::read(&foreign).unwrap(), before);
        let ours = dir.join("ours.sqlite");
        let _ = std::fs::remove_file(&ours);
        let id =
            Identity { seed: 3, kills: String::new(), config: serde_json::json!({"a": 1}), config_source: "x".into() };
        Store::open(&ours).unwrap().ensure_campaign(&id).unwrap();
        let store = Store::open(&ours).unwrap();
        store.ensure_campaign(&id).unwrap();
        let other = Identity { config: serde_json::json!({"a": 2}), ..id.clone() };
        let e = store.ensure_campaign(&other).unwrap_err().to_string();
        assert!(e.contains("config key `a`") && e.contains("ours.sqlite"), "{e}");
        let e = store.ensure_campaign(&Identity { seed: 4, ..id }).unwrap_err().to_string();
        assert!(e.contains("--seed"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
