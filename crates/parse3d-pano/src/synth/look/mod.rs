//! Procedural materials and lighting of a synthetic room: painted walls with
//! skirting boards, doors, windows and picture frames, plank/tile/carpet
//! floors, ceilings with light panels, furniture boxes with drawers and trim,
//! point-ish ceiling lights and ambient-occlusion darkening near edges.
//!
//! Every texture is a function of surface coordinates in metres, so edges are
//! straight lines in the room and the renderer needs no texture memory.
//! Colours are linear RGB in `[0, 1]` (shading may exceed 1; the renderer clips).
//!
//! `random` draws a room's look; this module holds the look and shades with it.

use parse3d_core::geometry::vec3;
use rand::Rng;

mod random;
mod realistic;

pub(crate) use realistic::CameraLook;
use realistic::{BeyondLook, Finish};

use super::scene::{FurnitureKind, Hit, Scene, Surface, SynthBox, Wall};

/// Linear RGB.
pub(crate) type Rgb = [f32; 3];

/// A rectangle on a wall, in wall coordinates: `u` metres along the wall from
/// its start corner, `v` metres above the floor.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Feature {
    pub u0: f64,
    pub u1: f64,
    pub v0: f64,
    pub v1: f64,
    pub kind: FeatureKind,
}

#[derive(Debug, Clone, Copy)]
pub(crate) enum FeatureKind {
    Door {
        leaf: Rgb,
        frame: Rgb,
        panels: u8,
        handle_at_start: bool,
    },
    Window {
        frame: Rgb,
        cols: u8,
        rows: u8,
    },
    Picture {
        frame: Rgb,
        frame_m: f64,
        art: [Rgb; 3],
        style: u8,
    },
    /// The casing around an open doorway (the opening itself is geometry: rays pass through it).
    Doorway {
        frame: Rgb,
    },
}

#[derive(Debug, Clone)]
pub(crate) struct WallLook {
    pub paint: Rgb,
    pub skirting_m: f64,
    pub skirting: Rgb,
    pub crown_m: f64,
    /// Chair rail height and colour, with moulded panels below it.
    pub rail: Option<(f64, Rgb)>,
    pub features: Vec<Feature>,
    pub finish: Finish,
}

#[derive(Debug, Clone, Copy)]
pub(crate) enum FloorStyle {
    Planks { base: Rgb, width_m: f64, length_m: f64, along_x: bool },
    Tiles { base: Rgb, grout: Rgb, size_m: f64 },
    Carpet { base: Rgb },
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct Light {
    pub xy: [f64; 2],
    pub half_m: f64,
    pub round: bool,
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct BoxLook {
    pub base: Rgb,
    pub top: Rgb,
    pub trim: Rgb,
    pub drawers: u8,
}

/// Everything about a room's appearance.
#[derive(Debug, Clone)]
pub(crate) struct Look {
    pub walls: Vec<WallLook>,
    pub floor: FloorStyle,
    pub ceiling: Rgb,
    pub lights: Vec<Light>,
    pub boxes: Vec<BoxLook>,
    pub seed: u32,
    /// Brightness of the light panels themselves.
    pub emission: f32,
    /// Strength of the ceiling lights on the surfaces.
    pub light_power: f32,
    pub ambient: f32,
    /// The spaces seen through the open doorways (parallel to the scene's openings).
    pub beyond: Vec<BeyondLook>,
    /// The camera's exposure, white balance and vignetting.
    pub camera: CameraLook,
}

const WALL_PAINTS: [Rgb; 8] = [
    [0.92, 0.90, 0.85],
    [0.87, 0.82, 0.72],
    [0.80, 0.80, 0.79],
    [0.75, 0.82, 0.86],
    [0.80, 0.85, 0.76],
    [0.93, 0.87, 0.70],
    [0.86, 0.77, 0.71],
    [0.95, 0.95, 0.93],
];
const ACCENTS: [Rgb; 5] =
    [[0.42, 0.50, 0.60], [0.58, 0.40, 0.33], [0.38, 0.48, 0.40], [0.60, 0.60, 0.63], [0.70, 0.58, 0.42]];
const WOODS: [Rgb; 5] =
    [[0.62, 0.45, 0.30], [0.75, 0.60, 0.42], [0.45, 0.32, 0.22], [0.82, 0.72, 0.56], [0.55, 0.40, 0.30]];
const TILES: [Rgb; 4] = [[0.86, 0.85, 0.81], [0.70, 0.68, 0.64], [0.55, 0.55, 0.56], [0.80, 0.76, 0.68]];
const CARPETS: [Rgb; 3] = [[0.55, 0.52, 0.48], [0.42, 0.44, 0.48], [0.68, 0.63, 0.55]];
const FABRICS: [Rgb; 5] =
    [[0.35, 0.38, 0.45], [0.62, 0.56, 0.48], [0.30, 0.30, 0.32], [0.55, 0.27, 0.24], [0.45, 0.52, 0.44]];
const TRIM_WHITE: Rgb = [0.95, 0.95, 0.93];
const ART: [Rgb; 8] = [
    [0.85, 0.35, 0.25],
    [0.20, 0.35, 0.60],
    [0.90, 0.75, 0.30],
    [0.25, 0.50, 0.35],
    [0.55, 0.75, 0.90],
    [0.15, 0.15, 0.18],
    [0.80, 0.55, 0.65],
    [0.60, 0.45, 0.30],
];

/// sRGB-ish to linear (gamma 2.2).
fn lin(c: Rgb) -> Rgb {
    [c[0].powf(2.2), c[1].powf(2.2), c[2].powf(2.2)]
}

fn pick<R: Rng>(rng: &mut R, palette: &[Rgb]) -> Rgb {
    let c = palette[rng.random_range(0..palette.len())];
    let k = rng.random_range(0.94f32..1.04);
    lin([(c[0] * k).min(1.0), (c[1] * k).min(1.0), (c[2] * k).min(1.0)])
}

fn scale(c: Rgb, k: f32) -> Rgb {
    [c[0] * k, c[1] * k, c[2] * k]
}

fn mix(a: Rgb, b: Rgb, t: f32) -> Rgb {
    [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t]
}

/// An integer hash (splitmix-style finaliser) of a seed and two lattice coordinates.
#[inline]
fn hash(seed: u32, x: i64, y: i64) -> u32 {
    let mut h =
        (seed as u64) ^ (x as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (y as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    h ^= h >> 30;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 27;
    h = h.wrapping_mul(0x94D0_49BB_1331_11EB);
    h ^= h >> 31;
    h as u32
}

/// A hash mapped to `[0, 1)`.
#[inline]
pub(crate) fn rand01(seed: u32, x: i64, y: i64) -> f32 {
    (hash(seed, x, y) >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// Smooth value noise in `[0, 1)` at continuous lattice coordinates.
#[inline]
fn vnoise(seed: u32, x: f64, y: f64) -> f32 {
    let (fx, fy) = (x.floor(), y.floor());
    let (ix, iy) = (fx as i64, fy as i64);
    let sx = (x - fx) as f32;
    let sy = (y - fy) as f32;
    let sx = sx * sx * (3.0 - 2.0 * sx);
    let sy = sy * sy * (3.0 - 2.0 * sy);
    let a = rand01(seed, ix, iy);
    let b = rand01(seed, ix + 1, iy);
    let c = rand01(seed, ix, iy + 1);
    let d = rand01(seed, ix + 1, iy + 1);
    let top = a + (b - a) * sx;
    let bottom = c + (d - c) * sx;
    top + (bottom - top) * sy
}

/// Coordinate `u` along `w` of the horizontal position `r` (along the wall's axis).
fn wall_u(w: &Wall, r: f64) -> f64 {
    (r - w.start[w.axis]) * w.dir[w.axis]
}

impl Look {
    /// The linear colour seen at `hit` (room frame).
    pub fn shade(&self, scene: &Scene, hit: &Hit) -> Rgb {
        let p = hit.point;
        let height = scene.ceil_z - scene.floor_z;
        let (albedo, ao, ambient_k) = match hit.surface {
            Surface::Floor => {
                let d_wall = wall_distance(&scene.walls, p);
                let d_box = realistic::floor_contact_distance(scene, p);
                let ao = (1.0 - 0.3 * (-d_wall / 0.25).exp()) * (1.0 - 0.45 * (-d_box / 0.12).exp());
                (floor_colour(&self.floor, self.seed, p), ao as f32, 0.85)
            }
            Surface::Ceiling => {
                if let Some(e) = self.light_emission(p) {
                    return e;
                }
                let d_wall = wall_distance(&scene.walls, p);
                (self.ceiling, (1.0 - 0.3 * (-d_wall / 0.3).exp()) as f32, 1.25)
            }
            Surface::Wall(i) => {
                let (Some(w), Some(look)) = (scene.walls.get(i), self.walls.get(i)) else {
                    return [0.0; 3];
                };
                let r = if w.axis == 0 { p[0] } else { p[1] };
                let u = wall_u(w, r);
                let v = p[2] - scene.floor_z;
                match self.wall_albedo(look, w.len, height, u, v) {
                    Err(emission) => return emission,
                    Ok(albedo) => {
                        let mut d = v.min(height - v);
                        if w.convex_start {
                            d = d.min(u);
                        }
                        if w.convex_end {
                            d = d.min(w.len - u);
                        }
                        (albedo, (1.0 - 0.28 * (-d / 0.2).exp()) as f32, 1.0)
                    }
                }
            }
            Surface::Furniture(i) => {
                let (Some(b), Some(look)) = (scene.boxes.get(i), self.boxes.get(i)) else {
                    return [0.0; 3];
                };
                let dz = p[2] - b.min[2];
                let albedo = match (hit.part, scene.pieces.get(i)) {
                    (Some(k), Some(parts)) if k < parts.len() => {
                        realistic::part_albedo(b.kind, look, &parts[k], hit, self.seed, i, k)
                    }
                    _ => box_albedo(b, look, hit, self.seed),
                };
                (albedo, (1.0 - 0.35 * (-dz / 0.08).exp()) as f32, 0.9)
            }
            Surface::Beyond(k) => return self.shade_beyond(scene, k, hit),
        };
        let e = self.irradiance(hit, scene.ceil_z) * ao;
        let k = e + self.ambient * ambient_k * ao;
        [albedo[0] * k, albedo[1] * k, albedo[2] * k]
    }

    fn irradiance(&self, hit: &Hit, ceil_z: f64) -> f32 {
        let p = hit.point;
        let n = hit.normal;
        let mut e = 0.0f32;
        for l in &self.lights {
            let to = vec3::sub([l.xy[0], l.xy[1], ceil_z - 0.02], p);
            let d2 = vec3::dot(to, to);
            let d = d2.sqrt().max(1e-6);
            let lambert = (vec3::dot(n, to) / d).max(0.0);
            let emit = (to[2] / d).max(0.0);
            e += (lambert * (0.35 + 0.65 * emit) / (1.0 + d2 / 4.0)) as f32;
        }
        e * self.light_power * 2.0
    }

    fn light_emission(&self, p: [f64; 3]) -> Option<Rgb> {
        for l in &self.lights {
            let dx = p[0] - l.xy[0];
            let dy = p[1] - l.xy[1];
            let (inside, rim) = if l.round {
                let r = dx.hypot(dy);
                (r < l.half_m, r > l.half_m - 0.015)
            } else {
                let m = dx.abs().max(dy.abs());
                (m < l.half_m, m > l.half_m - 0.025)
            };
            if inside {
                let e = if rim { 0.75 } else { self.emission };
                return Some([e, e * 0.97, e * 0.9]);
            }
        }
        None
    }

    /// The wall albedo at `(u, v)`, or `Err(radiance)` for self-lit window glass.
    fn wall_albedo(&self, look: &WallLook, len: f64, height: f64, u: f64, v: f64) -> Result<Rgb, Rgb> {
        for f in &look.features {
            if let Some(c) = feature_colour(f, u, v, self.seed) {
                return c;
            }
        }
        if v < look.skirting_m {
            return Ok(if look.skirting_m - v < 0.008 { scale(look.skirting, 0.7) } else { look.skirting });
        }
        if look.crown_m > 0.0 && height - v < look.crown_m {
            return Ok(if height - v > look.crown_m - 0.008 { scale(TRIM_WHITE, 0.75) } else { lin(TRIM_WHITE) });
        }
        let stain = 0.96 + 0.08 * vnoise(self.seed ^ 0x33, u * 1.5, v * 1.5);
        let paint = match look.finish {
            Finish::Paint => look.paint,
            finish => finish.colour(look.paint, self.seed, u, v),
        };
        if let Some((rail_m, rail)) = look.rail {
            if (v - rail_m).abs() < 0.025 {
                return Ok(if (v - rail_m).abs() > 0.018 { scale(rail, 0.7) } else { rail });
            }
            if v < rail_m {
                // Moulded panels below the rail: outlines 0.1 m in from rail, skirting and panel edges.
                let n = (len / 0.9).round().max(1.0);
                let pw = len / n;
                let fu = u - (u / pw).floor() * pw;
                let bottom = look.skirting_m + 0.1;
                let top = rail_m - 0.1;
                let on_u = (fu - 0.1).abs() < 0.01 || (fu - (pw - 0.1)).abs() < 0.01;
                let on_v = (v - bottom).abs() < 0.01 || (v - top).abs() < 0.01;
                let inside_u = fu > 0.09 && fu < pw - 0.09;
                let inside_v = v > bottom - 0.01 && v < top + 0.01;
                if (on_u && inside_v) || (on_v && inside_u) {
                    return Ok(scale(paint, 0.82 * stain));
                }
            }
        }
        Ok(scale(paint, stain))
    }
}

/// The albedo of a floor of `style` at room point `p` (the texture seeded by `s`).
fn floor_colour(style: &FloorStyle, s: u32, p: [f64; 3]) -> Rgb {
    match *style {
        FloorStyle::Planks { base, width_m, length_m, along_x } => {
            let (a, b) = if along_x { (p[0], p[1]) } else { (p[1], p[0]) };
            let row = (b / width_m).floor();
            let shift = rand01(s, row as i64, 17) as f64 * length_m;
            let col = ((a + shift) / length_m).floor();
            let fa = (a + shift) - col * length_m;
            let fb = b - row * width_m;
            if fa < 0.004 || fb < 0.004 {
                return scale(base, 0.45);
            }
            let k = 0.78 + 0.4 * rand01(s, row as i64, col as i64);
            let grain = vnoise(s ^ 0x55, a * 3.0, b * 60.0);
            scale(base, k * (0.9 + 0.2 * grain))
        }
        FloorStyle::Tiles { base, grout, size_m } => {
            let (ix, iy) = ((p[0] / size_m).floor(), (p[1] / size_m).floor());
            let fx = p[0] - ix * size_m;
            let fy = p[1] - iy * size_m;
            if fx < 0.005 || fy < 0.005 {
                return grout;
            }
            let k = 0.92 + 0.12 * rand01(s, ix as i64, iy as i64);
            scale(base, k * (0.94 + 0.1 * vnoise(s ^ 0x77, p[0] * 6.0, p[1] * 6.0)))
        }
        FloorStyle::Carpet { base } => scale(base, 0.88 + 0.2 * vnoise(s ^ 0x99, p[0] * 25.0, p[1] * 25.0)),
    }
}

/// The colour of feature `f` at wall coordinates `(u, v)`: `None` outside it,
/// `Some(Ok(albedo))` on lit parts, `Some(Err(radiance))` on self-lit glass.
fn feature_colour(f: &Feature, u: f64, v: f64, seed: u32) -> Option<Result<Rgb, Rgb>> {
    let pad = match f.kind {
        FeatureKind::Window { .. } => 0.05,
        FeatureKind::Doorway { .. } => DOORWAY_CASING_M,
        _ => 0.0,
    };
    let top_pad = if matches!(f.kind, FeatureKind::Doorway { .. }) { DOORWAY_CASING_M } else { 0.0 };
    if u < f.u0 - pad || u > f.u1 + pad || v < f.v0 - pad || v > f.v1 + top_pad {
        return None;
    }
    match f.kind {
        FeatureKind::Doorway { frame } => {
            // Only the casing is ever shaded: rays through the opening pass the wall.
            let edge = (f.u0 - u).max(u - f.u1).max(v - f.v1);
            Some(Ok(if (0.006..=DOORWAY_CASING_M - 0.008).contains(&edge) { frame } else { scale(frame, 0.7) }))
        }
        FeatureKind::Door { leaf, frame, panels, handle_at_start } => {
            let fw = 0.06;
            let du = (u - f.u0).min(f.u1 - u);
            let dv = f.v1 - v;
            if du < fw || dv < fw {
                let edge = du.min(dv);
                return Some(Ok(if edge < 0.008 || edge > fw - 0.006 { scale(frame, 0.7) } else { frame }));
            }
            // Handle.
            let hu = if handle_at_start { u - f.u0 - fw } else { f.u1 - fw - u };
            if (0.05..0.15).contains(&hu) && (0.95..1.02).contains(&v) {
                return Some(Ok(lin([0.25, 0.24, 0.22])));
            }
            if panels > 0 {
                let inner_u0 = f.u0 + fw + 0.1;
                let inner_u1 = f.u1 - fw - 0.1;
                let inner_v0 = 0.12;
                let inner_v1 = f.v1 - fw - 0.1;
                let ph = (inner_v1 - inner_v0) / panels as f64;
                if u > inner_u0 && u < inner_u1 && v > inner_v0 && v < inner_v1 {
                    let k = ((v - inner_v0) / ph).floor();
                    let pv0 = inner_v0 + k * ph + 0.03;
                    let pv1 = inner_v0 + (k + 1.0) * ph - 0.03;
                    let edge = (u - inner_u0).min(inner_u1 - u).min((v - pv0).abs()).min((v - pv1).abs());
                    if edge < 0.012 && v > pv0 - 0.012 && v < pv1 + 0.012 {
                        let shade = if v > pv1 - 0.012 || u < inner_u0 + 0.012 { 0.72 } else { 1.08 };
                        return Some(Ok(scale(leaf, shade)));
                    }
                }
            }
            Some(Ok(leaf))
        }
        FeatureKind::Window { frame, cols, rows } => {
            if v < f.v0 {
                // The sill, a little wider than the window.
                return Some(Ok(if f.v0 - v < 0.01 { frame } else { scale(frame, 0.8) }));
            }
            if u < f.u0 || u > f.u1 {
                return None;
            }
            let fw = 0.06;
            let du = (u - f.u0).min(f.u1 - u);
            let dv = (v - f.v0).min(f.v1 - v);
            if du < fw || dv < fw {
                return Some(Ok(if du.min(dv) > fw - 0.01 { scale(frame, 0.75) } else { frame }));
            }
            let cw = (f.u1 - f.u0) / cols as f64;
            let rh = (f.v1 - f.v0) / rows as f64;
            let cu = (u - f.u0) / cw;
            let rv = (v - f.v0) / rh;
            let mull = 0.02;
            if ((cu - cu.round()).abs() * cw) < mull || ((rv - rv.round()).abs() * rh) < mull {
                return Some(Ok(frame));
            }
            // The view outside: bright sky above a darker band of greenery/buildings.
            let t = ((v - f.v0) / (f.v1 - f.v0)) as f32;
            let horizon = 0.35 + 0.15 * rand01(seed, (f.u0 * 100.0) as i64, 3);
            let out = if t > horizon {
                mix([1.3, 1.35, 1.45], [1.6, 1.65, 1.7], (t - horizon) / (1.0 - horizon))
            } else {
                let k = 0.6 + 0.4 * vnoise(seed ^ 0x11, u * 6.0, v * 6.0);
                scale([0.35, 0.45, 0.35], k * 1.5)
            };
            Some(Err(out))
        }
        FeatureKind::Picture { frame, frame_m, art, style } => {
            let du = (u - f.u0).min(f.u1 - u);
            let dv = (v - f.v0).min(f.v1 - v);
            if du.min(dv) < frame_m {
                return Some(Ok(frame));
            }
            let mat = 0.035;
            if du.min(dv) < frame_m + mat {
                return Some(Ok(lin([0.92, 0.91, 0.88])));
            }
            let s = ((u - f.u0 - frame_m - mat) / (f.u1 - f.u0 - 2.0 * (frame_m + mat))) as f32;
            let t = ((v - f.v0 - frame_m - mat) / (f.v1 - f.v0 - 2.0 * (frame_m + mat))) as f32;
            let c = match style {
                0 => {
                    if t > 0.4 {
                        mix(art[0], art[1], (t - 0.4) / 0.6)
                    } else {
                        scale(art[2], 0.7 + 0.3 * t / 0.4)
                    }
                }
                1 => {
                    let cell = ((s * 3.0).floor() as i64, (t * 2.0).floor() as i64);
                    art[(hash(seed, cell.0, cell.1) % 3) as usize]
                }
                _ => {
                    if ((s + t) * 5.0).floor() as i64 % 2 == 0 {
                        art[0]
                    } else {
                        art[1]
                    }
                }
            };
            Some(Ok(c))
        }
    }
}

/// Width of the casing around an open doorway, metres.
const DOORWAY_CASING_M: f64 = 0.07;

/// Spans `(u0, u1, top_height_m)` of `w` that boxes standing against it cover.
pub(crate) fn blocked_spans(w: &Wall, boxes: &[SynthBox], floor_z: f64) -> Vec<(f64, f64, f64)> {
    let a = w.axis; // the wall runs along axis `a`, its constant coordinate is axis `1 - a`.
    let c = 1 - a;
    boxes
        .iter()
        .filter_map(|b| {
            let gap = if w.normal[c] > 0.0 { b.min[c] - w.c } else { w.c - b.max[c] };
            if !(-0.01..=0.7).contains(&gap) || b.max[a] < w.lo || b.min[a] > w.hi {
                return None;
            }
            let (u0, u1) = (wall_u(w, b.min[a]), wall_u(w, b.max[a]));
            Some((u0.min(u1) - 0.05, u0.max(u1) + 0.05, b.max[2] - floor_z))
        })
        .collect()
}

/// Horizontal distance from `p` to the nearest wall (axis-aligned segments).
#[inline]
fn wall_distance(walls: &[Wall], p: [f64; 3]) -> f64 {
    let mut best = f64::INFINITY;
    for w in walls {
        let a = w.axis;
        let along = (w.lo - p[a]).max(p[a] - w.hi).max(0.0);
        let perp = p[1 - a] - w.c;
        best = best.min(along * along + perp * perp);
    }
    best.sqrt()
}

/// Horizontal distance from `p` to the footprint of `b` (0 inside).
fn footprint_distance(b: &SynthBox, p: [f64; 3]) -> f64 {
    let dx = (b.min[0] - p[0]).max(p[0] - b.max[0]).max(0.0);
    let dy = (b.min[1] - p[1]).max(p[1] - b.max[1]).max(0.0);
    dx.hypot(dy)
}

fn box_albedo(b: &SynthBox, look: &BoxLook, hit: &Hit, seed: u32) -> Rgb {
    let p = hit.point;
    let n = hit.normal;
    // Face axis and the two in-face coordinates (s horizontal, t vertical or second horizontal).
    let k = if n[2].abs() > 0.5 {
        2
    } else if n[0].abs() > 0.5 {
        0
    } else {
        1
    };
    let (s_axis, t_axis) = match k {
        2 => (0, 1),
        0 => (1, 2),
        _ => (0, 2),
    };
    let ds = (p[s_axis] - b.min[s_axis]).min(b.max[s_axis] - p[s_axis]);
    let dt = (p[t_axis] - b.min[t_axis]).min(b.max[t_axis] - p[t_axis]);
    if ds.min(dt) < 0.012 {
        return look.trim;
    }
    let h = b.max[2] - b.min[2];
    let z = p[2] - b.min[2];
    match b.kind {
        FurnitureKind::Bed => {
            if k == 2 {
                let pillow = if (b.max[0] - b.min[0]) > (b.max[1] - b.min[1]) {
                    (p[0] - b.min[0]).min(b.max[0] - p[0])
                } else {
                    (p[1] - b.min[1]).min(b.max[1] - p[1])
                };
                let k = if pillow < 0.45 { 1.05 } else { 0.95 + 0.08 * vnoise(seed ^ 0x44, p[0] * 3.0, p[1] * 3.0) };
                return scale(look.top, k);
            }
            if z < 0.25 * h { look.trim } else { look.base }
        }
        FurnitureKind::Sofa => {
            if k == 2 {
                let c = (p[s_axis] - b.min[s_axis]) / 0.7;
                if (c - c.round()).abs() < 0.02 {
                    return scale(look.base, 0.7);
                }
                return look.top;
            }
            if (z - 0.45).abs() < 0.01 { scale(look.base, 0.7) } else { look.base }
        }
        FurnitureKind::Cabinet
        | FurnitureKind::Wardrobe
        | FurnitureKind::Table
        | FurnitureKind::Desk
        | FurnitureKind::Shelf
        | FurnitureKind::Nightstand
        | FurnitureKind::Chair => {
            if k == 2 {
                let grain = vnoise(seed ^ 0x66, p[0] * 2.0, p[1] * 40.0);
                return scale(look.top, 0.92 + 0.15 * grain);
            }
            let rows = f64::from(look.drawers.max(1));
            let rh = h / rows;
            let fr = z / rh;
            if (fr - fr.round()).abs() * rh < 0.008 {
                return look.trim;
            }
            // A handle centred on each drawer front.
            let width = b.max[s_axis] - b.min[s_axis];
            let sc = (p[s_axis] - b.min[s_axis]) - 0.5 * width;
            let rc = (fr - fr.floor() - 0.5) * rh;
            if !matches!(b.kind, FurnitureKind::Table | FurnitureKind::Chair) && sc.abs() < 0.08 && rc.abs() < 0.012 {
                return lin([0.2, 0.2, 0.2]);
            }
            look.base
        }
    }
}
