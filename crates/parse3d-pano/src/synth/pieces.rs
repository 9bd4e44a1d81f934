//! Procedural furniture ([`parse3d_furniture`] models made of cuboid parts)
//! placed in a synthetic room for the realistic look: beds, sofas, cabinets,
//! bookshelves, desks and nightstands with their backs to a wall, and tables
//! (with chairs around them), chairs and armchairs standing free. Unlike the
//! solid boxes of [`super::furniture`], rays pass between their legs, under
//! their tops and through open shelves.

use std::f64::consts::FRAC_PI_2;

use parse3d_furniture::{Furniture, FurnitureClass, generate};
use rand::Rng;

use super::furniture::{apart, clear_of_camera, fits};
use super::plan;
use super::scene::{FurnitureKind, PlacedPart, SynthBox, Wall};

/// What [`place`] returns: the bounding box of each piece (room frame) and its parts.
pub(crate) type Placed = (Vec<SynthBox>, Vec<Vec<PlacedPart>>);

/// Up to `count` pieces for the counter-clockwise polygon `poly` (camera at
/// the origin) with walls `walls`, floor at `floor_z` and ceiling at `ceil_z`;
/// a free-standing table brings up to four chairs, which count toward `count`.
pub(crate) fn place<R: Rng>(
    rng: &mut R,
    poly: &[[f64; 2]],
    walls: &[Wall],
    count: usize,
    floor_z: f64,
    ceil_z: f64,
) -> Placed {
    let mut out: Placed = (Vec::with_capacity(count), Vec::with_capacity(count));
    let mut tries = 0;
    while out.0.len() < count && tries < 40 * count {
        tries += 1;
        let class = random_class(rng);
        let model = generate(class, rng.random());
        let size = model.size();
        if size[2] > ceil_z - floor_z - 0.1 {
            continue;
        }
        let free = match class {
            FurnitureClass::Table => rng.random_bool(0.75),
            FurnitureClass::Chair => rng.random_bool(0.6),
            FurnitureClass::Sofa => rng.random_bool(0.25),
            _ => false,
        };
        let pose = if free {
            let clearance = 0.5 * size[0].hypot(size[1]) + 0.3;
            plan::random_interior_point(rng, poly, clearance, 50).map(|xy| {
                let quarter = f64::from(rng.random_range(0..4u8)) * FRAC_PI_2;
                let jitter = if class == FurnitureClass::Chair { rng.random_range(-0.3..0.3) } else { 0.0 };
                (xy, quarter + jitter)
            })
        } else {
            against_wall(rng, walls, size)
        };
        let Some((xy, yaw)) = pose else {
            continue;
        };
        if try_add(&mut out, &model, xy, yaw, floor_z, poly, 0.12) && class == FurnitureClass::Table && free {
            chairs_around(rng, &mut out, count, xy, yaw, size, floor_z, poly);
        }
    }
    out
}

/// A random class, weighted toward what rooms have most.
fn random_class<R: Rng>(rng: &mut R) -> FurnitureClass {
    match rng.random_range(0..20) {
        0..=2 => FurnitureClass::Bed,
        3..=5 => FurnitureClass::Sofa,
        6..=8 => FurnitureClass::Cabinet,
        9..=10 => FurnitureClass::Shelf,
        11..=12 => FurnitureClass::Desk,
        13..=14 => FurnitureClass::Nightstand,
        15..=17 => FurnitureClass::Table,
        _ => FurnitureClass::Chair,
    }
}

/// A pose with the model's back against a random wall long enough for it:
/// its footprint centre and the yaw that turns its front (−y) into the room.
fn against_wall<R: Rng>(rng: &mut R, walls: &[Wall], size: [f64; 3]) -> Option<([f64; 2], f64)> {
    let w = walls.get(rng.random_range(0..walls.len()))?;
    if w.len <= size[0] + 0.25 {
        return None;
    }
    let along = rng.random_range(0.1..w.len - size[0] - 0.1) + 0.5 * size[0];
    let out = 0.01 + 0.5 * size[1];
    let xy = [w.start[0] + w.dir[0] * along + w.normal[0] * out, w.start[1] + w.dir[1] * along + w.normal[1] * out];
    // R(yaw) (0, −1) = (sin yaw, −cos yaw) must be the inward normal.
    Some((xy, w.normal[0].atan2(-w.normal[1])))
}

/// Places `model` at footprint centre `xy` turned by `yaw` when it fits the
/// room, keeps clear of the camera and stays `margin_m` from the pieces
/// already placed; returns whether it was added.
fn try_add(
    out: &mut Placed,
    model: &Furniture,
    xy: [f64; 2],
    yaw: f64,
    floor_z: f64,
    poly: &[[f64; 2]],
    margin_m: f64,
) -> bool {
    let parts: Vec<PlacedPart> = model
        .parts
        .iter()
        .map(|p| PlacedPart { cuboid: p.cuboid.rotated_about_z(yaw).translated([xy[0], xy[1], floor_z]), kind: p.kind })
        .collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in &parts {
        let (a, b) = p.cuboid.aabb();
        lo = std::array::from_fn(|k| lo[k].min(a[k]));
        hi = std::array::from_fn(|k| hi[k].max(b[k]));
    }
    let bbox = SynthBox { kind: kind_of(model.class, hi[2] - lo[2]), min: lo, max: hi };
    let ok = fits(&bbox, poly) && clear_of_camera(&bbox, 0.6) && out.0.iter().all(|o| apart(&bbox, o, margin_m));
    if ok {
        out.0.push(bbox);
        out.1.push(parts);
    }
    ok
}

/// Up to four chairs facing the sides of the table placed at `xy` with `yaw` and `size`.
#[allow(clippy::too_many_arguments)]
fn chairs_around<R: Rng>(
    rng: &mut R,
    out: &mut Placed,
    count: usize,
    xy: [f64; 2],
    yaw: f64,
    size: [f64; 3],
    floor_z: f64,
    poly: &[[f64; 2]],
) {
    let chair = generate(FurnitureClass::Chair, rng.random());
    let depth = chair.size()[1];
    // Table sides in its model frame: (outward direction, half extent), −y, +x, +y, −x.
    for side in 0..4u8 {
        if out.0.len() >= count || !rng.random_bool(0.7) {
            continue;
        }
        let angle = yaw + f64::from(side) * FRAC_PI_2 - FRAC_PI_2;
        let half = if side % 2 == 0 { 0.5 * size[1] } else { 0.5 * size[0] };
        let dist = half + 0.5 * depth + 0.02;
        let (s, c) = angle.sin_cos();
        let at = [xy[0] + dist * c, xy[1] + dist * s];
        // The chair's front (−y) faces the table: R(y)(0, −1) = −(c, s).
        let chair_yaw = (-c).atan2(s);
        try_add(out, &chair, at, chair_yaw, floor_z, poly, 0.0);
    }
}

/// The box kind of a procedural model of `class`, `height_m` tall.
fn kind_of(class: FurnitureClass, height_m: f64) -> FurnitureKind {
    match class {
        FurnitureClass::Chair => FurnitureKind::Chair,
        FurnitureClass::Table => FurnitureKind::Table,
        FurnitureClass::Desk => FurnitureKind::Desk,
        FurnitureClass::Sofa => FurnitureKind::Sofa,
        FurnitureClass::Bed => FurnitureKind::Bed,
        FurnitureClass::Cabinet if height_m > 1.5 => FurnitureKind::Wardrobe,
        FurnitureClass::Cabinet => FurnitureKind::Cabinet,
        FurnitureClass::Shelf => FurnitureKind::Shelf,
        FurnitureClass::Nightstand => FurnitureKind::Nightstand,
    }
}

#[cfg(test)]
mod tests;
