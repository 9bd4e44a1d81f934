//! `parse3d fit-primitives` and `parse3d eval-primitives`: parse a shape into
//! oriented cuboids (the seed's Algorithm 6.2) and score cuboids against a mesh.

use std::path::PathBuf;

use anyhow::Context;
use parse3d_core::mesh::load_mesh;
use parse3d_primitives::input::{ShapePoints, load_shape};
use parse3d_primitives::{ParseParams, metrics, output, parse};
use parse3d_scene::rgbd;

use super::rgbd_to_cloud::DepthCamera;

/// Arguments of `parse3d fit-primitives`.
#[derive(clap::Args)]
pub struct Args {
    /// The shape: a mesh (.obj, .off, .ply, .glb, .gltf; its solid voxels, or its surface when it has no volume),
    /// a point cloud (.ply without faces, .xyz), or a depth map (.png; with --camera or --preset and --encoding).
    pub input: PathBuf,
    /// Output folder (created): primitives.json, primitives.glb, assignment.npy.
    #[arg(short, long)]
    pub output: PathBuf,
    /// At most this many primitives.
    #[arg(long = "max", default_value_t = 12)]
    pub max_primitives: usize,
    /// Seed of the random initialisations.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Voxels along the longest side of the working grid (thin parts need two across; sparse clouds fewer).
    #[arg(long, default_value_t = 40)]
    pub resolution: usize,
    /// Count the space a closed surface encloses as shape (for surface scans of closed objects).
    #[arg(long)]
    pub fill_enclosed: bool,
    /// Tighten each face to the outermost filled layer of the points it explains: boxes take their part's
    /// thickness (a higher IoU with both sides voxelised, a lower one by the seed's centre-inside protocol).
    #[arg(long)]
    pub tighten_to_layers: bool,
    /// Depth maps: their encoding and intrinsics.
    #[command(flatten)]
    pub depth_camera: DepthCamera,
    /// Print the result as one JSON object (primitives, coverage, seconds, output folder) instead of text.
    #[arg(long)]
    pub json: bool,
}

fn read_input(args: &Args) -> anyhow::Result<ShapePoints> {
    let is_png = args.input.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_png {
        return Ok(load_shape(&args.input)?);
    }
    let camera = args.depth_camera.camera()?;
    let depth = rgbd::read_depth(&args.input, args.depth_camera.encoding()?)?;
    let frame = rgbd::rgbd_points(&depth, None, &camera, f32::INFINITY)?;
    if frame.points.is_empty() {
        anyhow::bail!("{}: the depth map has no foreground (no valid depth)", args.input.display());
    }
    Ok(ShapePoints { points: frame.points, surface_only: true, mesh_without_volume: false })
}

/// Runs `parse3d fit-primitives`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let shape = read_input(&args)?;
    if shape.mesh_without_volume {
        eprintln!("{}: the mesh has no volume to sample, parsing its surface points", args.input.display());
    }
    let params = ParseParams {
        max_primitives: args.max_primitives,
        seed: args.seed,
        resolution: args.resolution,
        fill_enclosed: args.fill_enclosed,
        tighten_to_layers: args.tighten_to_layers,
        ..ParseParams::default()
    };
    let start = std::time::Instant::now();
    let result = parse(&shape.points, &params)?;
    let secs = start.elapsed().as_secs_f64();
    std::fs::create_dir_all(&args.output).with_context(|| format!("creating {}", args.output.display()))?;
    result.write(&args.output, shape.surface_only)?;
    if args.json {
        let doc = serde_json::json!({
            "input": args.input.display().to_string(),
            "primitives": result.primitives.len(),
            "coverage": result.coverage,
            "seconds": secs,
            "output": args.output.display().to_string(),
        });
        println!("{doc}");
        return Ok(());
    }
    println!(
        "{}: {} primitives, coverage {:.1} %, {:.3} s -> {}",
        args.input.display(),
        result.primitives.len(),
        100.0 * result.coverage,
        secs,
        args.output.display()
    );
    Ok(())
}

/// Arguments of `parse3d eval-primitives`.
#[derive(clap::Args)]
pub struct EvalArgs {
    /// primitives.json (as fit-primitives writes it).
    pub primitives: PathBuf,
    /// The ground-truth mesh.
    pub mesh: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `parse3d eval-primitives`.
pub fn run_eval(args: EvalArgs) -> anyhow::Result<()> {
    let text =
        std::fs::read_to_string(&args.primitives).map_err(|e| parse3d_core::CoreError::io(&args.primitives, e))?;
    let cuboids = output::read_cuboids(&text, &args.primitives.display().to_string())?;
    let mesh = load_mesh(&args.mesh)?;
    let iou = metrics::iou(&cuboids, &mesh)?;
    let iou_voxelised = metrics::iou_voxelised(&cuboids, &mesh)?;
    let distance = metrics::surface_to_surface(&cuboids, &mesh)?;
    if args.json {
        let doc = serde_json::json!({
            "primitives": cuboids.len(),
            "iou_30": iou,
            "iou_30_voxelised": iou_voxelised,
            "surface_distance": distance.normalised,
            "surface_distance_m": 0.5 * (distance.a_to_b + distance.b_to_a),
        });
        println!("{doc}");
    } else {
        println!("primitives: {}", cuboids.len());
        println!("3D IoU (30^3): {iou:.4}");
        println!("3D IoU (30^3, both voxelised): {iou_voxelised:.4}");
        println!("surface distance / diameter: {:.5}", distance.normalised);
    }
    Ok(())
}
