//! The paper's table (Huntsberger 1998, §5) from a campaign's store, beside
//! the paper's own numbers: Markdown for people, JSON for scripts.

use std::collections::BTreeMap;
use std::fmt::Write;

use rusqlite::Connection;
use serde::Serialize;

use super::store::CAMPAIGN;

/// What the paper reports for its 500 missions.
pub const PAPER_MISSIONS: u32 = 500;
pub const PAPER_CACHES_RETURNED: u32 = 1978;
pub const PAPER_CACHES_TOTAL: u32 = 2000;
pub const PAPER_NO_CACHE_MISSIONS: u32 = 1;
pub const PAPER_MEAN_COMPLETION_DAYS: f64 = 4.7;

/// Missions with no cache home named in the Markdown table.
const NAMED_NO_CACHE: usize = 8;

/// Every cause a rover can die of, so a zero is shown as a zero.
const CAUSES: [&str; 7] = ["battery", "fell", "stuck", "timeout", "killed", "hung", "tipped"];

/// One mission as the table needs it.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub idx: u32,
    pub seed: u64,
    pub outcome: String,
    pub caches_total: u32,
    pub caches_returned: u32,
    pub completion_sol: Option<f64>,
    pub takeovers: u32,
    pub wall_seconds: f64,
    pub world_cpu_s: Option<f64>,
    pub rovers_cpu_s: Option<f64>,
    /// (rover, cause) of every rover that died.
    pub deaths: Vec<(String, String)>,
}

pub fn load_rows(conn: &Connection, missions: u32) -> rusqlite::Result<Vec<Row>> {
    let mut deaths: BTreeMap<u32, Vec<(String, String)>> = BTreeMap::new();
    let mut q = conn
        .prepare("SELECT idx, name, cause FROM rover WHERE campaign = ?1 AND cause IS NOT NULL ORDER BY idx, name")?;
    for r in q.query_map([CAMPAIGN], |r| Ok((r.get::<_, i64>(0)?, r.get::<_, String>(1)?, r.get::<_, String>(2)?)))? {
        let (idx, name, cause) = r?;
        deaths.entry(idx as u32).or_default().push((name, cause));
    }
    let mut q = conn.prepare(
        // Completion is the last return (stores written before this rule kept the mission's end).
        "SELECT idx, seed, outcome, caches_total, caches_returned,
                CASE WHEN completion_sol IS NOT NULL THEN coalesce(last_return_s / ?3, completion_sol) END,
                takeovers, wall_seconds, world_cpu_s, rovers_cpu_s
         FROM mission WHERE campaign = ?1 AND idx < ?2 ORDER BY idx",
    )?;
    let sol = protocol::clock::SOL_SECONDS;
    let rows = q.query_map(rusqlite::params![CAMPAIGN, i64::from(missions), sol], |r| {
        let idx = r.get::<_, i64>(0)? as u32;
        Ok(Row {
            idx,
            seed: r.get::<_, i64>(1)? as u64,
            outcome: r.get(2)?,
            caches_total: r.get(3)?,
            caches_returned: r.get(4)?,
            completion_sol: r.get(5)?,
            takeovers: r.get(6)?,
            wall_seconds: r.get(7)?,
            world_cpu_s: r.get(8)?,
            rovers_cpu_s: r.get(9)?,
            deaths: Vec::new(),
        })
    })?;
    rows.map(|r| {
        r.map(|mut row| {
            row.deaths = deaths.remove(&row.idx).unwrap_or_default();
            row
        })
    })
    .collect()
}

#[derive(Debug, Clone, Serialize)]
pub struct Spread {
    pub n: usize,
    pub mean: f64,
    pub median: f64,
    pub min: f64,
    pub max: f64,
}

impl Spread {
    fn of(mut v: Vec<f64>) -> Option<Self> {
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let median = if n % 2 == 1 { v[n / 2] } else { f64::midpoint(v[n / 2 - 1], v[n / 2]) };
        Some(Self { n, mean: v.iter().sum::<f64>() / n as f64, median, min: v[0], max: v[n - 1] })
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct NoCacheMission {
    pub idx: u32,
    pub seed: u64,
    pub deaths: Vec<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Paper {
    pub missions: u32,
    pub caches_returned: u32,
    pub caches_total: u32,
    pub caches_rate: f64,
    pub no_cache_missions: u32,
    pub no_cache_cause: &'static str,
    pub mean_completion_days: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct Table {
    pub missions: usize,
    pub caches_returned: u32,
    pub caches_total: u32,
    pub caches_rate: f64,
    pub successes: usize,
    pub success_rate: f64,
    pub no_cache: Vec<NoCacheMission>,
    /// Sols to the last cache home, over the successful missions.
    pub completion_sols: Option<Spread>,
    /// Successful missions per whole sol of completion: `[count of sol 0..1, 1..2, …]`.
    pub completion_histogram: Vec<u32>,
    pub outcomes: BTreeMap<String, u32>,
    /// Rover deaths by cause, every cause listed.
    pub rover_deaths: BTreeMap<String, u32>,
    /// Missions in which a rover was killed (a `--kill` fault), and how they ended.
    pub killed_missions: usize,
    pub killed_successes: usize,
    pub killed_caches_returned: u32,
    pub killed_caches_total: u32,
    /// Missions where a rover took over another's task (impatience).
    pub takeover_missions: usize,
    pub wall_s_per_mission: Option<Spread>,
    pub world_cpu_s_per_mission: Option<Spread>,
    pub rovers_cpu_s_per_mission: Option<Spread>,
    pub paper: Paper,
}

fn pct(a: f64, b: f64) -> f64 {
    if b > 0.0 {
        100.0 * a / b
    } else {
        0.0
    }
}

impl Table {
    pub fn new(rows: &[Row]) -> Self {
        let caches_returned = rows.iter().map(|r| r.caches_returned).sum();
        let caches_total = rows.iter().map(|r| r.caches_total).sum();
        let successes = rows.iter().filter(|r| r.outcome == "success").count();
        let sols: Vec<f64> = rows.iter().filter_map(|r| r.completion_sol).collect();
        let mut histogram = vec![0u32; sols.iter().map(|s| s.floor() as usize + 1).max().unwrap_or(0)];
        for s in &sols {
            histogram[s.floor() as usize] += 1;
        }
        let mut outcomes = BTreeMap::new();
        for r in rows {
            *outcomes.entry(r.outcome.clone()).or_insert(0) += 1;
        }
        let mut rover_deaths: BTreeMap<String, u32> = CAUSES.iter().map(|c| ((*c).to_owned(), 0)).collect();
        for (_, cause) in rows.iter().flat_map(|r| &r.deaths) {
            *rover_deaths.entry(cause.clone()).or_insert(0) += 1;
        }
        let killed: Vec<&Row> = rows.iter().filter(|r| r.deaths.iter().any(|(_, c)| c == "killed")).collect();
        let spread = |f: &dyn Fn(&Row) -> Option<f64>| Spread::of(rows.iter().filter_map(f).collect());
        Self {
            missions: rows.len(),
            caches_returned,
            caches_total,
            caches_rate: pct(f64::from(caches_returned), f64::from(caches_total)),
            successes,
            success_rate: pct(successes as f64, rows.len() as f64),
            no_cache: rows
                .iter()
                .filter(|r| r.caches_returned == 0)
                .map(|r| NoCacheMission {
                    idx: r.idx,
                    seed: r.seed,
                    deaths: r.deaths.iter().map(|(n, c)| format!("{n} {c}")).collect(),
                })
                .collect(),
            completion_sols: Spread::of(sols),
            completion_histogram: histogram,
            outcomes,
            rover_deaths,
            killed_missions: killed.len(),
            killed_successes: killed.iter().filter(|r| r.outcome == "success").count(),
            killed_caches_returned: killed.iter().map(|r| r.caches_returned).sum(),
            killed_caches_total: killed.iter().map(|r| r.caches_total).sum(),
            takeover_missions: rows.iter().filter(|r| r.takeovers > 0).count(),
            wall_s_per_mission: spread(&|r| Some(r.wall_seconds)),
            world_cpu_s_per_mission: spread(&|r| r.world_cpu_s),
            rovers_cpu_s_per_mission: spread(&|r| r.rovers_cpu_s),
            paper: Paper {
                missions: PAPER_MISSIONS,
                caches_returned: PAPER_CACHES_RETURNED,
                caches_total: PAPER_CACHES_TOTAL,
                caches_rate: pct(f64::from(PAPER_CACHES_RETURNED), f64::from(PAPER_CACHES_TOTAL)),
                no_cache_missions: PAPER_NO_CACHE_MISSIONS,
                no_cache_cause: "scout fell",
                mean_completion_days: PAPER_MEAN_COMPLETION_DAYS,
            },
        }
    }

    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let p = &self.paper;
        let _ = writeln!(s, "| measure | this campaign | paper (Huntsberger 1998) |");
        let _ = writeln!(s, "|---|---|---|");
        let _ = writeln!(s, "| missions | {} | {} |", self.missions, p.missions);
        let _ = writeln!(
            s,
            "| caches returned | {}/{} ({:.1} %) | {}/{} ({:.1} %) |",
            self.caches_returned, self.caches_total, self.caches_rate, p.caches_returned, p.caches_total, p.caches_rate
        );
        let _ = writeln!(
            s,
            "| total mission success (all caches home) | {}/{} ({:.1} %) | 98.9 % as stated |",
            self.successes, self.missions, self.success_rate
        );
        let no_cache: Vec<String> = self
            .no_cache
            .iter()
            .map(|m| {
                let why = if m.deaths.is_empty() { "no death".to_owned() } else { m.deaths.join(", ") };
                format!("#{} ({why})", m.idx)
            })
            .collect();
        // The first few by name; a broken brain can make hundreds.
        let more = no_cache.len().saturating_sub(NAMED_NO_CACHE);
        let mut named = no_cache.into_iter().take(NAMED_NO_CACHE).collect::<Vec<_>>().join("; ");
        if more > 0 {
            let _ = write!(named, "; … {more} more");
        }
        let detail = if named.is_empty() { String::new() } else { format!(": {named}") };
        let _ = writeln!(
            s,
            "| missions with no cache returned | {}{detail} | {} ({}) |",
            self.no_cache.len(),
            p.no_cache_missions,
            p.no_cache_cause
        );
        let completion = self.completion_sols.as_ref().map_or_else(
            || "no successful mission".to_owned(),
            |c| format!("mean {:.3}, median {:.3}, {:.3}–{:.3} (n = {})", c.mean, c.median, c.min, c.max, c.n),
        );
        let _ = writeln!(
            s,
            "| completion time, sols (successful missions) | {completion} | mean {} days |",
            p.mean_completion_days
        );
        let outcomes: Vec<String> = self.outcomes.iter().map(|(k, v)| format!("{k} {v}")).collect();
        let _ = writeln!(s, "| outcomes | {} | |", outcomes.join(", "));
        let _ = writeln!(s, "| missions with a takeover (impatience) | {} | |", self.takeover_missions);
        if self.killed_missions > 0 {
            let _ = writeln!(
                s,
                "| missions with a rover killed | {}: {} all home, caches {}/{} ({:.1} %) | |",
                self.killed_missions,
                self.killed_successes,
                self.killed_caches_returned,
                self.killed_caches_total,
                pct(f64::from(self.killed_caches_returned), f64::from(self.killed_caches_total))
            );
        }
        let _ = writeln!(s, "\nFailure causes (rover deaths; the paper: \"the majority … battery lifetime\"):\n");
        let _ = writeln!(s, "| cause | rovers |");
        let _ = writeln!(s, "|---|---|");
        for (cause, n) in &self.rover_deaths {
            let _ = writeln!(s, "| {cause} | {n} |");
        }
        let _ = writeln!(
            s,
            "| missions ended by the time limit | {} |",
            self.outcomes.get("timeout").copied().unwrap_or(0)
        );
        if !self.completion_histogram.is_empty() {
            let _ = writeln!(s, "\nCompletion sols of the successful missions:\n");
            let _ = writeln!(s, "| sol | missions |");
            let _ = writeln!(s, "|---|---|");
            for (sol, n) in self.completion_histogram.iter().enumerate() {
                let _ = writeln!(s, "| {sol}–{} | {n} |", sol + 1);
            }
        }
        let time = |name: &str, v: &Option<Spread>| {
            v.as_ref().map(|v| format!("{name} mean {:.1} s (median {:.1}, max {:.1})", v.mean, v.median, v.max))
        };
        let times: Vec<String> = [
            time("wall", &self.wall_s_per_mission),
            time("world CPU", &self.world_cpu_s_per_mission),
            time("rovers CPU", &self.rovers_cpu_s_per_mission),
        ]
        .into_iter()
        .flatten()
        .collect();
        if !times.is_empty() {
            let _ = writeln!(s, "\nPer mission: {}.", times.join("; "));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(idx: u32, outcome: &str, returned: u32, sol: Option<f64>, deaths: &[(&str, &str)]) -> Row {
        Row {
            idx,
            seed: u64::from(idx) + 100,
            outcome: outcome.to_owned(),
            caches_total: 4,
            caches_returned: returned,
            completion_sol: sol,
            takeovers: u32::from(deaths.iter().any(|d| d.1 == "killed")),
            wall_seconds: 10.0,
            world_cpu_s: None,
            rovers_cpu_s: None,
            deaths: deaths.iter().map(|(a, b)| ((*a).to_owned(), (*b).to_owned())).collect(),
        }
    }

    #[test]
    fn the_table_counts_what_the_paper_counts() {
        let rows = vec![
            row(0, "success", 4, Some(4.2), &[]),
            row(1, "success", 4, Some(5.6), &[("scout", "killed")]),
            row(2, "failed", 0, None, &[("scout", "fell")]),
            row(3, "timeout", 3, None, &[("retrieval-1", "battery")]),
        ];
        let t = Table::new(&rows);
        assert_eq!((t.caches_returned, t.caches_total), (11, 16));
        assert_eq!(t.successes, 2);
        assert_eq!(t.no_cache.len(), 1);
        assert_eq!(t.no_cache[0].deaths, vec!["scout fell".to_owned()]);
        let c = t.completion_sols.as_ref().unwrap();
        assert!((c.mean - 4.9).abs() < 1e-9 && c.n == 2);
        assert_eq!(t.completion_histogram, vec![0, 0, 0, 0, 1, 1]);
        assert_eq!(t.rover_deaths["fell"], 1);
        assert_eq!(t.rover_deaths["stuck"], 0);
        assert_eq!((t.killed_missions, t.killed_successes), (1, 1));
        let md = t.markdown();
        assert!(md.contains("| caches returned | 11/16 (68.8 %) | 1978/2000 (98.9 %) |"), "{md}");
        assert!(md.contains("#2 (scout fell)"), "{md}");
        assert!(md.contains("| missions ended by the time limit | 1 |"), "{md}");
    }

    #[test]
    fn an_empty_campaign_is_a_table_of_zeros() {
        let t = Table::new(&[]);
        assert_eq!(t.missions, 0);
        assert!(t.completion_sols.is_none());
        assert!(t.markdown().contains("no successful mission"));
    }
}
