//! Drawing the random look of a synthetic room: paints and trims, the doors,
//! windows and pictures of every wall (placed clear of each other and of the
//! furniture), the floor, the ceiling lights and the furniture colours. Every
//! draw comes from the room's random generator, in a fixed order, so a seed
//! gives one look.

use rand::Rng;

use super::realistic::{CameraLook, Finish, random_beyond, random_camera, random_finish};
use super::{
    ACCENTS, ART, BoxLook, CARPETS, FABRICS, Feature, FeatureKind, FloorStyle, Light, Look, Rgb, TILES, TRIM_WHITE,
    WALL_PAINTS, WOODS, WallLook, blocked_spans, lin, pick, scale,
};
use crate::synth::plan;
use crate::synth::scene::{FurnitureKind, Scene, Wall};

impl Look {
    /// A random look for `scene` (whose boxes and openings are already
    /// placed). The `realistic` look adds wall finishes, the looks of the
    /// spaces behind open doorways and the camera's response; without it the
    /// draws are those of the basic look, unchanged.
    pub fn random<R: Rng>(rng: &mut R, scene: &Scene, realistic: bool) -> Self {
        let height = scene.ceil_z - scene.floor_z;
        let paint = pick(rng, &WALL_PAINTS);
        let accent_wall = if rng.random_bool(0.3) { Some(rng.random_range(0..scene.walls.len())) } else { None };
        let accent = pick(rng, &ACCENTS);
        let trim = if rng.random_bool(0.7) { lin(TRIM_WHITE) } else { pick(rng, &WOODS) };
        let skirting_m = rng.random_range(0.06..0.13);
        let crown_m = if rng.random_bool(0.4) { rng.random_range(0.04..0.09) } else { 0.0 };
        let rail = rng.random_bool(0.2).then(|| (rng.random_range(0.8..1.0), trim));
        let trims =
            Trims { door_leaf: if rng.random_bool(0.5) { lin(TRIM_WHITE) } else { pick(rng, &WOODS) }, frame: trim };
        let mut doors_left = rng.random_range(1..=2usize);
        let finish = if realistic { random_finish(rng, paint) } else { Finish::Paint };
        let mut walls = Vec::with_capacity(scene.walls.len());
        for (i, w) in scene.walls.iter().enumerate() {
            let doorways = scene.openings.iter().filter(|o| o.wall == i).map(|o| Feature {
                u0: o.u0,
                u1: o.u1,
                v0: 0.0,
                v1: o.top_m,
                kind: FeatureKind::Doorway { frame: trims.frame },
            });
            let mut features: Vec<Feature> = doorways.collect();
            random_features(rng, w, scene, height, trims, &mut doors_left, &mut features);
            let accent_here = accent_wall == Some(i);
            walls.push(WallLook {
                paint: if accent_here { accent } else { paint },
                skirting_m,
                skirting: trim,
                crown_m,
                rail,
                features,
                finish: if accent_here && realistic { random_finish(rng, accent) } else { finish },
            });
        }
        let floor = random_floor(rng);
        let lights = random_lights(rng, scene);
        let boxes = scene.boxes.iter().map(|b| random_box_look(rng, b.kind)).collect();
        let ceiling = pick(rng, &[[0.96, 0.96, 0.95], [0.93, 0.92, 0.90]]);
        let seed = rng.random();
        let emission = rng.random_range(1.6..2.4);
        let light_power = rng.random_range(0.35..0.55);
        let ambient = rng.random_range(0.45..0.6);
        let (beyond, camera) = if realistic {
            (scene.openings.iter().map(|_| random_beyond(rng)).collect(), random_camera(rng))
        } else {
            (Vec::new(), CameraLook::NEUTRAL)
        };
        Self { walls, floor, ceiling, lights, boxes, seed, emission, light_power, ambient, beyond, camera }
    }
}

/// The colours of a room's door leaves and of the frames of its doors and windows.
#[derive(Debug, Clone, Copy)]
struct Trims {
    door_leaf: Rgb,
    frame: Rgb,
}

/// A feature drawn for a wall before it is placed: its kind, width, the heights `v0` to `v1` it spans above the
/// floor, and the tallest furniture it may clear (metres).
struct FeatureDraft {
    kind: FeatureKind,
    width_m: f64,
    v0: f64,
    v1: f64,
    max_block_m: f64,
}

/// A random door (30 %, while `door_allowed`), window (35 %) or picture for wall `w` of a room `height` metres
/// high.
fn random_feature<R: Rng>(rng: &mut R, w: &Wall, height: f64, trims: Trims, door_allowed: bool) -> FeatureDraft {
    let roll: f64 = rng.random();
    if roll < 0.3 && door_allowed {
        let width_m = rng.random_range(0.78..0.95);
        let top = rng.random_range(2.0..2.12f64).min(height - 0.15);
        let kind = FeatureKind::Door {
            leaf: trims.door_leaf,
            frame: trims.frame,
            panels: rng.random_range(0..=3),
            handle_at_start: rng.random_bool(0.5),
        };
        FeatureDraft { kind, width_m, v0: 0.0, v1: top, max_block_m: 0.0 }
    } else if roll < 0.65 {
        let width_m = rng.random_range(0.8..2.2f64).min(w.len - 0.5);
        let sill = rng.random_range(0.75..1.0);
        let top = rng.random_range(2.0..2.3f64).min(height - 0.2);
        let kind = FeatureKind::Window {
            frame: trims.frame,
            cols: if width_m > 1.3 { rng.random_range(2..=3) } else { rng.random_range(1..=2) },
            rows: rng.random_range(1..=2),
        };
        FeatureDraft { kind, width_m, v0: sill, v1: top, max_block_m: sill - 0.05 }
    } else {
        let width_m = rng.random_range(0.35..1.2f64);
        let tall = rng.random_range(0.3..0.9f64);
        let centre = rng.random_range(1.4..1.7f64);
        let frame = if rng.random_bool(0.5) { pick(rng, &WOODS) } else { lin([0.12, 0.12, 0.13]) };
        let art = [pick(rng, &ART), pick(rng, &ART), pick(rng, &ART)];
        let kind =
            FeatureKind::Picture { frame, frame_m: rng.random_range(0.02..0.05), art, style: rng.random_range(0..3) };
        let (v0, v1) = (centre - 0.5 * tall, (centre + 0.5 * tall).min(height - 0.2));
        FeatureDraft { kind, width_m, v0, v1, max_block_m: 1.1 }
    }
}

/// Adds to `features` (the wall's open doorways) the doors, windows and pictures of wall `w`: up to three
/// features in all on a wall longer than 3 m (else at most one), each at a random place clear of the others and of
/// the furniture in front of the wall; doors count down `doors_left`.
fn random_features<R: Rng>(
    rng: &mut R,
    w: &Wall,
    scene: &Scene,
    height: f64,
    trims: Trims,
    doors_left: &mut usize,
    features: &mut Vec<Feature>,
) {
    let blocked = blocked_spans(w, &scene.boxes, scene.floor_z);
    let wanted = if w.len > 3.0 { rng.random_range(1..=3) } else { rng.random_range(0..=1) };
    for _ in 0..6 * wanted {
        if features.len() >= wanted {
            break;
        }
        let FeatureDraft { kind, width_m: width, v0, v1, max_block_m } =
            random_feature(rng, w, height, trims, *doors_left > 0);
        if width < 0.3 || w.len <= width + 0.45 {
            continue;
        }
        let u0 = rng.random_range(0.2..w.len - 0.2 - width);
        let u1 = u0 + width;
        let clear_of_features = features.iter().all(|f| u1 + 0.15 < f.u0 || u0 > f.u1 + 0.15);
        let clear_of_boxes = blocked.iter().all(|&(a, b, top)| u1 < a || u0 > b || top <= max_block_m);
        if clear_of_features && clear_of_boxes && v1 > v0 + 0.2 {
            if matches!(kind, FeatureKind::Door { .. }) {
                *doors_left -= 1;
            }
            features.push(Feature { u0, u1, v0, v1, kind });
        }
    }
}

/// A random floor: planks (50 %), tiles (30 %) or carpet.
fn random_floor<R: Rng>(rng: &mut R) -> FloorStyle {
    match rng.random_range(0..10) {
        0..=4 => FloorStyle::Planks {
            base: pick(rng, &WOODS),
            width_m: rng.random_range(0.12..0.24),
            length_m: rng.random_range(0.9..2.0),
            along_x: rng.random_bool(0.5),
        },
        5..=7 => FloorStyle::Tiles {
            base: pick(rng, &TILES),
            grout: lin([0.45, 0.44, 0.42]),
            size_m: rng.random_range(0.3..0.8),
        },
        _ => FloorStyle::Carpet { base: pick(rng, &CARPETS) },
    }
}

/// One ceiling light per 9 m² of floor (1 to 4, all round or all square), at random points at least 0.8 m from
/// the walls and 1.2 m from each other; fewer when no such point is found.
fn random_lights<R: Rng>(rng: &mut R, scene: &Scene) -> Vec<Light> {
    let area = plan::signed_area(&scene.poly).abs();
    let wanted_lights = (1 + (area / 9.0) as usize).min(4);
    let round = rng.random_bool(0.5);
    let half_m = if round { rng.random_range(0.06..0.12) } else { rng.random_range(0.2..0.35) };
    let mut lights = Vec::with_capacity(wanted_lights);
    for _ in 0..wanted_lights {
        if let Some(xy) = plan::random_interior_point(rng, &scene.poly, 0.8, 200)
            && lights.iter().all(|l: &Light| (l.xy[0] - xy[0]).hypot(l.xy[1] - xy[1]) > 1.2)
        {
            lights.push(Light { xy, half_m, round });
        }
    }
    lights
}

/// The random colours of a piece of furniture of `kind`.
fn random_box_look<R: Rng>(rng: &mut R, kind: FurnitureKind) -> BoxLook {
    match kind {
        FurnitureKind::Bed => {
            BoxLook { base: pick(rng, &FABRICS), top: lin([0.9, 0.9, 0.88]), trim: pick(rng, &WOODS), drawers: 0 }
        }
        FurnitureKind::Sofa => {
            let c = pick(rng, &FABRICS);
            BoxLook { base: c, top: scale(c, 1.1), trim: scale(c, 0.6), drawers: 0 }
        }
        FurnitureKind::Cabinet
        | FurnitureKind::Wardrobe
        | FurnitureKind::Shelf
        | FurnitureKind::Nightstand
        | FurnitureKind::Desk => {
            let c = if rng.random_bool(0.3) { lin(TRIM_WHITE) } else { pick(rng, &WOODS) };
            BoxLook { base: c, top: scale(c, 1.08), trim: scale(c, 0.55), drawers: rng.random_range(2..=4) }
        }
        FurnitureKind::Chair => {
            let c = if rng.random_bool(0.6) { pick(rng, &WOODS) } else { lin([0.15, 0.15, 0.16]) };
            let seat = if rng.random_bool(0.5) { pick(rng, &FABRICS) } else { scale(c, 1.1) };
            BoxLook { base: c, top: seat, trim: scale(c, 0.8), drawers: 0 }
        }
        FurnitureKind::Table => {
            let c = pick(rng, &WOODS);
            BoxLook { base: scale(c, 0.7), top: c, trim: scale(c, 0.5), drawers: 1 }
        }
    }
}
