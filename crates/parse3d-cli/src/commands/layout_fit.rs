//! `parse3d layout-fit`: a metric Manhattan room from saved network outputs
//! (HorizonNet `bon`/`cor` or LayoutNet edge/corner maps, as `.npy`), or an
//! LSUN perspective layout from LayoutNet's perspective head (edges, keypoint
//! maps and room-type scores).

use std::path::PathBuf;

use anyhow::{Context, bail};
use parse3d_core::DEFAULT_CAMERA_HEIGHT_M;
use parse3d_core::image::{load_rgb8, save_png};
use parse3d_core::npy::read_npy;
use parse3d_infer::contract::outputs::sigmoid;
use parse3d_layout::fit::{check_1d_shapes, check_2d_shapes, fit_1d, fit_2d};
use parse3d_layout::fit_overrides::FitOverrides;
use parse3d_layout::formats::layout_json;
use parse3d_layout::overlay::{OverlayStyle, draw_layout};
use parse3d_layout::perspective::{PerspectiveParams, RoomType, check_perspective_shapes, fit_perspective};

/// Arguments of `parse3d layout-fit`.
#[derive(clap::Args)]
pub struct Args {
    /// HorizonNet boundary output `bon`, shape [2, W] or batched [1, 2, W] (radians, positive downward), e.g.
    /// DIR/<stem>/boundary.npy of `parse3d layout --save-raw`.
    #[arg(long, requires = "cor", conflicts_with_all = ["edges", "corners"])]
    pub bon: Option<PathBuf>,
    /// HorizonNet wall-wall output `cor`, shape [W], [1, W] or [1, 1, W]: probabilities (as corner.npy of
    /// `--save-raw`), or logits with --cor-logits (as the network emits them, raw/<output>.npy).
    #[arg(long, requires = "bon")]
    pub cor: Option<PathBuf>,
    /// --cor holds logits (before the sigmoid), as HorizonNet's `cor` output; parse3d applies the sigmoid.
    #[arg(long, requires = "cor")]
    pub cor_logits: bool,
    /// LayoutNet edge maps, shape [3, H, W] (or batched [1, 3, H, W]): wall-wall, ceiling-wall, floor-wall with --corners; ceiling-wall,
    /// wall-wall, floor-wall (the perspective head's order) with --keypoints.
    #[arg(long)]
    pub edges: Option<PathBuf>,
    /// LayoutNet corner map, shape [1, H, W], [H, W] or batched [1, 1, H, W].
    #[arg(long, requires = "edges", conflicts_with = "keypoints")]
    pub corners: Option<PathBuf>,
    /// LayoutNet perspective keypoint maps, shape [8, H, W] (LSUN keypoint channels); fits an LSUN perspective
    /// layout and writes perspective.json and segmentation.png instead of the room files.
    #[arg(long, requires_all = ["edges", "room_type_scores"], conflicts_with_all = ["bon", "image"])]
    pub keypoints: Option<PathBuf>,
    /// LayoutNet perspective room-type scores, shape [11] (LSUN room types 0-10).
    #[arg(long, requires = "keypoints")]
    pub room_type_scores: Option<PathBuf>,
    /// Use this LSUN room type (0-10) instead of the best-scoring one.
    #[arg(long, requires = "keypoints")]
    pub room_type: Option<usize>,
    /// Room shape: auto, cuboid or general.
    #[arg(long, default_value = "auto")]
    pub mode: String,
    /// Camera height above the floor, metres (sets the scale).
    #[arg(long = "camera-height", visible_alias = "camera-height-m", value_name = "CAMERA_HEIGHT")]
    #[arg(default_value_t = DEFAULT_CAMERA_HEIGHT_M)]
    pub camera_height_m: f64,
    /// The panorama the outputs were computed from (equirectangular, 2:1): the
    /// glb is then textured with it and overlay.png shows the fitted
    /// boundaries on it.
    #[arg(long)]
    pub image: Option<PathBuf>,
    /// Output folder (created if missing): layout.json, layout.glb and, with
    /// --image, overlay.png; perspective.json and segmentation.png with --keypoints.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Print the result as one JSON object (walls, cuboid, yaw, heights, area, output folder) instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `shape` without a leading batch axis of 1 when it has one axis more than
/// the unbatched `rank` (network outputs as saved, `[1, ...]`).
fn unbatched(shape: &[usize], rank: usize) -> &[usize] {
    match shape {
        [1, rest @ ..] if shape.len() == rank + 1 => rest,
        _ => shape,
    }
}

/// Runs `parse3d layout-fit`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.keypoints.is_some() {
        return run_perspective(&args);
    }
    let room = FitOverrides::parse(&args.mode, args.camera_height_m)?;
    let pano = args.image.as_deref().map(load_rgb8).transpose()?;
    let (fit, width, height) = match (&args.bon, &args.cor, &args.edges, &args.corners) {
        (Some(bon), Some(cor), None, None) => {
            let b = read_npy(bon)?;
            let mut c = read_npy(cor)?;
            let w = check_1d_shapes(unbatched(&b.shape, 2), unbatched(&c.shape, 2))
                .with_context(|| format!("{} and {}", bon.display(), cor.display()))?;
            if args.cor_logits {
                c.data.iter_mut().for_each(|v| *v = sigmoid(*v));
            }
            (fit_1d(&b.data, &c.data, &room.fit_1d_params())?, w, w / 2)
        }
        (None, None, Some(edges), Some(corners)) => {
            let e = read_npy(edges)?;
            let k = read_npy(corners)?;
            let (w, h) = check_2d_shapes(unbatched(&e.shape, 3), unbatched(&k.shape, 3))
                .with_context(|| format!("{} and {}", edges.display(), corners.display()))?;
            (fit_2d(&e.data, &k.data, w, h, &room.fit_2d_params())?, w, h)
        }
        _ => bail!("give --bon and --cor, --edges and --corners, or --edges, --keypoints and --room-type-scores"),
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
    if args.json {
        let v = serde_json::json!({
            "walls": fit.layout.wall_count(),
            "cuboid": fit.is_cuboid,
            "yaw_deg": fit.yaw_rad.to_degrees(),
            "camera_height_m": fit.layout.camera_height_m,
            "ceiling_z_m": fit.layout.ceiling_z_m,
            "floor_area_m2": fit.layout.floor_area_m2(),
            "output": args.output.display().to_string(),
        });
        println!("{v}");
        return Ok(());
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

/// The perspective mode: an LSUN layout from edges, keypoint maps and room-type scores. Writes
/// `perspective.json` (`room_type`, `room_type_score`, `width`, `height`, `keypoints` as `[x, y]` pixels and the
/// segmentation's `labels`) and `segmentation.png` (8-bit labels: 1 floor, 2 front wall, 3 right wall,
/// 4 left wall, 5 ceiling).
fn run_perspective(args: &Args) -> anyhow::Result<()> {
    let (Some(edges), Some(keypoints), Some(scores)) = (&args.edges, &args.keypoints, &args.room_type_scores) else {
        bail!("give --edges, --keypoints and --room-type-scores");
    };
    let (e, k, s) = (read_npy(edges)?, read_npy(keypoints)?, read_npy(scores)?);
    let (w, h) = check_perspective_shapes(&e.shape, &k.shape, &s.shape)
        .with_context(|| format!("{}, {} and {}", edges.display(), keypoints.display(), scores.display()))?;
    let params = PerspectiveParams { room_type: args.room_type.map(RoomType::new).transpose()?, ..Default::default() };
    let fit = fit_perspective(&e.data, &k.data, &s.data, w, h, &params)?;
    let json = serde_json::json!({
        "room_type": fit.layout.room_type.index(),
        "room_type_score": fit.room_type_score,
        "width": w,
        "height": h,
        "keypoints": fit.layout.keypoints_px,
        "labels": {"1": "floor", "2": "front wall", "3": "right wall", "4": "left wall", "5": "ceiling"},
    });
    std::fs::create_dir_all(&args.output).with_context(|| format!("creating {}", args.output.display()))?;
    let text = serde_json::to_string_pretty(&json)? + "\n";
    parse3d_core::io::write_atomic(&args.output.join("perspective.json"), text.as_bytes())?;
    save_png(&fit.segmentation, &args.output.join("segmentation.png"))?;
    if args.json {
        println!(
            "{}",
            serde_json::json!({"room_type": json["room_type"], "room_type_score": fit.room_type_score,
            "keypoints": fit.layout.keypoints_px.len(), "output": args.output.display().to_string()})
        );
        return Ok(());
    }
    println!(
        "LSUN room type {} (score {:.3}), {} keypoints -> {}",
        fit.layout.room_type,
        fit.room_type_score,
        fit.layout.keypoints_px.len(),
        args.output.display()
    );
    Ok(())
}
