use super::*;
use crate::grid::vertices_near;
use rand::{Rng, SeedableRng};

/// Samples on a unit sphere with outward normals and scales between 0.05 and 0.1, in the tree's order.
fn sphere_samples(n: usize) -> (Vec<[f32; 3]>, Vec<Sample>, KdTree) {
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let mut pts = Vec::with_capacity(n);
    let mut normals = Vec::with_capacity(n);
    while pts.len() < n {
        let v: [f32; 3] = std::array::from_fn(|_| rng.random_range(-1.0f32..1.0));
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        if l > 0.1 && l <= 1.0 {
            normals.push(v.map(|c| c / l));
            pts.push(v.map(|c| c / l));
        }
    }
    let sigmas: Vec<f64> = (0..n).map(|_| rng.random_range(0.05..0.1)).collect();
    let tree = KdTree::new(&pts).unwrap();
    let by_slot = tree
        .ids_in_tree_order()
        .iter()
        .map(|&i| Sample::new(pts[i as usize], normals[i as usize], sigmas[i as usize]))
        .collect();
    (pts, by_slot, tree)
}

/// FSSR's basis and weight by the textbook formulas, with `f64::exp`.
fn basis(q: &[f64; 3], s: &Sample) -> (f64, f64) {
    let d = [0, 1, 2].map(|k| q[k] - s.p[k]);
    let x = d[0] * s.n[0] + d[1] * s.n[1] + d[2] * s.n[2];
    let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - x * x).max(0.0).sqrt();
    let sigma = 1.0 / s.inv_sigma;
    let (u, v) = (x / sigma, r / sigma);
    if !(-3.0..3.0).contains(&u) || v >= 3.0 {
        return (0.0, 0.0);
    }
    let wx = if u < 0.0 { u * u / 9.0 + 2.0 * u / 3.0 + 1.0 } else { 2.0 * u * u * u / 27.0 - u * u / 3.0 + 1.0 };
    let wr = 2.0 * v * v * v / 27.0 - v * v / 3.0 + 1.0;
    let f = x / (std::f64::consts::TAU * sigma.powi(4)) * (-0.5 * (u * u + v * v)).exp();
    (f, wx * wr)
}

#[test]
fn the_blocked_field_equals_a_sum_over_every_sample() {
    let (pts, by_slot, tree) = sphere_samples(600);
    let (origin, h) = ([-1.5; 3], 0.07);
    let keys = vertices_near(&pts, &origin, h, 1);
    let radius = 0.3;
    let field = Field { keys: &keys, origin, h, tree: &tree, by_slot: &by_slot, radius };
    let (values, ok) = field.evaluate(0.5);
    let mut trusted = 0;
    for (i, &k) in keys.iter().enumerate() {
        let c = unpack(k);
        let q = [0, 1, 2].map(|d| origin[d] + h * c[d] as f64);
        let (mut fw, mut w) = (0.0, 0.0);
        for s in &by_slot {
            let d2: f64 = (0..3).map(|d| (q[d] - s.p[d]).powi(2)).sum();
            if d2 <= radius * radius {
                let (f, wi) = basis(&q, s);
                fw += f * wi;
                w += wi;
            }
        }
        let want = if w > 0.0 { fw / w } else { 0.0 };
        assert!((values[i] as f64 - want).abs() <= 1e-5 * want.abs().max(1.0), "vertex {c:?}: {} vs {want}", values[i]);
        assert_eq!(ok[i], w > 0.5, "vertex {c:?}: W = {w}");
        trusted += usize::from(ok[i]);
    }
    assert!(trusted > keys.len() / 4, "{trusted} of {} vertices trusted", keys.len());
}

#[test]
fn the_cpu_specific_sums_match_the_portable_ones_bit_for_bit() {
    let (_, by_slot, _) = sphere_samples(200);
    let mut near = Columns::default();
    by_slot.iter().for_each(|s| near.push(s));
    while !near.len().is_multiple_of(LANES) {
        near.push(&Sample::FAR);
    }
    for q in [[0.0, 0.0, 1.02], [0.7, -0.7, 0.0], [0.0, 0.0, 0.0]] {
        let (a, b) = (sums(&q, &near, 0.09), sums_portable(&q, &near, 0.09));
        assert_eq!((a.0.to_bits(), a.1.to_bits()), (b.0.to_bits(), b.1.to_bits()), "at {q:?}");
    }
}
