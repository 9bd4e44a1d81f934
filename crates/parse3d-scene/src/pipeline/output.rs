//! The files of a parsed scene, as `parse3d scene` writes them:
//!
//! | file | content |
//! |---|---|
//! | `scene.json` | the camera with `world_from_camera`, the chosen layout planes with polygons, the chosen objects |
//! | `scene.glb` | the layout planes and the objects as named nodes (`floor`, `wall_1`, `chair_2`, ...) |
//! | `depth.png` | the scene's rendered depth, 16-bit millimetres (0 = nothing) |
//! | `instances.png` | 16 bit: 0 = layout or nothing, `k` = object `k` of `scene.json` |
//! | `overlay.png` | the colour image with the rendered objects blended in |
//! | `library/<class>/<name>.obj` | the procedural models the scene uses, when the library was procedural |
//!
//! `scene.json` has the schema of the synthetic scenes' ground truth
//! (`crate::synth::files`): `camera`, `layout` (`kind`, `normal`, `offset`,
//! `polygon`) and `objects`, each with `id`, `class`, `model` (the mesh file:
//! absolute for a library folder, relative to the scene folder for a
//! procedural model), `scale`, `world_from_model` (row-major 4x4 mapping the
//! model file's own vertices to the world, scale included), and also
//! `region` (the region id), `cost` (Eq. 4.1, with its terms), `score` (Eq.
//! 4.4), `p_class` and `p_background` (the classifier's `P(c|r)` and
//! `P(b|r)`, null without one) and `yaw_deg`. The chosen layout is a box (one plane per
//! direction), so its polygons are the box's faces.

use std::path::{Path, PathBuf};

use parse3d_core::geometry::transform::to_rows;
use parse3d_core::image::{save_png, save_png16};
use parse3d_core::mesh::{GlbNode, transform::transformed, write_glb_nodes};
use parse3d_core::{Image, TriMesh};
use parse3d_furniture::write_model;
use serde_json::{Value, json};

use super::ParsedScene;
use crate::SceneError;
use crate::folder::{camera_json, layout_json, millimetres, write_folder, write_json};
use crate::library::ModelSource;
use crate::library::index::LibraryIndex;
use crate::render::{Camera, RenderOptions, render};
use crate::synth::files::furniture_error;
use crate::synth::shading::{hsv, linear_to_srgb};
use crate::synth::{LayoutKind, Room, RoomShape};

/// The box room of the chosen layout planes.
pub fn chosen_room(parsed: &ParsedScene) -> Room {
    let c = &parsed.composition;
    let (mut x0, mut x1, mut y0, mut y1, mut h) = (-1.0, 1.0, -1.0, 1.0, 2.5);
    for &k in &c.layout {
        let p = &c.planes[k];
        let (n, o) = (p.normal, p.offset_m);
        match (n[0].round() as i32, n[1].round() as i32, n[2].round() as i32) {
            (1, 0, 0) => x0 = o,
            (-1, 0, 0) => x1 = -o,
            (0, 1, 0) => y0 = o,
            (0, -1, 0) => y1 = -o,
            (0, 0, -1) => h = -o,
            _ => {}
        }
    }
    Room {
        floor_polygon: vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]],
        ceiling_height_m: h,
        shape: RoomShape::Rectangle,
    }
}

/// The chosen scene's meshes in the world: the box room's planes (in
/// [`Room::planes`] order) and the chosen objects (in `scene.json` order).
struct Placed {
    room: Room,
    planes: Vec<TriMesh>,
    objects: Vec<TriMesh>,
}

impl Placed {
    fn of(parsed: &ParsedScene, index: &LibraryIndex<'_>) -> Result<Self, SceneError> {
        let room = chosen_room(parsed);
        let planes = room.plane_meshes();
        let objects = parsed
            .chosen()
            .map(|c| Ok(transformed(&index.model(c.alignment.entry).mesh, &c.alignment.world_from_model)?))
            .collect::<Result<_, SceneError>>()?;
        Ok(Self { room, planes, objects })
    }

    /// Depth and instances seen by `parsed`'s camera (see [`render_scene`]).
    fn render(&self, parsed: &ParsedScene) -> Result<(Image<f32>, Image<u16>), SceneError> {
        let meshes: Vec<&TriMesh> = self.planes.iter().chain(&self.objects).collect();
        let maps = render(&meshes, &Camera::Pinhole(parsed.view), RenderOptions::default())?;
        let n_room = self.planes.len() as u32;
        let ids = maps
            .instance
            .data()
            .iter()
            .map(|&i| if i != crate::NO_HIT && i >= n_room { (i - n_room + 1) as u16 } else { 0 });
        let (w, h) = (maps.depth_m.width(), maps.depth_m.height());
        Ok((maps.depth_m, Image::from_vec(w, h, 1, ids.collect())?))
    }
}

/// The scene rendered into its camera at full resolution: depth (metres, 0 =
/// nothing) and instances (0 = layout or nothing, `k` = chosen object `k`).
///
/// # Errors
/// [`SceneError::Core`] for a model that cannot be placed or rendered.
pub fn render_scene(parsed: &ParsedScene, index: &LibraryIndex<'_>) -> Result<(Image<f32>, Image<u16>), SceneError> {
    Placed::of(parsed, index)?.render(parsed)
}

/// The fraction of the pixels with observed depth (`> 0`) whose rendered
/// depth lies within `tolerance` (relative: 0.1 = 10 %) of it; a pixel the
/// scene does not cover counts as unexplained. 0 when no pixel has depth.
pub fn explained_fraction(observed: &Image<f32>, rendered: &Image<f32>, tolerance: f32) -> f64 {
    let (mut valid, mut ok) = (0usize, 0usize);
    for (&o, &r) in observed.data().iter().zip(rendered.data()) {
        if o > 0.0 {
            valid += 1;
            ok += usize::from(r > 0.0 && (r - o).abs() <= tolerance * o);
        }
    }
    ok as f64 / valid.max(1) as f64
}

/// A distinct colour per instance id (linear RGB): hues a golden angle apart.
fn instance_colour(id: u16) -> [f32; 3] {
    hsv(f64::from(id) * 137.508, 0.75, 0.95)
}

/// `color` with each instance's pixels blended half and half with its colour.
///
/// # Errors
/// [`SceneError::ImageSize`] when the images differ in size or `color` is not RGB.
pub fn overlay(color: &Image<u8>, instances: &Image<u16>) -> Result<Image<u8>, SceneError> {
    crate::error::check_image_size("colour image", color, (instances.width(), instances.height()), 3, "the depth's")?;
    let mut out = color.clone();
    for (px, &id) in out.data_mut().chunks_exact_mut(3).zip(instances.data()) {
        if id != 0 {
            let c = instance_colour(id).map(|v| linear_to_srgb(v) * 255.0);
            for k in 0..3 {
                px[k] = (0.5 * f32::from(px[k]) + 0.5 * c[k]).round().clamp(0.0, 255.0) as u8;
            }
        }
    }
    Ok(out)
}

/// `scene.json` (see the module docs); `model_files[k]` names chosen object `k`'s mesh file.
pub fn scene_json(parsed: &ParsedScene, index: &LibraryIndex<'_>, model_files: &[String]) -> Value {
    let classes = index.library.classes();
    let layout = layout_json(&chosen_room(parsed).planes());
    let objects: Vec<Value> = parsed
        .chosen()
        .enumerate()
        .map(|(k, c)| {
            let a = &c.alignment;
            let f = &a.cost;
            json!({
                "id": k + 1,
                "class": a.class,
                "class_index": classes.iter().position(|n| *n == a.class),
                "model": model_files.get(k),
                "model_name": a.name,
                "scale": a.scale,
                "world_from_model": to_rows(&a.world_from_file),
                "yaw_deg": a.yaw_rad.to_degrees(),
                "region": parsed.regions.get(c.region).map(|r| r.id),
                "cost": {"total": f.total, "depth": f.depth, "missing": f.missing, "occlusion": f.occlusion},
                "score": c.score,
                "p_class": c.p_class,
                "p_background": parsed.posteriors.get(c.region).map(|p| p.background),
            })
        })
        .collect();
    let e = &parsed.composition.energy;
    let st = &parsed.composition.stats;
    json!({
        "format": "parse3d scene 1",
        "frame": "CONVENTIONS.md, RGB-D scene frame: metres, z up, floor at z = 0",
        "camera": camera_json(&parsed.view),
        "frame_source": format!("{:?}", parsed.frame.source),
        "classes": classes,
        "layout": layout,
        "objects": objects,
        "regions": {"aligned": parsed.regions.len(),
                    "skipped": parsed.skipped_regions.iter().map(|(id, why)| json!({"id": id, "reason": why})).collect::<Vec<_>>()},
        "energy": {"total": e.total, "depth": e.depth, "object": e.object, "region": e.region, "overlap": e.overlap},
        "search": {"candidates": parsed.candidates.len(), "greedy_moves": st.greedy_moves, "hill_moves": st.hill_moves,
                   "swap_moves": st.swap_moves, "moves_priced": st.evaluations},
        "seconds": {"frame_layout": parsed.times.frame_layout_s, "proposals": parsed.times.proposals_s,
                    "align": parsed.times.align_s, "compose": parsed.times.compose_s},
    })
}

/// Writes the scene folder `dir` (see the module docs) whole or not at all,
/// and returns the rendered depth and instances it wrote (those of
/// [`render_scene`]).
///
/// # Errors
/// [`SceneError::ImageSize`] when `color` is not an RGB image of the camera's size, those of
/// [`render_scene`], and [`SceneError::Core`] when a file cannot be written or `dir` exists and
/// is neither empty nor a scene folder.
pub fn write_scene(
    dir: &Path,
    parsed: &ParsedScene,
    index: &LibraryIndex<'_>,
    color: &Image<u8>,
) -> Result<(Image<f32>, Image<u16>), SceneError> {
    let placed = Placed::of(parsed, index)?;
    let (depth, instances) = placed.render(parsed)?;
    let picture = overlay(color, &instances)?;
    write_folder(dir, "scene output folder", |tmp| {
        let mut files = Vec::new();
        for c in parsed.chosen() {
            let model = index.model(c.alignment.entry);
            files.push(match &model.source {
                ModelSource::File(p) => {
                    std::fs::canonicalize(p).unwrap_or_else(|_| p.clone()).to_string_lossy().into_owned()
                }
                ModelSource::Generated(furniture) => {
                    write_model(&tmp.join("library"), furniture, &model.name).map_err(furniture_error)?;
                    let rel: PathBuf = ["library", &model.class, &format!("{}.obj", model.name)].iter().collect();
                    rel.to_string_lossy().into_owned()
                }
            });
        }
        write_json(&scene_json(parsed, index, &files), &tmp.join("scene.json"))?;
        write_glb(parsed, &placed, &tmp.join("scene.glb"))?;
        save_png16(&millimetres(&depth), &tmp.join("depth.png"))?;
        save_png16(&instances, &tmp.join("instances.png"))?;
        save_png(&picture, &tmp.join("overlay.png"))?;
        Ok(())
    })?;
    Ok((depth, instances))
}

/// `scene.glb`: the box's planes (grey, the walls see-through) and the objects in their instance colours.
fn write_glb(parsed: &ParsedScene, placed: &Placed, path: &Path) -> Result<(), SceneError> {
    let kinds: Vec<LayoutKind> = placed.room.planes().iter().map(|p| p.kind).collect();
    let mut names: Vec<String> = Vec::new();
    let mut walls = 0;
    for kind in &kinds {
        names.push(match kind {
            LayoutKind::Wall => {
                walls += 1;
                format!("wall_{walls}")
            }
            kind => kind.name().to_string(),
        });
    }
    for (k, c) in parsed.chosen().enumerate() {
        names.push(format!("{}_{}", c.alignment.class, k + 1));
    }
    let mut nodes = Vec::new();
    for (k, m) in placed.planes.iter().enumerate() {
        let alpha = if kinds[k] == LayoutKind::Wall { 0.35 } else { 1.0 };
        nodes.push(GlbNode { name: &names[k], mesh: m, color: [0.7, 0.7, 0.7, alpha] });
    }
    for (k, m) in placed.objects.iter().enumerate() {
        let c = instance_colour((k + 1) as u16);
        nodes.push(GlbNode { name: &names[placed.planes.len() + k], mesh: m, color: [c[0], c[1], c[2], 1.0] });
    }
    Ok(write_glb_nodes(&nodes, path)?)
}
