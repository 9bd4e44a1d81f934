//! What alignment needs of every library model, computed once per run.
//!
//! [`LibraryIndex::new`] walks a [`Library`] and records for each model its
//! bounding box and size in the library model frame, the size normalised to
//! unit height (what a library in unknown units can be compared by), its
//! footprint centre and bottom (the point alignment stands on the floor) and
//! its yaw symmetry. The mesh itself is what alignment renders; it stays in
//! the library, which the index borrows, so nothing is copied.
//!
//! **Closed meshes.** A model whose mesh is closed and wound outward
//! ([`closed_outward`]) is rendered by its front faces alone.
//!
//! **Yaw symmetry.** A model whose vertices map onto its vertices under a turn
//! of `360°/n` about the vertical axis through its footprint centre has yaw
//! symmetry `n`; alignment cannot tell such yaws apart and evaluation accepts
//! a yaw modulo `360°/n`. The furniture generator records mirror symmetry
//! (`x ↦ −x`), which is not a turn and leaves the yaw determined, so the
//! index tests turns of 180°, 90°, 45° and 22.5° on the vertices directly. A
//! shape that passes 22.5° (a round table's polygon) is taken as rotationally
//! symmetric, [`ANY_YAW`]: every yaw fits it.

use parse3d_cloud::kdtree::KdTree;
use parse3d_core::geometry::vec3::{self, Vec3};
pub use parse3d_core::mesh::topology::closed_outward;

use super::{Library, LibraryModel};
use crate::SceneError;

/// The [`ModelEntry::yaw_symmetry`] of a rotationally symmetric model.
pub const ANY_YAW: u32 = 0;

/// Turn orders tested, the largest first; passing the first means [`ANY_YAW`].
const SYMMETRY_ORDERS: [u32; 4] = [16, 8, 4, 2];
/// A turned vertex matches when it lies within this fraction of the bounding
/// box diagonal of a vertex.
const SYMMETRY_TOLERANCE: f64 = 2e-3;
/// The fraction of turned vertices that must match.
const SYMMETRY_MATCHED: f64 = 0.98;

/// One model as alignment sees it. Lengths are in the library's units.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelEntry {
    /// Its index in [`Library::models`].
    pub model: usize,
    /// The bounds `(min, max)` in the library model frame.
    pub bounds: (Vec3, Vec3),
    /// Width, depth and height of the bounds.
    pub size: Vec3,
    /// `size` divided by the height: the height is 1.
    pub normalised_size: Vec3,
    /// The anchor: the centre of the footprint (the bounds seen from above)
    /// at the lowest z, where the model meets the floor (CONVENTIONS.md,
    /// "Library model frame").
    pub anchor: Vec3,
    /// Yaw symmetry order: 1 (none), 2, 4 or 8, or [`ANY_YAW`] (see the module docs).
    pub yaw_symmetry: u32,
    /// Whether the mesh is closed and wound outward, every connected piece of
    /// it ([`closed_outward`]): alignment then renders its front faces only
    /// ([`Faces::Front`](crate::render::Faces::Front)), the same depth at about half the work.
    pub closed: bool,
}

impl ModelEntry {
    /// The height of the bounds (> 0: the library rejects flat models).
    pub fn height(&self) -> f64 {
        self.size[2]
    }
}

/// The index of a library: one [`ModelEntry`] per model, in library order.
#[derive(Debug, Clone)]
pub struct LibraryIndex<'a> {
    /// The indexed library.
    pub library: &'a Library,
    /// One entry per model of [`Library::models`].
    pub entries: Vec<ModelEntry>,
}

impl<'a> LibraryIndex<'a> {
    /// Indexes every model of `library`.
    ///
    /// # Errors
    /// [`SceneError::Library`] naming the library root for a library without models, and
    /// [`SceneError::Core`] with [`Degenerate`](parse3d_core::CoreError::Degenerate) naming the model
    /// for one of zero height (a library read from files cannot hold one).
    pub fn new(library: &'a Library) -> Result<Self, SceneError> {
        if library.models.is_empty() {
            return Err(SceneError::Library {
                path: library.root.clone(),
                detail: "expected at least one model to align, found none".to_string(),
            });
        }
        let entries = library.models.iter().enumerate().map(|(k, m)| entry(k, m)).collect::<Result<_, _>>()?;
        Ok(Self { library, entries })
    }

    /// Whether the library is metric (models keep their own size).
    pub fn is_metric(&self) -> bool {
        self.library.options.is_metric()
    }

    /// The model of entry `k`.
    pub fn model(&self, k: usize) -> &'a LibraryModel {
        &self.library.models[self.entries[k].model]
    }

    /// The entries of `class`, in library order.
    pub fn of_class(&self, class: &str) -> Vec<usize> {
        (0..self.entries.len()).filter(|&k| self.model(k).class == class).collect()
    }
}

fn entry(k: usize, m: &LibraryModel) -> Result<ModelEntry, SceneError> {
    let size = m.size();
    if size[2].is_nan() || size[2] <= 0.0 {
        return Err(parse3d_core::CoreError::degenerate(
            format!("library model {}/{}", m.class, m.name),
            format!("expected a positive height, found {}", size[2]),
        )
        .into());
    }
    let anchor = m.anchor();
    Ok(ModelEntry {
        model: k,
        bounds: m.bounds,
        size,
        normalised_size: vec3::scale(size, 1.0 / size[2]),
        anchor,
        yaw_symmetry: yaw_symmetry(m, [anchor[0], anchor[1]], vec3::norm(size)),
        closed: closed_outward(&m.mesh),
    })
}

/// The yaw symmetry order of `m` (see the module docs).
pub(super) fn yaw_symmetry(m: &LibraryModel, centre: [f64; 2], diagonal: f64) -> u32 {
    let points = &m.mesh.positions;
    let Ok(tree) = KdTree::new(points) else { return 1 };
    let tol2 = (SYMMETRY_TOLERANCE * diagonal).powi(2) as f32;
    let needed = (SYMMETRY_MATCHED * points.len() as f64).ceil() as usize;
    for n in SYMMETRY_ORDERS {
        let (s, c) = (std::f64::consts::TAU / n as f64).sin_cos();
        let matched = points
            .iter()
            .filter(|p| {
                let (x, y) = (p[0] as f64 - centre[0], p[1] as f64 - centre[1]);
                let q = [(centre[0] + c * x - s * y) as f32, (centre[1] + s * x + c * y) as f32, p[2]];
                tree.nearest(q).1 <= tol2
            })
            .count();
        if matched >= needed {
            return if n == SYMMETRY_ORDERS[0] { ANY_YAW } else { n };
        }
    }
    1
}
