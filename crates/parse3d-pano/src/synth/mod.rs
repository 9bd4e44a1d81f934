//! Synthetic Manhattan rooms rendered to equirectangular panoramas, with
//! exact ground truth: `label_cor` corners, floor polygon, heights, the
//! camera tilt and the room's yaw.
//!
//! [`generate`] is deterministic: the same seed and options give the same
//! room and the same image bit for bit, on any machine and thread count.
//!
//! Frames (see `CONVENTIONS.md`, "Panorama (equirectangular) frame" and
//! "Room layout frame"):
//! - the **input** frame is the rendered camera's, possibly tilted;
//! - the **level** frame is the untilted camera's (z up, the room's walls at
//!   yaw [`SynthRoom::room_yaw_rad`]); `r_level = level_from_input · r_input`.
//!   Corners ([`SynthRoom::corners_px`]) and the floor polygon are in it;
//! - the **aligned** frame is the level frame turned about z by
//!   `−room_yaw_rad`, so walls run along ±x and ±y:
//!   `r_aligned = aligned_from_input · r_input`. Furniture boxes are in it.
//!
//! ```
//! use parse3d_pano::synth::{SynthOptions, generate};
//! let opts = SynthOptions { width: 128, min_walls: 6, max_walls: 6, ..Default::default() };
//! let room = generate(7, &opts).unwrap();
//! assert_eq!((room.image.width(), room.image.height()), (128, 64));
//! assert_eq!(room.floor_xy_m.len(), 6);
//! assert_eq!(room.corners_px.len(), 12); // a ceiling and a floor point per corner
//! assert!(room.label_cor_text().lines().count() == 12);
//! ```

mod doorway;
mod files;
mod furniture;
mod look;
mod pieces;
pub mod plan;
mod render;
pub mod scene;

use std::f64::consts::{FRAC_PI_4, TAU};

use nalgebra::{Rotation3, Unit, Vector3};
use parse3d_core::{CoreError, Image, equirect};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::Serialize;

pub use scene::{FurnitureKind, Hit, Surface, SynthBox};

use crate::PanoError;

/// What [`generate`] makes. `Default` gives 1024x512 panoramas of rooms with
/// 4 to 12 walls, a random yaw, no tilt, three pieces of furniture, 2x2
/// supersampling and light noise.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SynthOptions {
    /// Panorama width in pixels (even, 16 to 16384); the height is half of it.
    pub width: usize,
    /// Fewest walls (even, at least 4).
    pub min_walls: usize,
    /// Most walls (even, at most 16, at least `min_walls`).
    pub max_walls: usize,
    /// Smallest camera tilt, degrees (0 to `max_tilt_deg`).
    pub min_tilt_deg: f64,
    /// Largest camera tilt, degrees (0 to 45). The tilt angle is uniform in
    /// `[min_tilt_deg, max_tilt_deg]` about a random horizontal axis.
    pub max_tilt_deg: f64,
    /// Turn the room by a random yaw in `[−45°, 45°)`; when false its walls
    /// run along the panorama's x and y axes.
    pub random_yaw: bool,
    /// How many furniture boxes to place (0 to 8); fewer when the room is full.
    pub furniture: usize,
    /// Average 2x2 samples per pixel (antialiasing; 4x the work).
    pub supersample: bool,
    /// Amplitude of the per-pixel noise in `[0, 1]` units (0 to 0.2).
    pub noise: f32,
    /// Shortest wall and narrowest passage, metres (0.3 to 1.5).
    pub min_wall_m: f64,
    /// The realistic look, for training data that resembles real rooms:
    /// procedural furniture of eight classes made of parts (the
    /// `parse3d-furniture` models, against walls and standing free, with
    /// chairs around tables) instead of solid boxes, up to two open doorways
    /// showing the space behind them, plaster and wallpaper finishes, and a
    /// camera with random exposure, white balance and vignetting. The layout
    /// ground truth is drawn first and does not depend on it.
    pub realistic: bool,
}

impl Default for SynthOptions {
    fn default() -> Self {
        Self {
            width: 1024,
            min_walls: 4,
            max_walls: 12,
            min_tilt_deg: 0.0,
            max_tilt_deg: 0.0,
            random_yaw: true,
            furniture: 3,
            supersample: true,
            noise: 0.012,
            min_wall_m: 0.6,
            realistic: false,
        }
    }
}

impl SynthOptions {
    /// Checks every option against the ranges documented on its field.
    ///
    /// # Errors
    /// [`PanoError::Core`] with [`CoreError::InvalidParameter`] naming the first
    /// option out of its documented range (e.g. `synth width`).
    pub fn validate(&self) -> Result<(), PanoError> {
        let bad =
            |what: &str, detail: String| Err(PanoError::Core(CoreError::invalid(format!("synth {what}"), detail)));
        if self.width < 16 || self.width > 16384 || !self.width.is_multiple_of(2) {
            return bad("width", format!("must be even and in [16, 16384], got {}", self.width));
        }
        for (name, walls) in [("min_walls", self.min_walls), ("max_walls", self.max_walls)] {
            if !(4..=16).contains(&walls) || walls % 2 != 0 {
                return bad(name, format!("a Manhattan room has an even number of walls in [4, 16], got {walls}"));
            }
        }
        if self.min_walls > self.max_walls {
            return bad(
                "walls",
                format!("min_walls ({}) must not exceed max_walls ({})", self.min_walls, self.max_walls),
            );
        }
        if !(self.max_tilt_deg.is_finite() && (0.0..=45.0).contains(&self.max_tilt_deg)) {
            return bad("max_tilt_deg", format!("must lie in [0, 45], got {}", self.max_tilt_deg));
        }
        if !(self.min_tilt_deg.is_finite() && (0.0..=self.max_tilt_deg).contains(&self.min_tilt_deg)) {
            return bad(
                "min_tilt_deg",
                format!("must lie in [0, max_tilt_deg = {}], got {}", self.max_tilt_deg, self.min_tilt_deg),
            );
        }
        if self.furniture > 8 {
            return bad("furniture", format!("at most 8 boxes, got {}", self.furniture));
        }
        if !(self.noise.is_finite() && (0.0..=0.2).contains(&self.noise)) {
            return bad("noise", format!("must lie in [0, 0.2], got {}", self.noise));
        }
        if !(self.min_wall_m.is_finite() && (0.3..=1.5).contains(&self.min_wall_m)) {
            return bad("min_wall_m", format!("must lie in [0.3, 1.5] m, got {}", self.min_wall_m));
        }
        Ok(())
    }
}

/// A generated room: its panorama and ground truth. See the module docs for
/// the input, level and aligned frames.
#[derive(Debug, Clone)]
pub struct SynthRoom {
    /// The seed it was generated from.
    pub seed: u64,
    /// The rendered (input-frame, possibly tilted) panorama, RGB, `W x W/2`.
    pub image: Image<u8>,
    /// `label_cor` points in the level (untilted) panorama, in the
    /// pixel-index coordinates of `CONVENTIONS.md`: for each wall-wall corner
    /// its ceiling point then its floor point (same column). Corners follow
    /// the floor polygon in the direction of increasing column, starting at
    /// the corner with the smallest column, as HorizonNet's files do.
    pub corners_px: Vec<[f64; 2]>,
    /// For each corner, whether a wall hides it from the camera (non-convex
    /// rooms); furniture is not counted.
    pub occluded: Vec<bool>,
    /// Floor corners `(x, y)` in metres in the level frame (camera at the
    /// origin), in the order of [`SynthRoom::corners_px`].
    pub floor_xy_m: Vec<[f64; 2]>,
    /// Camera height above the floor, metres (the floor is `z = −camera_height_m`).
    pub camera_height_m: f64,
    /// Ceiling height above the camera, metres.
    pub ceiling_z_m: f64,
    /// Yaw of the room in the level frame, radians: the walls run along
    /// `(cos yaw, sin yaw)` and `(−sin yaw, cos yaw)`.
    pub room_yaw_rad: f64,
    /// The camera tilt, radians (the angle of `level_from_input`).
    pub tilt_rad: f64,
    /// Input-panorama rays to level rays: `r_level = level_from_input · r_input`.
    pub level_from_input: Rotation3<f64>,
    /// Input-panorama rays to aligned rays (walls along ±x/±y, z up):
    /// `r_aligned = aligned_from_input · r_input`.
    pub aligned_from_input: Rotation3<f64>,
    /// Furniture boxes in the aligned frame.
    pub furniture: Vec<SynthBox>,
    scene: scene::Scene,
    /// Index in the internal (counter-clockwise) polygon of the first corner.
    start: usize,
}

impl SynthRoom {
    /// Number of walls (and of wall-wall corners).
    pub fn wall_count(&self) -> usize {
        self.floor_xy_m.len()
    }

    /// Floor-to-ceiling height, metres.
    pub fn ceiling_height_m(&self) -> f64 {
        self.camera_height_m + self.ceiling_z_m
    }

    /// The rotation from the level frame to the aligned frame (about z by `−room_yaw_rad`).
    pub fn aligned_from_level(&self) -> Rotation3<f64> {
        Rotation3::from_axis_angle(&Vector3::z_axis(), -self.room_yaw_rad)
    }

    /// The first surface along the level-frame ray `ray_level` (any length >
    /// 0) from the camera, with point and normal in the level frame.
    /// `Surface::Wall(k)` is the wall from floor corner `k` to corner `k + 1`
    /// of [`SynthRoom::floor_xy_m`]; `Surface::Furniture(i)` is box `i` of
    /// [`SynthRoom::furniture`]. `None` for a zero or non-finite ray.
    pub fn cast(&self, ray_level: [f64; 3]) -> Option<Hit> {
        let r = Vector3::from(ray_level);
        let norm = r.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        let d = self.aligned_from_level() * (r / norm);
        let hit = self.scene.cast([d.x, d.y, d.z])?;
        let level_from_aligned = self.aligned_from_level().inverse();
        let p = level_from_aligned * Vector3::from(hit.point);
        let nrm = level_from_aligned * Vector3::from(hit.normal);
        let n = self.scene.walls.len();
        let surface = match hit.surface {
            Surface::Wall(i) => Surface::Wall((self.start + 2 * n - i - 1) % n),
            other => other,
        };
        Some(Hit { distance_m: hit.distance_m, point: p.into(), normal: nrm.into(), surface, part: hit.part })
    }

    /// The distance from the camera to the first surface for every pixel of the
    /// input panorama (metres, `W x W/2 x 1`, one ray through each pixel
    /// centre); 0 where nothing is hit.
    pub fn distance_map_m(&self) -> Image<f32> {
        use rayon::prelude::*;
        let (w, h) = (self.image.width(), self.image.height());
        let m = self.aligned_from_input.matrix();
        let mut out = Image::<f32>::new(w, h, 1);
        out.data_mut().par_chunks_mut(w).enumerate().for_each(|(j, row)| {
            for (i, v) in row.iter_mut().enumerate() {
                let d = m * Vector3::from(equirect::ray_from_px(i as f64, j as f64, w, h));
                *v = self.scene.cast([d.x, d.y, d.z]).map_or(0.0, |hit| hit.distance_m as f32);
            }
        });
        out
    }
}

/// Generates room `seed` with options `opts`; see the module docs.
///
/// # Errors
/// [`PanoError::Core`] with [`CoreError::InvalidParameter`] when an option
/// is out of range ([`SynthOptions::validate`]), or with
/// [`CoreError::Degenerate`] when no floor plan meets the size limits (lower
/// `min_wall_m` or the wall count).
pub fn generate(seed: u64, opts: &SynthOptions) -> Result<SynthRoom, PanoError> {
    opts.validate()?;
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let walls = 2 * rng.random_range(opts.min_walls / 2..=opts.max_walls / 2);
    let clearance_m = 0.6;
    let mut layout = None;
    for _ in 0..32 {
        let Some(poly) = plan::random_plan(&mut rng, walls, opts.min_wall_m, 16) else {
            continue;
        };
        if let Some(cam) = plan::random_interior_point(&mut rng, &poly, clearance_m, 500) {
            layout = Some(poly.into_iter().map(|p| [p[0] - cam[0], p[1] - cam[1]]).collect::<Vec<_>>());
            break;
        }
    }
    let Some(poly) = layout else {
        return Err(PanoError::Core(CoreError::degenerate(
            "synthetic room",
            format!(
                "seed {seed}: no {walls}-wall floor plan with walls of at least {} m and a camera {clearance_m} m \
                 from every wall was found",
                opts.min_wall_m
            ),
        )));
    };
    // Geometry first, so that changes to the look never move the ground truth.
    let ceiling_height_m = rng.random_range(2.4..=3.5);
    let camera_height_m = rng.random_range(1.0..=1.8);
    let ceiling_z_m = ceiling_height_m - camera_height_m;
    let room_yaw_rad = if opts.random_yaw { rng.random_range(-FRAC_PI_4..FRAC_PI_4) } else { 0.0 };
    let tilt_rad = if opts.max_tilt_deg > 0.0 {
        rng.random_range(opts.min_tilt_deg..=opts.max_tilt_deg).to_radians()
    } else {
        0.0
    };
    let azimuth = rng.random_range(0.0..TAU);
    let axis = Unit::new_normalize(Vector3::new(azimuth.cos(), azimuth.sin(), 0.0));
    let level_from_input = Rotation3::from_axis_angle(&axis, tilt_rad);
    let aligned_from_level = Rotation3::from_axis_angle(&Vector3::z_axis(), -room_yaw_rad);
    let aligned_from_input = aligned_from_level * level_from_input;
    let mut scene = scene::Scene::new(poly, Vec::new(), camera_height_m, ceiling_z_m);
    if opts.realistic {
        (scene.boxes, scene.pieces) =
            pieces::place(&mut rng, &scene.poly, &scene.walls, opts.furniture, scene.floor_z, scene.ceil_z);
        let doorways = [0, 1, 1, 2][rng.random_range(0..4usize)];
        scene.openings = doorway::place(&mut rng, &scene, doorways);
    } else {
        scene.boxes =
            furniture::place(&mut rng, &scene.poly, &scene.walls, opts.furniture, scene.floor_z, scene.ceil_z);
    }
    let look = look::Look::random(&mut rng, &scene, opts.realistic);
    let noise_seed: u32 = rng.random();
    let image = render::render(
        &scene,
        &look,
        aligned_from_input.matrix(),
        opts.width,
        opts.supersample,
        opts.noise,
        noise_seed,
    );

    // Ground truth in the level frame, in label_cor order: clockwise seen from
    // above (increasing longitude), starting at the smallest column.
    let (w, h) = (opts.width, opts.width / 2);
    let n = scene.poly.len();
    let (sy, cy) = room_yaw_rad.sin_cos();
    let level: Vec<[f64; 2]> = scene.poly.iter().map(|p| [cy * p[0] - sy * p[1], sy * p[0] + cy * p[1]]).collect();
    let column = |p: [f64; 2]| equirect::px_from_ray([p[0], p[1], 0.0], w, h).0;
    let start = (0..n).min_by(|&a, &b| column(level[a]).total_cmp(&column(level[b]))).unwrap_or(0);
    let order: Vec<usize> = (0..n).map(|k| (start + n - k) % n).collect();
    let floor_xy_m: Vec<[f64; 2]> = order.iter().map(|&i| level[i]).collect();
    let mut corners_px = Vec::with_capacity(2 * n);
    for p in &floor_xy_m {
        let (px, py_ceil) = equirect::px_from_ray([p[0], p[1], ceiling_z_m], w, h);
        let (_, py_floor) = equirect::px_from_ray([p[0], p[1], -camera_height_m], w, h);
        corners_px.push([px, py_ceil]);
        corners_px.push([px, py_floor]);
    }
    let occluded = floor_xy_m.iter().map(|&p| is_occluded(&floor_xy_m, p)).collect();
    Ok(SynthRoom {
        seed,
        image,
        corners_px,
        occluded,
        floor_xy_m,
        camera_height_m,
        ceiling_z_m,
        room_yaw_rad,
        tilt_rad,
        level_from_input,
        aligned_from_input,
        furniture: scene.boxes.clone(),
        scene,
        start,
    })
}

/// Whether a wall of `poly` crosses the sight line from the origin to corner `p`.
fn is_occluded(poly: &[[f64; 2]], p: [f64; 2]) -> bool {
    let end = [p[0] * (1.0 - 1e-9), p[1] * (1.0 - 1e-9)];
    let n = poly.len();
    (0..n).any(|i| plan::segments_intersect([0.0, 0.0], end, poly[i], poly[(i + 1) % n]))
}

#[cfg(test)]
mod tests;
