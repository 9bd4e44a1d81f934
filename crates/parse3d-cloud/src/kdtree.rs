//! A static 3D kd-tree with exact nearest-neighbour, k-nearest and radius
//! search, and rayon-batched versions of each.
//!
//! The tree is balanced (median splits on the axis of largest extent) and
//! implicit: node `i` has children `2i + 1` and `2i + 2`, and the points of
//! each leaf are stored contiguously, so a query touches little memory. The
//! point indices it returns are indices into the slice it was built from.
//!
//! ```
//! use parse3d_cloud::kdtree::KdTree;
//! let pts = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]];
//! let tree = KdTree::new(&pts).unwrap();
//! let (index, dist2) = tree.nearest([0.9, 0.1, 0.0]);
//! assert_eq!(index, 1);
//! assert!((dist2 - 0.02).abs() < 1e-6);
//! ```

use rayon::prelude::*;

use crate::error::{CloudError, check_cloud};

/// Points per leaf: small enough for tight pruning, large enough to amortise
/// the traversal.
const LEAF_SIZE: usize = 12;
/// Below this many points a subtree is built on the current thread.
const PARALLEL_BUILD: usize = 32 * 1024;

/// A static kd-tree over 3D points (see the module docs).
#[derive(Debug, Clone)]
pub struct KdTree {
    /// The points in tree order.
    points: Vec<[f32; 3]>,
    /// `ids[j]` is the input index of `points[j]`.
    ids: Vec<u32>,
    /// Split axis of each inner node (implicit heap layout).
    axes: Vec<u8>,
    /// Split value of each inner node.
    splits: Vec<f32>,
    /// The points' coordinates by axis, in tree order, each followed by
    /// [`LEAF_SIZE`] infinite entries: a leaf's squared distances are computed
    /// [`LEAF_SIZE`] at a time, side by side, past its end if it is short.
    by_axis: [Vec<f32>; 3],
}

/// The result of a batched k-nearest-neighbour query: `k` neighbours per
/// query, nearest first.
#[derive(Debug, Clone, PartialEq)]
pub struct Neighbours {
    /// Neighbours per query.
    pub k: usize,
    /// `indices[q * k + j]` is the input index of the `j`-th neighbour of query `q`.
    pub indices: Vec<u32>,
    /// `dist2[q * k + j]` is its squared distance.
    pub dist2: Vec<f32>,
}

impl Neighbours {
    /// The neighbour indices of query `q`.
    pub fn indices_of(&self, q: usize) -> &[u32] {
        &self.indices[q * self.k..(q + 1) * self.k]
    }

    /// The squared neighbour distances of query `q`.
    pub fn dist2_of(&self, q: usize) -> &[f32] {
        &self.dist2[q * self.k..(q + 1) * self.k]
    }
}

pub(crate) use parse3d_core::geometry::vec3::dist2_f32 as dist2;

/// A bounded, sorted buffer of the `k` best `(dist2, index)` pairs.
struct Best<'a> {
    items: &'a mut Vec<(f32, u32)>,
    k: usize,
}

impl Best<'_> {
    #[inline]
    fn worst(&self) -> f32 {
        if self.items.len() < self.k { f32::INFINITY } else { self.items[self.k - 1].0 }
    }

    #[inline]
    fn push(&mut self, d: f32, id: u32) {
        if self.items.len() == self.k {
            if d >= self.items[self.k - 1].0 {
                return;
            }
            self.items.pop();
        }
        let mut pos = self.items.len();
        while pos > 0 && self.items[pos - 1].0 > d {
            pos -= 1;
        }
        self.items.insert(pos, (d, id));
    }
}

/// What a tree search collects: the squared distance beyond which it takes no point, and the points offered
/// (squared distance, tree slot).
trait Found {
    fn bound(&self) -> f32;
    fn offer(&mut self, d2: f32, slot: u32);
}

/// The single nearest point (slot, squared distance).
impl Found for (u32, f32) {
    #[inline]
    fn bound(&self) -> f32 {
        self.1
    }

    #[inline]
    fn offer(&mut self, d2: f32, slot: u32) {
        if d2 < self.1 {
            *self = (slot, d2);
        }
    }
}

impl Found for Best<'_> {
    #[inline]
    fn bound(&self) -> f32 {
        self.worst()
    }

    #[inline]
    fn offer(&mut self, d2: f32, slot: u32) {
        if d2 < self.worst() {
            self.push(d2, slot);
        }
    }
}

/// The `K` nearest points within a bound, in fixed arrays (no allocation): tree slots and squared
/// distances, nearest first.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearestK<const K: usize> {
    /// Tree slots of the points found, nearest first (the first `len` are valid; see [`KdTree::at_slot`]).
    pub slots: [u32; K],
    /// Their squared distances.
    pub d2: [f32; K],
    /// How many were found (at most `K`).
    pub len: usize,
    /// Every point not among those found is at least this far (squared): the `K`-th distance when `K` were
    /// found, else the bound of the query.
    pub beyond_d2: f32,
}

impl<const K: usize> Found for NearestK<K> {
    #[inline]
    fn bound(&self) -> f32 {
        self.beyond_d2
    }

    #[inline]
    fn offer(&mut self, d2: f32, slot: u32) {
        if d2.is_nan() || d2 >= self.beyond_d2 || self.slots[..self.len].contains(&slot) {
            return;
        }
        let mut pos = self.len.min(K - 1);
        while pos > 0 && self.d2[pos - 1] > d2 {
            self.slots[pos] = self.slots[pos - 1];
            self.d2[pos] = self.d2[pos - 1];
            pos -= 1;
        }
        self.slots[pos] = slot;
        self.d2[pos] = d2;
        self.len = (self.len + 1).min(K);
        if self.len == K {
            self.beyond_d2 = self.d2[K - 1];
        }
    }
}

/// One inner-node split found while building: (node, axis, value).
type Split = (usize, u8, f32);

fn build_rec(pts: &[[f32; 3]], ids: &mut [u32], node: usize, out: &mut Vec<Split>) {
    let n = ids.len();
    if n <= LEAF_SIZE {
        return;
    }
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for &i in ids.iter() {
        let p = &pts[i as usize];
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let axis = (0..3).max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b]))).unwrap_or(0);
    let mid = n / 2;
    ids.select_nth_unstable_by(mid, |&x, &y| pts[x as usize][axis].total_cmp(&pts[y as usize][axis]));
    let split = pts[ids[mid] as usize][axis];
    out.push((node, axis as u8, split));
    let (left, right) = ids.split_at_mut(mid);
    if n >= PARALLEL_BUILD {
        let (mut l, mut r) = (Vec::new(), Vec::new());
        rayon::join(|| build_rec(pts, left, 2 * node + 1, &mut l), || build_rec(pts, right, 2 * node + 2, &mut r));
        out.extend(l);
        out.extend(r);
    } else {
        build_rec(pts, left, 2 * node + 1, out);
        build_rec(pts, right, 2 * node + 2, out);
    }
}

impl KdTree {
    /// Builds a tree over `points` (at least one, all finite; at most `u32::MAX`).
    ///
    /// # Errors
    /// [`CloudError::TooFewPoints`] for no points, [`CloudError::Core`] with
    /// [`NonFinite`](parse3d_core::CoreError::NonFinite) for a point with a NaN or infinite
    /// coordinate (drop it first), and [`CloudError::Core`] with
    /// [`InvalidParameter`](parse3d_core::CoreError::InvalidParameter) for more than `u32::MAX`
    /// points.
    pub fn new(points: &[[f32; 3]]) -> Result<Self, CloudError> {
        check_cloud("kd-tree points", points, 1)?;
        if points.len() > u32::MAX as usize {
            return Err(CloudError::invalid(
                "kd-tree points",
                format!("at most {} points are supported, found {}", u32::MAX, points.len()),
            ));
        }
        let mut ids: Vec<u32> = (0..points.len() as u32).collect();
        let mut splits = Vec::with_capacity(2 * points.len() / LEAF_SIZE + 1);
        build_rec(points, &mut ids, 0, &mut splits);
        let n_nodes = splits.iter().map(|s| s.0 + 1).max().unwrap_or(0);
        let mut axes = vec![0u8; n_nodes];
        let mut values = vec![0f32; n_nodes];
        for (node, axis, value) in splits {
            axes[node] = axis;
            values[node] = value;
        }
        let tree_points: Vec<[f32; 3]> = ids.iter().map(|&i| points[i as usize]).collect();
        let by_axis = std::array::from_fn(|a| {
            let mut v: Vec<f32> = Vec::with_capacity(tree_points.len() + LEAF_SIZE);
            v.extend(tree_points.iter().map(|p| p[a]));
            v.extend([f32::INFINITY; LEAF_SIZE]);
            v
        });
        Ok(Self { points: tree_points, ids, axes, splits: values, by_axis })
    }

    /// Number of points in the tree.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// The input indices of the tree's points in tree order: points that are close in space are close in this
    /// order, so queries issued in it find the tree's nodes and points still in cache.
    pub fn ids_in_tree_order(&self) -> &[u32] {
        &self.ids
    }

    /// The tree's points in tree order (`points_in_tree_order()[j]` is input point `ids_in_tree_order()[j]`).
    pub fn points_in_tree_order(&self) -> &[[f32; 3]] {
        &self.points
    }

    /// Always `false`: a tree holds at least one point.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The nearest point to `q`: its input index and squared distance (NaN,
    /// with some index, for a non-finite query).
    pub fn nearest(&self, q: [f32; 3]) -> (u32, f32) {
        let mut best = (0, dist2(&self.points[0], &q));
        self.search_from_root(&q, &mut best);
        (self.ids[best.0 as usize], best.1)
    }

    /// The nearest point to `q` within squared distance `max_d2` (inclusive):
    /// its input index and squared distance, or `None` when no point is that
    /// close (or `q` is not finite). The bound prunes the search from the
    /// start, so a query far from the cloud costs little.
    pub fn nearest_within(&self, q: [f32; 3], max_d2: f32) -> Option<(u32, f32)> {
        let mut best = (u32::MAX, max_d2.next_up());
        self.search_from_root(&q, &mut best);
        (best.0 != u32::MAX).then(|| (self.ids[best.0 as usize], best.1))
    }

    /// The `K` (≥ 1) nearest points to `q` within squared distance `max_d2` (inclusive), with how far all
    /// the others are at least ([`NearestK::beyond_d2`]); none for a non-finite query. ICP keeps them from one
    /// iteration to the next: a point that moved by `δ` has its nearest among them as long as the nearest of
    /// them is closer than `√beyond_d2 − δ`.
    ///
    /// `seeds` are tree slots offered before the search (slots beyond the tree are ignored): the previous
    /// answer for a query near `q` bounds the search from the start. They do not change the answer.
    pub fn k_nearest_within<const K: usize>(&self, q: [f32; 3], max_d2: f32, seeds: &[u32]) -> NearestK<K> {
        let mut found = NearestK { slots: [u32::MAX; K], d2: [f32::INFINITY; K], len: 0, beyond_d2: max_d2.next_up() };
        if K > 0 {
            for &s in seeds {
                if let Some(p) = self.points.get(s as usize) {
                    found.offer(dist2(p, &q), s);
                }
            }
            self.search_from_root(&q, &mut found);
        }
        found.beyond_d2 = found.beyond_d2.min(max_d2.next_up());
        found
    }

    /// The point at tree slot `slot` (as [`KdTree::k_nearest_within`] returns it) and its input index, or
    /// `None` beyond the tree.
    pub fn at_slot(&self, slot: u32) -> Option<([f32; 3], u32)> {
        Some((*self.points.get(slot as usize)?, self.ids[slot as usize]))
    }

    /// Descends to `q`'s leaf, then visits the far side of each split only when the split plane is nearer than
    /// the bound of `found`, in the order a depth-first recursion would (an explicit stack of the far sides,
    /// each with its plane's squared distance, tested when it is taken). (Pruning by the cell's full distance,
    /// Arya and Mount's incremental distance, was measured: it visits fewer nodes but costs more per node, and
    /// was 5-30 % slower here on real and synthetic clouds.)
    fn search_from_root<C: Found>(&self, q: &[f32; 3], found: &mut C) {
        // Far sides waiting: (node, start, end, squared plane distance). A balanced tree of at most
        // `u32::MAX` points is at most 32 levels deep.
        let mut stack = [(0u32, 0u32, 0u32, 0f32); 33];
        let mut depth = 0;
        let (mut node, mut start, mut end) = (0usize, 0usize, self.points.len());
        loop {
            while end - start > LEAF_SIZE {
                let mid = start + (end - start) / 2;
                let diff = q[self.axes[node] as usize] - self.splits[node];
                let far = if diff < 0.0 {
                    let far = (2 * node + 2, mid, end);
                    (node, end) = (2 * node + 1, mid);
                    far
                } else {
                    let far = (2 * node + 1, start, mid);
                    (node, start) = (2 * node + 2, mid);
                    far
                };
                stack[depth] = (far.0 as u32, far.1 as u32, far.2 as u32, diff * diff);
                depth += 1;
            }
            self.scan_leaf(start, end, q, found);
            loop {
                if depth == 0 {
                    return;
                }
                depth -= 1;
                let (n, s, e, d2) = stack[depth];
                if d2 < found.bound() {
                    (node, start, end) = (n as usize, s as usize, e as usize);
                    break;
                }
            }
        }
    }

    /// Offers the points of the leaf `start..end` (at most [`LEAF_SIZE`]) to `found`, in order. The squared
    /// distances are those of [`dist2`], bit for bit.
    #[inline(always)]
    fn scan_leaf<C: Found>(&self, start: usize, end: usize, q: &[f32; 3], found: &mut C) {
        let [xs, ys, zs] = &self.by_axis;
        let (xs, ys, zs) =
            (&xs[start..start + LEAF_SIZE], &ys[start..start + LEAF_SIZE], &zs[start..start + LEAF_SIZE]);
        let mut d2 = [0f32; LEAF_SIZE];
        for j in 0..LEAF_SIZE {
            let d = [xs[j] - q[0], ys[j] - q[1], zs[j] - q[2]];
            d2[j] = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        }
        for (j, &d) in d2[..end - start].iter().enumerate() {
            if d < found.bound() {
                found.offer(d, (start + j) as u32);
            }
        }
    }

    /// The `k` nearest points to `q`, nearest first, as `(dist2, input index)`
    /// pairs written into `out` (cleared first; its capacity is reused). Fewer
    /// than `k` come back when the tree holds fewer points, none for a
    /// non-finite query.
    pub fn knn_into(&self, q: [f32; 3], k: usize, out: &mut Vec<(f32, u32)>) {
        out.clear();
        if k == 0 {
            return;
        }
        let mut best = Best { items: out, k };
        self.search_from_root(&q, &mut best);
        for item in out.iter_mut() {
            item.1 = self.ids[item.1 as usize];
        }
    }

    /// Input indices of every point within `radius` of `q` (inclusive, in no
    /// particular order), written into `out` (cleared first).
    pub fn within_into(&self, q: [f32; 3], radius: f32, out: &mut Vec<u32>) {
        out.clear();
        self.for_each_within(q, radius, |slot, _| out.push(self.ids[slot]));
    }

    /// Calls `visit(slot, dist2)` for every point within `radius` of `q` (inclusive, in tree order), with the
    /// point's slot in [`KdTree::ids_in_tree_order`] and its squared distance. Callers that keep their
    /// per-point data in tree order read it contiguously, and no list of neighbours is built.
    pub fn for_each_within(&self, q: [f32; 3], radius: f32, mut visit: impl FnMut(usize, f32)) {
        self.within_rec(0, 0, self.points.len(), &q, radius * radius, &mut visit);
    }

    fn within_rec(
        &self,
        node: usize,
        start: usize,
        end: usize,
        q: &[f32; 3],
        r2: f32,
        visit: &mut impl FnMut(usize, f32),
    ) {
        if end - start <= LEAF_SIZE {
            for (j, p) in self.points[start..end].iter().enumerate() {
                let d2 = dist2(p, q);
                if d2 <= r2 {
                    visit(start + j, d2);
                }
            }
            return;
        }
        let mid = start + (end - start) / 2;
        let diff = q[self.axes[node] as usize] - self.splits[node];
        if diff <= 0.0 || diff * diff <= r2 {
            self.within_rec(2 * node + 1, start, mid, q, r2, visit);
        }
        if diff >= 0.0 || diff * diff <= r2 {
            self.within_rec(2 * node + 2, mid, end, q, r2, visit);
        }
    }

    /// The nearest tree point of every query (in parallel): input indices and
    /// squared distances, one per query. Queries must be finite.
    ///
    /// # Errors
    /// [`CloudError::Core`] with [`NonFinite`](parse3d_core::CoreError::NonFinite) for a query with
    /// a NaN or infinite coordinate.
    pub fn nearest_batch(&self, queries: &[[f32; 3]]) -> Result<(Vec<u32>, Vec<f32>), CloudError> {
        check_cloud("kd-tree queries", queries, 0)?;
        Ok(queries.par_iter().with_min_len(256).map(|&q| self.nearest(q)).unzip())
    }

    /// The `k` nearest tree points of every query, in parallel. `k` must be in
    /// `1..=len()` and the queries finite.
    ///
    /// # Errors
    /// [`CloudError::Core`] with [`NonFinite`](parse3d_core::CoreError::NonFinite) for a non-finite
    /// query, and [`CloudError::Core`] with
    /// [`InvalidParameter`](parse3d_core::CoreError::InvalidParameter) for `k` outside `1..=len()`.
    pub fn knn_batch(&self, queries: &[[f32; 3]], k: usize) -> Result<Neighbours, CloudError> {
        check_cloud("kd-tree queries", queries, 0)?;
        if k == 0 || k > self.len() {
            return Err(CloudError::invalid(
                "k (neighbours per query)",
                format!("expected 1..={} (the number of points in the tree), found {k}", self.len()),
            ));
        }
        let mut indices = vec![0u32; queries.len() * k];
        let mut dists = vec![0f32; queries.len() * k];
        indices.par_chunks_mut(k).zip(dists.par_chunks_mut(k)).zip(queries.par_iter()).with_min_len(128).for_each_init(
            || Vec::with_capacity(k + 1),
            |buf, ((ind, dst), &q)| {
                self.knn_into(q, k, buf);
                for (j, &(d, i)) in buf.iter().enumerate() {
                    ind[j] = i;
                    dst[j] = d;
                }
            },
        );
        Ok(Neighbours { k, indices, dist2: dists })
    }

    /// Input indices of the tree points within `radius` of each query, in
    /// parallel (one list per query, unsorted). Queries must be finite.
    ///
    /// # Errors
    /// [`CloudError::Core`] with [`NonFinite`](parse3d_core::CoreError::NonFinite) for a non-finite
    /// query, and [`CloudError::Core`] with
    /// [`InvalidParameter`](parse3d_core::CoreError::InvalidParameter) for a radius that is
    /// negative or not finite.
    pub fn within_batch(&self, queries: &[[f32; 3]], radius: f32) -> Result<Vec<Vec<u32>>, CloudError> {
        check_cloud("kd-tree queries", queries, 0)?;
        if !(radius.is_finite() && radius >= 0.0) {
            return Err(CloudError::invalid("search radius", format!("expected a finite value >= 0, found {radius}")));
        }
        Ok(queries
            .par_iter()
            .map(|&q| {
                let mut out = Vec::new();
                self.within_into(q, radius, &mut out);
                out
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::random_cloud;
    use parse3d_core::CoreError;
    use proptest::prelude::*;

    fn brute_knn(pts: &[[f32; 3]], q: [f32; 3], k: usize) -> Vec<f32> {
        let mut d: Vec<f32> = pts.iter().map(|p| dist2(p, &q)).collect();
        d.sort_by(f32::total_cmp);
        d.truncate(k);
        d
    }

    #[test]
    fn knn_matches_brute_force() {
        let pts = random_cloud(3000, 1);
        let queries = random_cloud(200, 2);
        let tree = KdTree::new(&pts).unwrap();
        let nb = tree.knn_batch(&queries, 7).unwrap();
        for (qi, &q) in queries.iter().enumerate() {
            assert_eq!(nb.dist2_of(qi), brute_knn(&pts, q, 7).as_slice());
            for (&i, &d) in nb.indices_of(qi).iter().zip(nb.dist2_of(qi)) {
                assert_eq!(dist2(&pts[i as usize], &q), d);
            }
        }
    }

    #[test]
    fn radius_search_matches_brute_force() {
        let pts = random_cloud(2000, 3);
        let tree = KdTree::new(&pts).unwrap();
        let lists = tree.within_batch(&random_cloud(50, 4), 0.3).unwrap();
        for (q, list) in random_cloud(50, 4).iter().zip(&lists) {
            let mut got = list.clone();
            got.sort();
            let want: Vec<u32> = (0..pts.len() as u32).filter(|&i| dist2(&pts[i as usize], q) <= 0.09).collect();
            assert_eq!(got, want);
        }
    }

    #[test]
    fn k_nearest_within_matches_brute_force() {
        let mut pts = random_cloud(800, 11);
        pts.extend_from_within(..20);
        let tree = KdTree::new(&pts).unwrap();
        let queries = random_cloud(300, 12);
        let seeds_of = |i: usize| -> Vec<u32> {
            let prev = queries[i.saturating_sub(1)].map(|v| v * 1.3);
            let last = tree.k_nearest_within::<6>(prev, 0.05, &[]);
            last.slots[..last.len].to_vec()
        };
        for (i, q) in queries.iter().copied().enumerate() {
            let q = [q[0] * 1.3, q[1] * 1.3, q[2] * 1.3];
            let bound = [0.002, 0.01, 0.05, 0.3][i % 4];
            let mut d: Vec<f32> = pts.iter().map(|p| dist2(p, &q)).filter(|&d| d <= bound).collect();
            d.sort_by(f32::total_cmp);
            let check = |len: usize, got: &[f32], slots: &[u32], beyond: f32, k: usize| {
                assert_eq!(len, d.len().min(k), "query {i}");
                assert_eq!(got, &d[..len], "query {i}");
                for (&slot, &g) in slots.iter().zip(got) {
                    let (p, id) = tree.at_slot(slot).unwrap();
                    assert_eq!((dist2(&p, &q), pts[id as usize]), (g, p));
                }
                let want = if d.len() >= k { d[k - 1] } else { bound.next_up() };
                assert_eq!(beyond, want, "query {i}");
            };
            let one = tree.k_nearest_within::<1>(q, bound, &[]);
            check(one.len, &one.d2[..one.len], &one.slots[..one.len], one.beyond_d2, 1);
            let six = tree.k_nearest_within::<6>(q, bound, &[]);
            check(six.len, &six.d2[..six.len], &six.slots[..six.len], six.beyond_d2, 6);
            // Seeds (the last answer, a far slot, one beyond the tree, a repeat) change nothing.
            let seeds = [seeds_of(i), vec![3, 3, u32::MAX]].concat();
            let seeded = tree.k_nearest_within::<6>(q, bound, &seeds);
            check(seeded.len, &seeded.d2[..seeded.len], &seeded.slots[..seeded.len], seeded.beyond_d2, 6);
        }
        assert_eq!(tree.at_slot(u32::MAX), None);
        assert_eq!(tree.k_nearest_within::<3>([f32::NAN; 3], 1.0, &[0, 1]).len, 0);
    }

    #[test]
    fn nearest_within_matches_the_unbounded_search() {
        let pts = random_cloud(500, 7);
        let tree = KdTree::new(&pts).unwrap();
        for (i, q) in random_cloud(200, 8).into_iter().enumerate() {
            let q = [q[0] * 1.5, q[1] * 1.5, q[2] * 1.5];
            let (j, d2) = tree.nearest(q);
            let bound = [0.0, 0.01, 0.05, 0.2][i % 4];
            match tree.nearest_within(q, bound) {
                Some((jb, db)) => {
                    assert!(d2 <= bound && db == d2, "query {i}: bounded {db} vs {d2} (bound {bound})");
                    assert_eq!(jb, j);
                }
                None => assert!(d2 > bound, "query {i}: missed a point at {d2} within {bound}"),
            }
        }
        assert_eq!(tree.nearest_within(pts[3], 0.0).map(|r| r.1), Some(0.0), "the bound is inclusive");
    }

    #[test]
    fn duplicates_and_tiny_trees_work() {
        let pts = vec![[1.0, 1.0, 1.0]; 100];
        let tree = KdTree::new(&pts).unwrap();
        assert_eq!(tree.nearest([1.0, 1.0, 1.5]).1, 0.25);
        let one = KdTree::new(&[[0.0, 0.0, 0.0]]).unwrap();
        let mut out = Vec::new();
        one.knn_into([1.0, 0.0, 0.0], 5, &mut out);
        assert_eq!(out, vec![(1.0, 0)]);
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(matches!(KdTree::new(&[]), Err(CloudError::TooFewPoints { .. })));
        assert!(matches!(
            KdTree::new(&[[0.0, f32::INFINITY, 0.0]]),
            Err(CloudError::Core(CoreError::NonFinite { index: 0, .. }))
        ));
        let tree = KdTree::new(&[[0.0; 3]; 3]).unwrap();
        assert!(tree.knn_batch(&[[0.0; 3]], 4).is_err());
        assert!(tree.knn_batch(&[[0.0; 3]], 0).is_err());
        assert!(tree.within_batch(&[[0.0; 3]], f32::NAN).is_err());
        assert!(tree.knn_batch(&[[f32::NAN, 0.0, 0.0]], 1).is_err());
        assert!(tree.nearest_batch(&[[0.0, f32::INFINITY, 0.0]]).is_err());
        assert!(tree.nearest([f32::NAN; 3]).1.is_nan());
        let mut out = Vec::new();
        tree.knn_into([f32::NAN; 3], 2, &mut out);
        assert!(out.is_empty());
    }

    proptest! {
        #[test]
        fn nearest_is_the_brute_force_minimum(seed in 0u64..1000, n in 1usize..400, qx in -2f32..2.0, qy in -2f32..2.0) {
            let pts = random_cloud(n, seed);
            let tree = KdTree::new(&pts).unwrap();
            let q = [qx, qy, 0.3];
            let (i, d) = tree.nearest(q);
            prop_assert_eq!(d, brute_knn(&pts, q, 1)[0]);
            prop_assert_eq!(dist2(&pts[i as usize], &q), d);
        }
    }
}
