use proptest::prelude::*;

use super::*;

fn block(lo: [i32; 3], hi: [i32; 3]) -> Vec<[f32; 3]> {
    let mut out = Vec::new();
    for i in lo[0]..hi[0] {
        for j in lo[1]..hi[1] {
            for k in lo[2]..hi[2] {
                out.push([i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5]);
            }
        }
    }
    out
}

#[test]
fn kernel_is_one_at_zero_and_vanishes_with_its_slope_at_the_radius() {
    let k = Kernel::new(2.0);
    assert!((k.eval(0.0).0 - 1.0).abs() < 1e-12);
    let r2 = k.radius().powi(2);
    let (v, d) = k.eval(r2 * (1.0 - 1e-9));
    assert!(v.abs() < 1e-8 && d.abs() < 1e-8, "{v} {d}");
    assert_eq!(k.eval(r2 * 1.01), (0.0, 0.0));
    assert!((k.radius() - 2.0 * (10f64).ln().sqrt()).abs() < 1e-12);
    let mut prev = 2.0;
    for i in 0..50 {
        let (v, _) = k.eval(r2 * f64::from(i) / 50.0);
        assert!(v < prev && v >= 0.0);
        prev = v;
    }
}

#[test]
fn samples_are_the_cell_centres_of_the_unit_cube() {
    let s = unit_cube_samples();
    assert_eq!(s.len(), 64);
    let mean: f64 = s.iter().map(|p| p[0] + p[1] + p[2]).sum::<f64>();
    assert!(mean.abs() < 1e-12);
    assert!(s.iter().all(|p| p.iter().all(|v| v.abs() == 0.25 || v.abs() == 0.75)));
}

#[test]
fn alpha_is_clamped() {
    assert_eq!(negative_weight(10, 1000), 0.1);
    assert_eq!(negative_weight(1000, 10), 10.0);
    assert!((negative_weight(100, 1000) - 0.5).abs() < 1e-12);
}

#[test]
fn the_best_box_is_the_block_and_overhangs_cost_energy() {
    let q = block([0, 0, 0], [6, 4, 2]);
    let neg: Vec<[f32; 3]> = block([-3, -3, -3], [9, 7, 5]).into_iter().filter(|p| !q.contains(p)).collect();
    let field = Field::new(&q, &neg, 0.5).unwrap();
    let fit = BoxParams::from_half_sizes([3.0, 2.0, 1.0], [3.0, 2.0, 1.0], [0.0; 3]);
    let wide = BoxParams::from_half_sizes([4.5, 2.0, 1.0], [3.0, 2.0, 1.0], [0.0; 3]);
    let small = BoxParams::from_half_sizes([1.5, 1.0, 0.5], [3.0, 2.0, 1.0], [0.0; 3]);
    let turned = BoxParams::from_half_sizes([3.0, 2.0, 1.0], [3.0, 2.0, 1.0], [0.0, 0.0, 0.6]);
    let e = field.energy(&fit);
    assert!(e > field.energy(&wide) && e > field.energy(&small) && e > field.energy(&turned));
}

/// The analytic gradient `g` of `field` at `params` (energy `e`) against
/// central differences.
fn check_gradient(field: &Field, params: &BoxParams, e: f64, g: &[f64; N_PARAMS]) -> Result<(), TestCaseError> {
    let scale = g.iter().fold(e.abs(), |m, v| m.max(v.abs())).max(1e-3);
    for i in 0..N_PARAMS {
        let h = 1e-5;
        let (mut a, mut b) = (*params, *params);
        a.0[i] += h;
        b.0[i] -= h;
        let fd = (field.energy(&a) - field.energy(&b)) / (2.0 * h);
        prop_assert!(
            (fd - g[i]).abs() <= 2e-4 * scale,
            "param {}: analytic {} vs fd {} (scale {})",
            i,
            g[i],
            fd,
            scale
        );
    }
    Ok(())
}

fn arb_params() -> impl Strategy<Value = BoxParams> {
    (prop::array::uniform3(0.5f64..3.0), prop::array::uniform3(-1.0f64..5.0), prop::array::uniform3(-0.8f64..0.8))
        .prop_map(|(h, t, a)| BoxParams::from_half_sizes(h, t, a))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn gradient_matches_central_differences(params in arb_params(), sigma in 0.6f64..2.5, seed in 0u64..1000) {
        let q = block([0, 0, 0], [4, 3, 2]);
        let neg: Vec<[f32; 3]> = block([-2, -2, -2], [6, 5, 4])
            .into_iter()
            .filter(|p| !q.contains(p))
            .enumerate()
            .filter(|(i, _)| !(*i as u64 + seed).is_multiple_of(3))
            .map(|(_, p)| p)
            .collect();
        let field = Field::new(&q, &neg, sigma).unwrap();
        let (e, g) = field.energy_and_gradient(&params, &mut Scratch::default());
        prop_assert!((field.energy(&params) - e).abs() <= 1e-12 * e.abs().max(1.0));
        check_gradient(&field, &params, e, &g)?;
    }
}

/// A `dims` grid with the voxels `pick` accepts in `Q`: the labels, and the
/// same sets as voxel-centre points, `Q⁻` with the voxels of a band of
/// `pad` voxels around the grid (space beyond the grid is `Q⁻`).
fn labelled(dims: [usize; 3], pad: i32, pick: impl Fn(usize) -> bool) -> (VoxelLabels, Vec<[f32; 3]>, Vec<[f32; 3]>) {
    let n = dims.iter().product::<usize>();
    let labels: Vec<bool> = (0..n).map(&pick).collect();
    let (mut pos, mut neg) = (Vec::new(), Vec::new());
    let d = dims.map(|v| v as i32);
    for i in -pad..d[0] + pad {
        for j in -pad..d[1] + pad {
            for k in -pad..d[2] + pad {
                let c = [i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5];
                let inside = (0..d[0]).contains(&i) && (0..d[1]).contains(&j) && (0..d[2]).contains(&k);
                if inside && labels[((i * d[1] + j) * d[2] + k) as usize] { pos.push(c) } else { neg.push(c) }
            }
        }
    }
    (VoxelLabels::new(dims, labels).unwrap(), pos, neg)
}

#[test]
fn voxel_labels_must_cover_the_grid() {
    assert!(matches!(VoxelLabels::new([2, 2, 2], vec![true; 7]), Err(PrimitivesError::Core(_))));
    assert!(matches!(VoxelLabels::new([usize::MAX, 2, 2], vec![true; 8]), Err(PrimitivesError::Core(_))));
    let (labels, pos, neg) = labelled([3, 4, 5], 0, |i| i % 3 == 0);
    assert_eq!((labels.positives(), labels.negatives()), (pos.len(), neg.len()));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// The voxel backend is the kd-tree field on the same voxel centres, with
    /// the space beyond the grid as voxels of `Q⁻`: same energy, same
    /// gradient, at both of the parser's widths and in between, for boxes
    /// inside, across and outside the grid.
    #[test]
    fn voxels_give_the_kd_tree_field(
        h in prop::array::uniform3(0.3f64..4.0),
        t in prop::array::uniform3(-3.0f64..12.0),
        a in prop::array::uniform3(-1.5f64..1.5),
        sigma in prop::sample::select(vec![0.5, 0.9, 2.0, 2.7]),
        seed in 0usize..1000,
    ) {
        let (labels, pos, neg) = labelled([9, 7, 8], 24, |i| (i * 7 + seed) % 5 < 2);
        let tree = Field::new(&pos, &neg, sigma).unwrap();
        let voxels = Field::on_voxels(&labels, sigma, 1).unwrap();
        let tree = tree.with_alpha(voxels.alpha());
        let p = BoxParams::from_half_sizes(h, t, a);
        let (e0, g0) = tree.energy_and_gradient(&p, &mut Scratch::default());
        let (e1, g1) = voxels.energy_and_gradient(&p, &mut Scratch::default());
        let scale = g0.iter().fold(e0.abs(), |m, v| m.max(v.abs())).max(1.0);
        prop_assert!((e0 - e1).abs() <= 1e-5 * scale, "energy {} vs {}", e0, e1);
        for i in 0..N_PARAMS {
            prop_assert!((g0[i] - g1[i]).abs() <= 1e-5 * scale, "param {}: {} vs {}", i, g0[i], g1[i]);
        }
    }
}

/// The solid voxels of a procedural chair on the parser's grid, with boxes
/// over it: centred on occupied voxels, 1–8 voxels half-sizes, turned.
fn chair_and_boxes() -> (crate::grid::ShapeGrid, Vec<BoxParams>) {
    let mesh = parse3d_furniture::generate(parse3d_furniture::FurnitureClass::Chair, 7).mesh();
    let pts = crate::input::points_from_mesh(&mesh).unwrap().points;
    let grid = crate::grid::ShapeGrid::new(&pts, 40, false).unwrap();
    let boxes = (0..60)
        .map(|i| {
            let c = grid.positive[(i * 7919) % grid.positive.len()];
            let h = [1.0 + (i % 8) as f64, 1.0 + (i * 3 % 7) as f64, 1.0 + (i * 5 % 6) as f64];
            let a = [0.3 * ((i % 5) as f64 - 2.0), 0.2 * ((i % 3) as f64 - 1.0), 0.1 * (i % 7) as f64];
            BoxParams::from_half_sizes(h, [f64::from(c[0]), f64::from(c[1]), f64::from(c[2])], a)
        })
        .collect();
    (grid, boxes)
}

/// At the coarse stage's width, merging 2³ voxels changes the energy of real
/// boxes by a few per cent of the shape's energy scale, and keeps their order.
#[test]
fn merged_voxels_keep_the_coarse_energy() {
    let (grid, boxes) = chair_and_boxes();
    let labels = grid.labels(|_| true).unwrap();
    let exact = Field::on_voxels(&labels, 2.0, 1).unwrap();
    let merged = Field::on_voxels(&labels, 2.0, merge_for(2.0)).unwrap();
    assert_eq!(merge_for(2.0), 2);
    assert_eq!(merge_for(0.5), 1);
    let e0: Vec<f64> = boxes.iter().map(|b| exact.energy(b)).collect();
    let e1: Vec<f64> = boxes.iter().map(|b| merged.energy(b)).collect();
    let scale = e0.iter().fold(0f64, |m, e| m.max(e.abs()));
    let worst = e0.iter().zip(&e1).map(|(a, b)| (a - b).abs()).fold(0f64, f64::max);
    let mean_rel = e0.iter().zip(&e1).map(|(a, b)| (a - b).abs() / a.abs().max(0.05 * scale)).sum::<f64>() / 60.0;
    println!("merged vs exact: worst {worst:.3} of scale {scale:.1}, mean relative {mean_rel:.4}");
    assert!(worst < 0.05 * scale, "worst {worst} of {scale}");
    // The pairs whose energies differ by more than the worst error keep their order.
    let mut swapped = 0;
    for i in 0..60 {
        for j in 0..60 {
            if e0[i] > e0[j] + 2.0 * worst && e1[i] <= e1[j] {
                swapped += 1;
            }
        }
    }
    assert_eq!(swapped, 0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// The merged field's gradient is its own derivative.
    #[test]
    fn merged_gradient_matches_central_differences(params in arb_params(), merge in 2usize..4, seed in 0usize..100) {
        let (labels, _, _) = labelled([9, 7, 8], 0, |i| (i * 7 + seed) % 5 < 2);
        let field = Field::on_voxels(&labels, 2.0, merge).unwrap();
        let (e, g) = field.energy_and_gradient(&params, &mut Scratch::default());
        check_gradient(&field, &params, e, &g)?;
    }
}
