//! `bismarc campaign export`: the store's missions as CSV, one row per
//! mission, rover fates and radio bytes per class flattened into columns.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write;
use std::process::ExitCode;

use anyhow::Context;
use rusqlite::types::ValueRef;

use super::store::{radio_by_class, Store, CAMPAIGN};
use super::{bad, ExportArgs, Failure};

const MISSION_COLUMNS: &str = "idx, seed, mode, faults, outcome, caches_total, caches_returned, sim_seconds, completion_sol, \
     last_return_s, ticks, scout_path_m, retrieval_path_m, radio_bytes, takeovers, events_fnv, events_lines, wall_seconds, \
     world_cpu_s, rovers_cpu_s, rerun";

pub fn run(a: &ExportArgs) -> Result<ExitCode, Failure> {
    if !a.db.exists() {
        return Err(bad(format!("{}: no such file", a.db.display())));
    }
    let store = Store::open(&a.db).map_err(bad)?;
    let csv = to_csv(&store).with_context(|| format!("reading {}", a.db.display()))?;
    std::fs::write(&a.csv, csv).with_context(|| format!("cannot write {}", a.csv.display()))?;
    Ok(ExitCode::SUCCESS)
}

fn field(v: ValueRef<'_>) -> String {
    let text = match v {
        ValueRef::Null => String::new(),
        ValueRef::Integer(i) => i.to_string(),
        ValueRef::Real(r) => r.to_string(),
        ValueRef::Text(t) | ValueRef::Blob(t) => String::from_utf8_lossy(t).into_owned(),
    };
    quote(&text)
}

/// RFC 4180 quoting where needed.
fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

pub fn to_csv(store: &Store) -> rusqlite::Result<String> {
    let conn = store.conn();
    let mut fates: BTreeMap<i64, Vec<String>> = BTreeMap::new();
    let mut q = conn.prepare("SELECT idx, name, fate, cause FROM rover WHERE campaign = ?1 ORDER BY idx, name")?;
    for r in q.query_map([CAMPAIGN], |r| {
        Ok((r.get::<_, i64>(0)?, r.get::<_, String>(1)?, r.get::<_, String>(2)?, r.get::<_, Option<String>>(3)?))
    })? {
        let (idx, name, fate, cause) = r?;
        let cause = cause.map(|c| format!(":{c}")).unwrap_or_default();
        fates.entry(idx).or_default().push(format!("{name}:{fate}{cause}"));
    }
    let radio = radio_by_class(conn)?;
    let classes: BTreeSet<&String> = radio.values().flat_map(BTreeMap::keys).collect();
    let mut out = String::new();
    let header: Vec<String> = MISSION_COLUMNS
        .split(',')
        .map(|c| c.trim().to_owned())
        .chain(["fates".to_owned()])
        .chain(classes.iter().map(|c| format!("bytes_{c}")))
        .collect();
    let _ = writeln!(out, "{}", header.join(","));
    let mut q = conn.prepare(&format!("SELECT {MISSION_COLUMNS} FROM mission WHERE campaign = ?1 ORDER BY idx"))?;
    let n = q.column_count();
    let mut rows = q.query([CAMPAIGN])?;
    while let Some(r) = rows.next()? {
        let mut cells: Vec<String> = (0..n).map(|i| r.get_ref(i).map(field)).collect::<Result<_, _>>()?;
        // SQLite keeps the u64 seed in an i64: half of all seeds read back negative.
        cells[1] = (r.get::<_, i64>(1)? as u64).to_string();
        let idx: i64 = r.get(0)?;
        cells.push(quote(&fates.get(&idx).map(|f| f.join(" ")).unwrap_or_default()));
        let by_class = radio.get(&(idx as u32));
        for c in &classes {
            cells.push(by_class.and_then(|b| b.get(*c)).map_or_else(|| "0".to_owned(), ToString::to_string));
        }
        let _ = writeln!(out, "{}", cells.join(","));
    }
    Ok(out)
}
