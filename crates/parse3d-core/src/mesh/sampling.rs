//! Surface sampling: area-weighted uniform samples and Poisson-disk samples by
//! sample elimination (Yuksel 2015, "Sample Elimination for Generating
//! Poisson Disk Sample Sets").
//!
//! Both are seeded and deterministic: the same mesh, count and seed give the
//! same samples whatever the number of threads.
//!
//! ```
//! use parse3d_core::mesh::{sampling, TriMesh};
//! let quad = TriMesh::new(
//!     vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
//!     vec![[0, 1, 2], [0, 2, 3]],
//! )
//! .unwrap();
//! let s = sampling::sample_poisson_disk(&quad, 200, 7).unwrap();
//! assert_eq!(s.points.len(), 200);
//! assert!(s.points.iter().all(|p| p[2] == 0.0 && (0.0..=1.0).contains(&p[0])));
//! ```

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;

use super::{TriMesh, cross_of, norm};
use crate::CoreError;

/// Points on a mesh surface with the triangle each lies on.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SurfaceSamples {
    /// The sample positions.
    pub points: Vec<[f32; 3]>,
    /// The unit normal of the triangle each sample lies on (its winding's side).
    pub normals: Vec<[f32; 3]>,
    /// The index of the triangle each sample lies on.
    pub triangles: Vec<u32>,
}

/// Samples per parallel chunk; each chunk has its own seeded generator.
const CHUNK: usize = 4096;

fn chunk_rng(seed: u64, chunk: usize) -> Pcg64Mcg {
    // SplitMix64 of (seed, chunk) so neighbouring seeds give unrelated streams.
    let mut z = seed ^ (chunk as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    Pcg64Mcg::seed_from_u64(z ^ (z >> 31))
}

/// Cumulative triangle areas, validated: the mesh must be valid and have a
/// positive, finite area.
fn cumulative_areas(mesh: &TriMesh) -> Result<Vec<f64>, CoreError> {
    mesh.validate()?;
    if mesh.triangles.is_empty() {
        return Err(CoreError::degenerate("mesh to sample", "the mesh has no triangles"));
    }
    let areas: Vec<f64> = mesh.triangles.par_iter().map(|&t| 0.5 * norm(cross_of(&mesh.positions, t))).collect();
    let mut cum = Vec::with_capacity(areas.len());
    let mut total = 0.0;
    for a in areas {
        total += a;
        cum.push(total);
    }
    if !(total > 0.0 && total.is_finite()) {
        return Err(CoreError::degenerate("mesh to sample", format!("the total surface area is {total}")));
    }
    Ok(cum)
}

/// `n` points distributed uniformly over the surface (each triangle is chosen
/// with probability proportional to its area, then a uniform point in it).
///
/// # Errors
/// [`CoreError::Degenerate`] for a mesh without triangles or of zero area, and the errors of
/// [`TriMesh::validate`].
pub fn sample_surface(mesh: &TriMesh, n: usize, seed: u64) -> Result<SurfaceSamples, CoreError> {
    let cum = cumulative_areas(mesh)?;
    Ok(sample_with_areas(mesh, &cum, n, seed))
}

fn sample_with_areas(mesh: &TriMesh, cum: &[f64], n: usize, seed: u64) -> SurfaceSamples {
    let total = cum[cum.len() - 1];
    let last = cum.len() - 1;
    let mut points = vec![[0.0f32; 3]; n];
    let mut triangles = vec![0u32; n];
    points.par_chunks_mut(CHUNK).zip(triangles.par_chunks_mut(CHUNK)).enumerate().for_each(|(c, (pts, tris))| {
        let mut rng = chunk_rng(seed, c);
        for (p, t) in pts.iter_mut().zip(tris.iter_mut()) {
            let u: f64 = rng.random::<f64>() * total;
            let k = cum.partition_point(|&a| a <= u).min(last);
            let [a, b, cc] = mesh.triangle_corners(k);
            let s = rng.random::<f64>().sqrt();
            let r2 = rng.random::<f64>();
            let (wa, wb, wc) = (1.0 - s, s * (1.0 - r2), s * r2);
            for d in 0..3 {
                p[d] = (wa * a[d] as f64 + wb * b[d] as f64 + wc * cc[d] as f64) as f32;
            }
            *t = k as u32;
        }
    });
    let normals = triangles
        .par_iter()
        .map(|&t| {
            let c = cross_of(&mesh.positions, mesh.triangles[t as usize]);
            let l = norm(c);
            [(c[0] / l) as f32, (c[1] / l) as f32, (c[2] / l) as f32]
        })
        .collect();
    SurfaceSamples { points, normals, triangles }
}

/// `n` points spread over the surface with a near-uniform spacing: `5n`
/// uniform candidates are thinned by weighted sample elimination (Yuksel
/// 2015, with weight limiting, α = 8, β = 0.65, γ = 1.5), so no two samples
/// are much closer than `2 r_max` with `r_max = sqrt(A / (2√3 n))` for a
/// surface of area `A`. Distances are Euclidean (not geodesic).
///
/// # Errors
/// Those of [`sample_surface`].
pub fn sample_poisson_disk(mesh: &TriMesh, n: usize, seed: u64) -> Result<SurfaceSamples, CoreError> {
    sample_poisson_disk_with(mesh, n, seed, 5)
}

/// [`sample_poisson_disk`] with `init_factor * n` candidates (≥ 2; 5 is the
/// usual choice, as in Open3D).
///
/// # Errors
/// Those of [`sample_poisson_disk`], and [`CoreError::InvalidParameter`] for `init_factor` < 2 or more than
/// 2³² candidates.
pub fn sample_poisson_disk_with(
    mesh: &TriMesh,
    n: usize,
    seed: u64,
    init_factor: usize,
) -> Result<SurfaceSamples, CoreError> {
    if init_factor < 2 {
        return Err(CoreError::invalid("Poisson-disk init_factor", format!("must be >= 2, got {init_factor}")));
    }
    let cum = cumulative_areas(mesh)?;
    if n == 0 {
        return Ok(SurfaceSamples::default());
    }
    let m = n.checked_mul(init_factor).filter(|&m| m <= u32::MAX as usize).ok_or_else(|| {
        CoreError::invalid("Poisson-disk sample count", format!("{n} x {init_factor} candidates is too many"))
    })?;
    let cand = sample_with_areas(mesh, &cum, m, seed);
    let area = cum[cum.len() - 1];
    let r_max = (area / (2.0 * 3f64.sqrt() * n as f64)).sqrt();
    let r_min = r_max * (1.0 - (n as f64 / m as f64).powf(1.5)) * 0.65;
    let keep = eliminate(&cand.points, n, r_max, r_min);
    Ok(SurfaceSamples {
        points: keep.iter().map(|&i| cand.points[i as usize]).collect(),
        normals: keep.iter().map(|&i| cand.normals[i as usize]).collect(),
        triangles: keep.iter().map(|&i| cand.triangles[i as usize]).collect(),
    })
}

/// Neighbour lists in CSR form: per-point offsets (or counts) and `(index, weight)` entries.
type NeighbourLists = (Vec<usize>, Vec<(u32, f64)>);

/// Neighbour lists (CSR) of all pairs closer than `radius`, each with its
/// `weight` of the distance, through a dense uniform grid whose cells are at
/// least `radius` wide.
fn neighbours(points: &[[f32; 3]], radius: f64, weight: impl Fn(f32) -> f64 + Sync) -> NeighbourLists {
    let (lo, hi) = crate::geometry::vec3::bounds_f32(points);
    // Cells no smaller than the radius, and no more than ~4 cells per point.
    let vol = (0..3).map(|k| (hi[k] - lo[k]).max(radius)).product::<f64>();
    let cell = radius.max((vol / (4.0 * points.len() as f64)).cbrt());
    let dims: [usize; 3] = std::array::from_fn(|k| ((hi[k] - lo[k]) / cell).floor() as usize + 1);
    let cell_of = |p: &[f32; 3]| -> [usize; 3] {
        std::array::from_fn(|k| (((p[k] as f64 - lo[k]) / cell) as usize).min(dims[k] - 1))
    };
    let flat = |c: [usize; 3]| (c[2] * dims[1] + c[1]) * dims[0] + c[0];
    let ncells = dims[0] * dims[1] * dims[2];
    let mut start = vec![0u32; ncells + 1];
    let keys: Vec<u32> = points.par_iter().map(|p| flat(cell_of(p)) as u32).collect();
    for &k in &keys {
        start[k as usize + 1] += 1;
    }
    for i in 0..ncells {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut sorted = vec![0u32; points.len()];
    for (i, &k) in keys.iter().enumerate() {
        sorted[fill[k as usize] as usize] = i as u32;
        fill[k as usize] += 1;
    }
    let r2 = (radius * radius) as f32;
    let chunks: Vec<NeighbourLists> = (0..points.len())
        .collect::<Vec<_>>()
        .par_chunks(2048)
        .map(|ids| {
            let mut counts = Vec::with_capacity(ids.len());
            let mut list = Vec::with_capacity(ids.len() * 24);
            for &i in ids {
                let p = points[i];
                let c = cell_of(&p);
                let before = list.len();
                for z in c[2].saturating_sub(1)..=(c[2] + 1).min(dims[2] - 1) {
                    for y in c[1].saturating_sub(1)..=(c[1] + 1).min(dims[1] - 1) {
                        let row = (z * dims[1] + y) * dims[0];
                        let x0 = c[0].saturating_sub(1);
                        let x1 = (c[0] + 1).min(dims[0] - 1);
                        let (s, e) = (start[row + x0] as usize, start[row + x1 + 1] as usize);
                        for &j in &sorted[s..e] {
                            if j as usize == i {
                                continue;
                            }
                            let q = points[j as usize];
                            let d2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2);
                            if d2 < r2 {
                                list.push((j, weight(d2.sqrt())));
                            }
                        }
                    }
                }
                counts.push(list.len() - before);
            }
            (counts, list)
        })
        .collect();
    let mut offsets = Vec::with_capacity(points.len() + 1);
    offsets.push(0);
    let total: usize = chunks.iter().map(|c| c.1.len()).sum();
    let mut all = Vec::with_capacity(total);
    for (counts, list) in chunks {
        for c in counts {
            offsets.push(offsets[offsets.len() - 1] + c);
        }
        all.extend(list);
    }
    (offsets, all)
}

/// Weighted sample elimination: removes the candidate of largest weight until
/// `n` remain; returns the kept candidates' indices in increasing order.
fn eliminate(points: &[[f32; 3]], n: usize, r_max: f64, r_min: f64) -> Vec<u32> {
    let m = points.len();
    if n >= m {
        return (0..m as u32).collect();
    }
    let two_r = 2.0 * r_max;
    let weight = |d: f32| -> f64 {
        // Weight limiting: distances below 2 r_min (the counterpart of the 2 r_max neighbourhood) all weigh the same.
        let d = (d as f64).max(2.0 * r_min);
        (1.0 - d / two_r).max(0.0).powi(8)
    };
    let (offsets, nbrs) = neighbours(points, two_r, weight);
    let mut w: Vec<f64> =
        (0..m).into_par_iter().map(|i| nbrs[offsets[i]..offsets[i + 1]].iter().map(|&(_, wij)| wij).sum()).collect();
    let mut heap = IndexedMaxHeap::new(&w);
    let mut removed = vec![false; m];
    let mut remaining = m;
    while remaining > n {
        let Some(i) = heap.pop(&w) else { break };
        removed[i] = true;
        remaining -= 1;
        for &(j, wij) in &nbrs[offsets[i]..offsets[i + 1]] {
            let j = j as usize;
            if !removed[j] {
                w[j] -= wij;
                heap.decreased(j, &w);
            }
        }
    }
    (0..m as u32).filter(|&i| !removed[i as usize]).collect()
}

/// A binary max-heap of indices keyed by an external weight slice, with a
/// position table so a key can be decreased in place.
struct IndexedMaxHeap {
    heap: Vec<u32>,
    pos: Vec<u32>,
}

impl IndexedMaxHeap {
    fn new(w: &[f64]) -> Self {
        let mut h = Self { heap: (0..w.len() as u32).collect(), pos: (0..w.len() as u32).collect() };
        for i in (0..w.len() / 2).rev() {
            h.sift_down(i, w);
        }
        h
    }

    /// Heap order: larger weight first, ties to the larger index (deterministic).
    #[inline]
    fn above(w: &[f64], a: u32, b: u32) -> bool {
        let (wa, wb) = (w[a as usize], w[b as usize]);
        wa > wb || (wa == wb && a > b)
    }

    fn swap(&mut self, a: usize, b: usize) {
        self.heap.swap(a, b);
        self.pos[self.heap[a] as usize] = a as u32;
        self.pos[self.heap[b] as usize] = b as u32;
    }

    fn sift_down(&mut self, mut i: usize, w: &[f64]) {
        let n = self.heap.len();
        loop {
            let (l, r) = (2 * i + 1, 2 * i + 2);
            let mut best = i;
            if l < n && Self::above(w, self.heap[l], self.heap[best]) {
                best = l;
            }
            if r < n && Self::above(w, self.heap[r], self.heap[best]) {
                best = r;
            }
            if best == i {
                return;
            }
            self.swap(i, best);
            i = best;
        }
    }

    fn pop(&mut self, w: &[f64]) -> Option<usize> {
        let top = *self.heap.first()?;
        let last = self.heap.len() - 1;
        self.swap(0, last);
        self.heap.pop();
        self.pos[top as usize] = u32::MAX;
        if !self.heap.is_empty() {
            self.sift_down(0, w);
        }
        Some(top as usize)
    }

    fn decreased(&mut self, item: usize, w: &[f64]) {
        let p = self.pos[item];
        if p != u32::MAX {
            self.sift_down(p as usize, w);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testdata::shared_data;
    use proptest::prelude::*;

    fn quad(side: f32) -> TriMesh {
        TriMesh::new(
            vec![[0.0, 0.0, 0.0], [side, 0.0, 0.0], [side, side, 0.0], [0.0, side, 0.0]],
            vec![[0, 1, 2], [0, 2, 3]],
        )
        .unwrap()
    }

    fn nn_distances(points: &[[f32; 3]]) -> Vec<f32> {
        // The identity weight: each entry keeps its distance.
        let (off, nb) = neighbours(points, 0.1, f64::from);
        (0..points.len())
            .map(|i| nb[off[i]..off[i + 1]].iter().map(|x| x.1 as f32).fold(f32::INFINITY, f32::min))
            .collect()
    }

    #[test]
    fn uniform_samples_follow_area() {
        // Two triangles of areas 1 and 3: about a quarter of the samples on the first.
        let m = TriMesh::new(
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [5.0, 0.0, 0.0], [8.0, 0.0, 0.0], [5.0, 2.0, 0.0]],
            vec![[0, 1, 2], [3, 4, 5]],
        )
        .unwrap();
        let s = sample_surface(&m, 40_000, 3).unwrap();
        let on_first = s.triangles.iter().filter(|&&t| t == 0).count() as f64 / 40_000.0;
        assert!((on_first - 0.25).abs() < 0.01, "{on_first}");
        // Mean of a uniform triangle is its centroid.
        let first: Vec<_> = s.points.iter().zip(&s.triangles).filter(|(_, t)| **t == 0).map(|(p, _)| p).collect();
        let mx = first.iter().map(|p| p[0] as f64).sum::<f64>() / first.len() as f64;
        assert!((mx - 1.0 / 3.0).abs() < 0.01, "{mx}");
        assert!(s.normals.iter().all(|n| *n == [0.0, 0.0, 1.0]));
    }

    #[test]
    fn poisson_disk_is_more_even_than_uniform() {
        let m = quad(1.0);
        let pd = sample_poisson_disk(&m, 2000, 1).unwrap();
        let un = sample_surface(&m, 2000, 1).unwrap();
        let cv = |d: &[f32]| {
            let mean = d.iter().map(|&v| v as f64).sum::<f64>() / d.len() as f64;
            let var = d.iter().map(|&v| (v as f64 - mean).powi(2)).sum::<f64>() / d.len() as f64;
            (mean, var.sqrt() / mean)
        };
        let (mean_pd, cv_pd) = cv(&nn_distances(&pd.points));
        let (_, cv_un) = cv(&nn_distances(&un.points));
        assert!(cv_pd < 0.5 * cv_un, "cv {cv_pd} vs uniform {cv_un}");
        // The minimum spacing is close to the nominal disk radius.
        let r_max = (1.0 / (2.0 * 3f64.sqrt() * 2000.0)).sqrt();
        let dmin = nn_distances(&pd.points).into_iter().fold(f32::INFINITY, f32::min) as f64;
        assert!(dmin > 0.5 * r_max && mean_pd > 1.2 * r_max, "dmin {dmin}, mean {mean_pd}, r_max {r_max}");
    }

    #[test]
    fn bad_input_is_rejected() {
        assert!(matches!(sample_surface(&TriMesh::default(), 10, 0), Err(CoreError::Degenerate { .. })));
        let flat = TriMesh::new(vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]], vec![[0, 1, 2]]).unwrap();
        assert!(matches!(sample_poisson_disk(&flat, 10, 0), Err(CoreError::Degenerate { .. })));
        let mut nan = quad(1.0);
        nan.positions[0][1] = f32::NAN;
        assert!(sample_surface(&nan, 10, 0).is_err());
        assert!(sample_poisson_disk_with(&quad(1.0), 10, 0, 1).is_err());
        assert!(sample_poisson_disk(&quad(1.0), 0, 0).unwrap().points.is_empty());
    }

    #[test]
    fn real_bunny_poisson_disk() {
        let Some(p) = shared_data("meshes/stanford_bunny_trimesh.ply") else { return };
        let (m, _) = crate::mesh::read_ply(&p).unwrap();
        let s = sample_poisson_disk(&m, 3000, 0).unwrap();
        assert_eq!(s.points.len(), 3000);
        let (lo, hi) = m.bounds().unwrap();
        assert!(s.points.iter().all(|p| (0..3).all(|k| p[k] >= lo[k] - 1e-6 && p[k] <= hi[k] + 1e-6)));
        // Even spacing: nearest-neighbour distances vary little and none is much below their mean (uniform
        // samples of the same count have a coefficient of variation near 0.5 and near-coincident pairs).
        let d: Vec<f64> = nn_distances(&s.points).iter().map(|&x| x as f64).collect();
        assert!(d.iter().all(|x| x.is_finite()));
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        let cv = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt() / mean;
        let min = d.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(cv < 0.1 && min > 0.8 * mean, "NN distance CV {cv:.3}, min / mean {:.3}", min / mean);
    }

    proptest! {
        #[test]
        fn samples_are_deterministic_and_on_the_surface(seed in 0u64..1000, side in 0.1f32..10.0) {
            let m = quad(side);
            let a = sample_surface(&m, 5000, seed).unwrap();
            prop_assert_eq!(&a, &sample_surface(&m, 5000, seed).unwrap());
            prop_assert!(a.points.iter().all(|p| p[2] == 0.0 && p[0] >= 0.0 && p[0] <= side && p[1] >= 0.0 && p[1] <= side));
            let b = sample_poisson_disk(&m, 300, seed).unwrap();
            prop_assert_eq!(b.points.len(), 300);
        }
    }
}
