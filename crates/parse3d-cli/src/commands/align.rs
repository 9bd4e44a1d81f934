//! `parse3d align`: Manhattan alignment of a panorama, with an optional line
//! map and a JSON record of the rotation and vanishing points.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use parse3d_core::image::{load_rgb8, save_png};
use parse3d_pano::align::{AlignParams, align};
use parse3d_pano::level;
use parse3d_pano::linemap::{LineMapParams, line_map};

/// Arguments of `parse3d align`.
#[derive(clap::Args)]
pub struct Args {
    /// Input equirectangular panorama (PNG or JPEG, width = 2 x height).
    pub input: PathBuf,
    /// Output aligned panorama (PNG).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also write the 3-channel Manhattan line map of the aligned panorama (PNG).
    #[arg(long)]
    pub lines: Option<PathBuf>,
    /// Also write the record (the rotations aligned_from_input and level_from_input, the vanishing points,
    /// the timings) as a JSON file, as align.json of `parse3d layout`.
    #[arg(long, value_name = "A.json")]
    pub record: Option<PathBuf>,
    /// Print the record as JSON on stdout (otherwise one line: the rotation angle and tilt).
    #[arg(long)]
    pub json: bool,
    /// Seed of the vanishing-point search (same seed, same result).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Line width in the line map, pixels.
    #[arg(long, default_value_t = 1)]
    pub line_thickness: usize,
}

fn require_png(path: &Path, what: &str) -> anyhow::Result<()> {
    let ok = path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !ok {
        bail!("{what} {}: only PNG output is written, use a .png file name", path.display());
    }
    Ok(())
}

/// Runs `parse3d align`.
pub fn run(args: Args) -> anyhow::Result<()> {
    require_png(&args.output, "output")?;
    if let Some(p) = &args.lines {
        require_png(p, "line map")?;
    }
    let t0 = Instant::now();
    let img = load_rgb8(&args.input)?;
    let mut params = AlignParams::default();
    if let Some(seed) = args.seed {
        params.vanishing.seed = seed;
    }
    let result = align(&img, &params).with_context(|| format!("aligning {}", args.input.display()))?;
    save_png(&result.image, &args.output)?;
    let mut line_map_s = 0.0;
    if let Some(p) = &args.lines {
        let t = Instant::now();
        let lp = LineMapParams { thickness_px: args.line_thickness, ..LineMapParams::default() };
        let map = line_map(&result.segments, &result.aligned_from_input, img.width(), img.height(), &lp)?;
        line_map_s = t.elapsed().as_secs_f64();
        save_png(&map, p)?;
    }
    let input = args.input.display().to_string();
    let timings = [("line_map", line_map_s), ("total", t0.elapsed().as_secs_f64())];
    if let Some(p) = &args.record {
        result.write_json(p, &input, &timings)?;
    }
    if args.json {
        println!("{}", result.to_json(&input, &timings));
    } else {
        println!(
            "{}: turned by {:.2}° (tilt {:.2}°, yaw {:.2}° from level) -> {}",
            input,
            result.aligned_from_input.angle().to_degrees(),
            level::tilt_rad(&result.aligned_from_input).to_degrees(),
            level::yaw_from_level_rad(&result.aligned_from_input).to_degrees(),
            args.output.display()
        );
    }
    Ok(())
}
