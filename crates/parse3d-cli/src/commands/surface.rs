//! `parse3d refine-cloud` and `parse3d reconstruct`: surfaces from point clouds (`parse3d-surface`).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use parse3d_cloud::io::{load_points, save_points};
use parse3d_core::mesh::save_mesh;
use parse3d_surface::{Method, ReconstructParams, RefineParams, Surface, reconstruct, refine_cloud};

/// The reconstruction method on the command line.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum MethodArg {
    /// The FSSR-like floating-scale implicit surface (the seed's).
    Fssr,
    /// Screened Poisson reconstruction on a dense grid.
    Poisson,
}

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Self {
        match m {
            MethodArg::Fssr => Method::Fssr,
            MethodArg::Poisson => Method::Poisson,
        }
    }
}

/// Arguments of `parse3d refine-cloud`.
#[derive(clap::Args)]
pub struct RefineArgs {
    /// The input cloud (.ply, .obj, .off, .xyz, .txt, .pts).
    pub input: PathBuf,
    /// The refined cloud (.ply, with normals).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also write the smoothed surface (.ply, .obj or .glb).
    #[arg(long)]
    pub mesh: Option<PathBuf>,
    /// Points in the refined cloud.
    #[arg(long, default_value_t = 2466)]
    pub points: usize,
    /// The surface reconstruction method.
    #[arg(long, value_enum, default_value_t = MethodArg::Fssr)]
    pub method: MethodArg,
    /// Print one JSON object (input and output counts, the surface, seconds) instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `parse3d reconstruct`.
#[derive(clap::Args)]
pub struct ReconstructArgs {
    /// The input cloud (.ply, .obj, .off, .xyz, .txt, .pts).
    pub input: PathBuf,
    /// The surface (.ply, .obj or .glb).
    #[arg(short, long)]
    pub output: PathBuf,
    /// The surface reconstruction method.
    #[arg(long, value_enum, default_value_t = MethodArg::Fssr)]
    pub method: MethodArg,
    /// Poisson grid depth (4..=8).
    #[arg(long, default_value_t = 7)]
    pub depth: u32,
    /// Print one JSON object (input count, the surface, seconds) instead of text.
    #[arg(long)]
    pub json: bool,
}

fn describe(s: &Surface) -> String {
    let shape = if s.planar {
        "planar input: no closed surface is possible, the surface is an open sheet"
    } else if s.closed {
        "closed"
    } else {
        "open"
    };
    format!("{} vertices, {} triangles, {shape}", s.mesh.positions.len(), s.mesh.triangles.len())
}

/// The surface's figures as JSON.
fn surface_json(s: &Surface) -> serde_json::Value {
    serde_json::json!({
        "vertices": s.mesh.positions.len(),
        "triangles": s.mesh.triangles.len(),
        "closed": s.closed,
        "planar": s.planar,
    })
}

/// Runs `parse3d refine-cloud`.
pub fn run_refine(args: RefineArgs) -> anyhow::Result<()> {
    let points = load_points(&args.input)?;
    let mut params = RefineParams { points: args.points, ..Default::default() };
    params.reconstruct.method = args.method.into();
    let t = Instant::now();
    let refined = refine_cloud(&points, &params).with_context(|| format!("refining {}", args.input.display()))?;
    let secs = t.elapsed().as_secs_f64();
    save_points(&args.output, &refined.points, Some(&refined.normals))?;
    if let Some(mesh) = &args.mesh {
        save_mesh(&refined.surface.mesh, mesh)?;
    }
    if args.json {
        let doc = serde_json::json!({
            "input_points": points.len(),
            "points": refined.points.len(),
            "surface": surface_json(&refined.surface),
            "seconds": secs,
            "output": args.output.display().to_string(),
        });
        println!("{doc}");
    } else {
        println!(
            "{} points -> {} points in {secs:.3} s; surface: {}",
            points.len(),
            refined.points.len(),
            describe(&refined.surface)
        );
    }
    Ok(())
}

/// Runs `parse3d reconstruct`.
pub fn run_reconstruct(args: ReconstructArgs) -> anyhow::Result<()> {
    let points = load_points(&args.input)?;
    let mut params = ReconstructParams { method: args.method.into(), ..Default::default() };
    params.poisson.depth = args.depth;
    let t = Instant::now();
    let surface = reconstruct(&points, &params).with_context(|| format!("reconstructing {}", args.input.display()))?;
    let secs = t.elapsed().as_secs_f64();
    save_mesh(&surface.mesh, &args.output)?;
    if args.json {
        let doc = serde_json::json!({
            "input_points": points.len(),
            "surface": surface_json(&surface),
            "seconds": secs,
            "output": args.output.display().to_string(),
        });
        println!("{doc}");
    } else {
        println!("{} points -> {} in {secs:.3} s", points.len(), describe(&surface));
    }
    Ok(())
}
