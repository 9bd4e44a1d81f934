//! `parse3d synth-room`: render a random synthetic Manhattan room with its
//! ground truth (`label_cor` corners, metadata JSON).

use std::path::PathBuf;

use anyhow::Context;
use parse3d_pano::synth::{SynthOptions, generate};

/// Arguments of `parse3d synth-room`.
#[derive(clap::Args)]
pub struct Args {
    /// Seed of the room; the same seed and options give the same files.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Panorama width in pixels (even); the height is half of it.
    #[arg(long, default_value_t = 1024)]
    pub width: usize,
    /// Wall count: `N` or a range `MIN..MAX` (even numbers, 4 to 16).
    #[arg(long, value_parser = parse_walls, conflicts_with_all = ["min_walls", "max_walls"])]
    pub walls: Option<(usize, usize)>,
    /// Fewest walls (even, at least 4).
    #[arg(long, default_value_t = 4)]
    pub min_walls: usize,
    /// Most walls (even, at most 16).
    #[arg(long, default_value_t = 12)]
    pub max_walls: usize,
    /// Largest camera tilt, degrees (the tilt is uniform in [min-tilt-deg, tilt-deg]).
    #[arg(long, default_value_t = 0.0)]
    pub tilt_deg: f64,
    /// Smallest camera tilt, degrees.
    #[arg(long, default_value_t = 0.0)]
    pub min_tilt_deg: f64,
    /// Keep the walls along the panorama's axes (no random room yaw).
    #[arg(long)]
    pub no_yaw: bool,
    /// Number of furniture boxes (0 to 8).
    #[arg(long, default_value_t = 3)]
    pub furniture: usize,
    /// Render one sample per pixel instead of 2x2.
    #[arg(long)]
    pub no_supersample: bool,
    /// Amplitude of the per-pixel noise in [0, 0.2].
    #[arg(long, default_value_t = 0.012)]
    pub noise: f32,
    /// The realistic look: procedural furniture of eight classes (against walls and standing free), open
    /// doorways showing the next room, plaster and wallpaper, random exposure, white balance and vignetting.
    #[arg(long)]
    pub realistic: bool,
    /// The panorama to write (PNG).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also write the corners as a HorizonNet label_cor text file.
    #[arg(long)]
    pub label: Option<PathBuf>,
    /// Also write the ground truth (heights, rotations, corners, furniture) as a JSON file.
    #[arg(long, value_name = "M.json")]
    pub truth: Option<PathBuf>,
    /// Print the ground truth as JSON on stdout instead of the one-line summary.
    #[arg(long)]
    pub json: bool,
}

/// Parses `N` or `MIN..MAX` (also `MIN..=MAX`).
fn parse_walls(s: &str) -> Result<(usize, usize), String> {
    let num = |t: &str| t.trim().parse::<usize>().map_err(|_| format!("expected a wall count or MIN..MAX, got {s:?}"));
    match s.split_once("..") {
        Some((a, b)) => Ok((num(a)?, num(b.strip_prefix('=').unwrap_or(b))?)),
        None => num(s).map(|n| (n, n)),
    }
}

/// Runs `parse3d synth-room`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let (min_walls, max_walls) = args.walls.unwrap_or((args.min_walls, args.max_walls));
    let opts = SynthOptions {
        width: args.width,
        min_walls,
        max_walls,
        min_tilt_deg: args.min_tilt_deg,
        max_tilt_deg: args.tilt_deg,
        random_yaw: !args.no_yaw,
        furniture: args.furniture,
        supersample: !args.no_supersample,
        noise: args.noise,
        realistic: args.realistic,
        ..SynthOptions::default()
    };
    let room = generate(args.seed, &opts).with_context(|| format!("synth-room seed {}", args.seed))?;
    room.save_png(&args.output)?;
    if let Some(path) = &args.label {
        room.write_label_cor(path)?;
    }
    if let Some(path) = &args.truth {
        room.write_json(path)?;
    }
    if args.json {
        println!("{}", room.metadata_json());
        return Ok(());
    }
    println!(
        "{}: {}x{}, {} walls, camera {:.2} m, ceiling {:.2} m, yaw {:.1}°, tilt {:.1}°",
        args.output.display(),
        room.image.width(),
        room.image.height(),
        room.wall_count(),
        room.camera_height_m,
        room.ceiling_height_m(),
        room.room_yaw_rad.to_degrees(),
        room.tilt_rad.to_degrees()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::parse_walls;

    #[test]
    fn wall_ranges_parse() {
        assert_eq!(parse_walls("6"), Ok((6, 6)));
        assert_eq!(parse_walls("4..10"), Ok((4, 10)));
        assert_eq!(parse_walls("4..=8"), Ok((4, 8)));
        assert!(parse_walls("four").is_err());
        assert!(parse_walls("4..").is_err());
    }
}
