//! `bandwidth.png`: how much of each modem's 1 Mbit/s link every message
//! class used over the mission, stacked, one panel per sender.

use std::io::Write;

use protocol::clock::TICK_SECONDS;
use protocol::link::SERIES_TICKS;
use protocol::messages::MessageClass;

use crate::plot::{Canvas, Rgb};
use crate::world::World;

const WIDTH: usize = 900;
const PANEL: usize = 110;
const LEFT: usize = 80;
const TOP: usize = 40;
const CLASS_COLORS: [Rgb; 4] = [[200, 40, 40], [40, 110, 200], [40, 160, 80], [230, 150, 20]];
const INK: Rgb = [30, 30, 30];
const GRID: Rgb = [225, 225, 225];

/// Renders one panel per participant into `out`.
pub fn write_bandwidth_png(world: &World, bit_rate_bps: u64, out: impl Write) -> Result<(), png::EncodingError> {
    let senders = world.participants();
    let height = TOP + senders.len() * (PANEL + 24) + 30;
    let mut c = Canvas::new(WIDTH, height, [255, 255, 255]);
    let ticks = world.tick() + 1;
    let sim_s = ticks as f64 * TICK_SECONDS;
    let seconds_per_bucket = SERIES_TICKS as f64 * TICK_SECONDS;
    // One scale for every panel: the busiest 10 s of any sender, up to the link's rate.
    let busiest = (0..senders.len())
        .flat_map(|p| world.bandwidth_series(p as u8).iter().map(|b| b.iter().map(|v| f64::from(*v)).sum::<f64>()))
        .fold(0.0, f64::max)
        / seconds_per_bucket;
    let full_scale = nice_ceiling(busiest.max(100.0)).min(bit_rate_bps as f64);
    c.text(8, 8, &format!("radio use per class over {}, stacked, mean of each 10 s", human_span(sim_s)), INK);
    c.text(
        8,
        20,
        &format!(
            "panel height = {} bit/s (the link carries {} bit/s)",
            human_bps(full_scale),
            human_bps(bit_rate_bps as f64)
        ),
        INK,
    );
    for (k, class) in MessageClass::ALL.iter().enumerate() {
        let x = LEFT + 420 + k * 110;
        c.rect(x, 18, x + 10, 28, CLASS_COLORS[k]);
        c.text(x + 14, 20, class.as_str(), INK);
    }
    let plot_w = WIDTH - LEFT - 20;
    for (p, spec) in senders.iter().enumerate() {
        let y0 = TOP + p * (PANEL + 24) + 12;
        let series = world.bandwidth_series(p as u8);
        c.text(8, y0 - 10, &spec.name, INK);
        for frac in [0.25, 0.5, 0.75, 1.0] {
            let y = y0 + PANEL - (frac * PANEL as f64) as usize;
            c.rect(LEFT, y, LEFT + plot_w, y + 1, GRID);
        }
        c.text(8, y0, &human_bps(full_scale), INK);
        c.text(8, y0 + PANEL - 8, "0", INK);
        let buckets = series.len().max(1);
        let total_buckets = (ticks.div_ceil(SERIES_TICKS) as usize).max(buckets);
        for x in 0..plot_w {
            // The buckets that fall in this column; show their mean.
            let b0 = x * total_buckets / plot_w;
            let b1 = ((x + 1) * total_buckets / plot_w).max(b0 + 1);
            let mut sums = [0f64; 4];
            for bucket in series.iter().take(b1).skip(b0) {
                for (s, v) in sums.iter_mut().zip(bucket) {
                    *s += f64::from(*v);
                }
            }
            let n = (b1 - b0) as f64 * seconds_per_bucket;
            let mut stacked = 0.0;
            for (k, s) in sums.iter().enumerate() {
                let bps = s / n;
                let lo = stacked;
                stacked += bps;
                let to_px = |v: f64| ((v / full_scale).min(1.0) * PANEL as f64) as usize;
                let (top, bottom) = (y0 + PANEL - to_px(stacked), y0 + PANEL - to_px(lo));
                if bottom > top {
                    c.rect(LEFT + x, top, LEFT + x + 1, bottom, CLASS_COLORS[k]);
                }
            }
        }
        c.rect(LEFT, y0 + PANEL, LEFT + plot_w, y0 + PANEL + 1, INK);
    }
    let axis_y = height - 22;
    for k in 0..=4 {
        let x = LEFT + k * plot_w / 4;
        c.text(x.saturating_sub(16), axis_y, &human_span(sim_s * k as f64 / 4.0), INK);
    }
    c.write_png(out)
}

/// 1, 2 or 5 × a power of ten, at least `v`.
fn nice_ceiling(v: f64) -> f64 {
    let p = 10f64.powf(v.log10().floor());
    [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * p).find(|n| *n >= v).unwrap_or(10.0 * p)
}

fn human_bps(v: f64) -> String {
    if v >= 1e6 {
        format!("{:.1}M", v / 1e6)
    } else if v >= 1e3 {
        format!("{:.0}k", v / 1e3)
    } else {
        format!("{v:.0}")
    }
}

fn human_span(s: f64) -> String {
    if s >= 2.0 * 3600.0 {
        format!("{:.1}h", s / 3600.0)
    } else {
        format!("{:.0}min", s / 60.0)
    }
}
