//! Implicit curvature flow (Desbrun, Meyer, Schröder & Barr 1999, "Implicit Fairing of Irregular Meshes
//! using Diffusion and Curvature Flow").
//!
//! Each iteration solves `(M + τ K) Xⁿ⁺¹ = M Xⁿ`, with `K` the cotangent stiffness matrix (the mean-curvature
//! normal is `−M⁻¹ K X`) and `M` the lumped (barycentric) vertex areas, both rebuilt from `Xⁿ`: a sparse
//! symmetric positive definite system, solved by conjugate gradients with a Jacobi preconditioner for the
//! three coordinates at once. The time step `τ` is `time_step` × the squared mean edge length, so the
//! default smooths the same at every size. Boundary vertices of an open mesh move like the others.

use parse3d_core::TriMesh;
use parse3d_core::geometry::vec3::{cross, dist, dot, norm, sub};
use rayon::prelude::*;

use crate::SurfaceError;
use crate::sparse::{Csr, Rhs, column_norms};

/// Parameters of [`smooth_mesh`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmoothParams {
    /// Implicit steps (default 5, the seed's).
    pub iterations: usize,
    /// The step `τ` in units of the squared mean edge length (> 0; default 0.3: five steps damp bumps of a
    /// few edges' wavelength, as a contoured surface has, and barely move longer ones).
    pub time_step: f64,
    /// Residual at which each solve stops, relative to the first step's right side (its largest coordinate
    /// column; > 0; default 1e-4: on a noisy sphere the vertices end within 1 % of an edge of a 1e-9 solve,
    /// `smooth::tests`; 1e-6 takes about 1.6× the conjugate-gradient iterations). Every step is solved to the
    /// same absolute residual, so the later steps, whose right sides shrink as the surface smooths, are not
    /// solved more finely than the first.
    pub tolerance: f64,
    /// Conjugate-gradient iterations per solve at most (default 500).
    pub max_cg_iterations: usize,
    /// Rescale a closed mesh about its centroid after each step to keep its enclosed volume, as Desbrun et
    /// al. do (curvature flow alone shrinks it; default true).
    pub preserve_volume: bool,
}

impl Default for SmoothParams {
    fn default() -> Self {
        Self { iterations: 5, time_step: 0.3, tolerance: 1e-4, max_cg_iterations: 500, preserve_volume: true }
    }
}

/// The mesh after `iterations` implicit curvature-flow steps (see the module docs); triangles are unchanged.
///
/// # Errors
/// [`SurfaceError::Core`] with `InvalidParameter` for a non-positive `time_step` or `tolerance`, the errors
/// of [`TriMesh::validate`], and [`SurfaceError::NotConverged`] when a solve misses its tolerance by more
/// than a factor of 100 within `max_cg_iterations`.
pub fn smooth_mesh(mesh: &TriMesh, params: &SmoothParams) -> Result<TriMesh, SurfaceError> {
    crate::error::check_positive("smoothing time_step", params.time_step)?;
    crate::error::check_positive("smoothing tolerance", params.tolerance)?;
    mesh.validate()?;
    let mut out =
        TriMesh { positions: mesh.positions.clone(), triangles: mesh.triangles.clone(), normals: None, uvs: None };
    if mesh.triangles.is_empty() {
        return Ok(out);
    }
    let mut x: Vec<[f64; 3]> = mesh.positions.iter().map(|p| p.map(f64::from)).collect();
    let edge = mean_edge_length(&x, &mesh.triangles);
    let tau = params.time_step * edge * edge;
    let volume = (params.preserve_volume && crate::clean::is_closed(mesh)).then(|| signed_volume(&x, &mesh.triangles));
    // Each solve starts from the previous step's displacement: the flow changes slowly from step to step, so
    // that start is already close (the first starts from rest).
    // The solves carry a fourth, zero column: a row's four columns fill one AVX register.
    let mut delta = vec![[0.0; 4]; x.len()];
    let mut padded = vec![[0.0; 4]; x.len()];
    let mut b = vec![[0.0; 4]; x.len()];
    let mut system = Cotangent::new(x.len(), &mesh.triangles);
    let mut reference = None;
    for _ in 0..params.iterations {
        // `(M + τK) Xⁿ⁺¹ = M Xⁿ` as `(M + τK) Δ = −τK Xⁿ`: the right side does not change when the mesh moves
        // (K annihilates translations), so neither does the solve's accuracy.
        system.update(&x, &mesh.triangles, tau);
        padded.iter_mut().zip(&x).for_each(|(q, p)| *q = [p[0], p[1], p[2], 0.0]);
        system.stiffness.mul(&padded, &mut b);
        b.iter_mut().for_each(|v| *v = v.map(|c| -c));
        // From here the matrix is `M + τK`: one product per conjugate-gradient iteration.
        system.add_mass_to_diagonal();
        // One reference for the three coordinates, the first step's largest column: a position error weighs
        // the same along every axis, and a mesh flat along one axis has a zero column there.
        let reference = *reference.get_or_insert_with(|| [column_norms(&b).into_iter().fold(0.0, f64::max); 4]);
        if reference[0] == 0.0 {
            // `K X = 0`: the mesh is at rest under the flow, and every step would leave it there.
            break;
        }
        let rhs = Rhs { b: &b, reference, tol: params.tolerance, max_iter: params.max_cg_iterations };
        let s = system.stiffness.solve(&rhs, &mut delta);
        if s.residual > 100.0 * params.tolerance {
            return Err(SurfaceError::NotConverged {
                what: "curvature-flow step".into(),
                iterations: s.iterations,
                residual: s.residual,
            });
        }
        x.par_iter_mut().zip(&delta).for_each(|(p, d)| *p = [p[0] + d[0], p[1] + d[1], p[2] + d[2]]);
        if let Some(v0) = volume {
            rescale_to_volume(&mut x, &mesh.triangles, v0);
        }
    }
    out.positions = x.iter().map(|p| p.map(|v| v as f32)).collect();
    Ok(out)
}

/// The signed volume enclosed by the triangles (positive for outward winding), about the first vertex.
fn signed_volume(x: &[[f64; 3]], tris: &[[u32; 3]]) -> f64 {
    let o = x[tris[0][0] as usize];
    tris.par_iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| sub(x[i as usize], o));
            dot(a, cross(b, c)) / 6.0
        })
        .sum()
}

/// Scales `x` about its vertex centroid so the enclosed volume becomes `v0` (unchanged when either volume is
/// not positive).
fn rescale_to_volume(x: &mut [[f64; 3]], tris: &[[u32; 3]], v0: f64) {
    let v = signed_volume(x, tris);
    if !(v > 0.0 && v0 > 0.0) {
        return;
    }
    let s = (v0 / v).cbrt();
    let n = x.len() as f64;
    let c = x.iter().fold([0.0; 3], |a, p| [a[0] + p[0] / n, a[1] + p[1] / n, a[2] + p[2] / n]);
    x.par_iter_mut().for_each(|p| *p = [0, 1, 2].map(|d| c[d] + s * (p[d] - c[d])));
}

/// The mean length of the edges of `tris` (each inner edge counted twice) with vertex positions `x`.
pub(crate) fn mean_edge_length(x: &[[f64; 3]], tris: &[[u32; 3]]) -> f64 {
    let sum: f64 =
        tris.par_iter().map(|t| (0..3).map(|e| dist(x[t[e] as usize], x[t[(e + 1) % 3] as usize])).sum::<f64>()).sum();
    sum / (3 * tris.len()) as f64
}

/// Edge weights above this are clamped: slivers' cotangents would otherwise dominate the system.
const MAX_WEIGHT: f64 = 10.0;

/// The system of one implicit step at the current positions: `τ K` (values rewritten each step on a sparsity
/// built once, since the triangles never change) and the lumped masses `M`. Each edge's weight
/// `½(cot α + cot β)` is clamped to `[0, MAX_WEIGHT]`, which keeps `K` positive semi-definite and well
/// conditioned on contoured meshes. Unused vertices get a unit mass (they stay put).
struct Cotangent {
    /// `τ K` after [`Cotangent::update`], `M + τ K` after [`Cotangent::add_mass_to_diagonal`].
    stiffness: Csr,
    /// The lumped vertex areas.
    mass: Vec<f64>,
    /// Per edge `i < j`: its vertices and the slots of `(i, j)` and `(j, i)` in `stiffness`.
    edges: Vec<(u32, u32, usize, usize)>,
    /// The slot of each diagonal entry.
    diagonal: Vec<usize>,
    /// Per triangle, the slot `(i, j)`, `i < j`, of the edge opposite each corner.
    opposite: Vec<[usize; 3]>,
    /// Per slot, the summed half cotangents of its edge (scratch; only the slots `(i, j)`, `i < j`, are used).
    weights: Vec<f64>,
    /// Per triangle, its area and the half cotangents of its three corners (scratch).
    corners: Vec<[f64; 4]>,
}

impl Cotangent {
    /// The sparsity of the `n`-vertex mesh `tris` (valid indices, as `TriMesh::validate` checks).
    fn new(n: usize, tris: &[[u32; 3]]) -> Self {
        let pairs: Vec<(u32, u32)> = tris.iter().flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])]).collect();
        let stiffness = Csr::symmetric_pattern(n, &pairs);
        let slot = |r: u32, c: u32| stiffness.slot(r, c).unwrap_or_default();
        let opposite = tris
            .par_iter()
            .map(|t| {
                std::array::from_fn(|k| {
                    let (i, j) = (t[(k + 1) % 3], t[(k + 2) % 3]);
                    slot(i.min(j), i.max(j))
                })
            })
            .collect();
        let edges = stiffness.upper_entries().map(|(i, j, ij)| (i, j, ij, slot(j, i))).collect();
        let diagonal = (0..n as u32).map(|i| slot(i, i)).collect();
        let weights = vec![0.0; stiffness.stored()];
        Self { edges, diagonal, opposite, weights, corners: Vec::new(), mass: vec![0.0; n], stiffness }
    }

    /// Rewrites `τ K` and `M` for positions `x`.
    fn update(&mut self, x: &[[f64; 3]], tris: &[[u32; 3]], tau: f64) {
        // Each triangle's area and half cotangents in parallel, then summed into the vertices and edges.
        tris.par_iter()
            .map(|t| {
                let p = t.map(|i| x[i as usize]);
                let area = 0.5 * norm(cross(sub(p[1], p[0]), sub(p[2], p[0])));
                let half_cot = |k: usize| {
                    let (u, v) = (sub(p[(k + 1) % 3], p[k]), sub(p[(k + 2) % 3], p[k]));
                    let c = norm(cross(u, v)).max(1e-12 * norm(u) * norm(v) + f64::MIN_POSITIVE);
                    0.5 * dot(u, v) / c
                };
                [area, half_cot(0), half_cot(1), half_cot(2)]
            })
            .collect_into_vec(&mut self.corners);
        self.mass.fill(0.0);
        self.weights.fill(0.0);
        for ((t, opp), c) in tris.iter().zip(&self.opposite).zip(&self.corners) {
            for &i in t {
                self.mass[i as usize] += c[0] / 3.0;
            }
            for k in 0..3 {
                self.weights[opp[k]] += c[k + 1];
            }
        }
        self.mass.iter_mut().filter(|m| **m <= 0.0).for_each(|m| *m = 1.0);
        let vals = self.stiffness.values_mut();
        vals.fill(0.0);
        for &(i, j, ij, ji) in &self.edges {
            let w = tau * self.weights[ij].clamp(0.0, MAX_WEIGHT);
            vals[ij] = -w;
            vals[ji] = -w;
            vals[self.diagonal[i as usize]] += w;
            vals[self.diagonal[j as usize]] += w;
        }
    }

    /// Adds the lumped masses to the diagonal of `τ K`, making it the step's matrix `M + τ K`.
    fn add_mass_to_diagonal(&mut self) {
        let vals = self.stiffness.values_mut();
        for (&slot, m) in self.diagonal.iter().zip(&self.mass) {
            vals[slot] += m;
        }
    }
}

#[cfg(test)]
mod tests;
