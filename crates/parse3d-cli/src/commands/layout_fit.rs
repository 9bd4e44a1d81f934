//! `parse3d layout-fit`: a metric Manhattan room from saved network outputs
//! (HorizonNet `bon`/`cor` or LayoutNet edge/corner maps, as `.npy`).

use std::path::PathBuf;

use anyhow::{Context, bail};
use parse3d_core::image::{load_rgb8, save_png};
use parse3d_core::npy::read_npy;
use parse3d_layout::fit::{Fit1dParams, Fit2dParams, FitMode, check_1d_shapes, check_2d_shapes, fit_1d, fit_2d};
use parse3d_layout::formats::layout_json;
use parse3d_layout::overlay::{OverlayStyle, draw_layout};

/// Arguments of `parse3d layout-fit`.
#[derive(clap::Args)]
pub struct Args {
    /// HorizonNet boundary output `bon`, shape [2, W] (radians, positive downward).
    #[arg(long, requires = "cor", conflicts_with_all = ["edges", "corners"])]
    pub bon: Option<PathBuf>,
    /// HorizonNet wall-wall probability `cor`, shape [W] or [1, W] (after the sigmoid).
    #[arg(long, requires = "bon")]
    pub cor: Option<PathBuf>,
    /// LayoutNet edge maps, shape [3, H, W] (wall-wall, ceiling-wall, floor-wall).
    #[arg(long, requires = "corners")]
    pub edges: Option<PathBuf>,
    /// LayoutNet corner map, shape [1, H, W] or [H, W].
    #[arg(long, requires = "edges")]
    pub corners: Option<PathBuf>,
    /// Room shape: auto, cuboid or general.
    #[arg(long, default_value = "auto")]
    pub mode: String,
    /// Camera height above the floor, metres (sets the scale).
    #[arg(long, default_value_t = 1.6)]
    pub camera_height: f64,
    /// The panorama the outputs were computed from (equirectangular, 2:1): the
    /// glb is then textured with it and overlay.png shows the fitted
    /// boundaries on it.
    #[arg(long)]
    pub image: Option<PathBuf>,
    /// Output folder (created if missing): layout.json, layout.glb and, with
    /// --image, overlay.png.
    #[arg(short, long)]
    pub output: PathBuf,
}

/// Runs `parse3d layout-fit`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let mode: FitMode = args.mode.parse()?;
    let pano = args.image.as_deref().map(load_rgb8).transpose()?;
    let (fit, width, height) = match (&args.bon, &args.cor, &args.edges, &args.corners) {
        (Some(bon), Some(cor), None, None) => {
            let b = read_npy(bon)?;
            let c = read_npy(cor)?;
            let w = check_1d_shapes(&b.shape, &c.shape)
                .with_context(|| format!("{} and {}", bon.display(), cor.display()))?;
            let params = Fit1dParams { mode, camera_height_m: args.camera_height, ..Default::default() };
            (fit_1d(&b.data, &c.data, &params)?, w, w / 2)
        }
        (None, None, Some(edges), Some(corners)) => {
            let e = read_npy(edges)?;
            let k = read_npy(corners)?;
            let (w, h) = check_2d_shapes(&e.shape, &k.shape)
                .with_context(|| format!("{} and {}", edges.display(), corners.display()))?;
            let params = Fit2dParams { mode, camera_height_m: args.camera_height, ..Default::default() };
            (fit_2d(&e.data, &k.data, w, h, &params)?, w, h)
        }
        _ => bail!("give either --bon and --cor, or --edges and --corners"),
    };
    // Drawn before writing anything, so a bad panorama leaves no partial output.
    let overlay = match (&pano, &args.image) {
        (Some(pano), Some(path)) => Some(
            draw_layout(pano, &fit.layout, &OverlayStyle::default())
                .with_context(|| format!("drawing the layout on {}", path.display()))?,
        ),
        _ => None,
    };
    std::fs::create_dir_all(&args.output).with_context(|| format!("creating {}", args.output.display()))?;
    layout_json::write(&args.output.join("layout.json"), &fit.layout, width, height)?;
    fit.layout.save_glb(&args.output.join("layout.glb"), pano.as_ref())?;
    if let Some(overlay) = &overlay {
        save_png(overlay, &args.output.join("overlay.png"))?;
    }
    println!(
        "{} walls ({}), yaw {:.2}°, ceiling {:.2} m above the camera, floor area {:.2} m² -> {}",
        fit.layout.wall_count(),
        if fit.is_cuboid { "cuboid" } else { "general" },
        fit.yaw_rad.to_degrees(),
        fit.layout.ceiling_z_m,
        fit.layout.floor_area_m2(),
        args.output.display()
    );
    Ok(())
}
