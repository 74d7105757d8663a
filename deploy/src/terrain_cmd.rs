//! `bismarc terrain`: the study zone as a picture (hillshade like the paper's
//! Fig. 9, with the caches, their 200 m circles and the lander), or exported
//! at full detail for other tools to check its statistics.

use std::process::ExitCode;

use anyhow::Context;

use world::terrain::export;

use crate::cli::TerrainArgs;
use crate::fleet_config;

pub fn run(args: &TerrainArgs) -> ExitCode {
    let started = std::time::Instant::now();
    let (config, world) = match fleet_config::world_for(args.config.as_deref(), args.seed) {
        Ok(cw) => cw,
        Err(code) => return code,
    };
    let result = (|| -> anyhow::Result<()> {
        if let Some(out) = &args.out {
            let file = std::fs::File::create(out).with_context(|| format!("cannot create {}", out.display()))?;
            world::map::write_terrain_png(&world, args.size, args.crude, std::io::BufWriter::new(file))?;
            println!(
                "wrote {} ({} px, {} m zone, built in {:.2} s)",
                out.display(),
                args.size,
                config.terrain.size_m,
                started.elapsed().as_secs_f64()
            );
        }
        if let Some(dir) = &args.export {
            let size = config.terrain.size_m;
            let region = args.region.map_or((0.0, 0.0, size, size), |r| (r[0], r[1], r[2], r[3]));
            std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
            export(world.terrain(), dir, region, args.cell)?;
            println!("wrote height.png, height.json, rocks.csv and craters.csv to {}", dir.display());
        }
        let t = world.terrain();
        let (lo, hi) = t.base_range_m();
        println!(
            "relief {:.1} m, {} craters, fitted Hurst exponent {:.2}, rock k {}",
            hi - lo,
            t.craters().len(),
            t.fitted_hurst(),
            config.terrain.rock_k
        );
        Ok(())
    })();
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bismarc terrain: {e:#}");
            ExitCode::FAILURE
        }
    }
}
