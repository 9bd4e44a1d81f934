//! `parse3d icp`: rigid registration of one point cloud to another.

use std::path::PathBuf;

use anyhow::Context;
use parse3d_cloud::icp::{IcpMode, IcpParams, IcpTarget};
use parse3d_cloud::io::{load_points, save_points};
use parse3d_cloud::normals::NormalParams;

/// The cost ICP minimises.
#[derive(Clone, Copy, clap::ValueEnum)]
#[value(rename_all = "snake_case")]
pub enum Mode {
    /// Point-to-point distances, rigid update by SVD.
    PointToPoint,
    /// Point-to-plane distances (target normals estimated from 6 neighbours).
    PointToPlane,
    /// Point-to-point distances, translation-only update.
    Translation,
}

/// Arguments of `parse3d icp`.
#[derive(clap::Args)]
pub struct Args {
    /// The source cloud to move (.ply, .obj, .off, .xyz, .txt, .pts).
    pub src: PathBuf,
    /// The target cloud (same formats).
    pub dst: PathBuf,
    /// What to minimise.
    #[arg(long, value_enum, default_value = "point_to_point")]
    pub mode: Mode,
    /// Maximum correspondence distance, in the clouds' units (metres).
    #[arg(long, default_value_t = 0.05)]
    pub max_distance: f32,
    /// Maximum number of iterations.
    #[arg(long, default_value_t = 30)]
    pub max_iterations: usize,
    /// Also write the aligned source cloud here (.ply or .xyz).
    #[arg(long)]
    pub output: Option<PathBuf>,
    /// Print the result as JSON (`dst_from_src` row-major) instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `parse3d icp`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let src = load_points(&args.src)?;
    let dst = load_points(&args.dst)?;
    let mode = match args.mode {
        Mode::PointToPoint => IcpMode::PointToPoint,
        Mode::PointToPlane => IcpMode::PointToPlane,
        Mode::Translation => IcpMode::Translation,
    };
    let target = match mode {
        IcpMode::PointToPlane => IcpTarget::with_estimated_normals(&dst, &NormalParams::default())?,
        _ => IcpTarget::new(&dst)?,
    };
    let params = IcpParams {
        mode,
        max_correspondence_distance: args.max_distance,
        max_iterations: args.max_iterations,
        ..Default::default()
    };
    let fit = target.align(&src, &params)?;
    if let Some(out) = &args.output {
        let moved = parse3d_cloud::icp::transform_points(&fit.dst_from_src, &src);
        save_points(out, &moved, None).with_context(|| format!("writing the aligned cloud {}", out.display()))?;
    }
    if args.json {
        let v = serde_json::json!({
            "dst_from_src": fit.dst_from_src,
            "rmse": fit.rmse,
            "fitness": fit.fitness,
            "correspondences": fit.correspondences,
            "iterations": fit.iterations,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!("dst_from_src:");
        for row in &fit.dst_from_src {
            println!("  {:>12.6} {:>12.6} {:>12.6} {:>12.6}", row[0], row[1], row[2], row[3]);
        }
        println!("rmse: {:.6}", fit.rmse);
        println!("fitness: {:.4} ({} correspondences)", fit.fitness, fit.correspondences);
        println!("iterations: {}", fit.iterations);
    }
    Ok(())
}
