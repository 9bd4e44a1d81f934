//! `parse3d rgbd-to-cloud`: back-project an RGB-D frame to a coloured point cloud (PLY).

use std::path::PathBuf;

use anyhow::bail;
use parse3d_core::Pinhole;
use parse3d_scene::rgbd::{self, DepthEncoding, intrinsics};

/// Named intrinsics stated by the datasets.
#[derive(Clone, Copy, clap::ValueEnum)]
#[value(rename_all = "kebab-case")]
pub enum Preset {
    /// PrimeSense / ROS default 640x480: fx = fy = 525, cx = 319.5, cy = 239.5 (TUM, Redwood, SUN RGB-D samples).
    Primesense,
    /// NYU Depth v2 depth camera (NYU toolbox).
    NyuDepth,
    /// NYU Depth v2 colour camera (NYU toolbox), without distortion.
    NyuColor,
}

/// How a depth map is stored and the camera that took it: the options of
/// every command that reads one.
#[derive(clap::Args)]
pub struct DepthCamera {
    /// How depth is stored: nyu (raw Kinect disparity), sun (SUN RGB-D bit rotation, mm),
    /// tum (1/5000 m), mm (Redwood and most sensors), or scale:<metres per unit>.
    #[arg(long, default_value = "mm")]
    pub encoding: String,
    /// Camera intrinsics JSON: parse3d's {"fx", "fy", "cx", "cy", "width", "height"} or an Open3D
    /// PinholeCameraIntrinsic file ("intrinsic_matrix", column-major). Overrides --preset.
    #[arg(long)]
    pub camera: Option<PathBuf>,
    /// Named intrinsics, used when --camera is not given.
    #[arg(long, value_enum, default_value = "primesense")]
    pub preset: Preset,
}

impl DepthCamera {
    /// The encoding of `--encoding`.
    pub fn encoding(&self) -> anyhow::Result<DepthEncoding> {
        Ok(DepthEncoding::parse(&self.encoding)?)
    }

    /// The intrinsics of `--camera` (parse3d or Open3D JSON), else of `--preset`.
    pub fn camera(&self) -> anyhow::Result<Pinhole> {
        Ok(match &self.camera {
            Some(path) => rgbd::read_camera(path)?.view.camera,
            None => match self.preset {
                Preset::Primesense => intrinsics::PRIMESENSE_640X480,
                Preset::NyuDepth => intrinsics::NYU_DEPTH,
                Preset::NyuColor => intrinsics::NYU_COLOR,
            },
        })
    }
}

/// Arguments of `parse3d rgbd-to-cloud`.
#[derive(clap::Args)]
pub struct Args {
    /// The depth image: 16-bit PNG, or the raw PGM for --encoding nyu.
    pub depth: PathBuf,
    /// Depth encoding and intrinsics.
    #[command(flatten)]
    pub depth_camera: DepthCamera,
    /// A colour image registered to the depth image (same size): .png, .jpg or .ppm.
    #[arg(long)]
    pub color: Option<PathBuf>,
    /// Drop points farther than this, metres.
    #[arg(long, default_value_t = 10.0)]
    pub max_depth: f32,
    /// The output point cloud (.ply, binary; camera frame, metres).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Print the result as one JSON object on stdout instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `parse3d rgbd-to-cloud`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if !args.output.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("ply")) {
        bail!("{}: the output must end in .ply", args.output.display());
    }
    let encoding = args.depth_camera.encoding()?;
    let camera = args.depth_camera.camera()?;
    let depth = rgbd::read_depth(&args.depth, encoding)?;
    let color = args.color.as_deref().map(rgbd::read_color).transpose()?;
    let frame = rgbd::rgbd_points(&depth, color.as_ref(), &camera, args.max_depth)?;
    parse3d_core::mesh::write_ply_points(&args.output, &frame.points, None, frame.colors.as_deref())?;
    if args.json {
        println!("{}", serde_json::json!({"output": args.output.display().to_string(), "points": frame.points.len()}));
    } else {
        println!("{}: {} points", args.output.display(), frame.points.len());
    }
    Ok(())
}
