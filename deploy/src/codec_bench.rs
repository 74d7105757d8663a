//! `bismarc codec-bench`: the scout's image codec against OpenJPEG on
//! rendered rover views: PSNR at 0.25, 0.5, 1 and 2 bits per pixel, the bytes
//! each actually wrote, and the time to encode and decode one image.
//!
//! OpenJPEG runs as its command-line tools (`opj_compress -I`, the 9/7
//! irreversible wavelet, its best lossy mode, at `-r 8/bpp`), so its times
//! include starting a process and reading and writing files; ours are the
//! library calls alone. Without the tools the OpenJPEG columns stay empty.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};
use std::time::Instant;

use anyhow::{bail, Context};

use world::plot::{Canvas, Rgb};
use world::view::Cameras;

use crate::cli::CodecBenchArgs;
use crate::fleet_config;

const RATES_BPP: [f64; 4] = [0.25, 0.5, 1.0, 2.0];

/// Mean squared error of `b` against `a`, per 8-bit pixel.
fn mse(a: &[u8], b: &[u8]) -> f64 {
    let se: f64 = a.iter().zip(b).map(|(x, y)| (f64::from(*x) - f64::from(*y)).powi(2)).sum();
    se / a.len().max(1) as f64
}

impl Sample {
    /// PSNR in dB; infinite for a lossless image.
    fn psnr_db(&self) -> f64 {
        10.0 * (255.0f64 * 255.0 / self.mse).log10()
    }
}

/// One codec's result on one image at one rate.
#[derive(Debug, Clone, Copy)]
struct Sample {
    bytes: usize,
    /// Mean squared error per pixel (0 when lossless).
    mse: f64,
    encode_us: f64,
    decode_us: f64,
}

struct Row {
    view: usize,
    pose: [f64; 3],
    rate: f64,
    ours: Sample,
    opj: Option<Sample>,
}

pub fn run(args: &CodecBenchArgs) -> ExitCode {
    let (config, world) = match fleet_config::world_for(args.config.as_deref(), args.seed) {
        Ok(cw) => cw,
        Err(code) => return code,
    };
    match bench(args, &config, &world) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bismarc codec-bench: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Seeded poses spread over the zone, away from its edges (splitmix64, so no RNG crate is needed here).
fn poses(seed: u64, n: usize, size_m: f64) -> Vec<[f64; 3]> {
    let mut s = seed ^ 0x5eed_c0de;
    let mut unit = move || {
        s = s.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        (z ^ (z >> 31)) as f64 / u64::MAX as f64
    };
    (0..n).map(|_| [size_m * (0.1 + 0.8 * unit()), size_m * (0.1 + 0.8 * unit()), 360.0 * unit()]).collect()
}

fn bench(args: &CodecBenchArgs, config: &protocol::config::MissionConfig, world: &world::World) -> anyhow::Result<()> {
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    let work = args.out.join("opj-work");
    let opj = opj_available();
    if opj {
        std::fs::create_dir_all(&work).with_context(|| format!("cannot create {}", work.display()))?;
    } else {
        println!(
            "opj_compress/opj_decompress not found (Debian: apt install libopenjp2-tools): OpenJPEG columns left empty"
        );
    }
    let mut objects = Vec::new();
    world.objects_in_view(None, &mut objects);
    let mut cams = Cameras::new(&config.rover);
    let (w, h) = (cams.stereo_model.width, cams.stereo_model.height);
    let (w16, h16) = (u16::try_from(w)?, u16::try_from(h)?);
    let mut rows = Vec::new();
    for (view, pose) in poses(args.seed, args.views as usize, world.terrain().size_m()).into_iter().enumerate() {
        cams.render(world.terrain(), pose[0], pose[1], pose[2].to_radians(), &objects, false);
        let image = cams.stereo_image[..w * h].to_vec();
        let pgm = work.join(format!("view{view:02}.pgm"));
        if opj {
            write_pgm(&pgm, &image, w, h)?;
        }
        for rate in RATES_BPP {
            let budget = (rate * (w * h) as f64 / 8.0).floor() as usize;
            let ours = ours(&image, w16, h16, budget)?;
            let opj = if opj { Some(openjpeg(&pgm, &image, rate)?) } else { None };
            rows.push(Row { view, pose, rate, ours, opj });
        }
    }
    if opj {
        std::fs::remove_dir_all(&work).with_context(|| format!("cannot remove {}", work.display()))?;
    }
    let pixels = (w * h) as f64;
    write_views_csv(&args.out.join("codec_views.csv"), &rows, pixels)?;
    let summary = summarize(&rows);
    write_summary_csv(&args.out.join("codec.csv"), &summary, pixels)?;
    let png = args.out.join("codec.png");
    let file = std::fs::File::create(&png).with_context(|| format!("cannot create {}", png.display()))?;
    plot(&summary, args.views as usize, w, h, pixels).write_png(std::io::BufWriter::new(file))?;
    print!("{}", table(&summary, args.views as usize, w, h, pixels));
    println!(
        "wrote {}, {} and {}",
        args.out.join("codec.csv").display(),
        args.out.join("codec_views.csv").display(),
        png.display()
    );
    Ok(())
}

/// Our codec, timed as the best of three runs (the machine is shared).
fn ours(image: &[u8], w: u16, h: u16, budget: usize) -> anyhow::Result<Sample> {
    let (mut encode_us, mut decode_us) = (f64::INFINITY, f64::INFINITY);
    let mut bytes = Vec::new();
    let mut pixels = Vec::new();
    for _ in 0..3 {
        let t = Instant::now();
        bytes = protocol::codec::encode(image, w, h, budget)?;
        encode_us = encode_us.min(t.elapsed().as_secs_f64() * 1e6);
        let t = Instant::now();
        pixels = protocol::codec::decode(&bytes)?.pixels;
        decode_us = decode_us.min(t.elapsed().as_secs_f64() * 1e6);
    }
    Ok(Sample { bytes: bytes.len(), mse: mse(image, &pixels), encode_us, decode_us })
}

fn opj_available() -> bool {
    ["opj_compress", "opj_decompress"]
        .iter()
        .all(|tool| Command::new(tool).arg("-h").stdout(Stdio::null()).stderr(Stdio::null()).status().is_ok())
}

fn run_tool(mut cmd: Command) -> anyhow::Result<f64> {
    let t = Instant::now();
    let out =
        cmd.stdout(Stdio::null()).stderr(Stdio::piped()).output().with_context(|| format!("cannot run {cmd:?}"))?;
    let us = t.elapsed().as_secs_f64() * 1e6;
    if !out.status.success() {
        bail!("{cmd:?} failed: {}", String::from_utf8_lossy(&out.stderr).trim());
    }
    Ok(us)
}

fn openjpeg(pgm: &Path, image: &[u8], rate: f64) -> anyhow::Result<Sample> {
    let j2k = pgm.with_extension(format!("{rate}.j2k"));
    let back = pgm.with_extension(format!("{rate}.out.pgm"));
    let mut enc = Command::new("opj_compress");
    enc.arg("-i").arg(pgm).arg("-o").arg(&j2k).arg("-I").arg("-r").arg(format!("{}", 8.0 / rate));
    let encode_us = run_tool(enc)?;
    let mut dec = Command::new("opj_decompress");
    dec.arg("-i").arg(&j2k).arg("-o").arg(&back);
    let decode_us = run_tool(dec)?;
    let bytes = std::fs::metadata(&j2k).with_context(|| format!("cannot stat {}", j2k.display()))?.len() as usize;
    let pixels = read_pgm(&back)?;
    if pixels.len() != image.len() {
        bail!("{} has {} pixels, expected {}", back.display(), pixels.len(), image.len());
    }
    Ok(Sample { bytes, mse: mse(image, &pixels), encode_us, decode_us })
}

fn write_pgm(path: &Path, image: &[u8], w: usize, h: usize) -> anyhow::Result<()> {
    let mut f = std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    write!(f, "P5\n{w} {h}\n255\n")?;
    f.write_all(image)?;
    Ok(())
}

/// The pixels of a binary 8-bit PGM (P5), comments allowed in the header.
fn read_pgm(path: &Path) -> anyhow::Result<Vec<u8>> {
    let data = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut fields = Vec::new();
    let mut i = 0;
    while fields.len() < 4 && i < data.len() {
        match data[i] {
            b'#' => {
                while i < data.len() && data[i] != b'\n' {
                    i += 1;
                }
            }
            c if c.is_ascii_whitespace() => i += 1,
            _ => {
                let start = i;
                while i < data.len() && !data[i].is_ascii_whitespace() {
                    i += 1;
                }
                fields.push(String::from_utf8_lossy(&data[start..i]).into_owned());
            }
        }
    }
    let number = |k: usize| fields.get(k).and_then(|f| f.parse::<usize>().ok());
    match (fields.first().map(String::as_str), number(1), number(2), number(3)) {
        (Some("P5"), Some(w), Some(h), Some(255)) if data.len() - i > w * h => Ok(data[i + 1..i + 1 + w * h].to_vec()),
        _ => bail!("{} is not an 8-bit binary PGM", path.display()),
    }
}

/// Means over the views at one rate (PSNR of the mean squared error, so a lossless view counts as zero error, not as infinity).
struct RateSummary {
    rate: f64,
    ours: Sample,
    opj: Option<Sample>,
}

fn mean(samples: &[Sample]) -> Sample {
    let n = samples.len().max(1) as f64;
    let sum = |f: fn(&Sample) -> f64| samples.iter().map(f).sum::<f64>() / n;
    Sample {
        bytes: (sum(|s| s.bytes as f64)).round() as usize,
        mse: sum(|s| s.mse),
        encode_us: sum(|s| s.encode_us),
        decode_us: sum(|s| s.decode_us),
    }
}

fn summarize(rows: &[Row]) -> Vec<RateSummary> {
    RATES_BPP
        .iter()
        .map(|&rate| {
            let at: Vec<&Row> = rows.iter().filter(|r| r.rate == rate).collect();
            let ours: Vec<Sample> = at.iter().map(|r| r.ours).collect();
            let opj: Option<Vec<Sample>> = at.iter().map(|r| r.opj).collect();
            RateSummary { rate, ours: mean(&ours), opj: opj.filter(|v| !v.is_empty()).map(|v| mean(&v)) }
        })
        .collect()
}

fn cells(s: Option<Sample>, pixels: f64) -> String {
    s.map_or_else(
        || ",,,,".to_owned(),
        |s| {
            format!(
                "{},{:.4},{:.3},{:.0},{:.0}",
                s.bytes,
                s.bytes as f64 * 8.0 / pixels,
                s.psnr_db(),
                s.encode_us,
                s.decode_us
            )
        },
    )
}

const SAMPLE_COLUMNS: &str = "bytes,bpp,psnr_db,encode_us,decode_us";

fn columns(prefix: &str) -> String {
    SAMPLE_COLUMNS.split(',').map(|c| format!("{prefix}_{c}")).collect::<Vec<_>>().join(",")
}

fn write_views_csv(path: &PathBuf, rows: &[Row], pixels: f64) -> anyhow::Result<()> {
    let mut s = format!("view,x_m,y_m,heading_deg,target_bpp,{},{}\n", columns("ours"), columns("opj"));
    for r in rows {
        let _ = writeln!(
            s,
            "{},{:.1},{:.1},{:.1},{},{},{}",
            r.view,
            r.pose[0],
            r.pose[1],
            r.pose[2],
            r.rate,
            cells(Some(r.ours), pixels),
            cells(r.opj, pixels)
        );
    }
    std::fs::write(path, s).with_context(|| format!("cannot write {}", path.display()))
}

fn write_summary_csv(path: &PathBuf, summary: &[RateSummary], pixels: f64) -> anyhow::Result<()> {
    let mut s = format!("target_bpp,{},{},psnr_gap_db\n", columns("ours"), columns("opj"));
    for r in summary {
        let gap = r.opj.map_or(String::new(), |o| format!("{:.3}", r.ours.psnr_db() - o.psnr_db()));
        let _ = writeln!(s, "{},{},{},{gap}", r.rate, cells(Some(r.ours), pixels), cells(r.opj, pixels));
    }
    std::fs::write(path, s).with_context(|| format!("cannot write {}", path.display()))
}

fn table(summary: &[RateSummary], views: usize, w: usize, h: usize, pixels: f64) -> String {
    let mut s = format!("image codec, mean of {views} rover views of {w}x{h} (OpenJPEG: opj_compress -I, times include process start)\n");
    s += "  target |  ours: bpp   PSNR dB  enc us  dec us | OpenJPEG: bpp   PSNR dB  enc us  dec us |  gap dB\n";
    for r in summary {
        let o = r.ours;
        let _ = write!(
            s,
            "  {:>6} | {:>10.3} {:>9.2} {:>7.0} {:>7.0} |",
            r.rate,
            o.bytes as f64 * 8.0 / pixels,
            o.psnr_db(),
            o.encode_us,
            o.decode_us
        );
        s += match r.opj {
            Some(j) => format!(
                " {:>13.3} {:>9.2} {:>7.0} {:>7.0} | {:>+7.2}\n",
                j.bytes as f64 * 8.0 / pixels,
                j.psnr_db(),
                j.encode_us,
                j.decode_us,
                o.psnr_db() - j.psnr_db()
            ),
            None => format!(" {:>13} {:>9} {:>7} {:>7} | {:>7}\n", "-", "-", "-", "-", "-"),
        }
        .as_str();
    }
    s
}

const OURS: Rgb = [200, 40, 40];
const OPJ: Rgb = [40, 110, 200];
const INK: Rgb = [30, 30, 30];
const GRID: Rgb = [225, 225, 225];

/// A codec's colour, name and (bits per pixel, PSNR dB) points.
type Curve = (Rgb, &'static str, Vec<(f64, f64)>);

/// PSNR against actual bits per pixel, one curve per codec.
fn plot(summary: &[RateSummary], views: usize, w: usize, h: usize, pixels: f64) -> Canvas {
    let (width, height, left, top, plot_w, plot_h) = (640, 420, 60, 50, 550, 320);
    let mut c = Canvas::new(width, height, [255, 255, 255]);
    let curves: Vec<Curve> = [
        (OURS, "ours (9/7 + context bit planes)", summary.iter().map(|r| Some(r.ours)).collect::<Vec<_>>()),
        (OPJ, "OpenJPEG opj_compress -I", summary.iter().map(|r| r.opj).collect()),
    ]
    .into_iter()
    .map(|(color, name, samples)| {
        let points = samples
            .iter()
            .flatten()
            .map(|s| (s.bytes as f64 * 8.0 / pixels, s.psnr_db()))
            .filter(|p| p.1.is_finite())
            .collect();
        (color, name, points)
    })
    .collect();
    let all = curves.iter().flat_map(|c| c.2.iter());
    let lo = (all.clone().map(|p| p.1).fold(f64::INFINITY, f64::min) / 5.0).floor() * 5.0;
    let hi = (all.map(|p| p.1).fold(f64::NEG_INFINITY, f64::max) / 5.0).ceil() * 5.0;
    let (lo, hi) = if lo.is_finite() && hi > lo { (lo, hi) } else { (0.0, 50.0) };
    let x_max = 2.25;
    let to_px = |(bpp, db): (f64, f64)| {
        (left as f64 + bpp / x_max * plot_w as f64, top as f64 + (hi - db) / (hi - lo) * plot_h as f64)
    };
    c.text(8, 8, &format!("PSNR vs bits per pixel, mean of {views} rover views ({w}x{h} gray)"), INK);
    let mut db = lo;
    while db <= hi {
        let (_, y) = to_px((0.0, db));
        c.rect(left, y as usize, left + plot_w, y as usize + 1, GRID);
        c.text(8, (y as usize).saturating_sub(4), &format!("{db:.0} dB"), INK);
        db += 5.0;
    }
    for bpp in [0.25, 0.5, 1.0, 1.5, 2.0] {
        let (x, _) = to_px((bpp, lo));
        c.rect(x as usize, top, x as usize + 1, top + plot_h, GRID);
        c.text((x as usize).saturating_sub(12), top + plot_h + 8, &format!("{bpp}"), INK);
    }
    c.text(left + plot_w / 2 - 60, top + plot_h + 24, "bits per pixel (actual)", INK);
    c.rect(left, top + plot_h, left + plot_w, top + plot_h + 1, INK);
    c.rect(left, top, left + 1, top + plot_h, INK);
    for (k, (color, name, points)) in curves.iter().enumerate() {
        for pair in points.windows(2) {
            c.line(to_px(pair[0]), to_px(pair[1]), 2.0, *color);
        }
        for p in points {
            let (x, y) = to_px(*p);
            c.disc(x, y, 4.0, *color);
        }
        let ly = 26 + k * 12;
        c.rect(left + 10, ly, left + 20, ly + 8, *color);
        c.text(left + 26, ly, name, INK);
    }
    c
}
