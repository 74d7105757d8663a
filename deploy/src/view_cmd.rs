//! `bismarc view`: the stereo pair and the goal camera as a rover at a pose
//! sees them, side by side in one PNG.

use std::process::ExitCode;

use anyhow::Context;

use world::plot::Canvas;
use world::view::Cameras;

use crate::cli::ViewArgs;
use crate::fleet_config;

pub fn run(args: &ViewArgs) -> ExitCode {
    let (config, world) = match fleet_config::world_for(args.config.as_deref(), args.seed) {
        Ok(cw) => cw,
        Err(code) => return code,
    };
    let [x, y, heading_deg] = args.at;
    let size = world.terrain().size_m();
    if !(0.0..=size).contains(&x) || !(0.0..=size).contains(&y) {
        eprintln!("bismarc: --at {x},{y} lies outside the {size} m zone (0..{size} on both axes)");
        return ExitCode::from(2);
    }
    let result = (|| -> anyhow::Result<()> {
        let mut objects = Vec::new();
        world.objects_in_view(None, &mut objects);
        let mut cams = Cameras::new(&config.rover);
        cams.render(world.terrain(), x, y, heading_deg.to_radians(), &objects, true);
        let canvas = compose(&cams, x, y, heading_deg);
        let file = std::fs::File::create(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
        canvas.write_png(std::io::BufWriter::new(file))?;
        println!(
            "wrote {} (left, right at 130°, goal camera at 20°) from ({x}, {y}) heading {heading_deg}°",
            args.out.display()
        );
        Ok(())
    })();
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bismarc view: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Left | right | goal, gray to RGB, with a caption.
fn compose(cams: &Cameras, x: f64, y: f64, heading_deg: f64) -> Canvas {
    let (sw, sh) = (cams.stereo_model.width, cams.stereo_model.height);
    let (gw, gh) = (cams.goal_model.width, cams.goal_model.height);
    let (gap, top) = (8, 24);
    let width = 2 * sw + gw + 4 * gap;
    let height = top + sh + gap;
    let mut c = Canvas::new(width, height, [20, 20, 20]);
    let blit = |c: &mut Canvas, img: &[u8], w: usize, h: usize, x0: usize| {
        for row in 0..h {
            for col in 0..w {
                let g = img[row * w + col];
                c.rect(x0 + col, top + row, x0 + col + 1, top + row + 1, [g, g, g]);
            }
        }
    };
    blit(&mut c, &cams.stereo_image[..sw * sh], sw, sh, gap);
    blit(&mut c, &cams.stereo_image[sw * sh..], sw, sh, 2 * gap + sw);
    blit(&mut c, &cams.goal_image, gw, gh, 3 * gap + 2 * sw);
    c.text(
        gap,
        8,
        &format!("left | right (130 deg, 5 cm baseline) | goal (20 deg)   at {x:.0},{y:.0} heading {heading_deg:.0}"),
        [230, 230, 230],
    );
    c
}
