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
use crate::sparse::{Csr, pcg};

/// Parameters of [`smooth_mesh`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmoothParams {
    /// Implicit steps (default 5, the seed's).
    pub iterations: usize,
    /// The step `τ` in units of the squared mean edge length (> 0; default 1).
    pub time_step: f64,
    /// Relative residual at which each solve stops (> 0; default 1e-6).
    pub tolerance: f64,
    /// Conjugate-gradient iterations per solve at most (default 500).
    pub max_cg_iterations: usize,
}

impl Default for SmoothParams {
    fn default() -> Self {
        Self { iterations: 5, time_step: 1.0, tolerance: 1e-6, max_cg_iterations: 500 }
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
    let mut out = TriMesh { positions: mesh.positions.clone(), triangles: mesh.triangles.clone(), normals: None, uvs: None };
    if mesh.triangles.is_empty() {
        return Ok(out);
    }
    let mut x: Vec<[f64; 3]> = mesh.positions.iter().map(|p| p.map(f64::from)).collect();
    let edge = mean_edge_length(&x, &mesh.triangles);
    let tau = params.time_step * edge * edge;
    for _ in 0..params.iterations {
        let (k, mass) = cotangent_system(&x, &mesh.triangles, tau);
        let b: Vec<[f64; 3]> = x.par_iter().zip(&mass).map(|(p, m)| p.map(|v| v * m)).collect();
        let diag = k.diagonal();
        let s = pcg(|u, v| k.mul(u, v), &diag, &b, &mut x, params.tolerance, params.max_cg_iterations);
        if s.residual > 100.0 * params.tolerance {
            return Err(SurfaceError::NotConverged { what: "curvature-flow step".into(), iterations: s.iterations, residual: s.residual });
        }
    }
    out.positions = x.iter().map(|p| p.map(|v| v as f32)).collect();
    Ok(out)
}

fn mean_edge_length(x: &[[f64; 3]], tris: &[[u32; 3]]) -> f64 {
    let sum: f64 = tris
        .par_iter()
        .map(|t| (0..3).map(|e| dist(x[t[e] as usize], x[t[(e + 1) % 3] as usize])).sum::<f64>())
        .sum();
    sum / (3 * tris.len()) as f64
}

/// `M + τ K` and the lumped masses `M` at positions `x`. Unused vertices get a unit mass (they stay put).
fn cotangent_system(x: &[[f64; 3]], tris: &[[u32; 3]], tau: f64) -> (Csr, Vec<f64>) {
    let mut mass = vec![0.0f64; x.len()];
    let mut triplets: Vec<(u32, u32, f64)> = Vec::with_capacity(tris.len() * 9 + x.len());
    for t in tris {
        let p = t.map(|i| x[i as usize]);
        let area = 0.5 * norm(cross(sub(p[1], p[0]), sub(p[2], p[0])));
        for &i in t {
            mass[i as usize] += area / 3.0;
        }
        for k in 0..3 {
            let (i, j) = (t[(k + 1) % 3], t[(k + 2) % 3]);
            let (u, v) = (sub(p[(k + 1) % 3], p[k]), sub(p[(k + 2) % 3], p[k]));
            let c = norm(cross(u, v)).max(1e-12 * norm(u) * norm(v) + f64::MIN_POSITIVE);
            let w = 0.5 * tau * dot(u, v) / c;
            triplets.extend([(i, j, -w), (j, i, -w), (i, i, w), (j, j, w)]);
        }
    }
    for (i, m) in mass.iter_mut().enumerate() {
        if !(*m > 0.0) {
            *m = 1.0;
        }
        triplets.push((i as u32, i as u32, *m));
    }
    (Csr::from_triplets(x.len(), triplets), mass)
}

#[cfg(test)]
mod tests;
