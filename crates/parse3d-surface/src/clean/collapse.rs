//! Collapse of short edges: the slivers and needles a contour leaves where it passes close to a grid vertex.
//!
//! A contoured surface has one vertex per crossed grid edge, so where the level set passes near a grid
//! vertex, several mesh vertices crowd around it and make tiny, badly shaped triangles. They carry no shape,
//! but they make the cotangent system of the smoothing ill conditioned (a vertex with a tiny area and large
//! weights), and each smoothing step shrinks them further. Collapsing every edge shorter than a fraction of
//! the mean edge removes them. A collapse is made only when it keeps the surface a manifold of the same
//! topology (the link condition), does not pinch a boundary, and turns no surrounding triangle over; a pass
//! collapses an independent set of edges (no two share a triangle), shortest first, and passes repeat until
//! none is left to collapse.

use parse3d_core::TriMesh;
use parse3d_core::geometry::vec3::{cross, dot, sub};
use rayon::prelude::*;

/// Passes at most (each collapses an independent set of edges; a few suffice in practice).
const MAX_PASSES: usize = 8;

/// A collapse is refused when it turns a surrounding triangle's normal by more than about 80°: the cosine
/// of the angle between the normals before and after must be above this.
const MIN_NORMAL_COSINE: f64 = 0.2;

/// A surrounding triangle whose area before the collapse is below this fraction of its area after is a
/// sliver, and its normal is not compared.
const SLIVER_AREA_RATIO: f64 = 0.01;

/// Collapses the edges of `mesh` shorter than `min_length` (see the module docs) and returns how many it
/// collapsed. Removed vertices stay in `positions`, unreferenced; triangles keep their winding.
/// `mesh` must be valid ([`TriMesh::validate`]).
pub(crate) fn collapse_short_edges(mesh: &mut TriMesh, min_length: f32) -> usize {
    let mut total = 0;
    let mut scratch = Scratch::default();
    // A collapse keeps the topology, so a vertex's side (on the boundary or inside) only passes from the
    // removed end to the kept one.
    let mut boundary = boundary_vertices(mesh.positions.len(), &mesh.triangles);
    for _ in 0..MAX_PASSES {
        let done = collapse_pass(mesh, min_length, &mut boundary, &mut scratch);
        total += done;
        if done == 0 {
            break;
        }
    }
    total
}

/// Reused buffers of one collapse.
#[derive(Default)]
struct Scratch {
    ring_u: Vec<u32>,
    ring_v: Vec<u32>,
    opposite: Vec<u32>,
    edges: Vec<u64>,
}

/// Vertex → triangle incidence in compressed rows.
struct Incidence {
    start: Vec<usize>,
    tris: Vec<u32>,
}

impl Incidence {
    fn new(n: usize, tris: &[[u32; 3]]) -> Self {
        let mut start = vec![0usize; n + 1];
        for t in tris {
            for &v in t {
                start[v as usize + 1] += 1;
            }
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut list = vec![0u32; start[n]];
        for (k, t) in tris.iter().enumerate() {
            for &v in t {
                list[fill[v as usize]] = k as u32;
                fill[v as usize] += 1;
            }
        }
        Self { start, tris: list }
    }

    fn of(&self, v: u32) -> &[u32] {
        &self.tris[self.start[v as usize]..self.start[v as usize + 1]]
    }

    /// The triangles at `v` that are still alive.
    fn live<'a>(&'a self, v: u32, alive: &'a [bool]) -> impl Iterator<Item = u32> + 'a {
        self.of(v).iter().copied().filter(|&t| alive[t as usize])
    }
}

/// One pass: the short edges, shortest first, whose ends no earlier collapse of this pass moved.
fn collapse_pass(mesh: &mut TriMesh, min_length: f32, boundary: &mut [bool], s: &mut Scratch) -> usize {
    let n = mesh.positions.len();
    let inc = Incidence::new(n, &mesh.triangles);
    let min2 = min_length * min_length;
    let positions = &mesh.positions;
    let mut short: Vec<(f32, u32, u32)> = mesh
        .triangles
        .par_iter()
        .with_min_len(4096)
        .flat_map_iter(|t| {
            (0..3).filter_map(move |k| {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let d = sub(positions[a as usize].map(f64::from), positions[b as usize].map(f64::from));
                let l2 = dot(d, d) as f32;
                (l2 < min2).then_some((l2, a.min(b), a.max(b)))
            })
        })
        .collect();
    short.par_sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then((x.1, x.2).cmp(&(y.1, y.2))));
    short.dedup_by_key(|e| (e.1, e.2));
    // Triangles change in place (`v` becomes `u`), so every incidence list stays right but `u`'s, which
    // lacks `v`'s triangles: the two ends are locked for the rest of the pass, and dead triangles skipped.
    let mut locked = vec![false; n];
    let mut alive = vec![true; mesh.triangles.len()];
    let mut done = 0;
    for &(_, u, v) in &short {
        if locked[u as usize] || locked[v as usize] {
            continue;
        }
        let Some(target) = collapse_target(mesh, &inc, &alive, boundary, (u, v), s) else { continue };
        if !keeps_orientation(mesh, &inc, &alive, (u, v), target) {
            continue;
        }
        for &t in inc.of(u).iter().chain(inc.of(v)) {
            if !alive[t as usize] {
                continue;
            }
            let tri = &mut mesh.triangles[t as usize];
            if tri.contains(&u) && tri.contains(&v) {
                alive[t as usize] = false;
            }
            tri.iter_mut().filter(|c| **c == v).for_each(|c| *c = u);
        }
        mesh.positions[u as usize] = target;
        boundary[u as usize] |= boundary[v as usize];
        (locked[u as usize], locked[v as usize]) = (true, true);
        done += 1;
    }
    let mut k = 0;
    mesh.triangles.retain(|_| {
        k += 1;
        alive[k - 1]
    });
    done
}

/// Whether each vertex lies on an edge that only one triangle has.
fn boundary_vertices(n: usize, tris: &[[u32; 3]]) -> Vec<bool> {
    let mut edges: Vec<(u32, u32)> = tris
        .par_iter()
        .flat_map_iter(|t| (0..3).map(move |k| (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]))))
        .collect();
    edges.par_sort_unstable();
    let mut out = vec![false; n];
    let mut i = 0;
    while i < edges.len() {
        let mut j = i + 1;
        while j < edges.len() && edges[j] == edges[i] {
            j += 1;
        }
        if j - i == 1 {
            out[edges[i].0 as usize] = true;
            out[edges[i].1 as usize] = true;
        }
        i = j;
    }
    out
}

/// Where the edge `(u, v)` collapses to, or `None` when collapsing it would change the topology: the edge
/// must have one or two triangles, the vertices adjacent to both ends must be exactly those triangles' third
/// corners (the link condition), and an inner edge between two boundary vertices is kept (it would pinch
/// the surface). A boundary end keeps its place; otherwise the midpoint.
fn collapse_target(
    mesh: &TriMesh,
    inc: &Incidence,
    alive: &[bool],
    boundary: &[bool],
    (u, v): (u32, u32),
    s: &mut Scratch,
) -> Option<[f32; 3]> {
    s.opposite.clear();
    for t in inc.live(u, alive) {
        let tri = mesh.triangles[t as usize];
        if tri.contains(&v) {
            s.opposite.extend(tri.iter().filter(|&&c| c != u && c != v));
        }
    }
    let shared = s.opposite.len();
    if shared == 0 || shared > 2 || (shared == 2 && boundary[u as usize] && boundary[v as usize]) {
        return None;
    }
    ring(mesh, inc, alive, u, &mut s.ring_u);
    ring(mesh, inc, alive, v, &mut s.ring_v);
    let common = s.ring_u.iter().filter(|w| s.ring_v.binary_search(w).is_ok()).count();
    if common != shared || s.opposite.iter().any(|w| s.ring_u.binary_search(w).is_err()) {
        return None;
    }
    // A lone triangle's edge (both other edges on the boundary) would take the whole triangle away.
    if shared == 1 && [u, v].iter().all(|&a| edge_triangles(mesh, inc, alive, a, s.opposite[0]) == 1) {
        return None;
    }
    // Two triangles that would become one (as on a tetrahedron): the same edge opposite u and opposite v.
    s.edges.clear();
    s.edges.extend(inc.live(u, alive).filter_map(|t| opposite_edge(mesh.triangles[t as usize], u, v)));
    s.edges.sort_unstable();
    let mut across = inc.live(v, alive).filter_map(|t| opposite_edge(mesh.triangles[t as usize], v, u));
    if across.any(|e| s.edges.binary_search(&e).is_ok()) {
        return None;
    }
    let (pu, pv) = (mesh.positions[u as usize], mesh.positions[v as usize]);
    Some(match (boundary[u as usize], boundary[v as usize]) {
        (true, false) => pu,
        (false, true) => pv,
        _ => [0, 1, 2].map(|d| 0.5 * (pu[d] + pv[d])),
    })
}

/// The triangles on the edge `(a, b)`.
fn edge_triangles(mesh: &TriMesh, inc: &Incidence, alive: &[bool], a: u32, b: u32) -> usize {
    inc.live(a, alive).filter(|&t| mesh.triangles[t as usize].contains(&b)).count()
}

/// The edge of `tri` opposite its corner `a`, packed as one number, unless `tri` also has corner `skip`.
fn opposite_edge(tri: [u32; 3], a: u32, skip: u32) -> Option<u64> {
    if tri.contains(&skip) {
        return None;
    }
    let mut rest = tri.iter().filter(|&&c| c != a);
    let (x, y) = (*rest.next()?, *rest.next()?);
    Some(u64::from(x.min(y)) << 32 | u64::from(x.max(y)))
}

/// The sorted, distinct neighbours of `v` (itself excluded).
fn ring(mesh: &TriMesh, inc: &Incidence, alive: &[bool], v: u32, out: &mut Vec<u32>) {
    out.clear();
    for t in inc.live(v, alive) {
        out.extend(mesh.triangles[t as usize].iter().filter(|&&c| c != v));
    }
    out.sort_unstable();
    out.dedup();
}

/// Whether moving `u` and `v` to `target` leaves every triangle around them that survives facing the way it
/// did.
fn keeps_orientation(mesh: &TriMesh, inc: &Incidence, alive: &[bool], (u, v): (u32, u32), target: [f32; 3]) -> bool {
    let pos = |c: u32| -> [f64; 3] {
        if c == u || c == v { target.map(f64::from) } else { mesh.positions[c as usize].map(f64::from) }
    };
    inc.live(u, alive).chain(inc.live(v, alive)).all(|t| {
        let tri = mesh.triangles[t as usize];
        if tri.contains(&u) && tri.contains(&v) {
            return true;
        }
        let p = tri.map(|c| mesh.positions[c as usize].map(f64::from));
        let before = cross(sub(p[1], p[0]), sub(p[2], p[0]));
        let q = tri.map(pos);
        let after = cross(sub(q[1], q[0]), sub(q[2], q[0]));
        let (nb, na) = (dot(before, before).sqrt(), dot(after, after).sqrt());
        // A sliver's normal says little about its side: only a triangle of some area must keep facing out.
        na > 0.0 && (nb < SLIVER_AREA_RATIO * na || dot(before, after) > MIN_NORMAL_COSINE * nb * na)
    })
}

#[cfg(test)]
mod tests;
