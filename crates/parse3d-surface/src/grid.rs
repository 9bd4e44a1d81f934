//! A hashed sparse grid of scalar samples and its contouring by marching tetrahedra.
//!
//! Grid vertices are keyed by their integer coordinates (21 bits each, packed in a `u64`) and stored sorted,
//! so a lookup is a binary search and every pass is a parallel loop over the vertices. Each grid cube is cut
//! into the 6 tetrahedra of its Kuhn triangulation (all sharing the main diagonal), which conform across
//! neighbouring cubes, so the contour is a consistent, crack-free mesh with one vertex per crossed grid edge.
//! Cubes with a missing or unconfident corner are skipped, which leaves the surface open there.

use parse3d_core::TriMesh;
use parse3d_core::sorted::gallop;
use rayon::prelude::*;

/// Bits per packed coordinate.
const BITS: u32 = 21;
const MASK: u64 = (1 << BITS) - 1;

/// The largest grid coordinate.
pub(crate) const MAX_COORD: i64 = MASK as i64 - 2;

/// Packs grid coordinates (each in `0..=MAX_COORD`).
#[inline]
pub(crate) fn pack(c: [i64; 3]) -> u64 {
    c[0] as u64 | (c[1] as u64) << BITS | (c[2] as u64) << (2 * BITS)
}

/// Unpacks grid coordinates.
#[inline]
pub(crate) fn unpack(k: u64) -> [i64; 3] {
    [(k & MASK) as i64, (k >> BITS & MASK) as i64, (k >> (2 * BITS) & MASK) as i64]
}

/// The key offset of a corner code (bit 0: +x, bit 1: +y, bit 2: +z).
#[inline]
fn corner_offset(code: usize) -> u64 {
    (code & 1) as u64 | ((code >> 1 & 1) as u64) << BITS | ((code >> 2 & 1) as u64) << (2 * BITS)
}

/// A sparse set of grid vertices with a value and a confidence flag each.
pub(crate) struct SparseGrid {
    /// World position of grid coordinate (0, 0, 0).
    pub origin: [f64; 3],
    /// Grid spacing (metres).
    pub h: f64,
    /// Sorted packed coordinates.
    pub keys: Vec<u64>,
    /// The implicit function at each vertex.
    pub values: Vec<f32>,
    /// Whether the value at each vertex is trusted.
    pub ok: Vec<bool>,
}

/// Grid coordinates of the cell holding `p`.
#[inline]
pub(crate) fn cell_of(p: &[f32; 3], origin: &[f64; 3], h: f64) -> [i64; 3] {
    [0, 1, 2].map(|d| ((p[d] as f64 - origin[d]) / h).floor() as i64)
}

/// The sorted, distinct grid vertices of the cells within `reach` cells (per axis) of a point's cell, clamped
/// to the grid: the occupied cells, dilated one axis at a time (so the work grows with the result, not with
/// `reach³` per point).
pub(crate) fn vertices_near(points: &[[f32; 3]], origin: &[f64; 3], h: f64, reach: i64) -> Vec<u64> {
    let mut keys: Vec<u64> =
        points.par_iter().map(|p| pack(cell_of(p, origin, h).map(|v| v.clamp(0, MAX_COORD)))).collect();
    keys.par_sort_unstable();
    keys.dedup();
    for axis in 0..3 {
        let mut grown: Vec<u64> = keys
            .par_iter()
            .with_min_len(1024)
            .flat_map_iter(|&k| {
                let c = unpack(k);
                (-reach..=reach + 1).map(move |o| {
                    let mut q = c;
                    q[axis] = (q[axis] + o).clamp(0, MAX_COORD);
                    pack(q)
                })
            })
            .collect();
        grown.par_sort_unstable();
        grown.dedup();
        keys = grown;
    }
    keys
}

/// No vertex: an absent corner in [`SparseGrid::corner_indices`].
const ABSENT: u32 = u32::MAX;

/// The position in `keys` (sorted) of `key`, searched from position `from` on by galloping, so a key a few
/// rows ahead is found in a few steps over nearby memory.
#[inline]
fn find_from(keys: &[u64], from: usize, key: u64) -> Option<usize> {
    let k = from + gallop(&keys[from..], |&x| x < key);
    (keys.get(k) == Some(&key)).then_some(k)
}

/// The mesh vertices on the crossed grid edges: per grid vertex, a bit per corner code `1..8` whose edge
/// the level set crosses, and where that vertex's first crossing sits in the mesh's vertex list.
struct Crossings {
    mask: Vec<u8>,
    start: Vec<u32>,
}

impl Crossings {
    /// The mesh vertex on the edge from grid vertex `v` to its corner `code` (which must be crossed).
    #[inline]
    fn vertex(&self, v: usize, code: usize) -> Option<u32> {
        let bit = 1u8 << (code - 1);
        (self.mask[v] & bit != 0).then(|| self.start[v] + (self.mask[v] & (bit - 1)).count_ones())
    }
}

impl SparseGrid {
    #[inline]
    fn position(&self, key: u64) -> [f64; 3] {
        let c = unpack(key);
        [0, 1, 2].map(|d| self.origin[d] + self.h * c[d] as f64)
    }

    /// Per vertex, the index of the vertex at each corner code `1..8` of its cube ([`ABSENT`] where there is
    /// none). The keys run in x fastest, so a +x corner is the next key; the others are galloped to from a
    /// nearer one.
    fn corner_indices(&self) -> Vec<[u32; 7]> {
        let keys = &self.keys;
        (0..keys.len())
            .into_par_iter()
            .with_min_len(1024)
            .map(|v| {
                let mut c = [ABSENT; 7];
                let next_x = |i: usize| (keys.get(i + 1) == Some(&(keys[i] + 1))).then_some(i + 1);
                let y = find_from(keys, v, keys[v] + corner_offset(2));
                let z = find_from(keys, v, keys[v] + corner_offset(4));
                let zy = z.and_then(|z| find_from(keys, z, keys[v] + corner_offset(6)));
                let found = [next_x(v), y, y.and_then(next_x), z, z.and_then(next_x), zy, zy.and_then(next_x)];
                for (slot, f) in c.iter_mut().zip(found) {
                    *slot = f.map_or(ABSENT, |i| i as u32);
                }
                c
            })
            .collect()
    }

    /// The point where the value crosses `iso` on the edge from vertex `v` to vertex `w`, if it does and both
    /// ends are trusted.
    fn crossing(&self, v: usize, w: u32, iso: f32) -> Option<[f32; 3]> {
        let w = w as usize;
        if w == ABSENT as usize || !self.ok[v] || !self.ok[w] {
            return None;
        }
        let (a, b) = (self.values[v], self.values[w]);
        if (a < iso) == (b < iso) {
            return None;
        }
        let t = ((iso - a) / (b - a)).clamp(0.0, 1.0) as f64;
        let (pa, pb) = (self.position(self.keys[v]), self.position(self.keys[w]));
        Some([0, 1, 2].map(|d| (pa[d] + t * (pb[d] - pa[d])) as f32))
    }

    /// The `iso` level set as a triangle mesh, oriented so normals point toward larger values.
    pub(crate) fn contour(&self, iso: f32) -> TriMesh {
        let corners = self.corner_indices();
        // Pass 1: one mesh vertex per crossed edge, in the order of (grid vertex, corner code).
        let crossed = |v: usize, code: usize| self.crossing(v, corners[v][code - 1], iso);
        let mask: Vec<u8> = (0..self.keys.len())
            .into_par_iter()
            .with_min_len(1024)
            .map(|v| (1..8).filter(|&code| crossed(v, code).is_some()).fold(0u8, |m, code| m | 1 << (code - 1)))
            .collect();
        let mut start = Vec::with_capacity(mask.len());
        let mut total = 0u32;
        for m in &mask {
            start.push(total);
            total += m.count_ones();
        }
        let crossings = Crossings { mask, start };
        let positions: Vec<[f32; 3]> = (0..self.keys.len())
            .into_par_iter()
            .with_min_len(1024)
            .flat_map_iter(|v| (1..8).filter_map(move |code| crossed(v, code)))
            .collect();
        // Pass 2: the tetrahedra of every cube whose eight corners are present and trusted.
        let triangles = (0..self.keys.len())
            .into_par_iter()
            .with_min_len(512)
            .fold(Vec::new, |mut out, v| {
                self.cube_triangles(v, &corners[v], iso, &crossings, &positions, &mut out);
                out
            })
            .reduce(Vec::new, |mut a, mut b| {
                a.append(&mut b);
                a
            });
        TriMesh { positions, triangles, normals: None, uvs: None }
    }

    fn cube_triangles(
        &self,
        v: usize,
        corners: &[u32; 7],
        iso: f32,
        crossings: &Crossings,
        positions: &[[f32; 3]],
        out: &mut Vec<[u32; 3]>,
    ) {
        let mut idx = [v; 8];
        for (slot, &c) in idx[1..].iter_mut().zip(corners) {
            if c == ABSENT {
                return;
            }
            *slot = c as usize;
        }
        if idx.iter().any(|&i| !self.ok[i]) {
            return;
        }
        let val = idx.map(|i| self.values[i]);
        if val.iter().all(|&f| f < iso) || val.iter().all(|&f| f >= iso) {
            return;
        }
        const PERMS: [[usize; 2]; 6] = [[1, 2], [1, 4], [2, 1], [2, 4], [4, 1], [4, 2]];
        for [a, b] in PERMS {
            let tet = [0, a, a | b, 7];
            self.tet_triangles(&tet, &idx, &val, iso, crossings, positions, out);
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn tet_triangles(
        &self,
        tet: &[usize; 4],
        idx: &[usize; 8],
        val: &[f32; 8],
        iso: f32,
        crossings: &Crossings,
        positions: &[[f32; 3]],
        out: &mut Vec<[u32; 3]>,
    ) {
        let inside = tet.map(|c| val[c] < iso);
        let n_in = inside.iter().filter(|&&b| b).count();
        if n_in == 0 || n_in == 4 {
            return;
        }
        // The mesh vertex on the tetrahedron edge between corners `i` and `j` (lower corner code first: in a
        // Kuhn tetrahedron each corner's code is a subset of the next one's, so the edge runs from grid vertex
        // `idx[lo]` to its corner `hi − lo`).
        let vert = |i: usize, j: usize| -> Option<u32> {
            let (lo, hi) = if tet[i] < tet[j] { (tet[i], tet[j]) } else { (tet[j], tet[i]) };
            crossings.vertex(idx[lo], hi - lo)
        };
        // Corners by side; the lone corner first when one side has a single corner.
        let mut ins = [0usize; 4];
        let mut outs = [0usize; 4];
        let (mut ni, mut no) = (0, 0);
        for (k, &is_in) in inside.iter().enumerate() {
            if is_in {
                ins[ni] = k;
                ni += 1;
            } else {
                outs[no] = k;
                no += 1;
            }
        }
        let mut emit = |t: [Option<u32>; 3]| {
            if let [Some(a), Some(b), Some(c)] = t {
                out.push(orient([a, b, c], positions, &self.toward_outside(tet, idx, &inside)));
            }
        };
        match n_in {
            1 => emit([vert(ins[0], outs[0]), vert(ins[0], outs[1]), vert(ins[0], outs[2])]),
            3 => emit([vert(outs[0], ins[0]), vert(outs[0], ins[1]), vert(outs[0], ins[2])]),
            _ => {
                let (a, b, c, d) = (ins[0], ins[1], outs[0], outs[1]);
                let (ac, ad, bd, bc) = (vert(a, c), vert(a, d), vert(b, d), vert(b, c));
                emit([ac, ad, bd]);
                emit([ac, bd, bc]);
            }
        }
    }

    /// The direction from the mean inside corner to the mean outside corner of a tetrahedron.
    fn toward_outside(&self, tet: &[usize; 4], idx: &[usize; 8], inside: &[bool; 4]) -> [f64; 3] {
        let mut dir = [0.0f64; 3];
        let n_in = inside.iter().filter(|&&b| b).count() as f64;
        for (k, &c) in tet.iter().enumerate() {
            let p = self.position(self.keys[idx[c]]);
            let w = if inside[k] { -1.0 / n_in } else { 1.0 / (4.0 - n_in) };
            for d in 0..3 {
                dir[d] += w * p[d];
            }
        }
        dir
    }
}

/// `t`, its winding flipped when its normal points against `toward`.
fn orient(t: [u32; 3], positions: &[[f32; 3]], toward: &[f64; 3]) -> [u32; 3] {
    let p = t.map(|i| positions[i as usize].map(f64::from));
    let u = [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]];
    let w = [p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]];
    let n = [u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]];
    if n[0] * toward[0] + n[1] * toward[1] + n[2] * toward[2] < 0.0 { [t[0], t[2], t[1]] } else { t }
}

#[cfg(test)]
mod tests;
