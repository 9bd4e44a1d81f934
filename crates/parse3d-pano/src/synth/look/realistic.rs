//! The realistic look's extra materials: wall finishes (plaster, wallpaper)
//! and noise at several scales, the parts of procedural furniture, the rooms
//! seen through open doorways, and the camera's exposure, white balance and
//! vignetting.

use rand::Rng;

use super::{
    BoxLook, CARPETS, FloorStyle, Look, Rgb, TILES, WALL_PAINTS, WOODS, floor_colour, footprint_distance, hash, lin,
    mix, pick, rand01, scale, vnoise,
};
use crate::synth::scene::{FurnitureKind, Hit, PlacedPart, Scene};
use parse3d_furniture::PartKind;

/// How a wall's paint is finished.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Finish {
    /// Flat paint, with faint large stains.
    Paint,
    /// Trowelled plaster: blotches at several scales.
    Plaster { strength: f32 },
    /// Wallpaper: stripes (`style` 0), a diamond lattice (1) or a scatter of
    /// motifs (2) in `second` over the paint, repeating every `period_m`.
    Wallpaper { second: Rgb, period_m: f64, style: u8 },
}

/// The look of the space behind an open doorway.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BeyondLook {
    pub paint: Rgb,
    pub floor: FloorStyle,
    pub ceiling: Rgb,
    /// How brightly it is lit, relative to the room's ambient light.
    pub light: f32,
}

/// The camera's response: per-channel gain (exposure times white balance)
/// and vignetting that darkens the seams between the `shots` shots stitched
/// into the panorama.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CameraLook {
    pub gain: [f32; 3],
    pub vignette: f32,
    pub shots: f64,
    pub phase: f64,
}

impl CameraLook {
    /// The camera that changes nothing.
    pub const NEUTRAL: Self = Self { gain: [1.0; 3], vignette: 0.0, shots: 1.0, phase: 0.0 };

    /// The vignetting factor at longitude `lon` (radians) and latitude `lat`.
    pub fn vignetting(&self, lon: f64, lat: f64) -> f32 {
        let s = (0.5 * self.shots * (lon - self.phase)).sin();
        let pole = lat * lat / (std::f64::consts::FRAC_PI_2 * std::f64::consts::FRAC_PI_2);
        (1.0 - f64::from(self.vignette) * (s * s + 0.4 * pole)).max(0.0) as f32
    }
}

/// Fractal value noise: `octaves` octaves from frequency `freq` (per metre), in `[0, 1)`.
pub(crate) fn fbm(seed: u32, x: f64, y: f64, freq: f64, octaves: u32) -> f32 {
    let (mut sum, mut norm, mut amp, mut f) = (0.0f32, 0.0f32, 1.0f32, freq);
    for o in 0..octaves {
        sum += amp * vnoise(seed.wrapping_add(o * 0x51ED), x * f, y * f);
        norm += amp;
        amp *= 0.5;
        f *= 2.03;
    }
    sum / norm
}

impl Finish {
    /// The finished wall colour at wall coordinates `(u, v)` (metres).
    pub fn colour(&self, paint: Rgb, seed: u32, u: f64, v: f64) -> Rgb {
        let stain = 0.95 + 0.1 * fbm(seed ^ 0x33, u, v, 0.7, 3);
        match *self {
            Finish::Paint => scale(paint, stain),
            Finish::Plaster { strength } => {
                let blotch = fbm(seed ^ 0x3C, u, v, 2.5, 5) - 0.5;
                scale(paint, stain * (1.0 + strength * blotch))
            }
            Finish::Wallpaper { second, period_m, style } => {
                let (a, b) = (u / period_m, v / period_m);
                let t = match style {
                    0 => {
                        let f = a - a.floor();
                        f32::from(u8::from(f < 0.35)) + 0.3 * f32::from(u8::from((f - 0.5).abs() < 0.04))
                    }
                    1 => {
                        let (p, q) = ((a + b) - (a + b).floor(), (a - b) - (a - b).floor());
                        f32::from(u8::from((p - 0.5).abs() < 0.06 || (q - 0.5).abs() < 0.06))
                    }
                    _ => {
                        let (ia, ib) = (a.floor(), b.floor());
                        let jitter = f64::from(rand01(seed, ia as i64, ib as i64)) * 0.4;
                        let d = (a - ia - 0.3 - jitter).hypot(b - ib - 0.5);
                        f32::from(u8::from(d < 0.18))
                    }
                };
                let grain = 0.97 + 0.06 * vnoise(seed ^ 0x3E, u * 80.0, v * 80.0);
                scale(mix(paint, second, 0.8 * t), stain * grain)
            }
        }
    }
}

impl Look {
    /// The colour of the space behind doorway `k` at `hit`.
    pub(super) fn shade_beyond(&self, scene: &Scene, k: usize, hit: &Hit) -> Rgb {
        let (Some(o), Some(b)) = (scene.openings.get(k), self.beyond.get(k)) else {
            return [0.0; 3];
        };
        let (p, n) = (hit.point, hit.normal);
        let v = p[2] - o.beyond_lo[2];
        let albedo = if n[2] > 0.5 {
            floor_colour(&b.floor, self.seed ^ 0xB0B, p)
        } else if n[2] < -0.5 {
            b.ceiling
        } else if v < 0.1 {
            scale(b.paint, 0.8)
        } else {
            scale(b.paint, 0.93 + 0.12 * fbm(self.seed ^ 0xBE, p[0] + p[1], p[2], 1.0, 3))
        };
        // Darker toward the space's edges and corners (ambient occlusion).
        let edge = (0..3)
            .filter(|&a| n[a].abs() < 0.5)
            .map(|a| (p[a] - o.beyond_lo[a]).min(o.beyond_hi[a] - p[a]))
            .fold(f64::INFINITY, f64::min);
        let ao = 1.0 - 0.35 * (-edge.max(0.0) / 0.25).exp() as f32;
        let facing = (-(n[0] * p[0] + n[1] * p[1] + n[2] * p[2]) / hit.distance_m.max(1e-9)).clamp(0.0, 1.0) as f32;
        let k = b.light * self.ambient * (0.7 + 0.6 * facing) * ao;
        scale(albedo, k)
    }
}

/// Horizontal distance from floor point `p` to the nearest floor contact of
/// the furniture: a solid box's footprint, or the footprints of the parts of a
/// procedural piece that stand on the floor (so that only its legs, not the
/// whole area under a table, darken the floor).
pub(super) fn floor_contact_distance(scene: &Scene, p: [f64; 3]) -> f64 {
    let mut best = f64::INFINITY;
    for (i, b) in scene.boxes.iter().enumerate() {
        let d = footprint_distance(b, p);
        match scene.pieces.get(i).filter(|parts| !parts.is_empty() && d < 0.6) {
            None => best = best.min(d),
            Some(parts) => {
                for part in parts {
                    let (lo, hi) = part.cuboid.aabb();
                    if lo[2] < scene.floor_z + 0.03 {
                        let dx = (lo[0] - p[0]).max(p[0] - hi[0]).max(0.0);
                        let dy = (lo[1] - p[1]).max(p[1] - hi[1]).max(0.0);
                        best = best.min(dx.hypot(dy));
                    }
                }
            }
        }
    }
    best
}

/// The albedo of part `part` (number `index` of piece `piece`, of kind
/// `kind`) at `hit`: fabric for cushions, seats of sofas and bedding, the
/// piece's wood or paint for its body, darker for legs and frames, dark metal
/// for handles, each part a little different and its edges darkened.
pub(super) fn part_albedo(
    kind: FurnitureKind,
    look: &BoxLook,
    part: &PlacedPart,
    hit: &Hit,
    seed: u32,
    piece: usize,
    index: usize,
) -> Rgb {
    let local = part.cuboid.to_local(hit.point);
    let h = part.cuboid.half_extents();
    let mut sorted: [f64; 3] = std::array::from_fn(|k| h[k] - local[k].abs());
    sorted.sort_by(f64::total_cmp);
    let soft = matches!(part.kind, PartKind::Cushion | PartKind::Mattress)
        || (kind == FurnitureKind::Sofa && matches!(part.kind, PartKind::Seat | PartKind::Back | PartKind::Arm));
    let base = match part.kind {
        PartKind::Handle => return lin([0.22, 0.21, 0.2]),
        PartKind::Mattress => look.top,
        _ if soft => look.base,
        PartKind::Seat | PartKind::Back if kind == FurnitureKind::Chair => look.top,
        PartKind::Leg | PartKind::Base | PartKind::Stretcher | PartKind::Apron | PartKind::Frame | PartKind::Plinth => {
            look.trim
        }
        _ => look.base,
    };
    let vary = 0.92 + 0.12 * rand01(seed, piece as i64, index as i64);
    let texture = if soft {
        0.9 + 0.15 * vnoise(seed ^ 0x44, local[0] * 30.0 + local[2] * 7.0, local[1] * 30.0)
    } else {
        // Wood grain along the part's longest axis.
        let long = (0..3).max_by(|&a, &b| h[a].total_cmp(&h[b])).unwrap_or(0);
        let across = (long + 1) % 3;
        0.9 + 0.18
            * vnoise(seed ^ (hash(seed, piece as i64, index as i64) & 0xFF), local[long] * 3.0, local[across] * 45.0)
    };
    // An edge: within 6 mm of two faces (soft parts: rounder, wider shading).
    let edge_m = if soft { 0.03 } else { 0.006 };
    let edge = if sorted[1] < edge_m { if soft { 0.8 } else { 0.65 } } else { 1.0 };
    scale(base, vary * texture * edge)
}

/// A random finish: paint (50 %), plaster (25 %) or wallpaper.
pub(super) fn random_finish<R: Rng>(rng: &mut R, paint: Rgb) -> Finish {
    match rng.random_range(0..4) {
        0 | 1 => Finish::Paint,
        2 => Finish::Plaster { strength: rng.random_range(0.05..0.2) },
        _ => {
            let second =
                if rng.random_bool(0.5) { scale(paint, rng.random_range(0.7..0.9)) } else { pick(rng, &WALL_PAINTS) };
            Finish::Wallpaper { second, period_m: rng.random_range(0.06..0.35), style: rng.random_range(0..3) }
        }
    }
}

/// A random look for the space behind a doorway.
pub(super) fn random_beyond<R: Rng>(rng: &mut R) -> BeyondLook {
    let floor = match rng.random_range(0..3) {
        0 => FloorStyle::Planks {
            base: pick(rng, &WOODS),
            width_m: rng.random_range(0.12..0.24),
            length_m: rng.random_range(0.9..2.0),
            along_x: rng.random_bool(0.5),
        },
        1 => FloorStyle::Tiles {
            base: pick(rng, &TILES),
            grout: lin([0.45, 0.44, 0.42]),
            size_m: rng.random_range(0.3..0.6),
        },
        _ => FloorStyle::Carpet { base: pick(rng, &CARPETS) },
    };
    BeyondLook {
        paint: pick(rng, &WALL_PAINTS),
        floor,
        ceiling: pick(rng, &[[0.95, 0.95, 0.94], [0.9, 0.89, 0.87]]),
        light: if rng.random_bool(0.3) { rng.random_range(1.4..2.4) } else { rng.random_range(0.35..1.1) },
    }
}

/// A random camera: exposure 0.6–1.5, white balance within ±12 % per
/// channel, and vignetting up to 0.35 between 2–6 stitched shots.
pub(super) fn random_camera<R: Rng>(rng: &mut R) -> CameraLook {
    let exposure = rng.random_range(0.6..1.5f32);
    let gain = std::array::from_fn(|_| exposure * rng.random_range(0.88..1.12f32));
    let shots = f64::from([2u8, 3, 4, 6][rng.random_range(0..4usize)]);
    CameraLook {
        gain,
        vignette: rng.random_range(0.0..0.35),
        shots,
        phase: rng.random_range(0.0..std::f64::consts::TAU),
    }
}
