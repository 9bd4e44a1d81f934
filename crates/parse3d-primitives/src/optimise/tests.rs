use super::*;

fn block(n: [i32; 3]) -> Vec<[f32; 3]> {
    let mut out = Vec::new();
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                out.push([i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5]);
            }
        }
    }
    out
}

#[test]
fn alternation_grows_a_small_box_inside_the_block() {
    let q = block([8, 4, 2]);
    let neg: Vec<[f32; 3]> = (0..12 * 8 * 6)
        .map(|i| [(i / 48) as f32 - 1.5, (i / 6 % 8) as f32 - 1.5, (i % 6) as f32 - 1.5])
        .filter(|p| !q.contains(p))
        .collect();
    let field = Field::new(&q, &neg, 2.0).unwrap();
    let start = BoxParams::from_half_sizes([1.0, 1.0, 0.5], [3.0, 2.0, 1.0], [0.0; 3]);
    let coarse = alternate(&field, start, 1, Budget { max_iters: 30, tolerance: 0.0 });
    let fine = alternate(&field.with_sigma(0.5), coarse, 1, Budget { max_iters: 30, tolerance: 0.0 });
    assert!(field.with_sigma(0.5).energy(&fine) > field.with_sigma(0.5).energy(&start));
    let (h, h0) = (fine.half_sizes(), start.half_sizes());
    assert!((0..3).all(|k| h[k] > h0[k] && h[k] < 4.5), "{h:?}");
    let c = fine.centre();
    assert!((0.0..8.0).contains(&c[0]) && (0.0..4.0).contains(&c[1]) && (0.0..2.0).contains(&c[2]), "{c:?}");
}

#[test]
fn a_stage_never_loses_energy() {
    let q = block([3, 3, 3]);
    let field = Field::new(&q, &[], 1.0).unwrap();
    let start = BoxParams::from_half_sizes([1.5; 3], [1.5; 3], [0.0; 3]);
    let after = maximise(&field, start, ROTATION, Budget { max_iters: 10, tolerance: 1e-3 });
    assert!(field.energy(&after) >= field.energy(&start));
}

/// A slab 36 x 36 x 3 voxels: a small box at its middle grows over most of
/// it. argmin's L-BFGS stopped such a box at 10 x 4 voxels after two
/// iterations (module docs).
#[test]
fn a_small_box_grows_over_a_wide_slab() {
    let dims = [40, 40, 9];
    let labels: Vec<bool> = (0..dims[0] * dims[1] * dims[2])
        .map(|idx| {
            let (i, j, k) = (idx / (dims[1] * dims[2]), idx / dims[2] % dims[1], idx % dims[2]);
            (2..38).contains(&i) && (2..38).contains(&j) && (3..6).contains(&k)
        })
        .collect();
    let labels = crate::field::VoxelLabels::new(dims, labels).unwrap();
    let coarse = Field::on_voxels(&labels, 2.0, 2).unwrap();
    let start = BoxParams::from_half_sizes([2.0; 3], [20.0, 20.0, 4.5], [0.0; 3]);
    let p = alternate(&coarse, start, 1, Budget { max_iters: 15, tolerance: 1e-3 });
    let h = p.half_sizes();
    assert!(h[0] > 12.0 && h[1] > 12.0 && h[2] < 3.0, "{h:?}");
    assert!(coarse.energy(&p) > 5.0 * coarse.energy(&start));
}
