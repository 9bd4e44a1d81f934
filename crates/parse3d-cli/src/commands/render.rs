//! `parse3d render`: the depth image of a mesh seen by a pinhole or panoramic camera.

use std::path::PathBuf;

use anyhow::bail;
use parse3d_core::Image;
use parse3d_scene::render::{Camera, EquirectView, PinholeView, RenderOptions, render};

/// Arguments of `parse3d render`.
#[derive(clap::Args)]
pub struct Args {
    /// The mesh to render (.obj, .glb, .gltf, .ply, .off), in world coordinates (metres).
    pub mesh: PathBuf,
    /// Pinhole camera JSON: {"fx", "fy", "cx", "cy", "width", "height"} and an optional
    /// row-major 4x4 "world_from_camera" (see CONVENTIONS.md, "Pinhole camera").
    #[arg(long, required_unless_present = "panorama", conflicts_with = "panorama")]
    pub camera: Option<PathBuf>,
    /// Render a WIDTH x WIDTH/2 equirectangular panorama from the world origin instead;
    /// its depth is the ray length, not z.
    #[arg(long, value_name = "WIDTH")]
    pub panorama: Option<usize>,
    /// Output depth: .png (16-bit millimetres, 0 = no hit or beyond 65.535 m) or .npy (f32 metres, 0 = no hit).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Print the result as one JSON object on stdout instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `parse3d render`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let ext = args.output.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("png" | "npy")) {
        bail!("{}: the output must end in .png or .npy", args.output.display());
    }
    let mesh = parse3d_core::mesh::load_mesh(&args.mesh)?;
    let camera = match (&args.camera, args.panorama) {
        (Some(path), _) => Camera::Pinhole(PinholeView::read_json(path)?),
        (None, Some(w)) => Camera::Equirect(EquirectView::new(w, w / 2)),
        (None, None) => bail!("give --camera CAMERA.json or --panorama WIDTH"),
    };
    let maps = render(&[&mesh], &camera, RenderOptions::default())?;
    let depth = maps.depth_m;
    let (w, h) = (depth.width(), depth.height());
    if ext.as_deref() == Some("npy") {
        parse3d_core::npy::write_npy(&args.output, &[h, w], depth.data())?;
    } else {
        let mm: Vec<u16> = depth
            .data()
            .iter()
            .map(|&z| {
                let v = (z as f64 * 1000.0).round();
                if v > 0.0 && v <= u16::MAX as f64 { v as u16 } else { 0 }
            })
            .collect();
        parse3d_core::image::save_png16(&Image::from_vec(w, h, 1, mm)?, &args.output)?;
    }
    let hits = depth.data().iter().filter(|&&z| z > 0.0).count();
    if args.json {
        println!(
            "{}",
            serde_json::json!({"output": args.output.display().to_string(), "width": w, "height": h, "hits": hits})
        );
    } else {
        println!("{}: {w} x {h}, {hits} pixels hit", args.output.display());
    }
    Ok(())
}
