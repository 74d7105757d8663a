//! `bismarc sweep-vector`: the visual brain trained and evaluated at several
//! vector lengths (which wavelet levels feed the FSOFM), on one set of
//! rendered pairs; `sweep.csv` and `sweep.png` (held-out recall and the
//! perception step's time against the length).

use std::fmt::Write as _;
use std::process::ExitCode;
use std::time::Instant;

use rover::vision::{Vision, VisionConfig};
use world::plot::Canvas;

use crate::cli::SweepArgs;
use crate::train::{self, scenes::Pair};

/// (finest level, levels): 40,960 down to 512 values.
const CONFIGS: [(usize, usize); 7] = [(1, 2), (1, 1), (2, 2), (2, 1), (3, 2), (3, 1), (4, 1)];

pub struct Row {
    pub finest_level: usize,
    pub levels: usize,
    pub vector_len: usize,
    pub epochs: usize,
    pub train_recall: f64,
    pub heldout_recall: f64,
    pub perception_step_us: f64,
}

pub fn run(args: &SweepArgs) -> ExitCode {
    match run_inner(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bismarc sweep-vector: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run_inner(args: &SweepArgs) -> anyhow::Result<()> {
    std::fs::create_dir_all(&args.out).map_err(|e| anyhow::anyhow!("cannot create {}: {e}", args.out.display()))?;
    let (train_set, heldout, size) = train::render_sets(args.pairs, args.seed)?;
    let mut rows = Vec::new();
    for (finest_level, levels) in CONFIGS {
        let config = VisionConfig { finest_level, levels, ..VisionConfig::default() };
        eprintln!("vector of {} values (levels {finest_level}..{})", config.vector_len(), config.deepest_level());
        let o = train::train_and_evaluate(config, &train_set, &heldout, size, args.seed);
        let perception_step_us = perception_step_us(config, &o.model.map, &heldout, size);
        rows.push(Row {
            finest_level,
            levels,
            vector_len: config.vector_len(),
            epochs: o.epochs,
            train_recall: o.train_recall,
            heldout_recall: o.heldout_recall,
            perception_step_us,
        });
    }
    let mut csv =
        String::from("vector_len,finest_level,levels,epochs,train_recall,heldout_recall,perception_step_us\n");
    for r in &rows {
        let _ = writeln!(
            csv,
            "{},{},{},{},{:.4},{:.4},{:.1}",
            r.vector_len, r.finest_level, r.levels, r.epochs, r.train_recall, r.heldout_recall, r.perception_step_us
        );
    }
    let csv_path = args.out.join("sweep.csv");
    std::fs::write(&csv_path, &csv).map_err(|e| anyhow::anyhow!("cannot write {}: {e}", csv_path.display()))?;
    let png_path = args.out.join("sweep.png");
    let file =
        std::fs::File::create(&png_path).map_err(|e| anyhow::anyhow!("cannot create {}: {e}", png_path.display()))?;
    plot(&rows).write_png(std::io::BufWriter::new(file))?;
    print!("{csv}");
    println!("wrote {} and {}", csv_path.display(), png_path.display());
    Ok(())
}

/// Median time of one perception step (wavelet of a pair + FSOFM recall), µs.
pub fn perception_step_us(
    config: VisionConfig,
    map: &rover::fsofm::Fsofm,
    pairs: &[Pair],
    size: (usize, usize),
) -> f64 {
    let mut vision = Vision::new(&config);
    let mut v = vec![0f32; vision.vector_len()];
    let mut times: Vec<f64> = pairs
        .iter()
        .cycle()
        .take(pairs.len().clamp(1, 200))
        .map(|p| {
            let t = Instant::now();
            vision.features(&p.stereo, size.0, size.1, &mut v);
            std::hint::black_box(map.recall(&v));
            t.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times.get(times.len() / 2).copied().unwrap_or(f64::NAN)
}

const INK: [u8; 3] = [30, 30, 30];
const RECALL: [u8; 3] = [40, 110, 200];
const TIME: [u8; 3] = [200, 60, 40];

/// Two panels over log₂ of the vector length: held-out recall (0–1) and step time (0–max µs).
fn plot(rows: &[Row]) -> Canvas {
    let (w, h, left, top, panel, gap) = (760usize, 460usize, 70usize, 40usize, 170usize, 50usize);
    let mut c = Canvas::new(w, h, [255, 255, 255]);
    c.text(8, 8, "visual brain vs FSOFM vector length (log scale): held-out recall, perception step", INK);
    let lens: Vec<f64> = rows.iter().map(|r| (r.vector_len as f64).log2()).collect();
    let (lo, hi) = (lens.iter().copied().fold(f64::INFINITY, f64::min), lens.iter().copied().fold(0.0, f64::max));
    let span = (hi - lo).max(1.0);
    let right = w - 30;
    let px = |l: f64| left as f64 + (l - lo) / span * (right - left) as f64;
    let max_us = rows.iter().map(|r| r.perception_step_us).fold(1.0, f64::max) * 1.1;
    for (k, (name, color)) in
        [("held-out recall (0..1)", RECALL), ("perception step, us", TIME)].into_iter().enumerate()
    {
        let y0 = top + k * (panel + gap);
        let y1 = y0 + panel;
        c.rect(left, y0, right, y0 + 1, INK);
        c.rect(left, y1, right, y1 + 1, INK);
        c.rect(left, y0, left + 1, y1, INK);
        let top_label = if k == 0 { "1.0".to_owned() } else { format!("{max_us:.0}") };
        c.text(8, y0, &top_label, INK);
        c.text(8, y1 - 8, "0", INK);
        c.text(left + 6, y0 + 6, name, color);
        let value = |r: &Row| if k == 0 { r.heldout_recall } else { r.perception_step_us / max_us };
        let py = |v: f64| y1 as f64 - v.clamp(0.0, 1.0) * panel as f64;
        let points: Vec<(f64, f64)> = rows.iter().zip(&lens).map(|(r, &l)| (px(l), py(value(r)))).collect();
        let mut sorted = points.clone();
        sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
        for pair in sorted.windows(2) {
            c.line(pair[0], pair[1], 1.5, color);
        }
        for &(x, y) in &points {
            c.disc(x, y, 3.5, color);
        }
        if k == 0 {
            let y90 = py(0.9) as usize;
            c.rect(left, y90, right, y90 + 1, [200, 200, 200]);
            c.text(right - 60, y90.saturating_sub(10), "0.90", INK);
        }
    }
    let axis_y = top + 2 * panel + gap + 8;
    for (r, &l) in rows.iter().zip(&lens) {
        let x = px(l) as usize;
        c.text(x.saturating_sub(16), axis_y, &r.vector_len.to_string(), INK);
    }
    c.text(left, axis_y + 14, "vector length (values fed to the FSOFM)", INK);
    c
}
