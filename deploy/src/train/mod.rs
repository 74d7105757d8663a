//! `bismarc train`: render labelled stereo pairs from the world, train the
//! visual brain's FSOFM on their wavelet vectors, report how well it recalls
//! them and fresh ones, and write the model. `bismarc sweep-vector` reuses
//! the same pairs at several vector lengths.

pub mod learn;
pub mod perception_bench;
pub mod scenes;

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rover::fsofm::{best, Action};
use rover::model::Model;
use rover::vision::{Vision, VisionConfig};

use crate::cli::TrainArgs;
use scenes::{Pair, Scenes};

/// Pairs of the held-out set.
pub const HELDOUT_PAIRS: usize = 500;

pub fn run(args: &TrainArgs) -> ExitCode {
    match run_inner(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bismarc train: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Training pairs, held-out pairs, and the draws each took.
pub type Sets = (Vec<Pair>, Vec<Pair>, (usize, usize));

/// The train and held-out pairs of `seed`, rendered on the paper's terrain.
pub fn render_sets(pairs: usize, seed: u64) -> anyhow::Result<Sets> {
    let (config, _) = crate::fleet_config::load_file(None)?;
    let terrain = world::terrain::Terrain::new(&config.terrain)?;
    let mut scenes = Scenes::new(terrain, &config.rover);
    let render = |scenes: &mut Scenes, n: usize, stream: u64, what: &'static str| {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream);
        let mut bar = Progress::new(what, n);
        (0..n)
            .map(|i| {
                bar.show(i + 1, "");
                scenes.pair(i, &mut rng)
            })
            .collect::<Vec<_>>()
    };
    let train = render(&mut scenes, pairs, 1, "rendering training pairs");
    let heldout = render(&mut scenes, HELDOUT_PAIRS, 2, "rendering held-out pairs");
    dump(&train, &heldout, scenes.image_size())?;
    Ok((train, heldout, scenes.image_size()))
}

/// Pairs written out to look at, when asked for by the environment:
/// `BISMARC_TRAIN_DUMP=DIR`, the first 24 training pairs as PGM files named by
/// their class; `BISMARC_TRAIN_RAW=DIR`, both sets whole, for study outside
/// the project: `{train,heldout}-labels.bin` (a byte a pair, the class's
/// index in `Action::ALL`) and `{train,heldout}-images.bin` (each pair's
/// left then right image, 8-bit gray, row-major).
fn dump(train: &[Pair], heldout: &[Pair], (w, h): (usize, usize)) -> anyhow::Result<()> {
    if let Some(dir) = std::env::var_os("BISMARC_TRAIN_DUMP") {
        for (i, p) in train.iter().take(24).enumerate() {
            let mut pgm = format!("P5 {} {h} 255\n", 2 * w).into_bytes();
            for y in 0..h {
                pgm.extend_from_slice(&p.stereo[y * w..(y + 1) * w]);
                pgm.extend_from_slice(&p.stereo[w * h + y * w..w * h + (y + 1) * w]);
            }
            let name = format!("{i:02}-{}.pgm", p.label.class_name().replace(' ', "_"));
            std::fs::write(std::path::Path::new(&dir).join(name), pgm)?;
        }
    }
    if let Some(dir) = std::env::var_os("BISMARC_TRAIN_RAW").map(PathBuf::from) {
        for (name, set) in [("train", train), ("heldout", heldout)] {
            let labels: Vec<u8> = set.iter().map(|p| p.label.index() as u8).collect();
            std::fs::write(dir.join(format!("{name}-labels.bin")), labels)?;
            let images: Vec<u8> = set.iter().flat_map(|p| p.stereo.iter().copied()).collect();
            std::fs::write(dir.join(format!("{name}-images.bin")), images)?;
        }
    }
    Ok(())
}

/// Wavelet vectors of `pairs`, row by row.
pub fn vectors(vision: &mut Vision, pairs: &[Pair], (w, h): (usize, usize)) -> Vec<f32> {
    let dim = vision.vector_len();
    let mut out = vec![0f32; pairs.len() * dim];
    for (p, row) in pairs.iter().zip(out.chunks_exact_mut(dim)) {
        vision.features(&p.stereo, w, h, row);
    }
    out
}

/// Training and held-out figures of one vision config.
pub struct Outcome {
    pub model: Model,
    pub epochs: usize,
    pub train_recall: f64,
    pub heldout_recall: f64,
    /// Rows: the true class; columns: the recalled one (held-out set).
    pub confusion: [[u32; 6]; 6],
}

pub fn train_and_evaluate(
    vision_config: VisionConfig,
    train: &[Pair],
    heldout: &[Pair],
    size: (usize, usize),
    seed: u64,
) -> Outcome {
    let mut vision = Vision::new(&vision_config);
    let x = vectors(&mut vision, train, size);
    let labels: Vec<Action> = train.iter().map(|p| p.label).collect();
    let params = learn::Params { seed, ..learn::Params::default() };
    let mut bar = Progress::new("training", params.fkcn_epochs + params.max_lvq_epochs);
    let trained = learn::train(vision_config, &x, &labels, &params, &mut |e, _, r| {
        bar.show(e, &format!("train recall {r:.3}"));
    });
    bar.done();
    drop(x);
    let mut confusion = [[0u32; 6]; 6];
    let mut v = vec![0f32; vision.vector_len()];
    for p in heldout {
        vision.features(&p.stereo, size.0, size.1, &mut v);
        confusion[p.label.index()][best(&trained.model.map.recall(&v)).index()] += 1;
    }
    let hits: u32 = (0..6).map(|i| confusion[i][i]).sum();
    Outcome {
        model: trained.model,
        epochs: trained.epochs,
        train_recall: trained.train_recall,
        heldout_recall: f64::from(hits) / heldout.len().max(1) as f64,
        confusion,
    }
}

fn run_inner(args: &TrainArgs) -> anyhow::Result<()> {
    let started = Instant::now();
    let (train, heldout, size) = render_sets(args.pairs, args.seed)?;
    let o = train_and_evaluate(VisionConfig::default(), &train, &heldout, size, args.seed);
    let bytes = o.model.to_bytes();
    write_model(&args.out, &bytes)?;
    let count = |set: &[Pair]| Action::ALL.map(|a| set.iter().filter(|p| p.label == a).count());
    if args.json {
        let out = serde_json::json!({
            "epochs": o.epochs,
            "train_recall": o.train_recall,
            "heldout_recall": o.heldout_recall,
            "confusion": o.confusion,
            "model_path": args.out.display().to_string(),
            "model_bytes": bytes.len(),
        });
        println!("{out}");
    } else {
        println!("pairs per class (train): {:?}; held-out: {:?}", count(&train), count(&heldout));
        println!("epochs to converge: {} (the paper needed 637)", o.epochs);
        println!("training-set recall: {:.4} (goal 1.0)", o.train_recall);
        println!("held-out recall ({} fresh pairs): {:.4} (goal ≥ 0.90)", heldout.len(), o.heldout_recall);
        println!("confusion (rows: true class, columns: recalled), held-out:");
        for (a, row) in Action::ALL.iter().zip(&o.confusion) {
            println!("  {:>22} {:?}", a.class_name(), row);
        }
        println!("wrote {} ({} bytes) in {:.1} s", args.out.display(), bytes.len(), started.elapsed().as_secs_f64());
    }
    Ok(())
}

pub fn write_model(path: &PathBuf, bytes: &[u8]) -> anyhow::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("cannot create {}: {e}", dir.display()))?;
    }
    std::fs::write(path, bytes).map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))
}

/// A progress bar on stderr (redrawn in place, only when its text changes).
pub struct Progress {
    what: &'static str,
    total: usize,
    last: String,
    key: String,
}

impl Progress {
    pub fn new(what: &'static str, total: usize) -> Self {
        Self { what, total: total.max(1), last: String::new(), key: String::new() }
    }

    pub fn show(&mut self, done: usize, note: &str) {
        let filled = (done.min(self.total) * 30) / self.total;
        let line = format!(
            "\r{:<26} [{}{}] {done}/{} {note}",
            self.what,
            "#".repeat(filled),
            " ".repeat(30 - filled),
            self.total
        );
        // Redrawn when the bar or the note changes, not on every step.
        let key = format!("{filled} {note}");
        if key != self.key || done >= self.total {
            self.key = key;
            let mut err = std::io::stderr().lock();
            let _ = err.write_all(line.as_bytes());
            if done >= self.total {
                let _ = err.write_all(b"\n");
            }
            let _ = err.flush();
            self.last = line;
        }
    }

    /// Ends the line when the bar stopped short of its total (converged early).
    pub fn done(&mut self) {
        if !self.last.is_empty() && !self.last.contains(&format!(" {}/{} ", self.total, self.total)) {
            let _ = writeln!(std::io::stderr());
        }
    }
}
