//! `parse3d synth-scene`: furnished rooms seen by a Kinect-like RGB-D camera,
//! with their ground truth (see `parse3d_scene::synth::files`).

use std::path::PathBuf;

use anyhow::Context;
use parse3d_scene::synth::{Library, SynthSceneParams, synth_scene};

use crate::exit::{PartialFailure, one_line};

/// Arguments of `parse3d synth-scene`.
#[derive(clap::Args)]
pub struct Args {
    /// Seed of the (first) scene; the same seed, options and library give the same files.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The scene folder (with --count: the folder of the scene folders <seed>/). A folder that
    /// exists is replaced only when it is empty or a scene folder.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Furnish from a mesh library DIR/<class>/<name>.{obj,off,ply,glb} (z up, metres) instead of
    /// procedural furniture; meshes that cannot be read are skipped with a warning.
    #[arg(long)]
    pub library: Option<PathBuf>,
    /// Objects per scene: N or MIN-MAX (0 to 20).
    #[arg(long, value_parser = parse_objects, default_value = "3-12")]
    pub objects: (usize, usize),
    /// How many scenes: seeds SEED..SEED+COUNT, written to OUTPUT/<seed>/.
    #[arg(long)]
    pub count: Option<u64>,
    /// Write the clean depth as depth.png too (no Kinect noise).
    #[arg(long)]
    pub no_noise: bool,
    /// Print one JSON object on stdout (per scene: folder, seed, room shape, kind, objects, objects in view,
    /// camera height) instead of one line per scene.
    #[arg(long)]
    pub json: bool,
}

/// Parses `N` or `MIN-MAX`.
fn parse_objects(s: &str) -> Result<(usize, usize), String> {
    let num =
        |t: &str| t.trim().parse::<usize>().map_err(|_| format!("expected an object count N or MIN-MAX, got {s:?}"));
    match s.split_once('-') {
        Some((a, b)) => Ok((num(a)?, num(b)?)),
        None => num(s).map(|n| (n, n)),
    }
}

/// Runs `parse3d synth-scene`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let mut params = SynthSceneParams { objects: [args.objects.0, args.objects.1], ..SynthSceneParams::default() };
    params.sensor.enabled = !args.no_noise;
    params.validate()?;
    let library = match &args.library {
        Some(dir) => {
            let lib = Library::read(dir)?;
            for s in &lib.skipped {
                eprintln!("parse3d: warning: {}: skipped: {}", s.path.display(), s.reason);
            }
            Some(lib)
        }
        None => None,
    };
    let seeds: Vec<u64> = match args.count {
        Some(k) => (0..k).map(|i| args.seed.wrapping_add(i)).collect(),
        None => vec![args.seed],
    };
    let mut failed = 0usize;
    let mut records = Vec::new();
    for (i, &seed) in seeds.iter().enumerate() {
        let dir = if args.count.is_some() { args.output.join(seed.to_string()) } else { args.output.clone() };
        let made = synth_scene(seed, &params, library.as_ref())
            .map_err(anyhow::Error::from)
            .and_then(|scene| scene.write(&dir).map(|()| scene).map_err(anyhow::Error::from))
            .with_context(|| format!("synth-scene seed {seed}"));
        let scene = match made {
            Ok(scene) => scene,
            Err(e) if seeds.len() > 1 => {
                failed += 1;
                eprintln!("parse3d: error: {}", one_line(&e));
                continue;
            }
            Err(e) => return Err(e),
        };
        if args.json {
            records.push(serde_json::json!({
                "output": dir.display().to_string(),
                "seed": seed,
                "shape": scene.room.shape.to_string(),
                "kind": scene.kind.to_string(),
                "objects": scene.objects.len(),
                "visible_objects": scene.visible_objects(),
                "camera_height_m": scene.view.world_from_camera[(2, 3)],
            }));
            continue;
        }
        let counter = if args.count.is_some() { format!("[{}/{}] ", i + 1, seeds.len()) } else { String::new() };
        println!(
            "{counter}{}: seed {seed}, {} {}, {} objects ({} in view), camera {:.2} m",
            dir.display(),
            scene.room.shape,
            scene.kind,
            scene.objects.len(),
            scene.visible_objects(),
            scene.view.world_from_camera[(2, 3)],
        );
    }
    if args.json {
        println!("{}", serde_json::json!({"scenes": records, "done": seeds.len() - failed, "failed": failed}));
    }
    match failed {
        0 => Ok(()),
        f if f == seeds.len() => anyhow::bail!("all {f} scenes failed (see above)"),
        f => Err(PartialFailure(format!("{f} of {} scenes failed (see above)", seeds.len())).into()),
    }
}

#[cfg(test)]
mod tests {
    use super::parse_objects;

    #[test]
    fn object_ranges_parse() {
        assert_eq!(parse_objects("5"), Ok((5, 5)));
        assert_eq!(parse_objects("3-12"), Ok((3, 12)));
        assert!(parse_objects("three").is_err());
        assert!(parse_objects("3-").is_err());
    }
}
